//! End-to-end tests of the `mason` binary: each runs it in a fresh temporary directory with
//! relative file names, as a user would, and checks its exit code and output.

// clippy's test allowance covers `#[test]` functions, not the helpers beside them; a failure
// in a helper is a failed test all the same.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use mason_planner::mission::DEFAULT_MISSION_TOML;
use mason_planner::{Mission, Pattern};

/// A temporary directory, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("mason-cli-{name}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn write(&self, name: &str, text: &str) {
        std::fs::write(self.0.join(name), text).unwrap();
    }

    fn read(&self, name: &str) -> String {
        std::fs::read_to_string(self.0.join(name)).unwrap()
    }

    fn entries(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn mason(dir: &TempDir, args: &[&str]) -> Run {
    let Output {
        status,
        stdout,
        stderr,
    } = Command::new(env!("CARGO_BIN_EXE_mason"))
        .args(args)
        .current_dir(dir.path())
        .output()
        .unwrap();
    Run {
        code: status.code(),
        stdout: String::from_utf8(stdout).unwrap(),
        stderr: String::from_utf8(stderr).unwrap(),
    }
}

fn default_pattern_text() -> String {
    Mission::embedded_default().unwrap().pattern.to_text()
}

/// The default pattern with its first line (Channel 1, Layer 1) given an orange brick.
fn pattern_with_orange_in_channel_1() -> String {
    let text = default_pattern_text();
    let (first, rest) = text.split_once('\n').unwrap();
    assert!(first.starts_with("Channel 1, Layer 1: "), "{first}");
    format!("{}\n{rest}", first.replacen("GREEN", "ORANGE", 1))
}

#[test]
fn validate_accepts_the_default_mission() {
    let dir = TempDir::new("validate-default");
    let run = mason(&dir, &["validate"]);
    assert_eq!(run.code, Some(0), "{}{}", run.stdout, run.stderr);
    assert!(
        run.stdout.ends_with("mission is valid (0 errors, 0 warnings)\n"),
        "{}",
        run.stdout
    );
}

#[test]
fn an_unknown_colour_is_a_located_parse_error() {
    let dir = TempDir::new("unknown-colour");
    dir.write(
        "pattern.txt",
        "Channel 1, Layer 1: RED\nChannel 2, Layer 1: RED\nChannel 3, Layer 1: PURPLE RED\n",
    );
    for args in [
        &["validate", "--pattern", "pattern.txt"][..],
        &["pattern", "check", "pattern.txt"],
    ] {
        let run = mason(&dir, args);
        assert_eq!(run.code, Some(2), "{args:?}: {}{}", run.stdout, run.stderr);
        assert!(
            run.stderr
                .starts_with("error: pattern.txt:3:21: unknown colour \"PURPLE\""),
            "{args:?}: {}",
            run.stderr
        );
        assert!(run.stdout.is_empty(), "{args:?}: {}", run.stdout);
    }
}

#[test]
fn an_orange_in_channel_1_is_located_in_the_pattern_file() {
    let dir = TempDir::new("orange-channel-1");
    dir.write("pattern.txt", &pattern_with_orange_in_channel_1());
    for args in [
        &["validate", "--pattern", "pattern.txt"][..],
        &["pattern", "check", "pattern.txt"],
    ] {
        let run = mason(&dir, args);
        assert_eq!(run.code, Some(1), "{args:?}: {}{}", run.stdout, run.stderr);
        assert!(
            run.stdout
                .contains("pattern.txt:1:1: error [layer-colours] Channel 1, Layer 1: "),
            "{args:?}: {}",
            run.stdout
        );
    }
}

#[test]
fn pattern_lines_are_counted_past_blank_lines() {
    let dir = TempDir::new("blank-lines");
    dir.write(
        "pattern.txt",
        &format!("\n\n{}", pattern_with_orange_in_channel_1()),
    );
    let run = mason(&dir, &["pattern", "check", "pattern.txt"]);
    assert_eq!(run.code, Some(1), "{}{}", run.stdout, run.stderr);
    assert!(
        run.stdout.contains("pattern.txt:3:1: error [layer-colours]"),
        "{}",
        run.stdout
    );
}

#[test]
fn a_bad_pattern_line_in_a_mission_is_located_in_the_mission_file() {
    let dir = TempDir::new("mission-pattern");
    let mut mission = Mission::embedded_default().unwrap();
    mission.pattern = Pattern::parse(&pattern_with_orange_in_channel_1(), "p.txt").unwrap();
    mission.save(&dir.path().join("mission.toml")).unwrap();
    let text = dir.read("mission.toml");
    let (line, column) = text
        .lines()
        .enumerate()
        .find_map(|(i, l)| l.find("\"Channel 1, Layer 1: ").map(|c| (i + 1, c + 2)))
        .unwrap();
    let run = mason(&dir, &["validate", "--mission", "mission.toml"]);
    assert_eq!(run.code, Some(1), "{}{}", run.stdout, run.stderr);
    let expected = format!("mission.toml:{line}:{column}: error [layer-colours] Channel 1, Layer 1: ");
    assert!(run.stdout.contains(&expected), "{expected}\n{}", run.stdout);
}

#[test]
fn the_embedded_mission_is_named_in_locations() {
    let dir = TempDir::new("embedded-name");
    dir.write("pattern.txt", &pattern_with_orange_in_channel_1());
    let run = mason(&dir, &["validate", "--pattern", "pattern.txt"]);
    // One orange too many for the pile, which is a field of the (embedded) mission, located at
    // the first of its rows in the embedded text.
    let line = 1 + mason_planner::mission::DEFAULT_MISSION_TOML
        .lines()
        .position(|l| l == "[[uav_pile.rows]]")
        .unwrap();
    assert!(
        run.stdout.contains(&format!(
            "<embedded mbzirc2020.toml>:{line}:1: field uav_pile.rows: error [pile-short]"
        )),
        "{}",
        run.stdout
    );
}

#[test]
fn a_short_pile_names_its_field() {
    let dir = TempDir::new("short-pile");
    let mut mission = Mission::embedded_default().unwrap();
    let red_row = mission
        .uav_pile
        .rows
        .iter_mut()
        .find(|r| r.colour == mason_planner::Colour::Red)
        .unwrap();
    red_row.count -= 2;
    mission.save(&dir.path().join("mission.toml")).unwrap();
    let run = mason(&dir, &["validate", "--mission", "mission.toml"]);
    assert_eq!(run.code, Some(1), "{}{}", run.stdout, run.stderr);
    let text = std::fs::read_to_string(dir.path().join("mission.toml")).unwrap();
    let line = 1 + text.lines().position(|l| l == "[[uav_pile.rows]]").unwrap();
    assert!(
        run.stdout.contains(&format!(
            "mission.toml:{line}:1: field uav_pile.rows: error [pile-short] the UAV pile has 22 red bricks"
        )),
        "{}",
        run.stdout
    );
    assert!(run.stdout.ends_with("1 error, 0 warnings\n"), "{}", run.stdout);
}

#[test]
fn json_output_adds_a_location_to_each_diagnostic() {
    let dir = TempDir::new("json");
    dir.write("pattern.txt", &pattern_with_orange_in_channel_1());
    let run = mason(
        &dir,
        &["validate", "--pattern", "pattern.txt", "--format", "json"],
    );
    assert_eq!(run.code, Some(1), "{}{}", run.stdout, run.stderr);
    let value: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    let diagnostics = value.as_array().unwrap();
    let colours = diagnostics.iter().find(|d| d["code"] == "layer-colours").unwrap();
    assert_eq!(colours["location"], "pattern.txt:1:1");
    assert_eq!(colours["severity"], "error");
    assert_eq!(colours["pattern_line"], 0);
    assert!(diagnostics.iter().all(|d| d["location"].is_string()));
}

#[test]
fn a_broken_mission_file_is_a_located_parse_error() {
    let dir = TempDir::new("broken-mission");
    dir.write("mission.toml", "format_version = 1\n[uav_pile]\npartitons = 3\n");
    let run = mason(&dir, &["validate", "--mission", "mission.toml"]);
    assert_eq!(run.code, Some(2), "{}{}", run.stdout, run.stderr);
    assert!(
        run.stderr.starts_with("error: mission.toml:3:1: "),
        "{}",
        run.stderr
    );
    let run = mason(&dir, &["validate", "--mission", "missing.toml"]);
    assert_eq!(run.code, Some(2));
    assert!(
        run.stderr
            .starts_with("error: missing.toml: cannot read the mission"),
        "{}",
        run.stderr
    );
}

#[test]
fn mission_default_loads_back_equal() {
    let dir = TempDir::new("mission-default");
    let run = mason(&dir, &["mission", "default"]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    assert_eq!(run.stdout, DEFAULT_MISSION_TOML);
    let back = Mission::from_toml(&run.stdout, "stdout").unwrap();
    assert_eq!(back, Mission::embedded_default().unwrap());

    let run = mason(&dir, &["mission", "default", "--out", "mission.toml"]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    assert!(run.stdout.is_empty());
    assert_eq!(dir.read("mission.toml"), DEFAULT_MISSION_TOML);
    assert_eq!(
        dir.entries(),
        ["mission.toml"],
        "no temporary file is left behind"
    );
}

#[test]
fn generated_patterns_are_deterministic_and_pass_the_check() {
    let dir = TempDir::new("generate");
    let first = mason(&dir, &["pattern", "generate", "--seed", "7"]);
    let second = mason(&dir, &["pattern", "generate", "--seed", "7"]);
    assert_eq!(first.code, Some(0), "{}", first.stderr);
    assert_eq!(first.stdout, second.stdout);
    let mission = Mission::embedded_default().unwrap();
    assert_eq!(
        first.stdout,
        Pattern::generate(7, &mission.pattern_spec()).to_text()
    );
    let other = mason(&dir, &["pattern", "generate", "--seed", "8"]);
    assert_ne!(other.stdout, first.stdout);

    let run = mason(
        &dir,
        &["pattern", "generate", "--seed", "7", "--out", "pattern.txt"],
    );
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    assert_eq!(dir.read("pattern.txt"), first.stdout);

    let run = mason(&dir, &["pattern", "check", "pattern.txt"]);
    assert_eq!(run.code, Some(0), "{}{}", run.stdout, run.stderr);
    assert_eq!(run.stdout, "pattern.txt: 18 lines, 91 bricks, valid\n");
    let run = mason(&dir, &["validate", "--pattern", "pattern.txt"]);
    assert_eq!(run.code, Some(0), "{}{}", run.stdout, run.stderr);
}

#[test]
fn pattern_check_refuses_to_call_a_pattern_valid_when_it_was_not_checked() {
    let dir = TempDir::new("unchecked");
    let mut mission = Mission::embedded_default().unwrap();
    mission.uav_pile.partitions = 0;
    mission.save(&dir.path().join("mission.toml")).unwrap();
    dir.write("pattern.txt", &default_pattern_text());
    let run = mason(
        &dir,
        &["pattern", "check", "pattern.txt", "--mission", "mission.toml"],
    );
    assert_eq!(run.code, Some(2), "{}{}", run.stdout, run.stderr);
    assert!(
        run.stderr
            .contains("stop validation before the pattern is checked"),
        "{}",
        run.stderr
    );
}

#[test]
fn run_writes_a_report_and_a_rerun_recording() {
    let dir = TempDir::new("run");
    dir.write(
        "faults.toml",
        "[[fault]]\nfault = \"comm-loss\"\nagent = \"uav1\"\nfrom_secs = 5.0\nto_secs = 15.0\n",
    );
    let r = mason(
        &dir,
        &[
            "run",
            "--time-limit",
            "40",
            "--seed",
            "7",
            "--faults",
            "faults.toml",
            "--report",
            "report.json",
            "--rrd",
            "trial.rrd",
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stdout.contains("stopped at the time limit"), "{}", r.stdout);
    assert!(r.stdout.contains("fault CommLoss"), "{}", r.stdout);
    let report: serde_json::Value = serde_json::from_str(&dir.read("report.json")).unwrap();
    assert_eq!(report["seed"], 7);
    assert_eq!(report["completed"], false);
    assert_eq!(report["max_points"], 291.0);
    assert_eq!(report["expected_uav_wall"], 46);
    assert_eq!(report["expected_ugv_wall"], 45);
    assert!(report["sim_time_secs"].as_f64().unwrap() >= 40.0);
    assert!(report["wall_time_secs"].as_f64().unwrap() > 0.0);
    assert_eq!(
        report["ledger"]["in_pile"].as_u64().unwrap()
            + report["ledger"]["gripped"].as_u64().unwrap()
            + report["ledger"]["on_deck"].as_u64().unwrap()
            + report["ledger"]["placed"].as_u64().unwrap()
            + report["ledger"]["dropped"].as_u64().unwrap(),
        91
    );
    for key in [
        "per_agent",
        "faults",
        "placement_errors",
        "min_uav_separation_m",
        "closest_approach",
    ] {
        assert!(report.get(key).is_some(), "{key} missing from {report}");
    }
    assert!(report["faults"][0]["fired_at_secs"].as_f64().is_some());
    let rrd = std::fs::read(dir.path().join("trial.rrd")).unwrap();
    assert!(rrd.starts_with(b"RRF2"), "not a rerun file");
    assert!(rrd.len() > 100_000, "{} bytes", rrd.len());
}

#[test]
fn run_refuses_a_bad_fault_file_with_its_location() {
    let dir = TempDir::new("run-bad");
    dir.write("faults.toml", "[[fault]]\nfault = \"meteor\"\nagent = \"uav1\"\n");
    let r = mason(&dir, &["run", "--time-limit", "1", "--faults", "faults.toml"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("faults.toml:2:"), "{}", r.stderr);
    let r = mason(&dir, &["run", "--time-limit=-3"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("--time-limit"), "{}", r.stderr);
}

#[test]
fn shot_writes_a_camera_image_of_the_asked_size() {
    let dir = TempDir::new("shot");
    let run = mason(
        &dir,
        &[
            "shot",
            "--at",
            "0.5",
            "--camera",
            "ugv1/front",
            "--size",
            "320x240",
            "--out",
            "down.png",
        ],
    );
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    let img = image::open(dir.path().join("down.png")).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (320, 240));
    // Not blank: the horizon shows, sky over ground.
    let first = *img.get_pixel(0, 0);
    assert!(img.pixels().any(|p| *p != first), "a uniform image");
    let overview = mason(
        &dir,
        &["shot", "--at", "0", "--view", "overview", "--out", "o.png"],
    );
    assert_eq!(overview.code, Some(0), "{}", overview.stderr);
    assert_eq!(image::open(dir.path().join("o.png")).unwrap().width(), 1280);
}

#[test]
fn shot_names_what_is_wrong_with_its_arguments() {
    let dir = TempDir::new("shot-bad");
    let run = mason(
        &dir,
        &["shot", "--at", "0", "--camera", "uav1/nose", "--out", "x.png"],
    );
    assert_eq!(run.code, Some(2));
    assert!(
        run.stderr
            .contains("uav1 has no camera \"nose\" (it has: down, side)"),
        "{}",
        run.stderr
    );
    let run = mason(&dir, &["shot", "--at", "0", "--camera", "uav1", "--out", "x.png"]);
    assert!(run.stderr.contains("expected AGENT/CAMERA"), "{}", run.stderr);
    let run = mason(
        &dir,
        &[
            "shot",
            "--at",
            "0",
            "--camera",
            "uav1/down",
            "--size",
            "big",
            "--out",
            "x.png",
        ],
    );
    assert!(run.stderr.contains("expected WIDTHxHEIGHT"), "{}", run.stderr);
    assert_eq!(dir.entries(), Vec::<String>::new(), "nothing written on an error");
}

#[test]
fn detect_prints_the_plate_of_a_golden_image_as_json() {
    let dir = TempDir::new("detect");
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/golden/uav_down_pile.png");
    let run = mason(&dir, &["detect", golden.to_str().unwrap(), "--colour", "green"]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
    assert_eq!(v["found"], true);
    let c = v["centre_px"].as_array().unwrap();
    let (x, y) = (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
    assert!((0.0..640.0).contains(&x) && (0.0..480.0).contains(&y));
    assert!(v["area_px"].as_f64().unwrap() > 500.0);
    let yaw = v["yaw_deg"].as_f64().unwrap();
    assert!(yaw > -90.0 && yaw <= 90.0);
    // Nothing on plain ground.
    image::RgbaImage::from_pixel(64, 48, image::Rgba([96, 104, 88, 255]))
        .save(dir.path().join("ground.png"))
        .unwrap();
    let none = mason(
        &dir,
        &[
            "detect",
            "ground.png",
            "--kind",
            "ugv-front",
            "--colour",
            "orange",
        ],
    );
    let v: serde_json::Value = serde_json::from_str(&none.stdout).unwrap();
    assert_eq!(v["found"], false);
    let missing = mason(&dir, &["detect", "nope.png"]);
    assert_eq!(missing.code, Some(2));
    assert!(
        missing.stderr.contains("nope.png: cannot read the image"),
        "{}",
        missing.stderr
    );
}

#[test]
fn no_gpu_adapter_is_a_clear_error_not_a_blank_image() {
    let dir = TempDir::new("no-adapter");
    let out = Command::new(env!("CARGO_BIN_EXE_mason"))
        .args(["shot", "--at", "0", "--view", "overview", "--out", "o.png"])
        .current_dir(dir.path())
        // Only Vulkan, and a Vulkan loader that finds no driver.
        .env("WGPU_BACKEND", "vulkan")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no GPU adapter"), "{stderr}");
    assert!(stderr.contains("mesa-vulkan-drivers"), "{stderr}");
    assert_eq!(dir.entries(), Vec::<String>::new());
}

#[test]
fn the_window_without_a_display_says_how_to_run_headless_in_one_line() {
    let dir = TempDir::new("no-display");
    for args in [&[][..], &["app"][..], &["edit"][..]] {
        let out = Command::new(env!("CARGO_BIN_EXE_mason"))
            .args(args)
            .current_dir(dir.path())
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .unwrap();
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert_eq!(out.status.code(), Some(2), "mason {args:?}: {stderr}");
        assert_eq!(
            stderr.lines().count(),
            1,
            "mason {args:?}: one line, no library noise: {stderr}"
        );
        assert!(stderr.contains("needs a display"), "{stderr}");
        assert!(
            stderr.contains("mason run") && stderr.contains("xvfb-run"),
            "{stderr}"
        );
        assert!(out.stdout.is_empty());
    }
    assert_eq!(dir.entries(), Vec::<String>::new());
}

/// A mission as the editor saves it: the UAV pile dragged, red bricks given the low corridor,
/// and channel 1's bottom layer reordered.
fn edited_by_the_editor(dir: &TempDir, name: &str, break_it: bool) -> mason::gui::editor::Editor {
    use mason_planner::edit::{Edit, LayerRef};
    let mut ed = mason::gui::editor::Editor::new(Mission::default(), None);
    let mut pile = ed.doc.mission().uav_pile.clone();
    pile.centre_m.y -= 2.0;
    ed.apply(Edit::UavPile(pile), true);
    ed.doc.end_gesture();
    let mut corridors = ed.doc.mission().corridors.clone();
    corridors.by_colour.insert(mason_planner::Colour::Red, 3.0);
    ed.apply(Edit::Corridors(corridors), false);
    let at = LayerRef {
        wall: mason_planner::WallKind::Uav,
        run: 1,
        layer: 1,
    };
    ed.apply(Edit::MoveBrick { at, from: 0, to: 6 }, false);
    if break_it {
        ed.apply(
            Edit::SetBrick {
                at,
                index: 0,
                colour: mason_planner::Colour::Orange,
            },
            false,
        );
    }
    assert!(ed.save_as(&dir.path().join(name)), "{:?}", ed.message);
    ed
}

#[test]
fn files_the_editor_writes_validate_as_the_editor_did() {
    let dir = TempDir::new("editor-validate");
    for (name, broken) in [("good.toml", false), ("bad.toml", true)] {
        let ed = edited_by_the_editor(&dir, name, broken);
        let r = mason(&dir, &["validate", "--mission", name, "--format", "json"]);
        assert_eq!(
            r.code,
            Some(if broken { 1 } else { 0 }),
            "{}{}",
            r.stdout,
            r.stderr
        );
        let found: Vec<serde_json::Value> = serde_json::from_str(&r.stdout).unwrap();
        let key = |v: &serde_json::Value| {
            (
                v["code"].as_str().unwrap().to_string(),
                v["field"].as_str().unwrap().to_string(),
                v["message"].as_str().unwrap().to_string(),
            )
        };
        let cli: Vec<_> = found.iter().map(key).collect();
        let editor: Vec<_> = ed
            .doc
            .diagnostics()
            .iter()
            .map(|d| key(&serde_json::to_value(d).unwrap()))
            .collect();
        assert_eq!(cli, editor, "{name}");
        assert_eq!(editor.is_empty(), !broken);
    }
}

#[test]
fn a_file_the_editor_writes_runs_as_the_editor_would_run_it() {
    let dir = TempDir::new("editor-run");
    let ed = edited_by_the_editor(&dir, "edited.toml", false);
    let r = mason(
        &dir,
        &[
            "run",
            "--mission",
            "edited.toml",
            "--time-limit",
            "150",
            "--report",
            "r.json",
        ],
    );
    assert_eq!(r.code, Some(0), "{}{}", r.stdout, r.stderr);
    let mut cli: serde_json::Value = serde_json::from_str(&dir.read("r.json")).unwrap();
    // What the editor's "Run this mission" starts: a trial on the document's mission.
    let mut trial = mason_sim::Trial::new(ed.doc.mission(), Vec::new()).unwrap();
    let report = trial.run(150.0, |_| {}).unwrap();
    // Through the same JSON text, so that both floats take the same round trip.
    let own: serde_json::Value =
        serde_json::from_str(&serde_json::to_string_pretty(&report).unwrap()).unwrap();
    let cli = cli.as_object_mut().unwrap();
    for key in ["mission", "seed", "wall_time_secs", "perception", "camera_frames"] {
        cli.remove(key);
    }
    assert_eq!(serde_json::Value::Object(cli.clone()), own);
    assert!(report.placed_uav_wall > 0, "the trial laid bricks in 150 s");
}

#[test]
fn figures_writes_every_table_from_the_trials_it_runs() {
    let dir = TempDir::new("figures");
    let run = mason(
        &dir,
        &[
            "figures",
            "--seeds",
            "1,2",
            "--sweep-seeds",
            "2",
            "--speed-seeds",
            "2",
            "--set",
            "rules.time_limit_secs=20",
            "--commit",
            "abc1234",
            "--out",
            "figures.md",
        ],
    );
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    let md = dir.read("figures.md");
    assert!(md.contains("Commit: abc1234."), "{md}");
    let rows = |heading: &str| {
        md.split(heading)
            .nth(1)
            .unwrap_or_else(|| panic!("no {heading}: {md}"))
            .split("\n## ")
            .next()
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("| ") && !l.starts_with("| seed") && !l.starts_with("| variant"))
            .count()
    };
    assert_eq!(rows("## Trials, oracle perception"), 2);
    // Two trials and their two fault rows.
    assert_eq!(rows("## Trials under the fault schedule"), 2 + 2);
    assert_eq!(rows("## Over seeds 1 to 2"), 2);
    // Three trip loads, their time table, and two paired differences.
    assert_eq!(rows("## The UGV's trip load"), 3 + 3 + 2);
    assert_eq!(rows("## UAVs on the UGV wall"), 2 + 2 + 1);
    assert!(md.contains("times as fast"), "{md}");
    assert!(md.contains("sweep's overhead over its trials"), "{md}");
}
