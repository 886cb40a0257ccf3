//! `mason` with no subcommand, or `mason app`: the desktop window on a mission (the embedded
//! default when none is given).

use std::process::ExitCode;

use super::{EXIT_INVALID, MissionArgs};

#[derive(Debug, Default, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: MissionArgs,
    /// The run's seed; default: the mission's.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let Some(mut source) = super::load_valid(&args.input)? else {
        return Ok(ExitCode::from(EXIT_INVALID));
    };
    if let Some(seed) = args.seed {
        source.mission.seed = seed;
    }
    mason::gui::run(&source.mission, &source.name)?;
    Ok(ExitCode::SUCCESS)
}
