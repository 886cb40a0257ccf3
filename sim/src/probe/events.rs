//! The station's event log as it grows: each decision, report and fault with its sim time and
//! agent (`mason run --events`).

use super::Probe;
use crate::Trial;

/// Prints each station event once, as it is logged.
#[derive(Debug, Default)]
pub struct EventLog {
    printed: usize,
}

impl Probe for EventLog {
    fn observe(&mut self, trial: &Trial, out: &mut Vec<String>) {
        let events = trial.station().events();
        for e in &events[self.printed.min(events.len())..] {
            let agent = e.agent.as_ref().map_or("-", |a| a.0.as_str());
            out.push(format!("{:7.1} s event {agent}: {:?}", e.t_secs, e.kind));
        }
        self.printed = events.len();
    }
}
