//! `mason`, the command line: the top layer, which may depend on every crate below it
//! (`mason-planner`, `mason-sim`) and on clap, anyhow, serde_json and toml.
//!
//! Data flows from files to the terminal: a subcommand loads a mission and maybe a pattern,
//! hands them to the planner (validation, the pattern generator), locates what comes back in the
//! files it was read from ([`locate`]) and prints it. Each subcommand is one variant of
//! [`Command`] and one module under `cli/`.
//!
//! Exit codes: 0 when all is well, 1 when validation found errors, 2 when an input could not be
//! read or parsed (or any other failure), as clap does for bad arguments.

mod cli;
mod locate;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Plan, simulate and debug multi-robot wall construction (MBZIRC 2020 Challenge 2).
#[derive(Debug, Parser)]
#[command(name = "mason", version)]
struct Cli {
    /// Without a subcommand, Mason opens its window on the embedded default mission.
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Open the desktop window on a mission: watch, steer and debug a live trial.
    App(cli::app::Args),
    /// Open the window on the mission editor: patterns, piles, corridors, walls and the roster,
    /// validated as you edit, then run.
    Edit(cli::app::EditArgs),
    /// Check a mission (and optionally a replacement pattern) for problems.
    Validate(cli::validate::Args),
    /// Generate or check official pattern files.
    #[command(subcommand)]
    Pattern(cli::pattern::Command),
    /// Work with mission files.
    #[command(subcommand)]
    Mission(cli::mission::Command),
    /// Rehearse the whole trial with the planner and kinematic stand-in vehicles (no physics).
    Plan(cli::plan::Args),
    /// Run a whole trial in the rigid-body world: onboard autonomy, the planner, faults, score.
    Run(cli::run::Args),
    /// Run the headless trial to a sim time and write what a camera or the overview sees (PNG).
    Shot(cli::shot::Args),
    /// Run one of the seed's detectors on an image and print the detection as JSON.
    Detect(cli::detect::Args),
    /// Run many trials over seeds and variants (missions, patterns, --set values) and sum them
    /// up with standard errors and paired differences.
    Sweep(cli::sweep::Command),
    /// Run the trials behind docs/figures.md and write its tables (Markdown).
    Figures(cli::figures::Args),
}

impl Command {
    fn run(self) -> anyhow::Result<ExitCode> {
        match self {
            Command::App(args) => cli::app::run(&args),
            Command::Edit(args) => cli::app::edit(&args),
            Command::Validate(args) => cli::validate::run(&args),
            Command::Pattern(command) => cli::pattern::run(&command),
            Command::Mission(command) => cli::mission::run(&command),
            Command::Plan(args) => cli::plan::run(&args),
            Command::Run(args) => cli::run::run(&args),
            Command::Shot(args) => cli::shot::run(&args),
            Command::Detect(args) => cli::detect::run(&args),
            Command::Figures(args) => cli::figures::run(&args),
            Command::Sweep(command) => cli::sweep::command(&command),
        }
    }
}

fn main() -> ExitCode {
    let command = Cli::parse()
        .command
        .unwrap_or(Command::App(cli::app::Args::default()));
    match command.run() {
        Ok(code) => code,
        Err(e) => {
            // The planner's errors already read `file:line:col: message`.
            eprintln!("error: {e:#}");
            ExitCode::from(cli::EXIT_FAILURE)
        }
    }
}
