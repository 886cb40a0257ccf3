//! `mason` with no subcommand, or `mason app`: the desktop window on a mission (the embedded
//! default when none is given).

use std::process::ExitCode;

use super::{EXIT_INVALID, TrialArgs};

#[derive(Debug, Default, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub trial: TrialArgs,
    /// Pin an onboard camera to the camera panel, AGENT/CAMERA (repeatable).
    #[arg(long, value_name = "AGENT/CAMERA")]
    pub camera: Vec<String>,
    /// Start playing at once.
    #[arg(long)]
    pub play: bool,
    /// Write a screenshot of the whole window (PNG) after `--screenshot-after` seconds of wall
    /// time, then close.
    #[arg(long, value_name = "FILE.png")]
    pub screenshot: Option<std::path::PathBuf>,
    #[arg(long, value_name = "SECS", default_value_t = 5.0, requires = "screenshot")]
    pub screenshot_after: f64,
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let Some(source) = args.trial.load_valid()? else {
        return Ok(ExitCode::from(EXIT_INVALID));
    };
    if !(args.screenshot_after.is_finite() && args.screenshot_after >= 0.0) {
        anyhow::bail!(
            "--screenshot-after {}: expected seconds, 0 or more",
            args.screenshot_after
        );
    }
    let mut cameras = Vec::new();
    for spec in &args.camera {
        match mason::render::capture::Viewpoint::camera(spec).map_err(anyhow::Error::msg)? {
            mason::render::capture::Viewpoint::Camera(id) => cameras.push(id),
            mason::render::capture::Viewpoint::Overview => {}
        }
    }
    let start = mason::gui::Start {
        play: args.play,
        cameras,
        screenshot: args.screenshot.clone().map(|p| {
            mason::gui::Screenshot::new(p, std::time::Duration::from_secs_f64(args.screenshot_after))
        }),
    };
    mason::gui::run(&source.mission, &source.name, start)?;
    Ok(ExitCode::SUCCESS)
}
