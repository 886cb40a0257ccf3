//! Runs a headless trial of the default mission and prints progress: a development aid.
//! `cargo run -p mason-sim --example trial -- [LIMIT_SECS]`

mod common;

use mason_sim::Trial;

fn main() {
    let (limit, mission) = common::limit_and_mission(300.0);
    let mut trial = Trial::new(&mission, common::faults()).unwrap_or_else(|e| panic!("{e}"));
    let mut last = 0usize;
    let report = trial
        .run(limit, |t| {
            if t.world().steps() % 200 != 0 {
                return;
            }
            let n = t.station().events().len();
            for e in &t.station().events()[last..] {
                println!(
                    "{:7.1} {:?} {:?}",
                    e.t_secs,
                    e.agent.as_ref().map(|a| a.0.as_str()),
                    e.kind
                );
            }
            last = n;
            if std::env::var("TRACE").is_ok() {
                for o in t.onboard() {
                    let f = t
                        .world()
                        .vehicle_frame(&o.agent)
                        .unwrap_or_else(|e| panic!("{e}"));
                    println!(
                        "  {:7.1} {} {:?} at {:.2?} frozen {} link hold {} control {:?}",
                        t.world().time_secs(),
                        o.agent,
                        o.task.as_ref().map(|t| t.1.name()),
                        f.p_m,
                        o.frozen,
                        o.holding_for_link(),
                        o.control
                    );
                }
            }
        })
        .unwrap_or_else(|e| panic!("{e}"));
    for b in trial.world().bricks() {
        if let mason_sim::BrickState::Dropped { at_m } = b.state {
            println!(
                "dropped {} {:?} from the {:?} pile at {:.2}",
                b.id, b.colour, b.pile, at_m
            );
        }
    }
    println!("{}", serde_json::to_string_pretty(&report).unwrap_or_default());
}
