//! Through the program: a sweep killed midway (SIGKILL) and started again with the
//! same command loses no run and ends with the results of an uninterrupted sweep;
//! three shards run as separate processes merge into the unsharded sweep.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const PLAN: &str = r#"
name = "kill and resume"
metrics = ["max_area_m2", "max_tension_n", "energy.closure_rel"]
[set]
duration = 0.3
"net.nodes_per_edge" = 4
[[parameter]]
key = "belts.force"
min = 2.0
max = 32.0
count = 16
"#;

fn program() -> Command {
    Command::new(env!("CARGO_BIN_EXE_netcast-study"))
}

fn records(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("runs"))
        .map(|d| {
            d.flatten()
                .filter(|e| {
                    let n = e.file_name().to_string_lossy().to_string();
                    n.starts_with('r') && n.ends_with(".json")
                })
                .count()
        })
        .unwrap_or(0)
}

#[test]
fn killed_sweep_resumes_with_the_same_command() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let full = dir.path().join("full");
    let st = program().args(["sweep", plan.to_str().unwrap(), "--out", full.to_str().unwrap(), "-q"]).status().unwrap();
    assert!(st.success());

    let part = dir.path().join("part");
    let args = ["sweep", plan.to_str().unwrap(), "--out", part.to_str().unwrap(), "--threads", "1"];
    let mut child = program().args(args).stderr(Stdio::null()).spawn().unwrap();
    let start = Instant::now();
    while records(&part) < 3 {
        assert!(start.elapsed() < Duration::from_secs(120), "no run finished in time");
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended before it could be killed");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    let kept = records(&part);
    assert!((3..16).contains(&kept), "{kept} runs stored when killed");
    assert!(!part.join("results.csv").exists(), "killed before the end");

    let out = program().args(args).output().unwrap(); // the same command
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains(&format!("({kept} reused, {} run now)", 16 - kept)), "{stderr}");
    let a = std::fs::read_to_string(part.join("results.csv")).unwrap();
    let b = std::fs::read_to_string(full.join("results.csv")).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.lines().count(), 17);
}

/// Records are not synced to the disk (a stop would wait for the disk), so a crash
/// of the machine may leave one empty or cut short: the same command runs those
/// again and ends with the results of an uninterrupted sweep.
#[test]
fn records_a_crash_left_empty_or_cut_short_are_run_again() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let out = dir.path().join("out");
    let args = ["sweep", plan.to_str().unwrap(), "--out", out.to_str().unwrap(), "--no-figures"];
    assert!(program().args(args).arg("-q").status().unwrap().success());
    let whole = std::fs::read_to_string(out.join("results.csv")).unwrap();
    std::fs::remove_file(out.join("results.csv")).unwrap();
    let runs = out.join("runs");
    std::fs::write(runs.join("r000003.json"), b"").unwrap();
    let seven = runs.join("r000007.json");
    let text = std::fs::read(&seven).unwrap();
    std::fs::write(&seven, &text[..text.len() / 2]).unwrap();
    let again = program().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{stderr}");
    assert!(stderr.contains("(14 reused, 2 run now)"), "{stderr}");
    assert_eq!(std::fs::read_to_string(out.join("results.csv")).unwrap(), whole);
    // Whole again: the same record but its wall time (its last line).
    let again = std::fs::read_to_string(&seven).unwrap();
    let before = String::from_utf8(text).unwrap();
    let head = |t: &str| t.lines().filter(|l| !l.contains("\"wall_s\"")).collect::<Vec<_>>().join("\n");
    assert_eq!(head(&again), head(&before));
}

#[test]
fn shards_as_processes_merge_into_the_whole_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN.replace("count = 16", "count = 7")).unwrap();
    let p = plan.to_str().unwrap();
    let whole = dir.path().join("whole");
    assert!(program().args(["sweep", p, "--out", whole.to_str().unwrap(), "-q"]).status().unwrap().success());
    let shards: Vec<_> = (1..=3).map(|k| dir.path().join(format!("s{k}"))).collect();
    let children: Vec<_> = shards
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let shard = format!("{}/3", k + 1);
            program()
                .args(["sweep", p, "--out", d.to_str().unwrap(), "--shard", &shard, "--threads", "1", "-q"])
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    let merged = dir.path().join("merged");
    let mut args = vec!["sweep".to_string(), "merge".into()];
    args.extend(shards.iter().map(|d| d.to_str().unwrap().to_string()));
    args.extend(["--out".into(), merged.to_str().unwrap().into()]);
    let out = program().args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        std::fs::read_to_string(merged.join("results.csv")).unwrap(),
        std::fs::read_to_string(whole.join("results.csv")).unwrap()
    );
    // Bad arguments are refused with the usage.
    let out = program().args(["sweep", p, "--out", "x", "--shard", "4/3"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--shard `4/3`"));
}
