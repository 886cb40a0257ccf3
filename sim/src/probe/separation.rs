//! Episodes in which two flying UAVs came closer than the rules' separation, and UAV falls
//! (`mason run --separation`): each episode is printed when it ends, with the pair's tasks,
//! modes and legs at the closest moment.

use std::collections::{BTreeMap, BTreeSet};

use glam::DVec3;
use mason_planner::mission::AgentId;

use super::Probe;
use crate::Trial;
use crate::world::Vehicle;

/// A UAV counts as flying above this height.
const FLYING_ABOVE_M: f64 = 0.3;
/// A UAV whose body z axis points less than this far up (cos 70 degrees) while off the ground
/// has fallen; one pointing up again (cos 18 degrees) is upright.
const FALLEN_UP_Z: f64 = 0.34;
const UPRIGHT_UP_Z: f64 = 0.95;
const FALLEN_ABOVE_M: f64 = 0.2;

/// An episode still open: when it began, the closest distance so far and the pair then.
#[derive(Debug)]
struct Episode {
    start_secs: f64,
    closest_m: f64,
    at_closest: String,
}

/// Lists episodes under `rules.min_uav_separation_m` and falls.
#[derive(Debug, Default)]
pub struct SeparationLog {
    open: BTreeMap<(AgentId, AgentId), Episode>,
    tipped: BTreeSet<AgentId>,
}

impl Probe for SeparationLog {
    fn observe(&mut self, trial: &Trial, out: &mut Vec<String>) {
        let w = trial.world();
        let now = w.time_secs();
        let mut flying: Vec<(AgentId, DVec3)> = Vec::new();
        for v in w.vehicles() {
            let Vehicle::Uav(u) = v else { continue };
            let f = u.frame(w.bodies());
            if f.p_m.z > FLYING_ABOVE_M {
                flying.push((u.agent.clone(), f.p_m));
            }
            let up = f.q * DVec3::Z;
            if up.z < FALLEN_UP_Z && f.p_m.z > FALLEN_ABOVE_M && self.tipped.insert(u.agent.clone()) {
                out.push(format!(
                    "{now:7.1} s FALL {} at {:.1?} tilt {:.0} deg task {:?}",
                    u.agent,
                    f.p_m,
                    up.z.acos().to_degrees(),
                    onboard_task(trial, &u.agent)
                ));
            } else if up.z > UPRIGHT_UP_Z {
                self.tipped.remove(&u.agent);
            }
        }
        let rule_m = w.mission().rules.min_uav_separation_m;
        let mut seen = BTreeSet::new();
        for (i, (a, pa)) in flying.iter().enumerate() {
            for (b, pb) in &flying[i + 1..] {
                let d = pa.distance(*pb);
                if d >= rule_m {
                    continue;
                }
                let key = (a.clone(), b.clone());
                seen.insert(key.clone());
                let e = self.open.entry(key).or_insert(Episode {
                    start_secs: now,
                    closest_m: f64::INFINITY,
                    at_closest: String::new(),
                });
                if d < e.closest_m {
                    e.closest_m = d;
                    e.at_closest = format!(
                        "at {now:.1} s: {} {pa:.1?} | {} {pb:.1?}",
                        describe(trial, a),
                        describe(trial, b)
                    );
                }
            }
        }
        let ended: Vec<_> = self.open.keys().filter(|k| !seen.contains(*k)).cloned().collect();
        for k in ended {
            if let Some(e) = self.open.remove(&k) {
                out.push(episode_line(&e, now));
            }
        }
    }

    fn finish(&mut self, trial: &Trial, out: &mut Vec<String>) {
        let now = trial.time_secs();
        for e in std::mem::take(&mut self.open).into_values() {
            out.push(episode_line(&e, now));
        }
        let r = trial.report();
        out.push(format!(
            "separation: closest {:.2} m; points {}, UAV wall {}/{}, UGV wall {}/{}",
            r.min_uav_separation_m,
            r.points,
            r.placed_uav_wall,
            r.expected_uav_wall,
            r.placed_ugv_wall,
            r.expected_ugv_wall
        ));
    }
}

fn episode_line(e: &Episode, end_secs: f64) -> String {
    format!(
        "{:7.1}-{end_secs:7.1} s CLOSE {:.2} m {}",
        e.start_secs, e.closest_m, e.at_closest
    )
}

fn onboard_task(trial: &Trial, agent: &AgentId) -> Option<String> {
    let o = trial.onboard().iter().find(|o| &o.agent == agent)?;
    o.task.as_ref().map(|t| t.kind.name().to_string())
}

/// An agent's task, whether it is frozen, and the station's mode and leg altitude for it.
fn describe(trial: &Trial, agent: &AgentId) -> String {
    let o = trial.onboard().iter().find(|o| &o.agent == agent);
    let rec = trial.station().agents().get(agent);
    format!(
        "{agent} task {:?} frozen {:?} mode {:?} leg {:?}",
        onboard_task(trial, agent),
        o.map(|o| o.frozen),
        rec.map(|r| &r.mode),
        rec.and_then(|r| r.leg.map(|l| l.altitude_m)),
    )
}
