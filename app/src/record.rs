//! rerun recordings of a trial: the site, corridors and slots once; then, over sim time, every
//! brick and vehicle pose, brick states, each agent's task and controller errors, and the
//! planner's events.

use std::path::Path;

use anyhow::Context as _;
use mason_planner::colour::Colour;
use mason_planner::mission::Mission;
use mason_sim::onboard::Machine;
use mason_sim::{BrickState, Frame, Trial, Vehicle};
use rerun::{
    Boxes3D, Color, LineStrips3D, Quaternion, RecordingStream, Scalars, TextDocument, TextLog, Transform3D,
};

/// How often poses are recorded, in sim time.
pub const RECORD_PERIOD_SECS: f64 = 0.1;
/// The timeline everything is recorded on.
pub const TIMELINE: &str = "sim_time";

#[derive(Debug)]
pub struct Recorder {
    rec: RecordingStream,
    next_secs: f64,
    events: usize,
    statics_done: bool,
}

fn colour(c: Colour) -> Color {
    match c {
        Colour::Red => Color::from_rgb(200, 40, 40),
        Colour::Green => Color::from_rgb(40, 160, 60),
        Colour::Blue => Color::from_rgb(40, 80, 200),
        Colour::Orange => Color::from_rgb(240, 140, 20),
    }
}

fn quat(f: &Frame) -> Quaternion {
    Quaternion::from_xyzw([f.q.x as f32, f.q.y as f32, f.q.z as f32, f.q.w as f32])
}

fn v3(v: glam::DVec3) -> [f32; 3] {
    v.as_vec3().to_array()
}

impl Recorder {
    /// A recording written to `path` (it must be writable now, not at the end of the run).
    pub fn create(path: &Path, mission: &Mission) -> anyhow::Result<Recorder> {
        let rec = rerun::RecordingStreamBuilder::new("mason")
            .save(path)
            .with_context(|| format!("{}: cannot write the recording", path.display()))?;
        rec.log_static(
            "mission",
            &TextDocument::new(format!("{} (seed {})", mission.name, mission.seed)),
        )?;
        Ok(Recorder {
            rec,
            next_secs: 0.0,
            events: 0,
            statics_done: false,
        })
    }

    fn statics(&mut self, trial: &Trial) -> anyhow::Result<()> {
        let world = trial.world();
        let site = world.site();
        self.rec.log_static(
            "world/site",
            &Boxes3D::from_centers_and_half_sizes(
                site.iter().map(|b| v3(b.frame.p_m)),
                site.iter().map(|b| v3(b.half_m)),
            )
            .with_quaternions(site.iter().map(|b| quat(&b.frame)))
            .with_colors(site.iter().map(|_| Color::from_rgb(150, 150, 150))),
        )?;
        let m = world.mission();
        let arena = m.arena.size_m;
        let alts = &m.corridors.altitudes_m;
        self.rec.log_static(
            "world/corridors",
            &Boxes3D::from_centers_and_half_sizes(
                alts.iter()
                    .map(|z| [(arena.x / 2.0) as f32, (arena.y / 2.0) as f32, *z as f32]),
                alts.iter()
                    .map(|_| [(arena.x / 2.0) as f32, (arena.y / 2.0) as f32, 0.05]),
            )
            .with_colors(
                alts.iter()
                    .map(|_| Color::from_unmultiplied_rgba(120, 180, 255, 40)),
            )
            .with_labels(alts.iter().map(|z| format!("corridor {z} m"))),
        )?;
        let slots = &world.layout().slots;
        self.rec.log_static(
            "world/slots",
            &Boxes3D::from_centers_and_half_sizes(
                slots.iter().map(|s| v3(s.pose.p_m)),
                slots.iter().map(|s| {
                    let t = m.bricks.get(s.colour);
                    [
                        (t.length_m / 2.0) as f32,
                        (t.width_m / 2.0) as f32,
                        (t.height_m / 2.0) as f32,
                    ]
                }),
            )
            .with_quaternions(
                slots
                    .iter()
                    .map(|s| quat(&Frame::yaw(s.pose.p_m, s.pose.yaw_rad))),
            )
            .with_colors(slots.iter().map(|s| colour(s.colour)))
            .with_labels(slots.iter().map(|s| format!("slot {}", s.id.0))),
        )?;
        Ok(())
    }

    /// Records the trial now, if a recording period has passed.
    pub fn record(&mut self, trial: &Trial) -> anyhow::Result<()> {
        let now = trial.time_secs();
        if now < self.next_secs {
            return Ok(());
        }
        self.next_secs = now + RECORD_PERIOD_SECS;
        if !self.statics_done {
            self.statics_done = true;
            self.statics(trial)?;
        }
        let rec = &self.rec;
        rec.set_duration_secs(TIMELINE, now);
        let world = trial.world();
        let bricks = world.bricks();
        let frames: Vec<Frame> = bricks.iter().map(|b| world.brick_frame(b.id)).collect();
        rec.log(
            "world/bricks",
            &Boxes3D::from_centers_and_half_sizes(
                frames.iter().map(|f| v3(f.p_m)),
                bricks.iter().map(|b| v3(b.size_m / 2.0)),
            )
            .with_quaternions(frames.iter().map(quat))
            .with_colors(bricks.iter().map(|b| colour(b.colour)))
            .with_labels(bricks.iter().map(|b| state_label(&b.state))),
        )?;
        for v in world.vehicles() {
            let agent = v.agent();
            let f = world.vehicle_frame(agent)?;
            rec.log(
                format!("world/vehicles/{agent}"),
                &Transform3D::from_translation_rotation(v3(f.p_m), quat(&f)),
            )?;
            if let Vehicle::Ugv(u) = v {
                let links: Vec<[f32; 3]> = u.link_frames(&f).iter().map(|l| v3(l.p_m)).collect();
                rec.log(format!("world/arms/{agent}"), &LineStrips3D::new([links]))?;
            }
        }
        for o in trial.onboard() {
            let agent = &o.agent;
            let task = o
                .task
                .as_ref()
                .map_or("idle".to_string(), |t| format!("{}: {}", t.id, t.kind.name()));
            let carrying = match &o.machine {
                Machine::Uav(m) => m.carrying.map(|c| c.to_string()).unwrap_or_default(),
                Machine::Ugv(m) => m
                    .carrying()
                    .iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(" "),
            };
            let state = if o.is_down() {
                "down"
            } else if o.frozen {
                "held"
            } else {
                "running"
            };
            rec.log(
                format!("agents/{agent}/state"),
                &TextDocument::new(format!("{state}; {task}; carrying [{carrying}]")),
            )?;
            let c = &o.control;
            for (name, value) in [
                ("e_cx_px", c.e_cx_px),
                ("e_cy_px", c.e_cy_px),
                ("e_yaw_deg", c.e_yaw_deg),
                ("e_area_px", c.e_area_px),
                ("cmd_vx_mps", c.cmd_v_mps[0]),
                ("cmd_vy_mps", c.cmd_v_mps[1]),
                ("cmd_vz_mps", c.cmd_v_mps[2]),
                ("cmd_yaw_rate_rad_s", c.cmd_yaw_rate_rad_s),
            ] {
                rec.log(format!("agents/{agent}/control/{name}"), &Scalars::single(value))?;
            }
        }
        let events = trial.station().events();
        for e in &events[self.events.min(events.len())..] {
            rec.log("planner/events", &TextLog::new(e.to_string()))?;
        }
        self.events = events.len();
        Ok(())
    }

    /// A camera image at sim time `now`, under `cameras/AGENT/CAMERA`.
    pub fn record_image(
        &mut self,
        now: f64,
        camera: &mason_sim::CameraId,
        img: &image::RgbaImage,
    ) -> anyhow::Result<()> {
        self.rec.set_duration_secs(TIMELINE, now);
        self.rec.log(
            format!("cameras/{}/{}", camera.agent, camera.camera),
            &rerun::Image::from_rgba32(img.as_raw().clone(), [img.width(), img.height()]),
        )?;
        Ok(())
    }

    /// Writes everything out.
    pub fn finish(self) -> anyhow::Result<()> {
        self.rec.flush_blocking().context("flushing the recording")?;
        Ok(())
    }
}

fn state_label(s: &BrickState) -> String {
    match s {
        BrickState::InPile { .. } => "in pile".into(),
        BrickState::Gripped { agent } => format!("gripped by {agent}"),
        BrickState::OnDeck { agent, slot } => format!("on {agent}'s deck {slot}"),
        BrickState::Placed { slot } => format!("placed in {slot}"),
        BrickState::Staged { spot } => format!("in {spot}"),
        BrickState::Dropped { .. } => "dropped".into(),
    }
}
