//! Separation supervision: from reported positions, velocities and planned legs, predict the
//! agents' paths over a horizon and find pairs that would come too close.

use glam::DVec3;

use crate::mission::{AgentId, SeparationParams};

/// What the supervisor knows of one agent's motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    pub agent: AgentId,
    pub position_m: DVec3,
    pub velocity_mps: DVec3,
    /// Where the current leg ends: the agent stops there.
    pub leg_end_m: Option<DVec3>,
    /// Right of way: higher goes first; ties go to the lower agent id.
    pub priority: i64,
}

impl Track {
    /// Position after `t_secs` at constant velocity, not past the leg's end.
    pub fn predict(&self, t_secs: f64) -> DVec3 {
        let travel = self.velocity_mps * t_secs;
        match self.leg_end_m {
            Some(end) => {
                let to_end = end - self.position_m;
                if travel.length() >= to_end.length() {
                    end
                } else {
                    self.position_m + travel
                }
            }
            None => self.position_m + travel,
        }
    }
}

/// How two agents first come too near, as predicted: how soon, and how far apart they are then.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// Seconds from now to the first predicted loss.
    pub in_secs: f64,
    pub horizontal_m: f64,
    pub vertical_m: f64,
}

/// A predicted loss of separation between two agents.
#[derive(Debug, Clone, PartialEq)]
pub struct Conflict {
    /// The agent with the right of way.
    pub keeps: AgentId,
    /// The agent that must yield.
    pub yields: AgentId,
    /// Seconds from now to the first predicted loss.
    pub in_secs: f64,
    pub horizontal_m: f64,
    pub vertical_m: f64,
}

/// Whether `a` keeps the right of way over `b`.
fn keeps(a: &Track, b: &Track) -> bool {
    (a.priority, std::cmp::Reverse(&a.agent)) > (b.priority, std::cmp::Reverse(&b.agent))
}

/// The first predicted loss of separation between two tracks within the horizon.
pub fn first_conflict(a: &Track, b: &Track, params: &SeparationParams) -> Option<Approach> {
    let steps = (params.horizon_secs / params.step_secs.max(1e-3)).ceil() as usize;
    (0..=steps).find_map(|k| {
        let t = k as f64 * params.step_secs;
        let (pa, pb) = (a.predict(t), b.predict(t));
        let h = pa.truncate().distance(pb.truncate());
        let v = (pa.z - pb.z).abs();
        let close = (h < params.min_horizontal_m && v < params.min_vertical_m)
            || pa.distance(pb) < params.min_distance_m;
        close.then_some(Approach {
            in_secs: t,
            horizontal_m: h,
            vertical_m: v,
        })
    })
}

/// Every predicted conflict among the tracks, pairs in a fixed order.
pub fn conflicts(tracks: &[Track], params: &SeparationParams) -> Vec<Conflict> {
    let mut out = Vec::new();
    for (i, a) in tracks.iter().enumerate() {
        for b in &tracks[i + 1..] {
            if let Some(approach) = first_conflict(a, b, params) {
                let (winner, loser) = if keeps(a, b) { (a, b) } else { (b, a) };
                out.push(Conflict {
                    keeps: winner.agent.clone(),
                    yields: loser.agent.clone(),
                    in_secs: approach.in_secs,
                    horizontal_m: approach.horizontal_m,
                    vertical_m: approach.vertical_m,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(name: &str, p: DVec3, v: DVec3, priority: i64) -> Track {
        Track {
            agent: AgentId::new(name),
            position_m: p,
            velocity_mps: v,
            leg_end_m: None,
            priority,
        }
    }

    #[test]
    fn head_on_agents_at_one_altitude_conflict_and_the_lower_priority_yields() {
        let a = track("uav1", DVec3::new(0.0, 0.0, 5.0), DVec3::new(4.0, 0.0, 0.0), 0);
        let b = track("uav2", DVec3::new(20.0, 0.0, 5.0), DVec3::new(-4.0, 0.0, 0.0), 2);
        let c = conflicts(&[a, b], &SeparationParams::default());
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].yields, AgentId::new("uav1"));
        assert!(c[0].in_secs > 1.5 && c[0].in_secs < 2.5, "{}", c[0].in_secs);
    }

    #[test]
    fn corridors_two_metres_apart_conflict_only_when_near_in_plan() {
        let params = SeparationParams::default();
        // Passing 3 m apart in plan: clear.
        let a = track("uav1", DVec3::new(0.0, 0.0, 5.0), DVec3::new(4.0, 0.0, 0.0), 0);
        let b = track("uav2", DVec3::new(20.0, 3.0, 7.0), DVec3::new(-4.0, 0.0, 0.0), 0);
        assert!(conflicts(&[a.clone(), b], &params).is_empty());
        // Right over it: exactly the rules' 2 m, with no room for a tracking error.
        let over = track("uav2", DVec3::new(20.0, 0.0, 7.0), DVec3::new(-4.0, 0.0, 0.0), 0);
        let c = conflicts(&[a.clone(), over], &params);
        assert_eq!(c.len(), 1);
        assert!(
            c[0].vertical_m >= 2.0 && c[0].horizontal_m < params.min_horizontal_m,
            "{:?}",
            c[0]
        );
        // With a box no taller than the corridor spacing, only the 3D margin catches it.
        let flat = SeparationParams {
            min_vertical_m: 2.0,
            ..params
        };
        let near = track("uav2", DVec3::new(20.0, 1.5, 7.0), DVec3::new(-4.0, 0.0, 0.0), 0);
        assert!(conflicts(&[a.clone(), near], &flat).is_empty(), "2.5 m in 3D");
        let over = track("uav2", DVec3::new(20.0, 0.0, 7.0), DVec3::new(-4.0, 0.0, 0.0), 0);
        assert_eq!(conflicts(&[a, over], &flat).len(), 1, "2 m in 3D");
    }

    #[test]
    fn a_leg_end_stops_the_prediction() {
        let mut a = track("uav1", DVec3::new(0.0, 0.0, 5.0), DVec3::new(4.0, 0.0, 0.0), 0);
        a.leg_end_m = Some(DVec3::new(4.0, 0.0, 5.0));
        let b = track("uav2", DVec3::new(12.0, 0.0, 5.0), DVec3::ZERO, 0);
        assert!(conflicts(&[a.clone(), b.clone()], &SeparationParams::default()).is_empty());
        a.leg_end_m = None;
        assert_eq!(conflicts(&[a, b], &SeparationParams::default()).len(), 1);
    }

    #[test]
    fn equal_priorities_break_ties_by_id() {
        let a = track("uav2", DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, 1);
        let b = track("uav1", DVec3::new(1.0, 0.0, 5.0), DVec3::ZERO, 1);
        let c = conflicts(&[a, b], &SeparationParams::default());
        assert_eq!(c[0].keeps, AgentId::new("uav1"));
    }
}
