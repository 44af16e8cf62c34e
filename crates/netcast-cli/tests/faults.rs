//! Faults through the program (issue 16): two runs into one folder at once, stale
//! staging folders, signals, and write failures. Each ends with a clear message,
//! a non-zero exit and no half result.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn netcast() -> Command {
    Command::new(env!("CARGO_BIN_EXE_netcast"))
}

/// The entries of `dir` whose name starts with a dot (locks, staging folders).
fn hidden(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    v.sort();
    v
}

/// Waits until `path` exists (or the child ends, or 60 s pass).
fn wait_for(path: &Path, child: &mut Child) {
    let start = Instant::now();
    while !path.exists() {
        assert!(child.try_wait().unwrap().is_none(), "the command ended before {} appeared", path.display());
        assert!(start.elapsed() < Duration::from_secs(60), "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn run_args(out: &Path, duration: &str) -> Vec<String> {
    ["run", "--quiet", "--set", &format!("duration={duration}"), "--out", out.to_str().unwrap()]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// Two runs into the same folder at once: the second refuses, naming the folder,
/// and the first ends whole.
#[test]
fn a_second_run_into_a_busy_folder_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let out: PathBuf = dir.path().join("busy");
    let mut first = netcast().args(run_args(&out, "2")).stderr(Stdio::piped()).spawn().unwrap();
    wait_for(&dir.path().join(".busy.lock"), &mut first);
    let second = netcast().args(run_args(&out, "0.05")).output().unwrap();
    let err = stderr(&second);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert!(err.contains(&out.display().to_string()) && err.contains("another netcast run"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let first = first.wait_with_output().unwrap();
    assert!(first.status.success(), "{}", stderr(&first));
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"duration\": 2.0"), "the first run's result, whole");
    assert!(hidden(dir.path()).is_empty(), "left: {:?}", hidden(dir.path()));
}

/// A staging folder of a process that is gone (SIGKILL) is removed by the next run
/// into the same parent; one of a live process stays.
#[test]
fn a_later_run_removes_stale_staging_folders() {
    let dir = tempfile::tempdir().unwrap();
    let mut killed = netcast().args(run_args(&dir.path().join("a"), "5")).spawn().unwrap();
    let partial = dir.path().join(format!(".a.partial-{}", killed.id()));
    wait_for(&partial, &mut killed);
    killed.kill().unwrap(); // SIGKILL: no chance to clean up
    killed.wait().unwrap();
    assert!(partial.exists(), "SIGKILL leaves the staging folder");
    let live = dir.path().join(format!(".c.partial-{}", std::process::id()));
    std::fs::create_dir(&live).unwrap();
    let o = netcast().args(run_args(&dir.path().join("b"), "0.05")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!partial.exists(), "the stale staging folder is removed");
    assert!(!dir.path().join(".a.lock").exists(), "and its lock");
    assert!(live.exists(), "the folder of a live process stays");
}
