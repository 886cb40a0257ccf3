//! The task scheduler: the seed's two decisions behind a [`Strategy`] trait. A free agent gets a
//! pick (cost = spot score + travel, traded against the points gained); an agent holding a brick
//! gets a drop (cost = placement + travel). The station works out what is feasible (demand,
//! blocking, precedence, what the agent can lift); a strategy only ranks.

use std::collections::BTreeMap;

use glam::{DVec2, DVec3};
use serde::Serialize;

use crate::colour::{Colour, WallKind};
use crate::dashboard::{Dashboard, SlotStatus, SpotStatus};
use crate::layout::{SlotId, SpotId};
use crate::mission::{AgentId, PlannerParams};
use crate::score::ScoreMatrix;

/// The agent a decision is for.
#[derive(Debug, Clone)]
pub struct AgentView<'a> {
    pub id: &'a AgentId,
    pub wall: WallKind,
    pub position_m: DVec3,
    /// Colours of the bricks it carries.
    pub carrying: Vec<Colour>,
    pub capacity: usize,
    /// Colours it may lift.
    pub can_carry: &'a [Colour],
}

/// Bricks wanted next on each wall, less those already on their way.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Demand {
    /// The next open slots of every run, in laying order, up to the lookahead.
    pub wanted: Vec<SlotId>,
    /// Wanted minus carried or being picked, per wall and colour (may be negative: surplus).
    pub unmet: BTreeMap<(WallKind, Colour), i64>,
}

impl Demand {
    pub fn unmet(&self, wall: WallKind, colour: Colour) -> i64 {
        self.unmet.get(&(wall, colour)).copied().unwrap_or(0)
    }
}

/// Everything a strategy may look at.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    pub dashboard: &'a Dashboard,
    pub scores: &'a ScoreMatrix,
    pub params: &'a PlannerParams,
    pub demand: &'a Demand,
    /// Where the other agents are.
    pub others: &'a [(AgentId, DVec3)],
    /// Where the agent may not pick or place now: round the other agents' work.
    pub keep_out: &'a [KeepOut],
    /// Runs the agent may not lay in now (a UAV helping on the UGV wall keeps out of those the
    /// UGV claims).
    pub closed_runs: &'a [(WallKind, u32)],
}

/// A disc on the ground the agent asking may not work in: round another agent's target, or
/// round a UGV's arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeepOut {
    pub centre_m: DVec2,
    pub radius_m: f64,
}

impl Context<'_> {
    fn clear_of_others(&self, p: DVec3) -> bool {
        self.keep_out
            .iter()
            .all(|k| k.centre_m.distance(p.truncate()) >= k.radius_m)
    }
}

/// A pick the strategy chose, with its cost terms for the event log.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PickChoice {
    pub spot: SpotId,
    pub spot_cost: f64,
    pub travel_cost: f64,
    pub points: f64,
    /// Points weighed against cost; the strategy maximised this.
    pub utility: f64,
}

/// A drop the strategy chose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DropChoice {
    pub slot: SlotId,
    pub placement_cost: f64,
    pub travel_cost: f64,
    pub total_cost: f64,
}

/// How the scheduler ranks feasible picks and drops.
pub trait Strategy: std::fmt::Debug + Send {
    fn name(&self) -> &'static str;
    fn choose_pick(
        &self,
        ctx: &Context<'_>,
        agent: &AgentView<'_>,
        candidates: &[SpotId],
    ) -> Option<PickChoice>;
    fn choose_drop(
        &self,
        ctx: &Context<'_>,
        agent: &AgentView<'_>,
        candidates: &[SlotId],
    ) -> Option<DropChoice>;
}

/// Spots the agent may pick from now: its wall's pile, available, a colour it can lift and its
/// wall still wants, not beside another agent's work.
pub fn pick_candidates(ctx: &Context<'_>, agent: &AgentView<'_>) -> Vec<SpotId> {
    if agent.carrying.len() >= agent.capacity {
        return Vec::new();
    }
    ctx.dashboard
        .spots
        .iter()
        .filter(|s| s.spot.pile == agent.wall && s.status == SpotStatus::Available && !s.remaining.is_empty())
        .filter(|s| agent.can_carry.contains(&s.colour) && ctx.demand.unmet(agent.wall, s.colour) > 0)
        .filter(|s| ctx.clear_of_others(s.pose.p_m))
        .map(|s| s.id)
        .collect()
}

/// Slots the agent may lay one of its bricks in now: open, precedence met, its run not blocked
/// by another agent, not beside another agent's work.
pub fn drop_candidates(ctx: &Context<'_>, agent: &AgentView<'_>) -> Vec<SlotId> {
    ctx.dashboard
        .slots
        .iter()
        .filter(|s| {
            s.wall == agent.wall && s.status == SlotStatus::Open && agent.carrying.contains(&s.colour)
        })
        .filter(|s| {
            ctx.dashboard
                .blocked
                .get(&(s.wall, s.run))
                .is_none_or(|owner| owner == agent.id)
        })
        .filter(|s| ctx.dashboard.precedence_met(s.id))
        .filter(|s| !ctx.closed_runs.contains(&(s.wall, s.run)))
        .filter(|s| ctx.clear_of_others(s.pose.p_m))
        .map(|s| s.id)
        .collect()
}

/// The seed's cost functions.
#[derive(Debug, Clone, Copy, Default)]
pub struct SeedStrategy;

impl SeedStrategy {
    /// Cst_spot: the score matrix entry for UAV pile spots (1 elsewhere), weighted.
    fn spot_cost(ctx: &Context<'_>, spot: SpotId) -> f64 {
        let record = ctx.dashboard.spot(spot);
        let value = if record.recovered || record.spot.pile != WallKind::Uav {
            1.0
        } else {
            let (row, col) = (record.colour.seed_row(), record.spot.partition as usize);
            if row < ctx.scores.rows() && col < ctx.scores.cols() {
                ctx.scores.value(row, col)
            } else {
                1.0
            }
        };
        ctx.params.k_spot * value
    }

    /// The nearest wanted slot of a colour on a wall, for the carry leg of a pick's travel.
    fn nearest_wanted(ctx: &Context<'_>, wall: WallKind, colour: Colour, from: DVec3) -> Option<DVec3> {
        ctx.demand
            .wanted
            .iter()
            .map(|id| ctx.dashboard.slot(*id))
            .filter(|s| s.wall == wall && s.colour == colour)
            .map(|s| s.pose.p_m)
            .min_by(|a, b| a.distance(from).total_cmp(&b.distance(from)))
    }

    /// Cst_placement: higher layers and later slots cost more, and so do other agents nearby.
    pub fn placement_cost(ctx: &Context<'_>, agent: &AgentView<'_>, slot: SlotId) -> f64 {
        let s = ctx.dashboard.slot(slot);
        let crowd = ctx
            .others
            .iter()
            .filter(|(id, p)| {
                id != agent.id && p.truncate().distance(s.pose.p_m.truncate()) < ctx.params.hindrance_radius_m
            })
            .count() as f64;
        ctx.params.k_place_layer * f64::from(s.layer - 1)
            + ctx.params.k_place_index * f64::from(s.slot.index)
            + ctx.params.k_place_hindrance * crowd
    }
}

impl Strategy for SeedStrategy {
    fn name(&self) -> &'static str {
        "seed"
    }

    fn choose_pick(
        &self,
        ctx: &Context<'_>,
        agent: &AgentView<'_>,
        candidates: &[SpotId],
    ) -> Option<PickChoice> {
        candidates
            .iter()
            .map(|&spot| {
                let record = ctx.dashboard.spot(spot);
                let at = record.pose.p_m;
                let carry =
                    Self::nearest_wanted(ctx, agent.wall, record.colour, at).map_or(0.0, |p| p.distance(at));
                let travel_cost =
                    ctx.params.k_tr * (agent.position_m.truncate().distance(at.truncate()) + carry);
                let spot_cost = Self::spot_cost(ctx, spot);
                let utility = ctx.params.k_points * record.points - (spot_cost + travel_cost);
                PickChoice {
                    spot,
                    spot_cost,
                    travel_cost,
                    points: record.points,
                    utility,
                }
            })
            .max_by(|a, b| a.utility.total_cmp(&b.utility).then(b.spot.cmp(&a.spot)))
    }

    fn choose_drop(
        &self,
        ctx: &Context<'_>,
        agent: &AgentView<'_>,
        candidates: &[SlotId],
    ) -> Option<DropChoice> {
        candidates
            .iter()
            .map(|&slot| {
                let placement_cost = Self::placement_cost(ctx, agent, slot);
                let travel_cost =
                    ctx.params.k_tr * agent.position_m.distance(ctx.dashboard.slot(slot).pose.p_m);
                DropChoice {
                    slot,
                    placement_cost,
                    travel_cost,
                    total_cost: placement_cost + travel_cost,
                }
            })
            .min_by(|a, b| a.total_cost.total_cmp(&b.total_cost).then(a.slot.cmp(&b.slot)))
    }
}

/// A baseline for comparison: a greedy queue in pattern order (the lowest, earliest wanted slot
/// first, from the nearest spot of its colour), ignoring the score matrix and points.
#[derive(Debug, Clone, Copy, Default)]
pub struct PatternOrderStrategy;

impl Strategy for PatternOrderStrategy {
    fn name(&self) -> &'static str {
        "pattern-order"
    }

    fn choose_pick(
        &self,
        ctx: &Context<'_>,
        agent: &AgentView<'_>,
        candidates: &[SpotId],
    ) -> Option<PickChoice> {
        let first = ctx
            .demand
            .wanted
            .iter()
            .map(|id| ctx.dashboard.slot(*id))
            .filter(|s| s.wall == agent.wall)
            .find(|s| {
                candidates
                    .iter()
                    .any(|c| ctx.dashboard.spot(*c).colour == s.colour)
            })?;
        candidates
            .iter()
            .filter(|c| ctx.dashboard.spot(**c).colour == first.colour)
            .map(|&spot| {
                let d = agent.position_m.distance(ctx.dashboard.spot(spot).pose.p_m);
                PickChoice {
                    spot,
                    spot_cost: 0.0,
                    travel_cost: ctx.params.k_tr * d,
                    points: ctx.dashboard.spot(spot).points,
                    utility: -d,
                }
            })
            .max_by(|a, b| a.utility.total_cmp(&b.utility).then(b.spot.cmp(&a.spot)))
    }

    fn choose_drop(
        &self,
        ctx: &Context<'_>,
        _agent: &AgentView<'_>,
        candidates: &[SlotId],
    ) -> Option<DropChoice> {
        candidates
            .iter()
            .min_by_key(|id| {
                let s = ctx.dashboard.slot(**id);
                (s.layer, s.run, s.slot.index)
            })
            .map(|&slot| DropChoice {
                slot,
                placement_cost: 0.0,
                travel_cost: 0.0,
                total_cost: 0.0,
            })
    }
}
