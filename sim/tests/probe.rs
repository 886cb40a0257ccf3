//! The probes `mason run` prints with `--events`, `--trace`, `--separation`, `--places` and
//! `--tally`: they report what happens and leave the trial as it would have been.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use mason_planner::mission::Mission;
use mason_sim::Trial;
use mason_sim::probe::{EventLog, PlaceLog, ProbeSet, SeparationLog, SlotTally, TimeWindow, VehicleTrace};

const LIMIT_SECS: f64 = 240.0;

fn all_probes() -> ProbeSet {
    let mut set = ProbeSet::default();
    set.push(EventLog::default());
    set.push(VehicleTrace::new("100-101".parse::<TimeWindow>().unwrap()));
    set.push(SeparationLog::default());
    set.push(PlaceLog::default());
    set.push(SlotTally::new(Some(120.0)));
    set
}

#[test]
fn probes_do_not_change_the_trial() {
    let mission = Mission::default();
    let plain = Trial::new(&mission, Vec::new())
        .unwrap()
        .run(LIMIT_SECS, |_| {})
        .unwrap();

    let mut probes = all_probes();
    let mut lines = Vec::new();
    let mut trial = Trial::new(&mission, Vec::new()).unwrap();
    let probed = trial.run(LIMIT_SECS, |t| probes.observe(t, &mut lines)).unwrap();
    probes.finish(&trial, &mut lines);

    assert_eq!(
        serde_json::to_string(&plain).unwrap(),
        serde_json::to_string(&probed).unwrap(),
        "a probed run must report what an unprobed one does"
    );
    let count = |needle: &str| lines.iter().filter(|l| l.contains(needle)).count();
    assert!(count(" event ") > 0, "the event log lists the station's events");
    // Three samples (100, 100.5 and 101 s) of four vehicles.
    assert_eq!(count("link hold"), 3 * 4, "{lines:#?}");
    assert_eq!(count(" demand "), 1, "the demand is printed once");
    assert!(count("stage ugv1 ") > 0, "the UGV's stage times are listed");
    assert!(lines.iter().any(|l| l.starts_with("separation: closest")));
    let judged = count(" place ");
    assert!(judged > 0, "a UAV has laid a brick in {LIMIT_SECS} s: {lines:#?}");
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with(&format!("places: {judged} judged")))
    );
    let placed = probed.placed_uav_wall + probed.placed_ugv_wall;
    assert!(placed > 0 && count(" rests in it") >= placed, "{lines:#?}");
}
