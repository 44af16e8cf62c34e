//! Bad inputs: each gives one clear message naming the key (and the file's line and
//! column for file errors), a non-zero exit, and never a panic.

use assert_cmd::Command;
use std::path::Path;

fn netcast() -> Command {
    Command::cargo_bin("netcast").unwrap()
}

/// Runs `netcast <args>` and checks it fails with a message holding every `expect`.
fn fails(args: &[&str], expect: &[&str]) {
    let out = netcast().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "args {args:?}: exit {:?}, stderr: {err}", out.status);
    assert!(!err.contains("panicked") && !err.contains("RUST_BACKTRACE"), "a panic: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one message: {err}");
    for e in expect {
        assert!(err.contains(e), "args {args:?}: `{e}` not in: {err}");
    }
}

/// Writes `text` as a scenario file and checks `netcast check` refuses it.
fn bad_file(text: &str, expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, text).unwrap();
    let mut want = vec!["bad.toml:"];
    want.extend_from_slice(expect);
    fails(&["check", p.to_str().unwrap()], &want);
}

#[test]
fn missing_file() {
    fails(&["check", "/no/such/scenario.toml"], &["cannot read", "/no/such/scenario.toml"]);
    fails(&["run", "/no/such/scenario.toml"], &["cannot read"]);
    fails(&["compare", "/no/such/a.toml", "/no/such/b.toml"], &["/no/such/a.toml"]);
}

#[test]
fn not_toml() {
    bad_file("this is [not toml\n", &["bad.toml:1:"]);
    bad_file("duration = 1.0\n[net\n", &["bad.toml:2:"]);
}

#[test]
fn unknown_keys() {
    bad_file("speed = 3\n", &["1:1", "key `speed`", "unknown field"]);
    bad_file("[net]\nnodes_per_edge = 10\nfoo = 1\n", &["3:1", "key `net.foo`", "unknown field"]);
    bad_file("[threads.mesh]\nstrength = 1\n", &["2:1", "key `threads.mesh.strength`"]);
}

#[test]
fn wrong_types() {
    bad_file("duration = \"long\"\n", &["1:12", "key `duration`", "allowed (0, 10000]"]);
    bad_file("[belts]\nenabled = 1\n", &["2:11", "key `belts.enabled`"]);
    bad_file("[net]\nnodes_per_edge = -3\n", &["2:18", "key `net.nodes_per_edge`", "2..=1000"]);
    bad_file("[belts]\nlaw = \"magic\"\n", &["2:7", "key `belts.law`", "elastic-plastic"]);
}

#[test]
fn masses() {
    bad_file("[pilots]\nmass = [-1.0, 1.0, 1.0, 1.0]\n", &["2:9", "`pilots.mass.0`", "> 0"]);
    bad_file("[pilots]\nmass = [1.0, 0.0, 1.0, 1.0]\n", &["2:14", "`pilots.mass.1`"]);
    bad_file("[pilots]\nmass = [1.0, 1.0, nan, 1.0]\n", &["2:19", "`pilots.mass.2`", "NaN"]);
}

#[test]
fn launch_scatter() {
    bad_file("[dispersion]\nangle_sd = -1.0\n", &["2:12", "`dispersion.angle_sd`", "[0, 90]"]);
    bad_file("[dispersion]\nspeed_sd = nan\n", &["2:12", "`dispersion.speed_sd`", "NaN"]);
    bad_file("[dispersion]\nmass_sdd = 0.1\n", &["2:1", "key `dispersion.mass_sdd`", "unknown field"]);
}

#[test]
fn geometry() {
    bad_file("[net]\nnodes_per_edge = 1\n", &["2:18", "`net.nodes_per_edge`", "2..=1000"]);
    bad_file("[net]\nfold_factor = 1.0\n", &["2:15", "`net.fold_factor`", "(0, 1)"]);
    bad_file("[net]\nfold_factor = 1.5\n", &["2:15", "`net.fold_factor`"]);
    bad_file("[net]\ndesign_area = inf\n", &["2:15", "`net.design_area`", "inf"]);
}

#[test]
fn belts_and_brake() {
    bad_file("[belts]\nl1_fraction = 0.95\nl2_fraction = 0.9\n", &["2:15", "`belts.l1_fraction`", "belts.l2_fraction"]);
    bad_file("[brake]\narea_min = 0.7\narea_max = 0.3\n", &["2:12", "`brake.area_min`", "brake.area_max"]);
    bad_file("[brake]\nforce = -2.0\n", &["2:9", "`brake.force`"]);
    bad_file("[integrator]\ndt = -1e-5\n", &["2:6", "`integrator.dt`"]);
}

#[test]
fn set_overrides() {
    fails(&["run", "--set", "net.nope=3", "--out", "/tmp/never"], &["--set net.nope=3", "unknown key `net.nope`"]);
    fails(&["check", "../../scenarios/paper.toml", "--set", "duration"], &["--set `duration`", "key=value"]);
    fails(&["paper", "--set", "net.nodes_per_edge=abc"], &["`net.nodes_per_edge`"]);
    fails(&["run", "--set", "duration=nan"], &["--set duration=nan", "`duration`"]);
    fails(&["run", "--set", "duration=0"], &["`duration`"]);
    fails(&["run", "--set", "pilots.mass.7=1"], &["`pilots.mass.7`"]);
    assert!(!Path::new("/tmp/never").exists());
}

#[test]
fn output_paths() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "keep").unwrap();
    let f = file.to_str().unwrap();
    fails(&["run", "--set", "duration=0.01", "--out", f], &[f, "not a folder"]);
    let inside = file.join("sub");
    fails(&["run", "--set", "duration=0.01", "--out", inside.to_str().unwrap()], &["not a folder"]);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
    let d = dir.path().to_str().unwrap();
    fails(&["scenario", "--out", d], &[d, "folder"]);
    fails(&["check", d], &["cannot read", d]);
}

/// `--threads` is bounded (1 to 1024, as netcast-study and the Python module take
/// it); a count the system cannot start (here a 1 TiB stack a thread, from
/// RUST_MIN_STACK, under a 4 GB address space: the first thread cannot start, so
/// no thread that started fails afterwards) is an error naming it, not a panic.
#[test]
fn threads_are_bounded_and_a_pool_that_cannot_start_is_an_error() {
    for n in ["0", "1025", "65535"] {
        let out = netcast().args(["--threads", n, "scenario"]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--threads {n}: {err}");
        assert!(err.contains(&format!("{n} is not in 1..=1024")), "--threads {n}: {err}");
    }
    let help = netcast().arg("--help").output().unwrap();
    assert!(String::from_utf8_lossy(&help.stdout).contains("1 to 1024"));
    let out = netcast().args(["--threads", "1024", "check", "../../scenarios/paper.toml"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    if cfg!(target_os = "linux") {
        let out = std::process::Command::new("sh")
            .args(["-c", "ulimit -v 4000000 && exec \"$0\" \"$@\"", env!("CARGO_BIN_EXE_netcast")])
            .env("RUST_MIN_STACK", (1u64 << 40).to_string())
            .args(["--threads", "1000", "check", "../../scenarios/paper.toml"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(!err.contains("panicked"), "a panic: {err}");
        assert!(err.starts_with("error: --threads 1000: cannot start 1000 worker threads"), "{err}");
        assert!(err.contains("ask for fewer"), "{err}");
    }
}

/// `scenario` writes a file and flies nothing, so `--threads` (global) is refused,
/// as `sweep merge` refuses it, not read and ignored.
#[test]
fn scenario_refuses_threads_it_would_not_use() {
    fails(&["--threads", "4", "scenario"], &["--threads 4", "scenario takes no --threads"]);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.toml");
    fails(&["scenario", "--threads", "2", "--out", file.to_str().unwrap()], &["--threads 2"]);
    assert!(!file.exists(), "nothing written");
}

#[test]
fn bad_arguments_are_usage_errors() {
    let out = netcast().args(["run", "--threads", "0"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = netcast().args(["frobnicate"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// A negative number given to a numeric option is that option's value, refused by
/// its range with the option named (it was "unexpected argument '-1' found", with a
/// tip to pass it after `--`, which made it a positional argument).
#[test]
fn a_negative_number_is_refused_naming_its_option() {
    let cases: [(&[&str], &str); 8] = [
        (&["--threads", "-1", "scenario"], "'--threads <N>'"),
        (&["bench", "--sizes", "-1"], "'--sizes <SIZES>'"),
        (&["bench", "--seconds", "-1"], "'--seconds <SECONDS>'"),
        (&["bench", "--steps", "-1"], "'--steps <K>'"),
        (&["bench", "--rounds", "-1"], "'--rounds <ROUNDS>'"),
        (&["bench", "--ensemble-duration", "-1"], "'--ensemble-duration <S>'"),
        (&["sweep", "plan.toml", "--out", "o", "--limit", "-1"], "'--limit <N>'"),
        (&["optimize", "plan.toml", "--out", "o", "--limit", "-2"], "'--limit <N>'"),
    ];
    for (args, option) in cases {
        let out = netcast().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        let first = err.lines().next().unwrap_or_default();
        assert!(first.starts_with("error: invalid value '-"), "{args:?}: {err}");
        assert!(first.contains(&format!("for {option}")), "{args:?}: {err}");
    }
}

/// A step far above the stable step blows up; the message names the model's stable
/// step and the automatic step, and the step it suggests runs (issue 16, item 1).
#[test]
fn blow_up_hint_suggests_a_step_that_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("blow");
    let o = out.to_str().unwrap();
    let run = |dt: &str| {
        netcast()
            .args(["run", "--quiet", "--set", &format!("integrator.dt={dt}"), "--set", "duration=0.3", "--out", o])
            .output()
            .unwrap()
    };
    let first = run("1e-3");
    let err = String::from_utf8_lossy(&first.stderr).to_string();
    assert_eq!(first.status.code(), Some(1), "{err}");
    assert!(err.contains("stable step is 1.04"), "the stable step of the reference (1.04e-4 s): {err}");
    assert!(err.contains("automatic step"), "{err}");
    assert!(err.contains("integrator.dt = 0"), "{err}");
    let tail = err.split("try integrator.dt = ").nth(1).unwrap_or_else(|| panic!("no suggested step: {err}"));
    let suggested: f64 = tail.split(|c: char| c == ',' || c.is_whitespace()).next().unwrap().parse().unwrap();
    assert!(suggested < 1.04e-4, "the suggested step {suggested:e} is below the stable step");
    let second = run(&format!("{suggested:e}"));
    assert!(
        second.status.success(),
        "the suggested step {suggested:e} fails: {}",
        String::from_utf8_lossy(&second.stderr)
    );
    assert!(out.join("summary.json").exists() || out.is_dir());
}

/// `check` refuses what `run` refuses before its first step, not only what the
/// key table and the model refuse: a target over the folded net at launch (it
/// said "valid" for both of these), and a contact interval too long for the step.
#[test]
fn check_refuses_what_the_flight_refuses_before_it_starts() {
    bad_file(
        "[target]\nshape = \"sphere\"\nradius = 2.0\nposition = [0.0, 0.0, 0.5]\n",
        &["`target.position`", "clears the folded net", "1.5000 m inside it"],
    );
    fails(
        &[
            "check",
            "../../scenarios/capture-sphere.toml",
            "--set",
            "contact.interval=7",
            "--set",
            "integrator.dt=8.3195e-6",
        ],
        &["`contact.interval` = 7", "from 1 to 6"],
    );
}

/// `compare` names each case's folder `DIR/<case>/` by its file's name. A name
/// that is not a folder of its own there is refused before anything flies, with
/// nothing written: `...toml` (case `..`) wrote a case into the parent of `DIR`,
/// `..toml` (case `.`) into `DIR` over the comparison's figures, and
/// `report.md.toml` flew every case and then failed on `report.md`.
#[test]
fn compare_refuses_a_case_name_that_is_not_a_folder_of_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.toml");
    std::fs::write(&good, "duration = 0.05\n").unwrap();
    for (file, why) in [
        ("...toml", "begins with a dot"),
        ("..toml", "begins with a dot"),
        (".hidden.toml", "begins with a dot"),
        ("report.md.toml", "`report.md`"),
        ("replay.html.toml", "`replay.html`"),
        ("area_time.png.toml", "`area_time.png`"),
    ] {
        let bad = dir.path().join(file);
        std::fs::write(&bad, "duration = 0.05\n").unwrap();
        let out = dir.path().join("cmp");
        let before: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name()).collect();
        fails(
            &["compare", good.to_str().unwrap(), bad.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()],
            &[file, "case name", why, "rename the file"],
        );
        let after: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(before, after, "{file}: nothing written");
        std::fs::remove_file(&bad).unwrap();
    }
    // A name with a dot inside is a folder like any other.
    let dotted = dir.path().join("v1.2.toml");
    std::fs::write(&dotted, "duration = 0.05\n").unwrap();
    let out = dir.path().join("ok");
    netcast()
        .args(["compare", good.to_str().unwrap(), dotted.to_str().unwrap(), "--quiet", "--no-replay", "--out"])
        .arg(&out)
        .assert()
        .success();
    assert!(out.join("v1.2/summary.json").is_file() && out.join("good/summary.json").is_file());
}
