//! Runs a headless trial and lists every episode in which two flying UAVs came closer than the
//! rules' separation: a development aid. `cargo run -p mason-sim --example separation -- [LIMIT]`
//! (MASON_SEED=N picks the seed).

mod common;

use mason_sim::Trial;
use mason_sim::world::Vehicle;

fn main() {
    let (limit, mut mission) = common::limit_and_mission(1800.0);
    // MASON_SEP="H V HORIZON" overrides the supervisor's separation box and horizon.
    if let Ok(sep) = std::env::var("MASON_SEP") {
        let v: Vec<f64> = sep.split_whitespace().filter_map(|x| x.parse().ok()).collect();
        if let [h, vert, horizon] = v[..] {
            let p = &mut mission.planner.separation;
            (p.min_horizontal_m, p.min_vertical_m, p.horizon_secs) = (h, vert, horizon);
        }
    }
    // MASON_CORRIDORS="3 5.5 8" overrides the corridor altitudes.
    if let Ok(c) = std::env::var("MASON_CORRIDORS") {
        let mut alts: Vec<f64> = c.split_whitespace().filter_map(|x| x.parse().ok()).collect();
        alts.sort_by(f64::total_cmp);
        let gap = alts.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
        mission.corridors.min_vertical_separation_m = mission.corridors.min_vertical_separation_m.min(gap);
        mission.corridors.altitudes_m = alts;
    }
    let rule = mission.rules.min_uav_separation_m;
    // MASON_TRACE="FROM TO" prints every UAV and the station's columns each 0.5 s in that window.
    let trace: Option<(f64, f64)> = std::env::var("MASON_TRACE").ok().and_then(|s| {
        let v: Vec<f64> = s.split_whitespace().filter_map(|x| x.parse().ok()).collect();
        (v.len() == 2).then(|| (v[0], v[1]))
    });
    let mut trial = Trial::new(&mission, common::faults()).unwrap_or_else(|e| panic!("{e}"));
    // (pair) -> (start, min distance, description at the minimum)
    let mut open: std::collections::BTreeMap<(String, String), (f64, f64, String)> = Default::default();
    // UAVs tipped past 45 degrees: a fall.
    let mut tipped: std::collections::BTreeSet<String> = Default::default();
    let report = trial
        .run(limit, |t| {
            let w = t.world();
            let uavs: Vec<_> = w
                .vehicles()
                .iter()
                .filter_map(|v| match v {
                    Vehicle::Uav(u) => Some((u.agent.clone(), u.frame(w.bodies()).p_m)),
                    Vehicle::Ugv(_) => None,
                })
                .filter(|(_, p)| p.z > 0.3)
                .collect();
            for v in w.vehicles() {
                if let Vehicle::Uav(u) = v {
                    let f = u.frame(w.bodies());
                    let up = f.q * glam::DVec3::Z;
                    let name = u.agent.0.clone();
                    if up.z < 0.34 && f.p_m.z > 0.2 && !tipped.contains(&name) {
                        let o = t.onboard().iter().find(|o| o.agent == u.agent);
                        println!(
                            "{:7.1} s FALL {name} at {:.1?} tilt {:.0} deg task {:?}",
                            w.time_secs(),
                            f.p_m,
                            up.z.acos().to_degrees(),
                            o.and_then(|o| o.task.as_ref().map(|(_, k)| k.clone())),
                        );
                        tipped.insert(name);
                    } else if up.z > 0.95 {
                        tipped.remove(&name);
                    }
                }
            }
            let describe = |a: &mason_planner::mission::AgentId| {
                let o = t.onboard().iter().find(|o| &o.agent == a);
                let rec = t.station().agents().get(a);
                format!(
                    "{a} task {:?} frozen {:?} mode {:?} leg {:?}",
                    o.and_then(|o| o.task.as_ref().map(|(_, k)| k.name())),
                    o.map(|o| o.frozen),
                    rec.map(|r| &r.mode),
                    rec.and_then(|r| r.leg.map(|l| l.altitude_m)),
                )
            };
            let now = w.time_secs();
            if let Some((from, to)) = trace
                && now >= from
                && now <= to
                && (now * 2.0 - (now * 2.0).round()).abs() < 1e-6
            {
                for (a, p) in &uavs {
                    let wait = t.station().waiting_point(a);
                    println!("  {now:6.1} {} {p:.2?} waits at {wait:.2?}", describe(a));
                }
                for c in t.station().columns() {
                    println!(
                        "  {now:6.1}   column {} at {:.2?} top {:.1} entered {}",
                        c.agent, c.centre_m, c.top_m, c.entered
                    );
                }
            }
            let mut seen = Vec::new();
            for (i, (a, pa)) in uavs.iter().enumerate() {
                for (b, pb) in &uavs[i + 1..] {
                    let d = pa.distance(*pb);
                    let key = (a.0.clone(), b.0.clone());
                    if d < rule {
                        seen.push(key.clone());
                        let e = open
                            .entry(key)
                            .or_insert((w.time_secs(), f64::INFINITY, String::new()));
                        if d < e.1 {
                            e.1 = d;
                            e.2 = format!(
                                "at {:.1} s: {} {:.1?} | {} {:.1?}",
                                w.time_secs(),
                                describe(a),
                                pa,
                                describe(b),
                                pb
                            );
                        }
                    }
                }
            }
            let closed: Vec<_> = open.keys().filter(|k| !seen.contains(k)).cloned().collect();
            for k in closed {
                if let Some((start, d, what)) = open.remove(&k) {
                    println!("{:7.1}-{:7.1} s {:.2} m {what}", start, w.time_secs(), d);
                }
            }
        })
        .unwrap_or_else(|e| panic!("{e}"));
    println!(
        "points {} UAV wall {}/{} UGV wall {}/{} min separation {:.2} m view errors {} fell {}",
        report.points,
        report.placed_uav_wall,
        report.expected_uav_wall,
        report.placed_ugv_wall,
        report.expected_ugv_wall,
        report.min_uav_separation_m,
        report.station_view_errors,
        report.places_seen_fallen
    );
}
