//! The subcommands, one module each, and what they share: reading the mission and pattern files
//! (keeping their text, so diagnostics can be located in it), writing outputs atomically and
//! printing diagnostics.

pub mod app;
pub mod detect;
pub mod figures;
pub mod mission;
pub mod pattern;
pub mod plan;
pub mod report;
pub mod run;
pub mod shot;
pub mod sweep;
pub mod validate;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use mason_planner::mission::{DEFAULT_MISSION_NAME, DEFAULT_MISSION_TOML, write_atomic};
use mason_planner::{Mission, Pattern};

/// Validation found errors.
pub const EXIT_INVALID: u8 = 1;
/// An input could not be read or parsed, or an output could not be written.
pub const EXIT_FAILURE: u8 = 2;

/// 0 when there are no errors, [`EXIT_INVALID`] otherwise.
pub fn exit_code(has_errors: bool) -> ExitCode {
    if has_errors {
        ExitCode::from(EXIT_INVALID)
    } else {
        ExitCode::SUCCESS
    }
}

/// A mission with the name its messages use and the text it was parsed from.
#[derive(Debug)]
pub struct MissionSource {
    pub mission: Mission,
    pub name: String,
    pub text: String,
}

impl MissionSource {
    /// The mission file at `path`, or the embedded default mission when there is none.
    pub fn load(path: Option<&Path>) -> anyhow::Result<MissionSource> {
        let Some(path) = path else {
            return Ok(MissionSource {
                mission: Mission::embedded_default()?,
                name: DEFAULT_MISSION_NAME.to_string(),
                text: DEFAULT_MISSION_TOML.to_string(),
            });
        };
        // Read once and parse that text, so that locations always refer to what was parsed.
        let name = path.display().to_string();
        let text =
            std::fs::read_to_string(path).with_context(|| format!("{name}: cannot read the mission"))?;
        let mission = Mission::from_toml(&text, &name)?;
        Ok(MissionSource { mission, name, text })
    }
}

/// `--mission FILE [--pattern FILE]`, shared by the subcommands that run a mission.
#[derive(Debug, Default, clap::Args)]
pub struct MissionArgs {
    /// The mission file (TOML); the embedded MBZIRC 2020 mission when left out.
    #[arg(long, value_name = "FILE")]
    pub mission: Option<PathBuf>,
    /// An official pattern file that replaces the mission's pattern.
    #[arg(long, value_name = "FILE")]
    pub pattern: Option<PathBuf>,
    /// Set a mission field for this run, KEY=VALUE with the field's dotted path and a TOML
    /// value (repeatable), e.g. `--set planner.ugv_trip_load=4 --set
    /// corridors.altitudes_m=[3,5.5,8]`; validated as the file is.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<mason_planner::mission::Override>,
}

impl MissionArgs {
    /// The mission (embedded default when no file is given), its pattern replaced by the
    /// pattern file when one is given, and the locator that points into whichever file the
    /// pattern came from.
    pub fn load(&self) -> anyhow::Result<(MissionSource, crate::locate::Locator)> {
        let mut source = MissionSource::load(self.mission.as_deref())?;
        let locator = match &self.pattern {
            Some(path) => {
                let pattern = PatternSource::load(path)?;
                source.mission.pattern = pattern.pattern;
                crate::locate::Locator::for_pattern_file(
                    &source.name,
                    &source.text,
                    &pattern.name,
                    &pattern.text,
                )
            }
            None => crate::locate::Locator::for_mission(&source.name, &source.text),
        };
        source.mission = source.mission.with_overrides(&self.overrides)?;
        Ok((source, locator))
    }
}

/// `--mission FILE [--pattern FILE] [--seed N]`, shared by the subcommands that run a trial.
#[derive(Debug, Default, clap::Args)]
pub struct TrialArgs {
    #[command(flatten)]
    pub input: MissionArgs,
    /// The run's seed (noise, faults drawn at random); default: the mission's.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
}

impl TrialArgs {
    /// The mission with the run's seed, or `None` after printing its validation errors.
    pub fn load_valid(&self) -> anyhow::Result<Option<MissionSource>> {
        let Some(mut source) = load_valid(&self.input)? else {
            return Ok(None);
        };
        if let Some(seed) = self.seed {
            source.mission.seed = seed;
        }
        Ok(Some(source))
    }
}

/// A pattern file with the name its messages use and its text.
#[derive(Debug)]
pub struct PatternSource {
    pub pattern: Pattern,
    pub name: String,
    pub text: String,
}

impl PatternSource {
    pub fn load(path: &Path) -> anyhow::Result<PatternSource> {
        let name = path.display().to_string();
        let text =
            std::fs::read_to_string(path).with_context(|| format!("{name}: cannot read the pattern"))?;
        let pattern = Pattern::parse(&text, &name)?;
        Ok(PatternSource { pattern, name, text })
    }
}

/// A progress bar on stderr of `len` steps drawn by `template` (indicatif's), in the style
/// `mason run` and `mason sweep` share; indicatif hides it where stderr is not a terminal.
pub fn progress_bar(len: u64, template: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("#>."),
    );
    bar
}

/// Prints `text` to stdout, or writes it to `out` atomically (a crash never leaves half a file).
pub fn write_output(out: Option<&Path>, text: &str) -> anyhow::Result<()> {
    match out {
        Some(path) => write_atomic(path, text.as_bytes())
            .with_context(|| format!("{}: cannot write the file", path.display())),
        None => {
            use std::io::Write as _;
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(text.as_bytes())
                .and_then(|()| stdout.flush())
                .context("cannot write to standard output")
        }
    }
}

/// The mission of `input`, or `None` after printing its validation errors (located in their
/// files) when it has any.
pub fn load_valid(input: &MissionArgs) -> anyhow::Result<Option<MissionSource>> {
    use mason_planner::validate::{Severity, validate};
    let (source, locator) = input.load()?;
    let errors: Vec<_> = validate(&source.mission)
        .into_iter()
        .filter(|d| d.severity == Severity::Error)
        .collect();
    if errors.is_empty() {
        return Ok(Some(source));
    }
    for d in &errors {
        eprintln!("{}", report::text_line(&locator, d));
    }
    eprintln!("the mission has {} errors; see `mason validate`", errors.len());
    Ok(None)
}

/// A fault script (TOML, `[[fault]]` tables), errors located `file:line:col`; none without a file.
pub fn load_faults(path: Option<&Path>) -> anyhow::Result<Vec<mason_sim::Fault>> {
    let Some(path) = path else { return Ok(Vec::new()) };
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).with_context(|| format!("{name}: cannot read the faults"))?;
    parse_faults(&text, &name)
}

pub use mason::fault_file::parse_faults;
