//! The `netcast-study` program takes the arguments of `netcast sweep`, `netcast
//! sweep merge` and `netcast optimize`, and refuses what `netcast` refuses.

use std::path::Path;
use std::process::{Command, Output};

const PLAN: &str = "name = \"t\"\nmetrics = [\"max_area_m2\"]\n[set]\nduration = 0.2\n\"net.nodes_per_edge\" = 4\n\
                    [[parameter]]\nkey = \"belts.force\"\nvalues = [2.0, 5.0, 9.0, 14.0]\n";

fn study(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_netcast-study")).args(args).output().unwrap()
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn takes_the_options_of_netcast() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let whole = dir.path().join("whole");
    // --lanes, -q and --threads before the command, --opt=value.
    let o = study(&["-q", "--threads", "1", "sweep", s(&plan), &format!("--out={}", s(&whole)), "--lanes", "4"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    // --help of a command.
    for args in [&["sweep", "--help"][..], &["sweep", "merge", "--help"], &["optimize", "-h"]] {
        let o = study(args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", err(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains("--lanes"), "{args:?}");
    }
    // Slices, merged.
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for (k, d) in [("1/2", &a), ("2/2", &b)] {
        let o = study(&["sweep", s(&plan), "--out", s(d), "--shard", k, "--no-figures", "-q"]);
        assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    }
    let merged = dir.path().join("merged");
    let o = study(&["-q", "sweep", "merge", s(&a), s(&b), "--out", s(&merged)]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    assert_eq!(std::fs::read(merged.join("results.csv")).unwrap(), std::fs::read(whole.join("results.csv")).unwrap());
}

#[test]
fn refuses_what_netcast_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let out = dir.path().join("out");
    let p = s(&plan);
    let o = s(&out);
    for (args, want) in [
        (vec!["--threads", "0", "sweep", p, "--out", o], "0 is not in 1..=65535"),
        (vec!["sweep", p, "--out", o, "--threads", "99999"], "99999 is not in 1..=65535"),
        (vec!["sweep", p, "--out", o, "--out", o], "'--out' cannot be used multiple times"),
        (vec!["sweep", p, "--out", o, "--shard", "1/2", "--shard", "2/2"], "'--shard' cannot be used multiple times"),
        (vec!["-q", "sweep", p, "--out", o, "--quiet"], "'--quiet' cannot be used multiple times"),
        (vec!["sweep", p, "--out", o, "--lanes", "3"], "--lanes"),
        (vec!["sweep", "merge", o, "--out", o, "--limit", "2"], "sweep merge takes no --limit"),
        (vec!["sweep", "merge", o, "--out", o, "--threads", "2"], "sweep merge takes no --threads"),
        (vec!["sweep", "merge", o, "--out", o, "--lanes", "4"], "sweep merge takes no --lanes"),
    ] {
        let r = study(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", err(&r));
        assert!(err(&r).contains(want), "{args:?}: {}", err(&r));
        assert!(!out.exists(), "{args:?} wrote {o}");
    }
    // An error of the plan is exit code 1, as in netcast.
    std::fs::write(&plan, "metrics = []\n").unwrap();
    let r = study(&["sweep", p, "--out", o]);
    assert_eq!(r.status.code(), Some(1), "{}", err(&r));
    assert!(err(&r).contains("`metrics` is empty"), "{}", err(&r));
}
