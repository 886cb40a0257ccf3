//! `mason sweep`: variants compared over seeds, resumed without rerunning, sliced as Slurm and
//! Kubernetes array jobs slice it (the slices together, in one directory or merged from several,
//! give the unsliced summary), and bad input refused before anything runs or is overwritten.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A scratch directory removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("mason-sweep-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A short sweep: two trip loads over three seeds, a minute of sim time each.
const SWEEP: [&str; 7] = [
    "sweep",
    "--seeds",
    "1..3",
    "--set",
    "planner.ugv_trip_load=2,3",
    "--time-limit",
    "60",
];

fn sweep(out: &Path, extra: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mason"));
    cmd.args(SWEEP).arg("--out").arg(out).args(extra);
    for name in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "JOB_COMPLETION_INDEX",
    ] {
        cmd.env_remove(name);
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn trial_files(dir: &Path) -> Vec<(String, String)> {
    let mut files: Vec<(String, String)> = std::fs::read_dir(dir.join("trials"))
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    files.sort();
    files
}

#[test]
fn a_sweep_compares_variants_over_the_same_seeds_and_resumes() {
    let scratch = Scratch::new("resume");
    let dir = scratch.join("s");
    let out = sweep(&dir, &["--jobs", "2"], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let s = summary(&dir);
    let variants = s["variants"].as_array().unwrap();
    assert_eq!(variants.len(), 2);
    assert_eq!(variants[0]["variant"], "planner.ugv_trip_load=2");
    assert_eq!(variants[1]["variant"], "planner.ugv_trip_load=3");
    for v in variants {
        assert_eq!(v["trials"], 3);
        assert_eq!(v["failed"], 0);
        assert_eq!(v["points"]["n"], 3);
        assert!(v["points"]["se"].is_number(), "three seeds give a standard error");
    }
    let paired = s["paired"].as_array().unwrap();
    assert_eq!(paired.len(), 1);
    assert_eq!(
        paired[0]["points"]["n"], 3,
        "paired over the three seeds both ran"
    );
    assert_eq!(trial_files(&dir).len(), 6);
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(
        md.contains("| planner.ugv_trip_load=3 | planner.ugv_trip_load=2 |"),
        "{md}"
    );
    let csv = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "a header and a row per variant: {csv}");
    for plot in ["points.png", "completion.png"] {
        assert!(
            md.contains(&format!("]({plot})")),
            "summary.md links {plot}: {md}"
        );
        let image = image::open(dir.join(plot)).unwrap_or_else(|e| panic!("{plot}: {e}"));
        assert_eq!(image.width(), 960);
        assert!(image.height() > 200, "{plot}: a row per variant");
        let pixels = image.to_rgb8();
        let drawn = pixels.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        assert!(
            drawn > 5_000,
            "{plot} has axes, text and dots drawn ({drawn} pixels)"
        );
    }

    // Any trial replays with `mason run` from the variant's mission the sweep kept.
    let replay = scratch.join("replay.json");
    let out = Command::new(env!("CARGO_BIN_EXE_mason"))
        .args(["run", "--seed", "2", "--time-limit", "60", "--mission"])
        .arg(dir.join("variants/v1.toml"))
        .arg("--faults")
        .arg(dir.join("variants/faults.toml"))
        .arg("--report")
        .arg(&replay)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(outcome_of(&replay), outcome_of(&dir.join("trials/v1-seed2.json")));
    assert!(md.contains("- v1: planner.ugv_trip_load=3"), "{md}");

    let before = trial_files(&dir);
    let again = sweep(&dir, &[], &[]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(stderr(&again).contains("0 to run"), "{}", stderr(&again));
    assert_eq!(trial_files(&dir), before, "a resumed sweep rewrites no report");
    assert_eq!(summary(&dir), s);
}

#[test]
fn slices_run_as_slurm_and_kubernetes_set_them_and_give_the_unsliced_summary() {
    let scratch = Scratch::new("shards");
    let whole = scratch.join("whole");
    assert!(sweep(&whole, &["--jobs", "1"], &[]).status.success());

    let slurm = scratch.join("slurm");
    for id in ["1", "2", "3"] {
        let env = [
            ("SLURM_ARRAY_TASK_ID", id),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ];
        let out = sweep(&slurm, &["--jobs", "1"], &env);
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(
            stderr(&out).contains(&format!("shard {id}/3: 2")),
            "{}",
            stderr(&out)
        );
    }
    // An indexed job's pods start together and share the directory.
    let k8s = scratch.join("k8s");
    let pods: Vec<_> = ["0", "1"]
        .into_iter()
        .map(|index| {
            let k8s = k8s.clone();
            std::thread::spawn(move || sweep(&k8s, &["--shards", "2"], &[("JOB_COMPLETION_INDEX", index)]))
        })
        .collect();
    for pod in pods {
        let out = pod.join().unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
    }
    // Each pod sums up after its own last report, so the summary written last covers them all.
    assert_eq!(summary(&slurm), summary(&whole));
    assert_eq!(summary(&k8s), summary(&whole));

    // Slices in directories of their own, merged.
    let first = scratch.join("first");
    assert!(sweep(&first, &["--shard", "1/2"], &[]).status.success());
    let md = std::fs::read_to_string(first.join("summary.md")).unwrap();
    assert!(md.contains("3 trials have no report yet"), "{md}");
    let second = scratch.join("second");
    assert!(sweep(&second, &["--shard", "2/2"], &[]).status.success());
    let merge = |dirs: &[&Path], out: &Path| {
        Command::new(env!("CARGO_BIN_EXE_mason"))
            .arg("sweep")
            .arg("merge")
            .args(dirs)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap()
    };
    let merged = scratch.join("merged");
    let out = merge(&[&first, &second], &merged);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(summary(&merged), summary(&whole));
    for plot in ["points.png", "completion.png"] {
        assert_eq!(
            std::fs::read(merged.join(plot)).unwrap(),
            std::fs::read(whole.join(plot)).unwrap(),
            "the merged {plot} is the unsliced one"
        );
    }

    let partial = scratch.join("partial");
    let out = merge(&[&first], &partial);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("3 trials missing"), "{}", stderr(&out));

    let other = scratch.join("other");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mason"));
    cmd.args(["sweep", "--seeds", "1", "--time-limit", "30", "--out"])
        .arg(&other);
    assert!(cmd.output().unwrap().status.success());
    let refused = scratch.join("refused");
    let out = merge(&[&first, &other], &refused);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("not slices of one sweep"),
        "{}",
        stderr(&out)
    );
    assert!(!refused.exists());
}

#[test]
fn bad_sweep_input_is_refused_before_anything_runs_or_is_overwritten() {
    let scratch = Scratch::new("bad");
    let dir = scratch.join("s");
    let refused = |args: &[&str], env: &[(&str, &str)], says: &str| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_mason"));
        cmd.arg("sweep").args(args).arg("--out").arg(&dir);
        for (k, v) in env {
            cmd.env(k, v);
        }
        let out = cmd.output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(says), "{args:?}: {}", stderr(&out));
    };
    refused(&["--seeds", "5..1"], &[], "runs backwards");
    refused(&["--seeds", ""], &[], "--seeds");
    refused(&["--seeds", "1..x"], &[], "is not a seed");
    refused(&["--seeds", "1", "--jobs", "0"], &[], "--jobs 0");
    refused(&["--seeds", "1", "--shard", "3/2"], &[], "1 <= I <= N");
    refused(
        &["--seeds", "1", "--set", "planner.ugv_trip_lod=2"],
        &[],
        "ugv_trip_lod",
    );
    refused(
        &["--seeds", "1", "--set", "planner.ugv_trip_load=two"],
        &[],
        "ugv_trip_load",
    );
    refused(&["--seeds", "1"], &[("JOB_COMPLETION_INDEX", "0")], "--shards N");
    refused(
        &["--seeds", "1"],
        &[("SLURM_ARRAY_TASK_ID", "7"), ("SLURM_ARRAY_TASK_COUNT", "2")],
        "outside the array",
    );
    assert!(!dir.exists(), "nothing was written for refused input");

    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    refused(&["--seeds", "1"], &[], "holds no sweep");
    assert_eq!(std::fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine");
    std::fs::remove_file(dir.join("notes.txt")).unwrap();

    assert!(sweep(&dir, &[], &[]).status.success());
    let held = std::fs::read_to_string(dir.join("sweep.json")).unwrap();
    refused(
        &[
            "--seeds",
            "1",
            "--set",
            "planner.ugv_trip_load=4",
            "--time-limit",
            "60",
        ],
        &[],
        "holds another sweep",
    );
    assert_eq!(std::fs::read_to_string(dir.join("sweep.json")).unwrap(), held);
}

/// A report with what only a single run or a sweep writes taken out: the trial's outcome.
fn outcome_of(path: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let map = v.as_object_mut().unwrap();
    for key in [
        "wall_time_secs",
        "mission",
        "seed",
        "perception",
        "camera_frames",
        "variant",
        "label",
    ] {
        map.remove(key);
    }
    v
}

#[test]
fn a_rendered_sweep_runs_each_trial_as_mason_run_renders_it() {
    let scratch = Scratch::new("rendered");
    let dir = scratch.join("s");
    // Two minutes of sim time: the UAVs' first picks and places are seen through the cameras.
    let limit = ["--time-limit", "120"];
    let out = Command::new(env!("CARGO_BIN_EXE_mason"))
        .args(["sweep", "--seeds", "1", "--perception", "rendered", "--out"])
        .arg(&dir)
        .args(limit)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(manifest["perception"], "rendered");

    let run = |perception: &str| {
        let report = scratch.join(&format!("{perception}.json"));
        let out = Command::new(env!("CARGO_BIN_EXE_mason"))
            .args(["run", "--seed", "1", "--perception", perception, "--report"])
            .arg(&report)
            .args(limit)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        outcome_of(&report)
    };
    let swept = outcome_of(&dir.join("trials/v0-seed1.json"));
    assert_eq!(swept, run("rendered"));
    assert_ne!(
        swept,
        run("oracle"),
        "the sweep's trial saw through the cameras, not the oracle"
    );

    // The same parameters with the oracle are another sweep: the directory refuses them.
    let out = Command::new(env!("CARGO_BIN_EXE_mason"))
        .args(["sweep", "--seeds", "1", "--out"])
        .arg(&dir)
        .args(limit)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("holds another sweep"), "{}", stderr(&out));
}

/// A rerun with another build of mason (another commit, or uncommitted changes) would sum up the
/// old build's reports with the new one's as if one build had run them all: the directory
/// records the build that ran it and refuses another, for a run and for a merge.
#[test]
fn a_sweep_directory_of_another_build_is_refused_and_left_as_it_is() {
    let scratch = Scratch::new("build");
    let run = |dir: &Path| {
        Command::new(env!("CARGO_BIN_EXE_mason"))
            .args([
                "sweep",
                "--seeds",
                "1",
                "--time-limit",
                "5",
                "--jobs",
                "1",
                "--out",
            ])
            .arg(dir)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("JOB_COMPLETION_INDEX")
            .output()
            .unwrap()
    };
    let dir = scratch.join("s");
    assert!(run(&dir).status.success());
    let manifest = dir.join("sweep.json");
    let held: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&manifest).unwrap()).unwrap();
    let build = held["build"].as_str().unwrap().to_string();
    assert_eq!(build.len(), 16, "the build is recorded: {held}");
    // This build resumes its own directory.
    assert!(run(&dir).status.success());
    // As if another build had run it.
    let other = std::fs::read_to_string(&manifest)
        .unwrap()
        .replace(&build, "0123456789abcdef");
    std::fs::write(&manifest, &other).unwrap();
    let trials = trial_files(&dir);
    let out = run(&dir);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("another build of mason"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read_to_string(&manifest).unwrap(), other);
    assert_eq!(trial_files(&dir), trials);
    // Slices run by two builds are not merged.
    let second = scratch.join("t");
    assert!(run(&second).status.success());
    let merged = Command::new(env!("CARGO_BIN_EXE_mason"))
        .args(["sweep", "merge"])
        .arg(&dir)
        .arg(&second)
        .arg("--out")
        .arg(scratch.join("merged"))
        .output()
        .unwrap();
    assert!(!merged.status.success());
    assert!(
        stderr(&merged).contains("slices of one sweep run one build"),
        "{}",
        stderr(&merged)
    );
}
