// The ground: one large quad at z = 0 generated from the vertex index, with a 1 m grid, a
// brighter 5 m grid and the arena's outline drawn procedurally from the world position (the
// view uniform is in common.wgsl).

struct Colours {
    ground: vec4<f32>,
    grid: vec4<f32>,
    outline: vec4<f32>,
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

// Coverage of lines of the given width (metres) every `spacing` metres, antialiased by the
// screen-space derivative so distant lines do not shimmer.
fn grid_line(p: vec2<f32>, spacing: f32, width: f32) -> f32 {
    let q = p / spacing;
    let d = abs(fract(q - 0.5) - 0.5) * spacing;
    let w = max(fwidth(p), vec2<f32>(1e-4));
    let cover = 1.0 - smoothstep(vec2<f32>(width * 0.5), vec2<f32>(width * 0.5) + w, d);
    return max(cover.x, cover.y);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let shade = view.sun.w + (1.0 - view.sun.w) * max(view.sun.z, 0.0);
    var colour = colours.ground.rgb;
    let minor = grid_line(in.world, 1.0, 0.02);
    let major = grid_line(in.world, 5.0, 0.06);
    colour = mix(colour, colours.grid.rgb, max(minor * 0.6, major));
    let size = view.arena.xy;
    let inside = all(in.world >= vec2<f32>(0.0)) && all(in.world <= size);
    let edge = min(min(in.world.x, size.x - in.world.x), min(in.world.y, size.y - in.world.y));
    if (inside && edge < 0.1) {
        colour = colours.outline.rgb;
    }
    if (!inside) {
        colour = colour * 0.8;
    }
    return vec4<f32>(colour * shade, 1.0);
}
