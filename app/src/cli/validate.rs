//! `mason validate`: every problem of a mission, located in the files it came from.

use std::fmt::Write as _;
use std::process::ExitCode;

use mason_planner::validate::{has_errors, validate};

use super::report::{Counts, Format, json, text_line};
use super::{MissionArgs, exit_code, write_output};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: MissionArgs,
    /// How to print the diagnostics.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let (source, locator) = args.input.load()?;
    let diagnostics = validate(&source.mission);
    let mut out = String::new();
    match args.format {
        Format::Text => {
            for diagnostic in &diagnostics {
                let _ = writeln!(out, "{}", text_line(&locator, diagnostic));
            }
            let counts = Counts::of(&diagnostics);
            if counts.errors > 0 {
                let _ = writeln!(out, "{counts}");
            } else {
                let _ = writeln!(out, "mission is valid ({counts})");
            }
        }
        Format::Json => {
            out = json(&locator, &diagnostics)?;
            out.push('\n');
        }
    }
    write_output(None, &out)?;
    Ok(exit_code(has_errors(&diagnostics)))
}
