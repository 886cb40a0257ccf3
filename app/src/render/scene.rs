//! The scene renderer: four long-lived pipelines (ground, opaque solids, translucent overlays,
//! lines), one WGSL file each, and per-frame draw data uploaded into buffers that grow as
//! needed. [`DrawList`] is what a frame draws; [`SceneRenderer::draw`] records it into any
//! render pass with a colour target of the format it was built for and a depth target of
//! [`DEPTH_FORMAT`].

use bytemuck::{Pod, Zeroable};
use glam::{DQuat, DVec3};
use mason_planner::colour::Colour;
use mason_planner::mission::AgentId;
use mason_planner::station::GroundStation;
use mason_sim::World;
use mason_sim::palette::{self, Rgb8};
use mason_sim::scene::{Owner, Shape, Solid, solids};
use mason_sim::site::SitePart;
use wgpu::util::DeviceExt;

use super::mesh::{self, MeshData, Vertex};
use super::view::ViewCamera;

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Ground drawn this far beyond the arena's edge.
pub const GROUND_MARGIN_M: f32 = 12.0;
/// Grid lines stand this proud of the ground (the outline twice as much).
pub const GRID_PROUD_M: f64 = 0.004;
/// The arena's outline on the ground.
pub const OUTLINE: Rgb8 = [200, 200, 190];

fn mix(a: Rgb8, b: Rgb8, t: f64) -> Rgb8 {
    [0, 1, 2].map(|i| (f64::from(a[i]) * (1.0 - t) + f64::from(b[i]) * t).round() as u8)
}

/// Each pipeline's file with `shaders/common.wgsl` (the view uniform and the instanced vertex
/// stage) in front of it: WGSL has no includes.
macro_rules! shader {
    ($file:literal) => {
        concat!(
            include_str!("../../../shaders/common.wgsl"),
            "\n",
            include_str!(concat!("../../../shaders/", $file))
        )
    };
}

const MESH_WGSL: &str = shader!("mesh.wgsl");
const GHOST_WGSL: &str = shader!("ghost.wgsl");
const GROUND_WGSL: &str = shader!("ground.wgsl");
const LINES_WGSL: &str = shader!("lines.wgsl");

/// The file every pipeline's shader starts with.
pub const COMMON_WGSL_FILE: &str = "common.wgsl";

/// Every pipeline's shader (common part included), by file name, for validation.
pub const SHADERS: [(&str, &str); 4] = [
    ("mesh.wgsl", MESH_WGSL),
    ("ghost.wgsl", GHOST_WGSL),
    ("ground.wgsl", GROUND_WGSL),
    ("lines.wgsl", LINES_WGSL),
];

/// One placed unit mesh.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Instance {
    pub centre: [f32; 3],
    pub half_extent: [f32; 3],
    pub rotation: [f32; 4],
    pub colour: [f32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LineVertex {
    pub position: [f32; 3],
    pub colour: [f32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct ViewUniform {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    sun: [f32; 4],
    arena: [f32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct GroundColours {
    ground: [f32; 4],
}

fn rgba(rgb: Rgb8, alpha: f32) -> [f32; 4] {
    [
        f32::from(rgb[0]) / 255.0,
        f32::from(rgb[1]) / 255.0,
        f32::from(rgb[2]) / 255.0,
        alpha,
    ]
}

fn instance(p: DVec3, q: DQuat, half_m: DVec3, colour: [f32; 4]) -> Instance {
    Instance {
        centre: p.as_vec3().to_array(),
        half_extent: half_m.as_vec3().to_array(),
        rotation: q.as_quat().to_array(),
        colour,
    }
}

/// Which operator overlays a view shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Overlays {
    pub corridors: bool,
    pub legs: bool,
    pub ghost_slots: bool,
    /// Runs blocked by the agent working in them, as red slabs over the run.
    pub blocked: bool,
    /// The drop zone's outline, and its staging spots by what the station has them hold.
    pub drop_zone: bool,
}

impl Overlays {
    pub const ALL: Overlays = Overlays {
        corridors: true,
        legs: true,
        ghost_slots: true,
        blocked: true,
        drop_zone: true,
    };
}

/// What one frame draws.
#[derive(Debug, Clone, Default)]
pub struct DrawList {
    pub cubes: Vec<Instance>,
    pub cylinders: Vec<Instance>,
    pub ghosts: Vec<Instance>,
    pub lines: Vec<LineVertex>,
    pub arena_m: [f32; 2],
}

impl DrawList {
    /// The world as `viewer`'s cameras see it (without that vehicle, the nets and the grid),
    /// or all of it as the operator does.
    pub fn world(world: &World, viewer: Option<&AgentId>) -> DrawList {
        let arena = world.mission().arena.size_m;
        let mut list = DrawList {
            arena_m: [arena.x as f32, arena.y as f32],
            ..DrawList::default()
        };
        // The grid is the operator's: onboard cameras see plain ground, and a software
        // rasteriser is spared 300 screen-long slivers per frame.
        if viewer.is_none() {
            list.push_grid(arena.x, arena.y);
        }
        for s in solids(world, viewer) {
            // The nets are mesh: the operator sees them faintly; a camera sees through them
            // (and is spared blending them over its whole image).
            if s.owner == Owner::Site(SitePart::Net) {
                if viewer.is_none() {
                    list.ghosts
                        .push(instance(s.frame.p_m, s.frame.q, s.half_m, rgba(s.rgb, 0.15)));
                }
            } else {
                list.push_solid(&s);
            }
        }
        list
    }

    /// The ground's 1 m grid (brighter every 5 m) and the arena's outline, as boxes just proud
    /// of the ground, out to the margin drawn around the arena.
    fn push_grid(&mut self, x_m: f64, y_m: f64) {
        let m = f64::from(GROUND_MARGIN_M);
        let minor = rgba(mix(palette::GROUND, palette::GROUND_GRID, 0.6), 1.0);
        let major = rgba(palette::GROUND_GRID, 1.0);
        let outline = rgba(OUTLINE, 1.0);
        let line = |centre: DVec3, half: DVec3, colour| instance(centre, DQuat::IDENTITY, half, colour);
        let (cx, cy) = (x_m / 2.0, y_m / 2.0);
        let (hx, hy) = (cx + m, cy + m);
        let z = GRID_PROUD_M / 2.0;
        for k in (-m as i64)..=((x_m + m) as i64) {
            let (w, c) = if k % 5 == 0 { (0.03, major) } else { (0.01, minor) };
            self.cubes
                .push(line(DVec3::new(k as f64, cy, z), DVec3::new(w, hy, z), c));
        }
        for k in (-m as i64)..=((y_m + m) as i64) {
            let (w, c) = if k % 5 == 0 { (0.03, major) } else { (0.01, minor) };
            self.cubes
                .push(line(DVec3::new(cx, k as f64, z), DVec3::new(hx, w, z), c));
        }
        let z = GRID_PROUD_M;
        for (centre, half) in [
            (DVec3::new(cx, 0.0, z), DVec3::new(cx, 0.05, z)),
            (DVec3::new(cx, y_m, z), DVec3::new(cx, 0.05, z)),
            (DVec3::new(0.0, cy, z), DVec3::new(0.05, cy, z)),
            (DVec3::new(x_m, cy, z), DVec3::new(0.05, cy, z)),
        ] {
            self.cubes.push(line(centre, half, outline));
        }
    }

    fn push_solid(&mut self, s: &Solid) {
        let i = instance(s.frame.p_m, s.frame.q, s.half_m, rgba(s.rgb, 1.0));
        match s.shape {
            Shape::Cube => self.cubes.push(i),
            Shape::Cylinder => self.cylinders.push(i),
        }
    }

    /// The operator's overlays: corridors and empty slots from the world, planned legs from the
    /// ground station when there is one.
    pub fn with_overlays(
        mut self,
        world: &World,
        station: Option<&GroundStation>,
        overlays: Overlays,
    ) -> DrawList {
        let mission = world.mission();
        let arena = mission.arena.size_m;
        if overlays.corridors {
            for alt in &mission.corridors.altitudes_m {
                self.ghosts.push(instance(
                    DVec3::new(arena.x / 2.0, arena.y / 2.0, *alt),
                    DQuat::IDENTITY,
                    DVec3::new(arena.x / 2.0, arena.y / 2.0, 0.05),
                    [0.3, 0.6, 1.0, 0.05],
                ));
            }
        }
        if overlays.ghost_slots {
            let filled: Vec<_> = [
                mason_planner::colour::WallKind::Uav,
                mason_planner::colour::WallKind::Ugv,
            ]
            .into_iter()
            .flat_map(|w| world.placed(w).into_keys())
            .collect();
            for slot in &world.layout().slots {
                if filled.contains(&slot.id) {
                    continue;
                }
                let size = brick_size(world, slot.colour);
                self.ghosts.push(instance(
                    slot.pose.p_m,
                    DQuat::from_rotation_z(slot.pose.yaw_rad),
                    size / 2.0,
                    rgba(palette::brick(slot.colour), 0.3),
                ));
            }
        }
        if let (true, Some(station)) = (overlays.blocked, station) {
            for (wall, run) in station.dashboard().blocked.keys() {
                let Some(r) = world.layout().run(*wall, *run) else {
                    continue;
                };
                let mid = r.point(r.length_m / 2.0, 0.0);
                self.ghosts.push(instance(
                    mid + DVec3::Z * 0.6,
                    DQuat::from_rotation_z(r.dir.y.atan2(r.dir.x)),
                    DVec3::new(r.length_m / 2.0, r.width_m, 0.6),
                    [1.0, 0.15, 0.1, 0.25],
                ));
            }
        }
        if let (true, Some(station)) = (overlays.legs, station) {
            for a in station.agents().values() {
                let Some(leg) = &a.leg else { continue };
                let colour = [1.0, 1.0, 0.2, 1.0];
                for p in [leg.from_m, leg.to_m] {
                    self.lines.push(LineVertex {
                        position: [p.x as f32, p.y as f32, leg.altitude_m as f32],
                        colour,
                    });
                }
            }
        }
        if overlays.drop_zone {
            self.draw_drop_zone(world, station);
        }
        self
    }

    /// A rectangle on the ground outlined at `z_m`, its four edges as line pairs.
    pub fn outline(&mut self, rect: &mason_planner::geometry::Rect, z_m: f32, colour: [f32; 4]) {
        let c = rect.corners();
        for k in 0..4 {
            for p in [c[k], c[(k + 1) % 4]] {
                self.lines.push(LineVertex {
                    position: [p.x as f32, p.y as f32, z_m],
                    colour,
                });
            }
        }
    }

    /// The drop zone's outline on the ground, and a slab over each staging spot: grey while
    /// free, yellow while a UAV brings a brick, green while one lies there, red once closed.
    fn draw_drop_zone(&mut self, world: &World, station: Option<&GroundStation>) {
        use mason_planner::dashboard::StagingStatus;
        let mission = world.mission();
        if world.layout().staging.is_empty() {
            return;
        }
        let zone = mason_planner::staging::zone_rect(&mission.strategy.drop_zone);
        self.outline(&zone, 0.02, [0.9, 0.9, 0.95, 1.0]);
        let largest = mason_planner::staging::largest_brick_m(mission);
        for spot in &world.layout().staging {
            let status = station.map(|s| s.dashboard().staging_spot(spot.id).status);
            let colour = match status {
                Some(StagingStatus::Reserved { .. }) => [1.0, 0.85, 0.2, 0.35],
                Some(StagingStatus::Holding { .. }) => [0.3, 0.9, 0.4, 0.35],
                Some(StagingStatus::Closed) => [1.0, 0.2, 0.15, 0.35],
                Some(StagingStatus::Free) | None => [0.8, 0.8, 0.85, 0.2],
            };
            self.ghosts.push(instance(
                spot.pose.p_m.extend(0.01),
                DQuat::from_rotation_z(spot.pose.yaw_rad),
                DVec3::new(largest.x / 2.0, largest.y / 2.0, 0.01),
                colour,
            ));
        }
    }
}

fn brick_size(world: &World, colour: Colour) -> DVec3 {
    let t = world.mission().bricks.get(colour);
    DVec3::new(t.length_m, t.width_m, t.height_m)
}

struct MeshBuffers {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

impl MeshBuffers {
    fn new(device: &wgpu::Device, m: &MeshData, label: &str) -> Self {
        Self {
            vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(&m.vertices),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(&m.indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
            count: m.indices.len() as u32,
        }
    }
}

/// A vertex buffer rewritten every frame, reallocated (doubling) when it is too small.
struct GrowBuffer {
    buffer: wgpu::Buffer,
    capacity: u64,
    label: &'static str,
}

impl GrowBuffer {
    fn new(device: &wgpu::Device, label: &'static str) -> Self {
        let capacity = 64 * 1024;
        Self {
            buffer: Self::alloc(device, label, capacity),
            capacity,
            label,
        }
    }

    fn alloc(device: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
        let need = bytes.len() as u64;
        if need > self.capacity {
            self.capacity = need.next_power_of_two();
            self.buffer = Self::alloc(device, self.label, self.capacity);
        }
        if need > 0 {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Counts {
    cubes: u32,
    cylinders: u32,
    ghosts: u32,
    lines: u32,
}

/// The pipelines and buffers, built once per device and colour format.
pub struct SceneRenderer {
    ground: wgpu::RenderPipeline,
    mesh: wgpu::RenderPipeline,
    ghost: wgpu::RenderPipeline,
    lines_pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
    view_buffer: wgpu::Buffer,
    cube: MeshBuffers,
    cylinder: MeshBuffers,
    instances: GrowBuffer,
    lines: GrowBuffer,
    counts: Counts,
}

impl std::fmt::Debug for SceneRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SceneRenderer").finish_non_exhaustive()
    }
}

const INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 4] =
    wgpu::vertex_attr_array![2 => Float32x3, 3 => Float32x3, 4 => Float32x4, 5 => Float32x4];
const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 2] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
const LINE_ATTRIBUTES: [wgpu::VertexAttribute; 2] = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];

struct PipelineSpec<'a> {
    label: &'a str,
    wgsl: &'a str,
    vertex_entry: &'a str,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    topology: wgpu::PrimitiveTopology,
    cull: Option<wgpu::Face>,
    blend: Option<wgpu::BlendState>,
    depth_write: bool,
}

fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    format: wgpu::TextureFormat,
    spec: PipelineSpec<'_>,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(spec.label),
        source: wgpu::ShaderSource::Wgsl(spec.wgsl.into()),
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some(spec.vertex_entry),
            compilation_options: Default::default(),
            buffers: spec.buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: spec.topology,
            cull_mode: spec.cull,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(spec.depth_write),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: spec.blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn uniform_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl SceneRenderer {
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let both = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene view"),
            entries: &[
                uniform_entry(0, both),
                uniform_entry(1, wgpu::ShaderStages::FRAGMENT),
            ],
        });
        let view_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scene view"),
            size: std::mem::size_of::<ViewUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let colours = GroundColours {
            ground: rgba(palette::GROUND, 1.0),
        };
        let colours_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ground colours"),
            contents: bytemuck::bytes_of(&colours),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene view"),
            layout: &bgl,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: view_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: colours_buffer.as_entire_binding(),
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let mesh_buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &VERTEX_ATTRIBUTES,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Instance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &INSTANCE_ATTRIBUTES,
            }),
        ];
        let line_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<LineVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &LINE_ATTRIBUTES,
        })];
        let tri = wgpu::PrimitiveTopology::TriangleList;
        Self {
            ground: pipeline(
                device,
                &layout,
                format,
                PipelineSpec {
                    label: "ground",
                    wgsl: GROUND_WGSL,
                    vertex_entry: "vs_main",
                    buffers: &[],
                    topology: tri,
                    cull: None,
                    blend: None,
                    depth_write: true,
                },
            ),
            mesh: pipeline(
                device,
                &layout,
                format,
                PipelineSpec {
                    label: "mesh",
                    wgsl: MESH_WGSL,
                    vertex_entry: "vs_instance",
                    buffers: &mesh_buffers,
                    topology: tri,
                    cull: Some(wgpu::Face::Back),
                    blend: None,
                    depth_write: true,
                },
            ),
            ghost: pipeline(
                device,
                &layout,
                format,
                PipelineSpec {
                    label: "ghost",
                    wgsl: GHOST_WGSL,
                    vertex_entry: "vs_instance",
                    buffers: &mesh_buffers,
                    topology: tri,
                    cull: None,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    depth_write: false,
                },
            ),
            lines_pipeline: pipeline(
                device,
                &layout,
                format,
                PipelineSpec {
                    label: "lines",
                    wgsl: LINES_WGSL,
                    vertex_entry: "vs_main",
                    buffers: &line_buffers,
                    topology: wgpu::PrimitiveTopology::LineList,
                    cull: None,
                    blend: None,
                    depth_write: true,
                },
            ),
            bind_group,
            view_buffer,
            cube: MeshBuffers::new(device, &mesh::cube(), "cube"),
            cylinder: MeshBuffers::new(device, &mesh::cylinder(), "cylinder"),
            instances: GrowBuffer::new(device, "instances"),
            lines: GrowBuffer::new(device, "lines"),
            counts: Counts::default(),
        }
    }

    /// Uploads a frame's draw data and view.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        list: &DrawList,
        view: &ViewCamera,
    ) {
        let sun = DVec3::from_array(palette::SUN_DIR.map(f64::from))
            .normalize()
            .as_vec3();
        let uniform = ViewUniform {
            view_proj: view.view_proj().to_cols_array_2d(),
            eye: view.optical.p_m.as_vec3().extend(1.0).to_array(),
            sun: sun.extend(palette::AMBIENT).to_array(),
            arena: [list.arena_m[0], list.arena_m[1], GROUND_MARGIN_M, 0.0],
        };
        queue.write_buffer(&self.view_buffer, 0, bytemuck::bytes_of(&uniform));
        let mut all = Vec::with_capacity(list.cubes.len() + list.cylinders.len() + list.ghosts.len());
        all.extend_from_slice(&list.cubes);
        all.extend_from_slice(&list.cylinders);
        all.extend_from_slice(&list.ghosts);
        self.instances.write(device, queue, bytemuck::cast_slice(&all));
        self.lines.write(device, queue, bytemuck::cast_slice(&list.lines));
        self.counts = Counts {
            cubes: list.cubes.len() as u32,
            cylinders: list.cylinders.len() as u32,
            ghosts: list.ghosts.len() as u32,
            lines: list.lines.len() as u32,
        };
    }

    /// Records the prepared frame: ground, solids, lines, then the translucent overlays.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        let c = self.counts;
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_pipeline(&self.ground);
        pass.draw(0..6, 0..1);
        pass.set_vertex_buffer(1, self.instances.buffer.slice(..));
        pass.set_pipeline(&self.mesh);
        let first_cylinder = c.cubes;
        let first_ghost = c.cubes + c.cylinders;
        self.draw_mesh(pass, &self.cube, 0..c.cubes);
        self.draw_mesh(pass, &self.cylinder, first_cylinder..first_ghost);
        if c.lines > 0 {
            pass.set_pipeline(&self.lines_pipeline);
            pass.set_vertex_buffer(0, self.lines.buffer.slice(..));
            pass.draw(0..c.lines, 0..1);
        }
        if c.ghosts > 0 {
            pass.set_pipeline(&self.ghost);
            pass.set_vertex_buffer(1, self.instances.buffer.slice(..));
            self.draw_mesh(pass, &self.cube, first_ghost..first_ghost + c.ghosts);
        }
    }

    fn draw_mesh(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        mesh: &MeshBuffers,
        instances: std::ops::Range<u32>,
    ) {
        if instances.is_empty() {
            return;
        }
        pass.set_vertex_buffer(0, mesh.vertices.slice(..));
        pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint16);
        pass.draw_indexed(0..mesh.count, 0, instances);
    }
}
