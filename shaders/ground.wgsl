// The ground: one large quad at z = 0 generated from the vertex index, flat, darker outside the
// arena (the view uniform is in common.wgsl). The grid and the arena's outline are thin boxes
// drawn by the mesh pipeline: a procedural grid cost as much as the rest of a camera frame on
// a software rasteriser.

struct Colours {
    ground: vec4<f32>,
};

@group(0) @binding(1) var<uniform> colours: Colours;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> VertexOut {
    // Two triangles: (0,0) (1,0) (1,1) and (0,0) (1,1) (0,1).
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 1.0), vec2<f32>(0.0, 1.0),
    );
    let margin = view.arena.z;
    let c = corners[index];
    let xy = vec2<f32>(-margin, -margin) + c * (view.arena.xy + vec2<f32>(2.0 * margin));
    var out: VertexOut;
    out.clip = view.view_proj * vec4<f32>(xy, 0.0, 1.0);
    out.world = xy;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let shade = view.sun.w + (1.0 - view.sun.w) * max(view.sun.z, 0.0);
    var colour = colours.ground.rgb;
    let size = view.arena.xy;
    let inside = all(in.world >= vec2<f32>(0.0)) && all(in.world <= size);
    if (!inside) {
        colour = colour * 0.8;
    }
    return vec4<f32>(colour * shade, 1.0);
}
