//! Collaboration between the UAVs and the UGV: which wall a UAV works on (its own, or the UGV's
//! where the mission's rules allow it and nothing is left open on its own), and the space round
//! a working UGV's arm that no UAV works in.

use super::GroundStation;
use crate::colour::{Colour, WallKind};
use crate::dashboard::SlotStatus;
use crate::messages::TaskKind;
use crate::mission::{AgentId, Mission, VehicleModel};
use crate::scheduler::{Demand, KeepOut};

/// How far round a UGV its arm may sweep a brick, and so how far from it no UAV works.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmSpace {
    /// Round the chassis centre: the arm's mount off the centre, its reach, and the longest
    /// brick held by its end plate (the whole brick beyond the gripper).
    pub round_chassis_m: f64,
    /// Round the brick a UGV goes to pick or place: the chassis stands within the mount's offset
    /// and the arm's reach of it, so its arm's space reaches this far from the target.
    pub round_target_m: f64,
}

impl ArmSpace {
    /// The widest over the mission's UGV models; none without a UGV.
    pub fn of(mission: &Mission) -> ArmSpace {
        let longest_m = crate::staging::largest_brick_m(mission).x;
        let arm_m = mission
            .vehicles
            .values()
            .filter_map(|v| mission.presets.get(&v.preset))
            .filter_map(|m| match m {
                VehicleModel::Ugv(u) => Some(u.arm.mount_xyz_m.truncate().length() + u.arm.reach_m),
                VehicleModel::Uav(_) => None,
            })
            .fold(None, |widest: Option<f64>, a| {
                Some(widest.map_or(a, |w| w.max(a)))
            });
        match arm_m {
            Some(arm_m) => ArmSpace {
                round_chassis_m: arm_m + longest_m,
                round_target_m: 2.0 * arm_m + longest_m,
            },
            None => ArmSpace {
                round_chassis_m: 0.0,
                round_target_m: 0.0,
            },
        }
    }
}

impl GroundStation {
    /// The wall `agent` works on from now. A UGV, and a UAV carrying a brick, keep theirs; an
    /// empty-handed UAV works on its own wall while a slot there is open, else on the UGV wall
    /// where the rules let it, which they do not by default.
    pub(super) fn choose_wall(&mut self, agent: &AgentId) {
        let Some(record) = self.agents.get(agent) else {
            return;
        };
        if !record.is_uav || !record.carrying.is_empty() {
            return;
        }
        let own = record.builds;
        let own_open = self
            .dashboard
            .slots
            .iter()
            .any(|s| s.wall == own && s.status == SlotStatus::Open);
        let wall = if own_open || !self.mission.rules.uavs_may_lay_ugv_wall {
            own
        } else {
            WallKind::Ugv
        };
        if let Some(record) = self.agents.get_mut(agent) {
            record.wall = wall;
        }
    }

    /// Where `agent` may not pick or place now, and how far round each point: the other agents'
    /// live targets (the separation's horizontal distance between two vehicles of one kind,
    /// the UGV arm's space round its target between a UAV and a UGV) and, for a UAV, where each
    /// UGV stands (its arm's space round the chassis).
    pub(super) fn keep_out(&self, agent: &AgentId) -> Vec<KeepOut> {
        let is_uav = |id: &AgentId| self.agents.get(id).is_some_and(|a| a.is_uav);
        let asking_uav = is_uav(agent);
        let apart_m = self.mission.planner.separation.min_horizontal_m;
        let targets = self
            .tasks
            .live_tasks()
            .filter(|t| &t.agent != agent)
            .filter_map(|t| match &t.kind {
                TaskKind::Pick { pose, .. } | TaskKind::Place { pose, .. } | TaskKind::Stage { pose, .. } => {
                    Some(KeepOut {
                        centre_m: pose.p_m.truncate(),
                        radius_m: if is_uav(&t.agent) == asking_uav {
                            apart_m
                        } else {
                            self.arm_space.round_target_m.max(apart_m)
                        },
                    })
                }
                _ => None,
            });
        let ugvs = self
            .agents
            .values()
            .filter(|a| asking_uav && !a.is_uav)
            .map(|a| KeepOut {
                centre_m: a.position_m().truncate(),
                radius_m: self.arm_space.round_chassis_m,
            });
        targets.chain(ugvs).collect()
    }
}

/// The UGV wall's runs closed to an agent now: those it may not pick a brick for, and those it may
/// not lay in.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct ClosedRuns {
    pub for_picks: Vec<(WallKind, u32)>,
    pub for_drops: Vec<(WallKind, u32)>,
}

impl GroundStation {
    /// The runs `agent` may not work for now, where UAVs help on the UGV wall. A run is claimed
    /// by whoever carries, or is picking, a colour its next open slots want. A helping UAV picks
    /// for, and lays in, no run a UGV claims, so that it never keeps a UGV from laying what it
    /// brought (the run an agent lays in is blocked for the others until its place ends); a UGV
    /// picks for no run a helping UAV claims, so that the two do not fetch the same bricks, but
    /// lays in it (its claim wins: a UAV waits for it, never the other way round).
    pub(super) fn closed_runs(&self, agent: &AgentId, demand: &Demand) -> ClosedRuns {
        let Some(record) = self.agents.get(agent) else {
            return ClosedRuns::default();
        };
        let helping = |a: &super::agent::AgentRecord| a.is_uav && a.wall != a.builds;
        if helping(record) {
            let claimed = self.claimed_runs(demand, |a| !a.is_uav);
            ClosedRuns {
                for_picks: claimed.clone(),
                for_drops: claimed,
            }
        } else if !record.is_uav {
            ClosedRuns {
                for_picks: self.claimed_runs(demand, helping),
                for_drops: Vec::new(),
            }
        } else {
            ClosedRuns::default()
        }
    }

    /// The UGV wall's runs whose next open slots want a colour one of the agents `by` picks
    /// out carries or is picking. A UGV's carried bricks claim only while it lays them: its live
    /// task is a place, or it has none (a place comes next); while it loads at the pile, helping
    /// UAVs may lay in those runs, and it waits at most for a place under way when it comes.
    fn claimed_runs(
        &self,
        demand: &Demand,
        by: impl Fn(&super::agent::AgentRecord) -> bool,
    ) -> Vec<(WallKind, u32)> {
        let mut colours: Vec<Colour> = Vec::new();
        for a in self.agents.values().filter(|a| by(a)) {
            let live = self.tasks.live(&a.id).map(|t| &t.kind);
            let laying = a.is_uav || !matches!(live, Some(TaskKind::Pick { .. }));
            if laying {
                colours.extend(a.carrying.iter().map(|b| self.dashboard.brick(*b).colour));
            }
            if let Some(TaskKind::Pick { colour, .. }) = live
                && a.is_uav
            {
                colours.push(*colour);
            }
        }
        let mut claimed: Vec<(WallKind, u32)> = demand
            .wanted
            .iter()
            .map(|id| self.dashboard.slot(*id))
            .filter(|s| s.wall == WallKind::Ugv && colours.contains(&s.colour))
            .map(|s| (s.wall, s.run))
            .collect();
        claimed.sort_unstable();
        claimed.dedup();
        claimed
    }

    /// `demand` as an agent may meet it: less the slots of the runs closed to it.
    pub(super) fn demand_open_to(&self, demand: &Demand, closed: &[(WallKind, u32)]) -> Demand {
        let mut open = demand.clone();
        open.wanted.retain(|id| {
            let s = self.dashboard.slot(*id);
            let is_closed = closed.contains(&(s.wall, s.run));
            if is_closed {
                *open.unmet.entry((s.wall, s.colour)).or_default() -= 1;
            }
            !is_closed
        });
        open
    }
}
