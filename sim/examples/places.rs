//! Runs a headless trial and lists every UAV place: where the brick was, against its slot, when
//! the magnet let it go, and where it came to rest (from the true poses). A development aid for
//! placement accuracy: `MASON_SEED=N cargo run -p mason-sim --example places -- [LIMIT]`.

mod common;

use std::collections::BTreeMap;

use mason_planner::messages::TaskKind;
use mason_planner::mission::AgentId;
use mason_sim::magnet::MagnetStatus;
use mason_sim::{BrickId, Trial};

/// One brick let go over its slot: along- and across-run errors at release, and the slot.
struct Drop {
    slot: mason_planner::layout::SlotId,
    at_secs: f64,
    release: (f64, f64),
    /// The brick's centre from the vehicle's and the vehicle's GPS error, both in the world's
    /// plane, just before the magnet let go.
    grip: glam::DVec2,
    gps: glam::DVec2,
}

fn main() {
    let (limit, mission) = common::limit_and_mission(1800.0);
    let mut trial = Trial::new(&mission, common::faults()).unwrap_or_else(|e| panic!("{e}"));
    let uavs: Vec<AgentId> = mission
        .vehicles
        .keys()
        .filter(|a| a.0.starts_with("uav"))
        .cloned()
        .collect();
    let mut held: BTreeMap<AgentId, (BrickId, glam::DVec2, glam::DVec2)> = BTreeMap::new();
    let mut falling: Vec<(BrickId, Drop)> = Vec::new();
    let mut stats: Vec<f64> = Vec::new();
    trial
        .run(limit, |t| {
            let w = t.world();
            let now = w.time_secs();
            let errors = |brick: BrickId, slot| {
                let s = w.layout().slot(slot);
                let d = w.brick_frame(brick).p_m.truncate() - s.pose.p_m.truncate();
                let along = glam::DVec2::from_angle(s.pose.yaw_rad);
                (d.dot(along), d.perp_dot(along))
            };
            for agent in &uavs {
                let status = w.magnet_status(agent).unwrap_or(MagnetStatus::Off);
                match (status, held.get(agent).copied()) {
                    (MagnetStatus::Holding { brick, .. }, _) => {
                        let truth = w.vehicle_frame(agent).map(|f| f.p_m).unwrap_or_default();
                        let gps = w.gps_fix(agent).unwrap_or(truth) - truth;
                        let grip = (w.brick_frame(brick).p_m - truth).truncate();
                        held.insert(agent.clone(), (brick, grip, gps.truncate()));
                    }
                    (_, Some((brick, grip, gps))) => {
                        held.remove(agent);
                        let o = t.onboard().iter().find(|o| &o.agent == agent);
                        if let Some((_, TaskKind::Place { slot, .. })) = o.and_then(|o| o.task.as_ref()) {
                            let release = errors(brick, *slot);
                            falling.push((
                                brick,
                                Drop {
                                    slot: *slot,
                                    at_secs: now,
                                    release,
                                    grip,
                                    gps,
                                },
                            ));
                        }
                    }
                    _ => {}
                }
            }
            falling.retain(|(brick, d)| {
                if now - d.at_secs < 3.0 {
                    return true;
                }
                let (a, c) = errors(*brick, d.slot);
                let up = w.brick_frame(*brick).p_m.z - w.layout().slot(d.slot).pose.p_m.z;
                let placed = matches!(
                    w.bricks()[brick.0 as usize].state,
                    mason_sim::BrickState::Placed { slot } if slot == d.slot
                );
                let s = w.layout().slot(d.slot);
                let off = (a * a + c * c).sqrt();
                let dir = glam::DVec2::from_angle(s.pose.yaw_rad);
                stats.push(off);
                println!(
                    "{:7.1} s {} run {} layer {} brick {}: released along {:+.3} across {:+.3}, rests along {:+.3} across {:+.3} ({:.3} m), grip along {:+.3}, gps along {:+.3}, up {:+.3}{}{}",
                    d.at_secs,
                    d.slot,
                    s.run,
                    s.layer,
                    s.index,
                    d.release.0,
                    d.release.1,
                    a,
                    c,
                    off,
                    d.grip.dot(dir),
                    d.gps.dot(dir),
                    up,
                    if off > 0.1 { "  MISS" } else { "" },
                    if placed { "" } else { "  NOT PLACED" }
                );
                false
            });
        })
        .unwrap_or_else(|e| panic!("{e}"));
    let misses = stats.iter().filter(|d| **d > 0.1).count();
    println!("{} places, {misses} more than 0.1 m off", stats.len());
}
