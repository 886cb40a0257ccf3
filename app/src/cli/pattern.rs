//! `mason pattern`: official pattern files, generated the organisers' way or checked against a
//! mission.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::bail;
use mason_planner::Pattern;
use mason_planner::validate::{Diagnostic, Severity, has_errors, validate};

use super::report::{Counts, text_line};
use super::{MissionSource, PatternSource, exit_code, write_output};
use crate::locate::Locator;

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Draw a pattern the way the organisers' generator does; the same seed gives the same pattern.
    Generate(GenerateArgs),
    /// Check a pattern file against a mission's walls, rules and piles.
    Check(CheckArgs),
}

#[derive(Debug, clap::Args)]
pub struct GenerateArgs {
    /// The generator's seed.
    #[arg(long)]
    pub seed: u64,
    /// The mission whose walls and rules shape the pattern; the embedded one when left out.
    #[arg(long, value_name = "FILE")]
    pub mission: Option<PathBuf>,
    /// Write the pattern to this file (atomically) instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The official pattern file.
    pub file: PathBuf,
    /// The mission to check it against; the embedded one when left out.
    #[arg(long, value_name = "FILE")]
    pub mission: Option<PathBuf>,
}

pub fn run(command: &Command) -> anyhow::Result<ExitCode> {
    match command {
        Command::Generate(args) => generate(args),
        Command::Check(args) => check(args),
    }
}

fn generate(args: &GenerateArgs) -> anyhow::Result<ExitCode> {
    let source = MissionSource::load(args.mission.as_deref())?;
    let pattern = Pattern::generate(args.seed, &source.mission.pattern_spec());
    write_output(args.out.as_deref(), &pattern.to_text())?;
    Ok(ExitCode::SUCCESS)
}

fn check(args: &CheckArgs) -> anyhow::Result<ExitCode> {
    let mut source = MissionSource::load(args.mission.as_deref())?;
    let pattern = PatternSource::load(&args.file)?;
    let lines = pattern.pattern.lines.len();
    let bricks: usize = pattern.pattern.lines.iter().map(|l| l.bricks.len()).sum();
    source.mission.pattern = pattern.pattern;
    let all = validate(&source.mission);
    let mission_hint = match &args.mission {
        Some(path) => format!("mason validate --mission {}", path.display()),
        None => "mason validate".to_string(),
    };
    let blocking = all.iter().filter(|d| stops_validation(d)).count();
    if blocking > 0 {
        bail!(
            "{}: the mission has {blocking} error{} that stop validation before the pattern is checked (`{mission_hint}` shows them)",
            source.name,
            if blocking == 1 { "" } else { "s" }
        );
    }
    let (diagnostics, others): (Vec<Diagnostic>, Vec<Diagnostic>) =
        all.into_iter().partition(is_pattern_related);
    let other_errors = others.iter().filter(|d| d.severity == Severity::Error).count();
    if other_errors > 0 {
        eprintln!(
            "note: {} has {other_errors} other error{} (`{mission_hint}` shows them)",
            source.name,
            if other_errors == 1 { "" } else { "s" }
        );
    }
    let locator = Locator::for_pattern_file(&source.name, &source.text, &pattern.name, &pattern.text);
    let mut out = String::new();
    for diagnostic in &diagnostics {
        let _ = writeln!(out, "{}", text_line(&locator, diagnostic));
    }
    let counts = Counts::of(&diagnostics);
    let verdict = match counts {
        Counts {
            errors: 0,
            warnings: 0,
        } => "valid".to_string(),
        Counts { errors: 0, .. } => format!("valid ({counts})"),
        _ => counts.to_string(),
    };
    let _ = writeln!(out, "{}: {lines} lines, {bricks} bricks, {verdict}", pattern.name);
    write_output(None, &out)?;
    Ok(exit_code(has_errors(&diagnostics)))
}

/// The findings about the pattern itself, or about what it asks of the mission.
fn is_pattern_related(diagnostic: &Diagnostic) -> bool {
    let code = diagnostic.code;
    code.starts_with("pattern-")
        || code.starts_with("layer-")
        || matches!(code, "unsupported-brick" | "pile-short" | "ugv-reach")
}

/// Errors of the mission's shape checks, after which `validate` returns before it looks at the
/// pattern: with one of them, "no pattern errors" would mean "not checked", not "valid".
/// The planner does not say whether it stopped early, so this follows its stable codes.
fn stops_validation(diagnostic: &Diagnostic) -> bool {
    diagnostic.severity == Severity::Error
        && matches!(
            diagnostic.code,
            "not-positive" | "no-plate" | "no-such-run" | "ugv-wall-shape"
        )
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::Mission;

    #[test]
    fn a_broken_mission_shape_is_not_reported_as_a_valid_pattern() {
        let mut mission = Mission::embedded_default().unwrap();
        mission.uav_pile.partitions = 0;
        let diagnostics = validate(&mission);
        assert!(!diagnostics.iter().any(is_pattern_related), "{diagnostics:#?}");
        assert!(diagnostics.iter().any(stops_validation), "{diagnostics:#?}");
    }

    #[test]
    fn a_short_pile_is_pattern_related_and_does_not_stop_validation() {
        let mut mission = Mission::embedded_default().unwrap();
        mission.uav_pile.rows.iter_mut().for_each(|row| row.count /= 2);
        let diagnostics = validate(&mission);
        assert!(
            diagnostics
                .iter()
                .any(|d| d.code == "pile-short" && is_pattern_related(d))
        );
        assert!(!diagnostics.iter().any(stops_validation), "{diagnostics:#?}");
    }
}
