// Opaque solids (vertex stage `vs_instance` in common.wgsl), shaded by an ambient term plus one
// directional light. Colours are display values written as they are (no sRGB conversion), so
// detectors see albedo times shading.

@fragment
fn fs_main(in: InstanceOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let lambert = max(dot(n, view.sun.xyz), 0.0);
    let ambient = view.sun.w;
    let shade = ambient + (1.0 - ambient) * lambert;
    return vec4<f32>(in.colour.rgb * shade, 1.0);
}
