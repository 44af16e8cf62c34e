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
        (vec!["--threads", "0", "sweep", p, "--out", o], "0 is not in 1..=1024"),
        (vec!["sweep", p, "--out", o, "--threads", "1025"], "1025 is not in 1..=1024"),
        (vec!["sweep", p, "--out", o, "--threads", "65535"], "65535 is not in 1..=1024"),
        (vec!["sweep", p, "--out", o, "--threads", "99999"], "99999 is not in 1..=1024"),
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

/// The bound of `--threads` is the one constant, said in the usage; a count the
/// system cannot start (here under a 400 MB address space: 2 MiB of stack a
/// thread) is an error naming it, not a panic.
#[test]
fn threads_are_bounded_and_a_pool_that_cannot_start_is_an_error() {
    assert_eq!(netcast_study::cli::MAX_THREADS, 1024);
    assert!(netcast_study::cli::USAGE.contains("--threads N        runs in parallel, 1 to 1024 "));
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let out = dir.path().join("out");
    let o = study(&["-q", "--threads", "1024", "sweep", s(&plan), "--out", s(&out), "--no-figures"]);
    assert_eq!(o.status.code(), Some(0), "{}", err(&o));
    if cfg!(target_os = "linux") {
        // Each worker asks for a 1 TiB stack (std reads RUST_MIN_STACK) under a
        // 4 GB address space, so the first thread cannot start. (A limit of 400 MB
        // with the default stacks stopped the pool some 190 threads in, and 2 of
        // 30 times a thread that had started then failed its own small
        // allocations, and the process aborted, exit 134.)
        let out = dir.path().join("limited");
        let r = Command::new("sh")
            .args(["-c", "ulimit -v 4000000 && exec \"$0\" \"$@\"", env!("CARGO_BIN_EXE_netcast-study")])
            .env("RUST_MIN_STACK", (1u64 << 40).to_string())
            .args(["-q", "--threads", "1000", "sweep", s(&plan), "--out", s(&out)])
            .output()
            .unwrap();
        let e = err(&r);
        assert_eq!(r.status.code(), Some(1), "{e}");
        assert!(e.contains("cannot start 1000 worker threads (--threads)") && e.contains("ask for fewer"), "{e}");
        assert!(!e.contains("panicked"), "{e}");
        assert!(!out.exists(), "a study that could not start its threads made {}", out.display());
    }
}

/// Counts in messages agree with their nouns: a one-run sweep said "1 runs".
#[test]
fn messages_count_one_run_in_the_singular() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, PLAN.replace("[2.0, 5.0, 9.0, 14.0]", "[2.0]")).unwrap();
    let out = dir.path().join("one");
    let o = study(&["sweep", s(&plan), "--out", s(&out), "--no-figures"]);
    let e = err(&o);
    assert_eq!(o.status.code(), Some(0), "{e}");
    assert!(e.contains(": 1 run into "), "{e}");
    assert!(e.contains("sweep complete: 1 of 1 run done (0 reused, 1 run now)"), "{e}");
    let o = study(&["sweep", s(&plan), "--out", s(&dir.path().join("two")), "--shard", "2/2", "-q"]);
    let e = err(&o);
    assert!(e.contains("this plan has 1 run, so at most 1 slice (--shard K/N with N <= 1)"), "{e}");
    let merged = dir.path().join("merged");
    let o = study(&["sweep", "merge", s(&out), "--out", s(&merged)]);
    let e = err(&o);
    assert_eq!(o.status.code(), Some(0), "{e}");
    assert!(e.contains("merged 1 folder: 1 run: 1 ok"), "{e}");
}
