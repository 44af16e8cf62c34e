//! `netcast sweep`, `netcast sweep merge` and `netcast optimize` through the program:
//! a sweep killed midway (SIGKILL) finishes with the same command and loses no run;
//! three shards merge into the unsharded sweep.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const PLAN: &str = r#"
metrics = ["max_area_m2", "max_tension_n"]
[set]
duration = 0.3
"net.nodes_per_edge" = 4
[[parameter]]
key = "belts.force"
min = 2.0
max = 29.0
count = 10
"#;

fn netcast() -> Command {
    Command::new(env!("CARGO_BIN_EXE_netcast"))
}

fn stored(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("runs")).map_or(0, |d| {
        d.flatten()
            .filter(|e| {
                let n = e.file_name().to_string_lossy().to_string();
                n.starts_with('r') && n.ends_with(".json")
            })
            .count()
    })
}

#[test]
fn sweep_killed_midway_resumes_and_shards_merge() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let p = plan.to_str().unwrap();
    let whole = dir.path().join("whole");
    assert!(netcast().args(["-q", "sweep", p, "--out", whole.to_str().unwrap()]).status().unwrap().success());
    let expected = std::fs::read_to_string(whole.join("results.csv")).unwrap();
    assert_eq!(expected.lines().count(), 11);

    // Killed after a few runs, then the same command again.
    let part = dir.path().join("part");
    let args = ["--threads", "1", "sweep", p, "--out", part.to_str().unwrap()];
    let mut child = netcast().args(args).stderr(Stdio::null()).spawn().unwrap();
    let start = Instant::now();
    while stored(&part) < 2 {
        assert!(start.elapsed() < Duration::from_secs(120), "no run finished in time");
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended before it could be killed");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = stored(&part);
    assert!((2..10).contains(&kept), "{kept}");
    let out = netcast().args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains(&format!("({kept} reused, {} run now)", 10 - kept)), "{stderr}");
    assert_eq!(std::fs::read_to_string(part.join("results.csv")).unwrap(), expected);

    // Three shards, then merge.
    let shards: Vec<String> = (1..=3).map(|k| dir.path().join(format!("s{k}")).to_str().unwrap().to_string()).collect();
    for (k, d) in shards.iter().enumerate() {
        let shard = format!("{}/3", k + 1);
        assert!(netcast().args(["-q", "sweep", p, "--out", d, "--shard", &shard]).status().unwrap().success());
    }
    let merged = dir.path().join("merged");
    let mut args = vec!["sweep", "merge"];
    args.extend(shards.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap()]);
    let out = netcast().args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read_to_string(merged.join("results.csv")).unwrap(), expected);
}

#[test]
fn optimize_writes_pareto_set_and_best_scenarios() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("opt.toml");
    let text = "[set]\nduration = 0.2\n\"net.nodes_per_edge\" = 4\n\
                [[variable]]\nkey = \"belts.force\"\nmin = 2.0\nmax = 30.0\n\
                [[objective]]\nmetric = \"max_area_m2\"\nsense = \"max\"\n\
                [[objective]]\nmetric = \"max_tension_n\"\nsense = \"min\"\n\
                [optimizer]\npopulation = 4\ngenerations = 2\nseed = 1\n";
    std::fs::write(&plan, text).unwrap();
    let out = dir.path().join("opt");
    let st =
        netcast().args(["-q", "optimize", plan.to_str().unwrap(), "--out", out.to_str().unwrap()]).status().unwrap();
    assert!(st.success());
    assert!(out.join("pareto.csv").exists());
    // The best scenario is ready for `netcast check` / `netcast run`.
    let best = out.join("best_max_area_m2.toml");
    assert!(netcast().args(["-q", "check", best.to_str().unwrap()]).status().unwrap().success());
    // A bad plan is one clear error naming the key.
    std::fs::write(&plan, "[optimizer]\npopulaton = 4\n").unwrap();
    let o = netcast().args(["optimize", plan.to_str().unwrap(), "--out", out.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("populaton"));
}

/// The job-array variables `--shard auto` reads, removed from a child's environment
/// so that a test run inside a job array sees only what the test gives it.
const ARRAY_VARS: [&str; 6] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_JOB_ID",
    "JOB_COMPLETION_INDEX",
];

fn in_array(vars: &[(&str, &str)]) -> Command {
    let mut c = netcast();
    for v in ARRAY_VARS {
        c.env_remove(v);
    }
    c.envs(vars.iter().copied());
    c
}

#[test]
fn shard_auto_takes_the_slice_from_the_job_array_and_the_slices_merge() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let p = plan.to_str().unwrap();
    let whole = dir.path().join("whole");
    assert!(netcast().args(["-q", "sweep", p, "--out", whole.to_str().unwrap()]).status().unwrap().success());
    // Three slices: two as tasks of a SLURM array 1-3, the third as pod 2 of a
    // Kubernetes Indexed Job of 3 completions.
    let shards: Vec<String> = (1..=3).map(|k| dir.path().join(format!("s{k}")).to_str().unwrap().to_string()).collect();
    for k in 1..=2 {
        let id = k.to_string();
        let env = [("SLURM_ARRAY_TASK_ID", id.as_str()), ("SLURM_ARRAY_TASK_COUNT", "3")];
        let o = in_array(&env).args(["-q", "sweep", p, "--out", &shards[k - 1], "--shard", "auto"]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let o = in_array(&[("JOB_COMPLETION_INDEX", "2")])
        .args(["-q", "sweep", p, "--out", &shards[2], "--shard", "auto/3"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (k, d) in shards.iter().enumerate() {
        let info: serde_json::Value =
            serde_json::from_slice(&std::fs::read(Path::new(d).join("study.json")).unwrap()).unwrap();
        assert_eq!(info["shard"], serde_json::json!({ "number": k + 1, "count": 3 }), "{d}");
    }
    let merged = dir.path().join("merged");
    let mut args = vec!["-q", "sweep", "merge"];
    args.extend(shards.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap()]);
    assert!(netcast().args(&args).status().unwrap().success());
    assert_eq!(std::fs::read(merged.join("results.csv")).unwrap(), std::fs::read(whole.join("results.csv")).unwrap());
}

#[test]
fn shard_auto_outside_a_job_array_is_refused_naming_the_variables() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let out = dir.path().join("out");
    let args = ["sweep", plan.to_str().unwrap(), "--out", out.to_str().unwrap(), "--shard", "auto"];
    let o = in_array(&[]).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("SLURM_ARRAY_TASK_ID") && err.contains("JOB_COMPLETION_INDEX"), "{err}");
    assert!(!out.exists(), "a refused sweep wrote {}", out.display());
    // A task resubmitted alone (sbatch --array=3) must be given the count.
    let alone = [
        ("SLURM_ARRAY_TASK_ID", "3"),
        ("SLURM_ARRAY_TASK_COUNT", "1"),
        ("SLURM_ARRAY_TASK_MIN", "3"),
        ("SLURM_ARRAY_TASK_MAX", "3"),
    ];
    let o = in_array(&alone).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("--shard auto/N"), "{err}");
    // An optimisation runs on one node, and says why.
    let o = in_array(&alone)
        .args(["optimize", plan.to_str().unwrap(), "--out", out.to_str().unwrap(), "--shard", "auto"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("runs on one node") && err.contains("generation"), "{err}");
}

#[test]
fn merge_refuses_a_folder_twice_and_slices_that_overlap() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let p = plan.to_str().unwrap();
    let folder = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let sweep = |out: &str, shard: Option<&str>| {
        let mut args = vec!["-q", "sweep", p, "--out", out, "--no-figures"];
        args.extend(shard.map(|s| ["--shard", s]).into_iter().flatten());
        let o = netcast().args(&args).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let (whole, h1, h2, q1) = (folder("whole"), folder("h1"), folder("h2"), folder("q1"));
    sweep(&whole, None);
    sweep(&h1, Some("1/2"));
    sweep(&h2, Some("2/2"));
    sweep(&q1, Some("1/4"));
    let merged = folder("merged");
    let merge = |dirs: &[&str]| {
        let mut args = vec!["sweep", "merge"];
        args.extend(dirs);
        args.extend(["--out", merged.as_str()]);
        netcast().args(&args).output().unwrap()
    };
    let h1_again = format!("{}/../h1", folder("whole"));
    for (dirs, want) in [
        (vec![h1.as_str(), h1.as_str(), h2.as_str()], format!("the folder {h1} is given twice")),
        (vec![h1.as_str(), h2.as_str(), h1_again.as_str()], "is given twice".to_string()),
        (vec![q1.as_str(), h1.as_str(), h2.as_str()], format!("{q1} (shard 1/4) and {h1} (shard 1/2) overlap")),
        (vec![whole.as_str(), h2.as_str()], format!("{whole} (the whole sweep) and {h2} (shard 2/2) overlap")),
    ] {
        let o = merge(&dirs);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{dirs:?}: {e}");
        assert!(e.contains(&want), "{dirs:?}: {e}");
        assert!(!Path::new(&merged).exists(), "{dirs:?}: a refused merge wrote {merged}");
    }
    // Slices of different counts that share no run are one sweep.
    let (q2, q4) = (folder("q2"), folder("q4"));
    sweep(&q2, Some("2/4"));
    sweep(&q4, Some("4/4"));
    let o = merge(&[&h1, &q2, &q4]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(Path::new(&merged).join("results.csv")).unwrap(),
        std::fs::read(Path::new(&whole).join("results.csv")).unwrap()
    );
}

#[test]
fn merge_refuses_the_options_it_does_not_use() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let m = dir.path().join("m");
    let m = m.to_str().unwrap();
    for args in [
        vec!["sweep", "merge", d, "--out", m, "--limit", "2"],
        vec!["sweep", "merge", d, "--out", m, "--lanes", "4"],
        vec!["--threads", "2", "sweep", "merge", d, "--out", m],
    ] {
        let o = netcast().args(&args).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains("--limit") || e.contains("--lanes") || e.contains("takes no --threads"), "{args:?}: {e}");
    }
    let help = netcast().args(["sweep", "merge", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(help.contains("--no-figures") && !help.contains("--limit") && !help.contains("--lanes"), "{help}");
}

#[test]
fn more_slices_than_runs_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let out = dir.path().join("s");
    let o = netcast()
        .args(["sweep", plan.to_str().unwrap(), "--out", out.to_str().unwrap(), "--shard", "11/12"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("this plan has 10 runs, so at most 10 slices"), "{e}");
    assert!(!out.exists());
}
