//! Rendering and vision benchmarks (`cargo bench -p mason --bench render`), on whatever adapter
//! wgpu finds (lavapipe on a machine without a GPU):
//! - offscreen render plus read-back of one camera frame of the default mission, at 320x240
//!   and 640x480;
//! - the pick, front and edge detectors on one 640x480 frame;
//! - a rendered trial's real-time factor with four 640x480 cameras (two UAV down cameras, a UAV
//!   side camera, the UGV front camera) rendered and run through their detectors at 15 Hz,
//!   against the same trial with no cameras, measured in the same run.

use std::time::Instant;

use glam::DVec2;
use mason::render::Renderer;
use mason::render::capture::{Viewpoint, frame};
use mason_planner::colour::Colour;
use mason_planner::mission::{AgentId, Mission};
use mason_sim::vision::edge::{EdgeClass, EdgeEnd, EdgeTarget, detect_edge};
use mason_sim::vision::front::detect_front;
use mason_sim::vision::pick::detect_pick;
use mason_sim::{CameraId, Trial};

fn time_per<T>(n: u32, mut f: impl FnMut() -> T) -> f64 {
    let _ = f();
    let started = Instant::now();
    for _ in 0..n {
        std::hint::black_box(f());
    }
    started.elapsed().as_secs_f64() * 1e3 / f64::from(n)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mission = Mission::embedded_default()?;
    let mut trial = Trial::new(&mission, Vec::new())?;
    trial.run(40.0, |_| {})?;
    let mut r = Renderer::headless()?;
    println!("adapter: {}", r.gpu.describe());
    let down = Viewpoint::Camera(CameraId::new(&AgentId::new("uav1"), "down"));
    for size in [(320, 240), (640, 480)] {
        let (view, list) = frame(trial.world(), None, &down, Some(size))?;
        let ms = time_per(200, || r.render(&list, &view));
        println!("render + read-back {}x{}: {ms:.3} ms per frame", size.0, size.1);
    }
    let (view, list) = frame(trial.world(), None, &down, None)?;
    let empty = mason::render::DrawList {
        arena_m: list.arena_m,
        ..Default::default()
    };
    println!(
        "render + read-back 640x480, ground only: {:.3} ms per frame",
        time_per(200, || r.render(&empty, &view))
    );
    let ms = time_per(100, || frame(trial.world(), None, &down, None));
    println!("draw list from the world: {ms:.3} ms per frame");
    let img = r.render(&list, &view)?;
    let centre = DVec2::new(320.0, 240.0);
    let edge = EdgeTarget {
        class: EdgeClass::Steel,
        end: EdgeEnd::Start,
        run_dir_px: DVec2::Y,
        near_px: centre,
        band_px: None,
    };
    println!(
        "detect pick 640x480: {:.3} ms",
        time_per(100, || detect_pick(&img, Some(Colour::Red)))
    );
    println!(
        "detect front 640x480: {:.3} ms",
        time_per(100, || detect_front(&img, Colour::Red))
    );
    println!(
        "detect edge 640x480: {:.3} ms",
        time_per(100, || detect_edge(&img, edge))
    );

    // Real-time factor: 120 s of the default mission from t = 0.
    let sim_secs = 120.0;
    let cameras = [
        ("uav1", "down"),
        ("uav2", "down"),
        ("uav3", "side"),
        ("ugv1", "front"),
    ]
    .map(|(a, c)| Viewpoint::Camera(CameraId::new(&AgentId::new(a), c)));
    let baseline = {
        let mut t = Trial::new(&mission, Vec::new())?;
        let started = Instant::now();
        t.run(sim_secs, |_| {})?;
        sim_secs / started.elapsed().as_secs_f64()
    };
    let mut t = Trial::new(&mission, Vec::new())?;
    let started = Instant::now();
    let mut next = 0.0;
    let mut frames = 0u64;
    while t.time_secs() < sim_secs {
        t.step()?;
        if t.time_secs() >= next {
            next += 1.0 / 15.0;
            for (i, cam) in cameras.iter().enumerate() {
                let (view, list) = frame(t.world(), None, cam, None)?;
                let img = r.render(&list, &view)?;
                frames += 1;
                match i {
                    0 | 1 => drop(std::hint::black_box(detect_pick(&img, None))),
                    2 => drop(std::hint::black_box(detect_edge(&img, edge))),
                    _ => drop(std::hint::black_box(detect_front(&img, Colour::Red))),
                }
            }
        }
    }
    let rendered = sim_secs / started.elapsed().as_secs_f64();
    println!(
        "trial real-time factor over {sim_secs} s: {rendered:.1}x with four 640x480 cameras at 15 Hz \
         ({frames} frames), {baseline:.1}x without cameras (ratio {:.2})",
        rendered / baseline
    );
    Ok(())
}
