//! `mason` with no subcommand, or `mason app`: the desktop window on a mission (the embedded
//! default when none is given).

use std::process::ExitCode;

use super::{EXIT_FAILURE, EXIT_INVALID, TrialArgs};

/// The window needs an X11 or Wayland display. Without one, the user is told in one line how to
/// run the same trial headless or under Xvfb, before winit or the GPU libraries print anything,
/// and the exit code is [`EXIT_FAILURE`].
fn require_display() -> Result<(), ExitCode> {
    let has = |name: &str| std::env::var_os(name).is_some_and(|v| !v.is_empty());
    if !cfg!(target_os = "linux") || has("DISPLAY") || has("WAYLAND_DISPLAY") {
        return Ok(());
    }
    eprintln!(
        "error: the window needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set): run the \
         same trial headless with `mason run`, or the window under Xvfb with `xvfb-run mason`"
    );
    Err(ExitCode::from(EXIT_FAILURE))
}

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
    if let Err(missing) = require_display() {
        return Ok(missing);
    }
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
        // A replaced pattern is not the file's: saving asks where rather than overwrite it.
        mission_path: args
            .trial
            .input
            .mission
            .clone()
            .filter(|_| args.trial.input.pattern.is_none()),
        edit: None,
        edit_new_file: false,
    };
    mason::gui::run(&source.mission, &source.name, start)?;
    Ok(ExitCode::SUCCESS)
}

#[derive(Debug, clap::Args)]
pub struct EditArgs {
    /// The mission to edit; it may have validation errors, but must parse. A file that does
    /// not exist yet is started from the MBZIRC defaults and saved there.
    pub file: Option<std::path::PathBuf>,
}

/// `mason edit [FILE]`: the window on the planning layout with the mission in the editor. The
/// live trial runs the edited mission once it is valid, else the embedded default until
/// "Run this mission".
pub fn edit(args: &EditArgs) -> anyhow::Result<ExitCode> {
    if let Err(missing) = require_display() {
        return Ok(missing);
    }
    use mason_planner::Mission;
    let new_file = args.file.as_ref().is_some_and(|p| !p.exists());
    let edited = match &args.file {
        Some(p) if !new_file => mason::gui::editor::files::open_mission(p)?,
        _ => Mission::embedded_default()?,
    };
    let valid = !mason_planner::validate::has_errors(&mason_planner::validate::validate(&edited));
    let live = if valid {
        edited.clone()
    } else {
        Mission::embedded_default()?
    };
    let title = args.file.as_ref().map_or_else(
        || mason_planner::mission::DEFAULT_MISSION_NAME.to_string(),
        |p| p.display().to_string(),
    );
    let start = mason::gui::Start {
        mission_path: args.file.clone(),
        edit: Some(edited),
        edit_new_file: new_file,
        ..Default::default()
    };
    mason::gui::run(&live, &title, start)?;
    Ok(ExitCode::SUCCESS)
}
