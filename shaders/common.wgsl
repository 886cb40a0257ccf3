// Shared by every pipeline's shader (prepended to each file when the pipelines are built): the
// view uniform, and the vertex stage of instanced unit meshes (cube, cylinder) placed by
// position, rotation and half extents.

struct View {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // xyz: unit direction towards the sun; w: ambient.
    sun: vec4<f32>,
    // x, y: arena size (metres); z: margin of ground drawn around it; w: unused.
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

struct InstanceOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) colour: vec4<f32>,
};

fn rotate(q: vec4<f32>, v: vec3<f32>) -> vec3<f32> {
    let t = 2.0 * cross(q.xyz, v);
    return v + q.w * t + cross(q.xyz, t);
}

@vertex
fn vs_instance(v: VertexIn, i: InstanceIn) -> InstanceOut {
    let world = i.centre + rotate(i.rotation, v.position * i.half_extent);
    var out: InstanceOut;
    out.clip = view.view_proj * vec4<f32>(world, 1.0);
    // Normals of a scaled mesh scale by the inverse.
    out.normal = normalize(rotate(i.rotation, v.normal / i.half_extent));
    out.colour = i.colour;
    return out;
}
