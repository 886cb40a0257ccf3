// Translucent overlays for the operator view: altitude corridors as slabs and empty slots as
// ghost bricks in their pattern colour. Same instance layout as mesh.wgsl; alpha blended, depth
// tested but not written, lightly shaded so faces still read.

struct View {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    sun: vec4<f32>,
    arena: vec4<f32>,
};

@group(0) @binding(0) var<uniform> view: View;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

struct InstanceIn {
    @location(2) centre: vec3<f32>,
    @location(3) half_extent: vec3<f32>,
    @location(4) rotation: vec4<f32>,
    @location(5) colour: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) colour: vec4<f32>,
};

fn rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

@vertex
fn vs_main(v: VertexIn, i: InstanceIn) -> VertexOut {
    let world = i.centre + rotate(i.rotation, v.position * i.half_extent);
    var out: VertexOut;
    out.clip = view.view_proj * vec4<f32>(world, 1.0);
    out.normal = normalize(rotate(i.rotation, v.normal / i.half_extent));
    out.colour = i.colour;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let shade = 0.75 + 0.25 * abs(dot(normalize(in.normal), view.sun.xyz));
    return vec4<f32>(in.colour.rgb * shade, in.colour.a);
}
