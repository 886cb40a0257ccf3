//! Every UAV place against its slot (`mason run --places`): where the brick was along and
//! across the run when the magnet let it go, where it came to rest, the grip's and GPS's part
//! of the error, and whether it counts as placed; at the end, how many were off by more than
//! [`MISS_M`].

use std::collections::BTreeMap;

use glam::DVec2;
use mason_planner::layout::SlotId;
use mason_planner::messages::TaskKind;
use mason_planner::mission::AgentId;

use super::Probe;
use crate::magnet::MagnetStatus;
use crate::onboard::TaskInHand;
use crate::world::{Vehicle, World};
use crate::{BrickId, BrickState, Trial};

/// A place is judged this long after its release, when the brick has come to rest.
const SETTLE_SECS: f64 = 3.0;
/// A brick resting farther than this from its slot's centre is a miss.
pub const MISS_M: f64 = 0.1;

/// What a UAV's magnet held at the last step: the brick, and the brick's and the GPS's offsets
/// from the vehicle's true position in the world's plane.
#[derive(Debug, Clone, Copy)]
struct Held {
    brick: BrickId,
    grip_m: DVec2,
    gps_error_m: DVec2,
}

/// A brick let go over its slot, waiting to come to rest.
#[derive(Debug)]
struct Release {
    brick: BrickId,
    slot: SlotId,
    at_secs: f64,
    offset: SlotOffset,
    held: Held,
}

/// A brick's centre against its slot's: along the run and across it.
#[derive(Debug, Clone, Copy)]
struct SlotOffset {
    along_m: f64,
    across_m: f64,
}

fn offset(w: &World, brick: BrickId, slot: SlotId) -> SlotOffset {
    let s = w.layout().slot(slot);
    let d = w.brick_frame(brick).p_m.truncate() - s.pose.p_m.truncate();
    let along = DVec2::from_angle(s.pose.yaw_rad);
    SlotOffset {
        along_m: d.dot(along),
        across_m: d.perp_dot(along),
    }
}

/// Lists each UAV place once its brick has come to rest.
#[derive(Debug, Default)]
pub struct PlaceLog {
    held: BTreeMap<AgentId, Held>,
    falling: Vec<Release>,
    rest_offsets_m: Vec<f64>,
}

impl Probe for PlaceLog {
    fn observe(&mut self, trial: &Trial, out: &mut Vec<String>) {
        let w = trial.world();
        for v in w.vehicles() {
            if let Vehicle::Uav(u) = v {
                self.watch_magnet(trial, &u.agent);
            }
        }
        let now = w.time_secs();
        let (rested, falling): (Vec<_>, Vec<_>) = std::mem::take(&mut self.falling)
            .into_iter()
            .partition(|r| now - r.at_secs >= SETTLE_SECS);
        self.falling = falling;
        for r in rested {
            out.push(self.judge(w, &r));
        }
    }

    fn finish(&mut self, _trial: &Trial, out: &mut Vec<String>) {
        let misses = self.rest_offsets_m.iter().filter(|d| **d > MISS_M).count();
        out.push(format!(
            "places: {} judged, {misses} more than {MISS_M} m off",
            self.rest_offsets_m.len()
        ));
    }
}

impl PlaceLog {
    fn watch_magnet(&mut self, trial: &Trial, agent: &AgentId) {
        let w = trial.world();
        match w.magnet_status(agent).unwrap_or(MagnetStatus::Off) {
            MagnetStatus::Holding { brick, .. } => {
                let truth_m = w.vehicle_frame(agent).map(|f| f.p_m).unwrap_or_default();
                let gps_m = w.gps_fix(agent).unwrap_or(truth_m);
                let held = Held {
                    brick,
                    grip_m: (w.brick_frame(brick).p_m - truth_m).truncate(),
                    gps_error_m: (gps_m - truth_m).truncate(),
                };
                self.held.insert(agent.clone(), held);
            }
            _ => {
                let Some(held) = self.held.remove(agent) else {
                    return;
                };
                let o = trial.onboard().iter().find(|o| &o.agent == agent);
                if let Some(TaskInHand {
                    kind: TaskKind::Place { slot, .. },
                    ..
                }) = o.and_then(|o| o.task.as_ref())
                {
                    self.falling.push(Release {
                        brick: held.brick,
                        slot: *slot,
                        at_secs: w.time_secs(),
                        offset: offset(w, held.brick, *slot),
                        held,
                    });
                }
            }
        }
    }

    fn judge(&mut self, w: &World, r: &Release) -> String {
        let rest = offset(w, r.brick, r.slot);
        let s = w.layout().slot(r.slot);
        let up_m = w.brick_frame(r.brick).p_m.z - s.pose.p_m.z;
        let placed = matches!(
            w.bricks()[r.brick.0 as usize].state,
            BrickState::Placed { slot } if slot == r.slot
        );
        let off_m = rest.along_m.hypot(rest.across_m);
        let along = DVec2::from_angle(s.pose.yaw_rad);
        self.rest_offsets_m.push(off_m);
        format!(
            "{:7.1} s place {} run {} layer {} brick {}: released along {:+.3} across {:+.3}, rests along {:+.3} across {:+.3} ({off_m:.3} m), grip along {:+.3}, gps along {:+.3}, up {up_m:+.3}{}{}",
            r.at_secs,
            r.slot,
            s.run,
            s.layer,
            s.index,
            r.offset.along_m,
            r.offset.across_m,
            rest.along_m,
            rest.across_m,
            r.held.grip_m.dot(along),
            r.held.gps_error_m.dot(along),
            if off_m > MISS_M { "  MISS" } else { "" },
            if placed { "" } else { "  NOT PLACED" }
        )
    }
}
