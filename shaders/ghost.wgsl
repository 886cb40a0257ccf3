// Translucent overlays for the operator view (vertex stage `vs_instance` in common.wgsl):
// altitude corridors as slabs, empty slots as ghost bricks in their pattern colour, the nets.
// Alpha blended, depth tested but not written, lightly shaded so faces still read.

@fragment
fn fs_main(in: InstanceOut) -> @location(0) vec4<f32> {
    let shade = 0.75 + 0.25 * abs(dot(normalize(in.normal), view.sun.xyz));
    return vec4<f32>(in.colour.rgb * shade, in.colour.a);
}
