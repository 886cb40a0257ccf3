//! The walls against the station's picture of them (`mason run --tally`): each brick that comes
//! to rest in or leaves a slot (with what the UGVs were doing, since their own arm or chassis is
//! what knocks their wall), each brick dropped, optionally the station's demand and UGV wall at
//! one instant, and at the end the sim time and ground each UGV spent in each kind of stage and
//! every slot where the station's picture differs from what stands there.

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};
use mason_planner::colour::WallKind;
use mason_planner::dashboard::{SlotRecord, SlotStatus};
use mason_planner::geometry::wrap_angle;
use mason_planner::layout::SlotId;

use super::Probe;
use crate::bricks::brick_yaw;
use crate::onboard::Machine;
use crate::{BrickId, BrickState, Trial};

/// A dropped brick that moves farther than this is reported again.
const DROPPED_MOVED_M: f64 = 0.05;

/// Where a UGV's time and driving go, by kind of stage (the stage's first word).
#[derive(Debug, Default)]
struct StageUse {
    secs: f64,
    ground_m: f64,
    runs: u32,
}

/// Follows the walls and the station's picture of them.
#[derive(Debug, Default)]
pub struct SlotTally {
    /// When to print the station's demand and its UGV wall, once.
    demand_at_secs: Option<f64>,
    standing: BTreeMap<SlotId, BrickId>,
    dropped_at_m: BTreeMap<BrickId, DVec3>,
    stages: BTreeMap<String, StageUse>,
    last_stage: BTreeMap<String, (String, DVec2)>,
}

impl SlotTally {
    pub fn new(demand_at_secs: Option<f64>) -> SlotTally {
        SlotTally {
            demand_at_secs,
            ..SlotTally::default()
        }
    }

    fn count_stages(&mut self, trial: &Trial) {
        let w = trial.world();
        for o in trial.onboard() {
            let Machine::Ugv(m) = &o.machine else { continue };
            let stage = m.stage();
            let kind = stage_kind(&stage).to_string();
            let key = format!("{} {kind}", o.agent);
            let entry = self.stages.entry(key).or_default();
            entry.secs += w.step_secs();
            let Ok(at_m) = w.vehicle_frame(&o.agent).map(|f| f.p_m.truncate()) else {
                continue;
            };
            if let Some((was_stage, was_m)) = self.last_stage.insert(o.agent.to_string(), (stage, at_m)) {
                entry.ground_m += was_m.distance(at_m);
                if stage_kind(&was_stage) != kind {
                    entry.runs += 1;
                }
            }
        }
    }

    fn follow_slots(&mut self, trial: &Trial, out: &mut Vec<String>) {
        let w = trial.world();
        let now = w.time_secs();
        let mut standing = w.placed(WallKind::Uav);
        standing.extend(w.placed(WallKind::Ugv));
        for (slot, brick) in &standing {
            if self.standing.get(slot) != Some(brick) {
                out.push(format!("{now:7.1} s slot {slot}: {brick} rests in it"));
            }
        }
        for (slot, brick) in &self.standing {
            if !standing.contains_key(slot) {
                let doing: Vec<String> = trial
                    .onboard()
                    .iter()
                    .filter_map(|o| match &o.machine {
                        Machine::Ugv(m) => Some(format!("{} {}", o.agent, m.stage())),
                        Machine::Uav(_) => None,
                    })
                    .collect();
                out.push(format!(
                    "{now:7.1} s slot {slot}: {brick} left it ({})",
                    doing.join("; ")
                ));
            }
        }
        self.standing = standing;
        for b in w.bricks() {
            if let BrickState::Dropped { at_m } = b.state
                && self
                    .dropped_at_m
                    .insert(b.id, at_m)
                    .is_none_or(|was| was.distance(at_m) > DROPPED_MOVED_M)
            {
                out.push(format!("{now:7.1} s {}: dropped at {at_m:.2?}", b.id));
            }
        }
    }

    fn print_demand(&mut self, trial: &Trial, out: &mut Vec<String>) {
        let now = trial.time_secs();
        if !self.demand_at_secs.is_some_and(|at| now >= at) {
            return;
        }
        self.demand_at_secs = None;
        let st = trial.station();
        out.push(format!("{now:7.1} s demand {:?}", st.demand()));
        for s in st.dashboard().slots.iter().filter(|s| s.wall == WallKind::Ugv) {
            out.push(format!(
                "          {} run {} layer {} {:?} {:?}",
                s.id, s.run, s.layer, s.colour, s.status
            ));
        }
    }
}

/// A stage's kind: its first word (`drive (12.3 m to ...)` is a `drive`).
fn stage_kind(stage: &str) -> &str {
    stage.split([' ', '(']).next().unwrap_or_default()
}

impl Probe for SlotTally {
    fn observe(&mut self, trial: &Trial, out: &mut Vec<String>) {
        self.count_stages(trial);
        self.follow_slots(trial, out);
        self.print_demand(trial, out);
    }

    fn finish(&mut self, trial: &Trial, out: &mut Vec<String>) {
        for (stage, used) in &self.stages {
            out.push(format!(
                "stage {stage}: {:.1} s, {:.1} m, {} times",
                used.secs, used.ground_m, used.runs
            ));
        }
        for s in &trial.station().dashboard().slots {
            if let Some(line) = difference(trial, s, self.standing.get(&s.id)) {
                out.extend(line);
            }
        }
    }
}

/// Where the station believes a slot laid and nothing stands there, or the other way round:
/// the slot, both pictures and, for an empty slot, the nearest brick and how it lies.
fn difference(trial: &Trial, s: &SlotRecord, stands: Option<&BrickId>) -> Option<Vec<String>> {
    let laid = matches!(
        s.status,
        SlotStatus::Completed {
            missed_by_m: None,
            ..
        }
    );
    if laid == stands.is_some() {
        return None;
    }
    let believed = match &s.status {
        SlotStatus::Completed {
            missed_by_m: None,
            by,
            ..
        } => format!("laid by {by}"),
        SlotStatus::Completed {
            missed_by_m: Some(m),
            by,
            ..
        } => format!("missed by {by} ({m:.3} m)"),
        other => format!("{other:?}"),
    };
    let mut lines = Vec::new();
    if stands.is_none() {
        let w = trial.world();
        let nearest = w
            .bricks()
            .iter()
            .map(|b| (w.brick_frame(b.id), b))
            .min_by(|a, b| {
                a.0.p_m
                    .distance(s.pose.p_m)
                    .total_cmp(&b.0.p_m.distance(s.pose.p_m))
            });
        if let Some((f, b)) = nearest {
            let dyaw_rad = wrap_angle(2.0 * (brick_yaw(&f) - s.pose.yaw_rad)) / 2.0;
            lines.push(format!(
                "     nearest {} {:?}: off {:.3?}, yaw {:.1} deg, {:?}",
                b.id,
                b.colour,
                f.p_m - s.pose.p_m,
                dyaw_rad.to_degrees(),
                b.state
            ));
        }
    }
    lines.push(format!(
        "DIFF {} {:?} run {} layer {}: station {believed}, wall {}",
        s.id,
        s.wall,
        s.run,
        s.layer,
        stands.map_or("empty".to_string(), |b| format!("holds {b}"))
    ));
    Some(lines)
}
