//! `mason mission`: mission files.

use std::path::PathBuf;
use std::process::ExitCode;

use mason_planner::mission::DEFAULT_MISSION_TOML;

use super::write_output;

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Print the embedded MBZIRC 2020 mission, a starting point for your own.
    Default(DefaultArgs),
}

#[derive(Debug, clap::Args)]
pub struct DefaultArgs {
    /// Write it to this file (atomically) instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

pub fn run(command: &Command) -> anyhow::Result<ExitCode> {
    match command {
        Command::Default(args) => {
            // As shipped, comments included, rather than re-serialised.
            write_output(args.out.as_deref(), DEFAULT_MISSION_TOML)?;
            Ok(ExitCode::SUCCESS)
        }
    }
}
