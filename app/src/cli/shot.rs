//! `mason shot`: runs the headless trial to a sim time and writes what a camera (or the
//! operator's overview) sees then, as PNG.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use mason::render::Renderer;
use mason::render::capture::{Viewpoint, capture, encode_png, parse_size};
use mason_planner::mission::write_atomic;
use mason_sim::Trial;

use super::{EXIT_INVALID, TrialArgs};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub trial: TrialArgs,
    /// Sim time to run to before taking the picture.
    #[arg(long, value_name = "SECS")]
    pub at: f64,
    /// An onboard camera, AGENT/CAMERA (as uav1/down, uav2/side, ugv1/front, ugv1/arm).
    #[arg(
        long,
        value_name = "AGENT/CAMERA",
        conflicts_with = "view",
        required_unless_present = "view"
    )]
    pub camera: Option<String>,
    /// A view that is not a camera's: `overview`, the whole arena with corridors, legs and
    /// empty slots.
    #[arg(long, value_enum)]
    pub view: Option<View>,
    /// Image size, WxH (default: the camera's own, 1280x720 for the overview).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Where to write the PNG.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum View {
    Overview,
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let viewpoint = match (&args.camera, args.view) {
        (Some(spec), _) => Viewpoint::camera(spec).map_err(anyhow::Error::msg)?,
        (None, Some(View::Overview)) => Viewpoint::Overview,
        (None, None) => anyhow::bail!("give --camera AGENT/CAMERA or --view overview"),
    };
    let size = args
        .size
        .as_deref()
        .map(parse_size)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    if !(args.at.is_finite() && args.at >= 0.0) {
        anyhow::bail!("--at {}: expected a sim time in seconds, 0 or more", args.at);
    }
    let Some(source) = args.trial.load_valid()? else {
        return Ok(ExitCode::from(EXIT_INVALID));
    };
    // Find the GPU before the (long) run, so a missing driver is reported at once.
    let mut renderer = Renderer::headless()?;
    let mut trial = Trial::new(&source.mission, Vec::new())?;
    if let Viewpoint::Camera(id) = &viewpoint {
        trial.world().camera(id)?;
    }
    while trial.time_secs() < args.at {
        trial.step()?;
    }
    let img = capture(
        &mut renderer,
        trial.world(),
        Some(trial.station()),
        &viewpoint,
        size,
    )?;
    let png = encode_png(&img)?;
    write_atomic(&args.out, &png)
        .with_context(|| format!("{}: cannot write the image", args.out.display()))?;
    eprintln!(
        "{}: {}x{} at {:.2} s on {}",
        args.out.display(),
        img.width(),
        img.height(),
        trial.time_secs(),
        renderer.gpu.describe()
    );
    Ok(ExitCode::SUCCESS)
}
