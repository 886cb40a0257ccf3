//! Probes: read-only observers of a running [`Trial`] that write what they see as text lines,
//! for debugging a run from the command line (`mason run --events --trace 300-340 --separation
//! --places --tally`). A probe only reads the trial, so a run with probes gives the same report
//! as one without (held by `probes_do_not_change_the_trial`).
//!
//! Each probe is called once per world step with the trial as it stands and, once the run has
//! ended, with the final trial; it appends whole lines to the output it is given.

mod events;
mod places;
mod separation;
mod tally;
mod trace;

pub use events::EventLog;
pub use places::PlaceLog;
pub use separation::SeparationLog;
pub use tally::SlotTally;
pub use trace::{TRACE_PERIOD_SECS, TimeWindow, VehicleTrace};

use crate::Trial;

/// A read-only observer of a trial that writes lines of text.
pub trait Probe {
    /// Called after every world step.
    fn observe(&mut self, trial: &Trial, out: &mut Vec<String>);
    /// Called once after the run has ended.
    fn finish(&mut self, _trial: &Trial, _out: &mut Vec<String>) {}
}

/// The probes a run asked for, called in the order they were added.
#[derive(Default)]
pub struct ProbeSet {
    probes: Vec<Box<dyn Probe>>,
}

impl std::fmt::Debug for ProbeSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ProbeSet")
            .field("probes", &self.probes.len())
            .finish()
    }
}

impl ProbeSet {
    pub fn push(&mut self, probe: impl Probe + 'static) {
        self.probes.push(Box::new(probe));
    }

    pub fn observe(&mut self, trial: &Trial, out: &mut Vec<String>) {
        for p in &mut self.probes {
            p.observe(trial, out);
        }
    }

    pub fn finish(&mut self, trial: &Trial, out: &mut Vec<String>) {
        for p in &mut self.probes {
            p.finish(trial, out);
        }
    }
}

/// Whether `now_secs` is on the grid of `period_secs` (a trace's sampling instants), to within
/// a small fraction of a step.
fn on_period(now_secs: f64, period_secs: f64) -> bool {
    let k = now_secs / period_secs;
    (k - k.round()).abs() < 1e-6
}
