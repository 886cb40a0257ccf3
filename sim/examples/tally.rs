//! Runs a headless trial and compares, slot by slot, what the ground station believes of the
//! walls with what stands on them, printing each brick that comes to rest in or leaves a slot. A
//! development aid for the station's count: `MASON_SEED=N cargo run -p mason-sim --example tally
//! -- [LIMIT]`. At the end it prints the sim time each UGV spent in each kind of stage.

mod common;

use std::collections::BTreeMap;

use mason_planner::colour::WallKind;
use mason_planner::dashboard::SlotStatus;
use mason_sim::Trial;

fn main() {
    let (limit, mission) = common::limit_and_mission(1800.0);
    let mut trial = Trial::new(&mission, common::faults()).unwrap_or_else(|e| panic!("{e}"));
    // MASON_UGV="FROM TO" prints, every 0.25 s in that window, each UGV's stage, its magnet and
    // tool, and every brick within 2 m of the tool that moves.
    let ugv_window = window_var("MASON_UGV");
    let mut next_ugv = 0.0;
    // MASON_DEMAND=T prints, at T, the station's demand and its picture of the UGV wall.
    let mut demand_at: Option<f64> = std::env::var("MASON_DEMAND").ok().and_then(|t| t.parse().ok());
    // The sim time each UGV spends in each kind of stage, printed at the end: where its time
    // goes.
    let mut stage_secs: BTreeMap<String, f64> = BTreeMap::new();
    // The ground each UGV covers in each kind of stage, and how many stages of each kind it ran.
    let mut stage_m: BTreeMap<String, f64> = BTreeMap::new();
    let mut stage_runs: BTreeMap<String, u32> = BTreeMap::new();
    let mut last: BTreeMap<String, (String, glam::DVec3)> = BTreeMap::new();
    let mut stood = BTreeMap::new();
    let mut dropped = BTreeMap::new();
    trial
        .run(limit, |t| {
            let w = t.world();
            for o in t.onboard() {
                if let mason_sim::onboard::Machine::Ugv(m) = &o.machine {
                    let stage = m.stage();
                    let kind = stage.split([' ', '(']).next().unwrap_or_default();
                    let key = format!("{} {kind}", o.agent);
                    *stage_secs.entry(key.clone()).or_default() += w.step_secs();
                    if let Ok(at) = w.vehicle_frame(&o.agent).map(|f| f.p_m) {
                        let was = last.insert(o.agent.to_string(), (stage.to_string(), at));
                        if let Some((was_stage, was_at)) = was {
                            *stage_m.entry(key.clone()).or_default() +=
                                was_at.truncate().distance(at.truncate());
                            if was_stage.split([' ', '(']).next() != Some(kind) {
                                *stage_runs.entry(key).or_default() += 1;
                            }
                        }
                    }
                }
            }
            let mut now = BTreeMap::new();
            for wall in [WallKind::Uav, WallKind::Ugv] {
                now.extend(w.placed(wall));
            }
            for (slot, brick) in &now {
                if stood.get(slot) != Some(brick) {
                    println!("{:7.1} s {slot}: {brick} rests in it", w.time_secs());
                }
            }
            for (slot, brick) in &stood {
                if !now.contains_key(slot) {
                    // What the UGVs were doing: their own arm or chassis is what knocks their
                    // wall.
                    let doing: Vec<String> = t
                        .onboard()
                        .iter()
                        .filter_map(|o| match &o.machine {
                            mason_sim::onboard::Machine::Ugv(m) => Some(format!("{} {}", o.agent, m.stage())),
                            _ => None,
                        })
                        .collect();
                    println!(
                        "{:7.1} s {slot}: {brick} left it ({})",
                        w.time_secs(),
                        doing.join("; ")
                    );
                }
            }
            stood = now;
            if demand_at.is_some_and(|at| w.time_secs() >= at) {
                demand_at = None;
                let st = t.station();
                println!("{:7.1} s demand {:?}", w.time_secs(), st.demand());
                for s in st.dashboard().slots.iter().filter(|s| s.wall == WallKind::Ugv) {
                    println!(
                        "          {} run {} layer {} {:?} {:?}",
                        s.id, s.run, s.layer, s.colour, s.status
                    );
                }
            }
            if ugv_window.is_some_and(|(a, b)| (a..=b).contains(&w.time_secs())) && w.time_secs() >= next_ugv
            {
                next_ugv = w.time_secs() + 0.25;
                trace_ugvs(t);
            }
            for b in w.bricks() {
                if let mason_sim::BrickState::Dropped { at_m } = b.state
                    && dropped
                        .insert(b.id, at_m)
                        .is_none_or(|was| was.distance(at_m) > 0.05)
                {
                    println!("{:7.1} s {}: dropped at {:.2?}", w.time_secs(), b.id, at_m);
                }
            }
        })
        .unwrap_or_else(|e| panic!("{e}"));
    for (stage, secs) in &stage_secs {
        println!(
            "stage {stage}: {secs:.1} s, {:.1} m, {} times",
            stage_m.get(stage).copied().unwrap_or_default(),
            stage_runs.get(stage).copied().unwrap_or_default()
        );
    }
    let window = window_var("MASON_EVENTS");
    for e in trial.station().events() {
        if window.is_some_and(|(a, b)| e.t_secs >= a && e.t_secs <= b) {
            println!("{:7.1} s event: {:?} {:?}", e.t_secs, e.agent, e.kind);
        }
        if matches!(
            e.kind,
            mason_planner::station::EventKind::Placed { .. }
                | mason_planner::station::EventKind::PlaceMissed { .. }
                | mason_planner::station::EventKind::PlaceFell { .. }
        ) {
            println!("{:7.1} s station: {:?} {:?}", e.t_secs, e.agent, e.kind);
        }
    }
    let d = trial.station().dashboard();
    for s in &d.slots {
        let stands = stood.get(&s.id);
        let believed = match &s.status {
            SlotStatus::Completed {
                missed_by_m: None,
                by,
                ..
            } => Some(format!("laid by {by}")),
            SlotStatus::Completed {
                missed_by_m: Some(m),
                by,
                ..
            } => Some(format!("missed by {by} ({m:.3} m)")),
            _ => None,
        };
        let agree = matches!(
            (&s.status, stands),
            (
                SlotStatus::Completed {
                    missed_by_m: None,
                    ..
                },
                Some(_)
            )
        ) || (stands.is_none()
            && !matches!(
                s.status,
                SlotStatus::Completed {
                    missed_by_m: None,
                    ..
                }
            ));
        if !agree && stands.is_none() {
            // The nearest brick to the slot, and how it lies against it.
            let w = trial.world();
            let near = w
                .bricks()
                .iter()
                .map(|b| (w.brick_frame(b.id), b))
                .min_by(|a, b| {
                    a.0.p_m
                        .distance(s.pose.p_m)
                        .total_cmp(&b.0.p_m.distance(s.pose.p_m))
                });
            if let Some((f, b)) = near {
                let d = f.p_m - s.pose.p_m;
                let dyaw = mason_planner::geometry::wrap_angle(
                    2.0 * (mason_sim::bricks::brick_yaw(&f) - s.pose.yaw_rad),
                ) / 2.0;
                println!(
                    "     nearest {} {:?}: off {:.3?}, yaw {:.1} deg, {:?}",
                    b.id,
                    b.colour,
                    d,
                    dyaw.to_degrees(),
                    b.state
                );
            }
        }
        if !agree {
            println!(
                "DIFF {} {:?} run {} layer {}: station {}, wall {}",
                s.id,
                s.wall,
                s.run,
                s.layer,
                believed.unwrap_or_else(|| format!("{:?}", s.status)),
                stands.map_or("empty".to_string(), |b| format!("holds {b}"))
            );
        }
    }
}

/// A time window from an environment variable holding "FROM TO".
fn window_var(name: &str) -> Option<(f64, f64)> {
    std::env::var(name).ok().and_then(|w| {
        let v: Vec<f64> = w.split_whitespace().filter_map(|x| x.parse().ok()).collect();
        (v.len() == 2).then(|| (v[0], v[1]))
    })
}

fn trace_ugvs(t: &Trial) {
    let w = t.world();
    for o in t.onboard() {
        let mason_sim::onboard::Machine::Ugv(m) = &o.machine else {
            continue;
        };
        let Ok((chassis, Some(tool))) = w.mount_frames(&o.agent) else {
            continue;
        };
        let magnet = w
            .magnet_status(&o.agent)
            .map(|m| format!("{m:?}"))
            .unwrap_or_default();
        println!(
            "{:7.2} s {} chassis {:.2?} tool {:.2?} magnet {magnet} stage {}",
            w.time_secs(),
            o.agent,
            chassis.p_m,
            tool.p_m,
            m.stage()
        );
        for b in w.bricks() {
            let f = w.brick_frame(b.id);
            let v = w.bodies()[b.body].linvel();
            let speed = (v.x * v.x + v.y * v.y + v.z * v.z).sqrt();
            if f.p_m.distance(tool.p_m) < 2.0 && speed > 0.02 {
                let (axis, angle) = f.q.to_axis_angle();
                println!(
                    "          {} {:?} at {:.3?} {:.1} deg about {:.2?}, {speed:.2} m/s, {:?}",
                    b.id,
                    b.colour,
                    f.p_m,
                    angle.to_degrees(),
                    axis,
                    b.state
                );
            }
        }
    }
}
