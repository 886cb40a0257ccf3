//! The radio link between the ground station and the vehicles: every message is delayed by the
//! mission's latency and may be lost; a cut (comm-loss fault, a crashed vehicle) loses
//! everything sent or due to arrive while it lasts.

use std::collections::VecDeque;

use mason_planner::messages::{Envelope, ToStation};
use mason_planner::mission::AgentId;
use mason_planner::rng::RunRng;
use rand::Rng;

#[derive(Debug, Clone, Default)]
pub struct LinkStats {
    pub sent: u64,
    pub lost_random: u64,
    pub lost_cut: u64,
}

/// Messages in flight, each way, in send order (the latency is the same for all, so they arrive
/// in order).
#[derive(Debug)]
pub struct Link {
    latency_secs: f64,
    loss_prob: f64,
    up: VecDeque<(f64, ToStation)>,
    down: VecDeque<(f64, Envelope)>,
    pub stats: LinkStats,
}

impl Link {
    pub fn new(latency_secs: f64, loss_prob: f64) -> Self {
        Self {
            latency_secs,
            loss_prob,
            up: VecDeque::new(),
            down: VecDeque::new(),
            stats: LinkStats::default(),
        }
    }

    fn lost(&mut self, rng: &mut RunRng, cut: bool) -> bool {
        self.stats.sent += 1;
        if cut {
            self.stats.lost_cut += 1;
            return true;
        }
        if rng.random::<f64>() < self.loss_prob {
            self.stats.lost_random += 1;
            return true;
        }
        false
    }

    /// A vehicle sends to the station.
    pub fn send_up(&mut self, now: f64, msg: ToStation, rng: &mut RunRng, cut: bool) {
        if !self.lost(rng, cut) {
            self.up.push_back((now + self.latency_secs, msg));
        }
    }

    /// The station sends to a vehicle.
    pub fn send_down(&mut self, now: f64, env: Envelope, rng: &mut RunRng, cut: bool) {
        if !self.lost(rng, cut) {
            self.down.push_back((now + self.latency_secs, env));
        }
    }

    /// Messages to the station due by `now`; those of a cut vehicle are lost.
    pub fn arrivals_up(&mut self, now: f64, cut: impl Fn(&AgentId) -> bool) -> Vec<ToStation> {
        let mut out = Vec::new();
        while self.up.front().is_some_and(|(t, _)| *t <= now) {
            if let Some((_, msg)) = self.up.pop_front() {
                if cut(msg.agent()) {
                    self.stats.lost_cut += 1;
                } else {
                    out.push(msg);
                }
            }
        }
        out
    }

    /// Messages to vehicles due by `now`; those to a cut vehicle are lost.
    pub fn arrivals_down(&mut self, now: f64, cut: impl Fn(&AgentId) -> bool) -> Vec<Envelope> {
        let mut out = Vec::new();
        while self.down.front().is_some_and(|(t, _)| *t <= now) {
            if let Some((_, env)) = self.down.pop_front() {
                if cut(&env.to) {
                    self.stats.lost_cut += 1;
                } else {
                    out.push(env);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mason_planner::rng::subsystem_rng;

    fn hb(name: &str) -> ToStation {
        ToStation::Heartbeat {
            agent: AgentId::new(name),
        }
    }

    #[test]
    fn messages_arrive_after_the_latency_in_order() {
        let mut rng = subsystem_rng(1, "link");
        let mut link = Link::new(0.05, 0.0);
        link.send_up(1.0, hb("uav1"), &mut rng, false);
        link.send_up(1.01, hb("uav2"), &mut rng, false);
        assert!(link.arrivals_up(1.04, |_| false).is_empty());
        let got = link.arrivals_up(1.06, |_| false);
        assert_eq!(got, vec![hb("uav1"), hb("uav2")]);
    }

    #[test]
    fn a_cut_loses_messages_sent_and_in_flight() {
        let mut rng = subsystem_rng(1, "link");
        let mut link = Link::new(0.05, 0.0);
        link.send_up(0.0, hb("uav1"), &mut rng, true);
        link.send_up(0.0, hb("uav2"), &mut rng, false);
        let got = link.arrivals_up(1.0, |a| a.0 == "uav2");
        assert!(got.is_empty());
        assert_eq!(link.stats.lost_cut, 2);
    }

    #[test]
    fn random_loss_matches_its_probability() {
        let mut rng = subsystem_rng(2, "link");
        let mut link = Link::new(0.0, 0.1);
        for _ in 0..10_000 {
            link.send_up(0.0, hb("uav1"), &mut rng, false);
        }
        let got = link.arrivals_up(0.0, |_| false).len();
        assert!((8_800..=9_200).contains(&got), "{got}");
    }
}
