//! Warning before a huge run (issue 16, "Also"): `check` prints the estimate of
//! memory and wall time, and `run` warns before it starts when the estimate is
//! over 4 GB or 30 minutes.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

fn netcast() -> Command {
    Command::new(env!("CARGO_BIN_EXE_netcast"))
}

const HUGE: [&str; 4] = ["--set", "net.nodes_per_edge=1000", "--set", "duration=1000"];

#[test]
fn check_prints_the_estimate() {
    let o = netcast().args(["check", "../../scenarios/paper.toml"]).output().unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{err}");
    assert!(out.contains("estimate: 225 nodes, 324 segments, 6.01e5 steps: about 1 MB and"), "{out}");
    assert!(!err.contains("warning"), "{err}");
}

#[test]
fn check_warns_of_a_huge_run() {
    let o = netcast().args(["check", "../../scenarios/paper.toml"]).args(HUGE).output().unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{err}");
    assert!(out.contains("estimate: 1,000,125 nodes, 2,000,124 segments"), "{out}");
    assert!(err.contains("warning: a huge run (over 30 minutes): estimated 1,000,125 nodes"), "{err}");
    assert!(err.contains("days on") && err.contains("ns per segment-step"), "{err}");
}

/// `run` says so before it starts; the test stops it at the warning.
/// Runs `netcast <args>`, takes the first line of its standard error (30 s at
/// most), then stops it with SIGTERM.
fn first_line_then_stop(args: &[&str]) -> String {
    let mut child = netcast().args(args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut first = String::new();
        let _ = BufReader::new(stderr).read_line(&mut first);
        let _ = tx.send(first);
    });
    // The warning comes before the run starts, or not at all: wait 30 s at most.
    let first = rx.recv_timeout(Duration::from_secs(30)).unwrap_or_default();
    let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
    child.wait().unwrap();
    first
}

#[test]
fn run_warns_before_a_huge_run_starts() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("huge");
    let first = first_line_then_stop(&[&["run", "--out", out.to_str().unwrap()][..], &HUGE].concat());
    assert!(first.starts_with("warning: a huge run (over 30 minutes): estimated 1,000,125 nodes"), "{first:?}");
    assert!(!out.exists());
}

/// An ensemble of many small flights is warned about too: the warning looked at
/// the nominal flight alone, so 100,000 draws (some 13 h) started without one.
#[test]
fn an_ensemble_of_many_draws_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("many");
    let first = first_line_then_stop(&["run", "--ensemble", "100000", "--out", out.to_str().unwrap()]);
    assert!(first.starts_with("warning: a huge run (over 30 minutes): estimated 22,500,225 nodes"), "{first:?}");
    let first = first_line_then_stop(&["paper", "--ensemble", "100000", "--out", out.to_str().unwrap()]);
    assert!(first.starts_with("warning: a huge run (over 30 minutes)"), "{first:?}");
    assert!(!out.exists());
    // 16 draws of the reference are not.
    let o = netcast()
        .args(["paper", "--quiet", "--set", "duration=0.02", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success() && o.stderr.is_empty(), "{}", String::from_utf8_lossy(&o.stderr));
}
