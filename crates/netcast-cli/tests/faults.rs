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

/// Starts netcast with `args` and `--out out`, and returns once it is flying (its
/// staging folder, also returned, exists and 300 ms have passed).
fn spawn_flying(args: &[&str], out: &Path) -> (Child, PathBuf) {
    let mut child = netcast()
        .args(args)
        .args(["--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let name = out.file_name().unwrap().to_string_lossy();
    let partial = out.with_file_name(format!(".{name}.partial-{}", child.id()));
    wait_for(&partial, &mut child);
    std::thread::sleep(Duration::from_millis(300)); // flying by now
    (child, partial)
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

/// Sends `signal` (a `kill` name) to the child, and returns its output and how long
/// it took to end.
fn signal_and_wait(child: Child, signal: &str) -> (Output, Duration) {
    let st = Command::new("kill").args([&format!("-{signal}"), &child.id().to_string()]).status().unwrap();
    assert!(st.success());
    let sent = Instant::now();
    let out = child.wait_with_output().unwrap();
    (out, sent.elapsed())
}

/// `run`, `run --ensemble`, `compare` and `paper` stopped by SIGTERM or SIGINT while flying: they end
/// within a second with 143 or 130, remove their staging folder and lock, leave an
/// earlier result untouched, and say so in one line.
#[test]
fn signals_stop_run_compare_and_paper_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let scen = dir.path().join("long.toml");
    std::fs::write(&scen, "duration = 20.0\n").unwrap();
    let s = scen.to_str().unwrap();
    let cases: [(&str, Vec<&str>, &str, i32); 5] = [
        ("run", vec!["run", "--set", "duration=20"], "TERM", 143),
        ("run", vec!["run", "--set", "duration=20"], "INT", 130),
        // An ensemble's report named its metrics by a tiny flight that the stop
        // stopped too: it panicked, exit 101.
        ("ensemble", vec!["run", "--ensemble", "4", "--set", "duration=20"], "INT", 130),
        ("compare", vec!["compare", s, s], "TERM", 143),
        ("paper", vec!["paper", "--set", "duration=20"], "INT", 130),
    ];
    for (name, args, signal, code) in cases {
        let out = dir.path().join(name);
        // An earlier result that the interrupted run must not touch.
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("earlier.txt"), "kept").unwrap();
        let (child, partial) = spawn_flying(&args, &out);
        let (o, took) = signal_and_wait(child, signal);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{name} SIG{signal}: {err}");
        assert!(took < Duration::from_secs(1), "{name} took {took:?} to stop");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        assert!(err.contains(&format!("interrupted by SIG{signal}: nothing written")), "{err}");
        assert!(err.contains(&out.display().to_string()), "{err}");
        assert!(!partial.exists() && hidden(dir.path()).is_empty(), "left: {:?}", hidden(dir.path()));
        assert_eq!(std::fs::read_to_string(out.join("earlier.txt")).unwrap(), "kept");
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1, "the earlier result only");
    }
}

/// One signal sent twice at once (GNU `timeout` signals the process and then its
/// process group): the second ended the program at once, leaving the staging
/// folder and the lock, in 6 to 11 of 20 tries. The same signal within `ECHO` of
/// the first is the same request, so every try cleans up.
#[test]
fn a_signal_sent_twice_at_once_still_cleans_up() {
    assert_eq!(netcast_io::interrupt::ECHO, Duration::from_millis(100));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("twice");
    for _ in 0..10 {
        let (child, _) = spawn_flying(&["run", "--set", "duration=20"], &out);
        let pid = child.id();
        assert!(Command::new("sh")
            .args(["-c", &format!("kill -TERM {pid}; kill -TERM {pid}")])
            .status()
            .unwrap()
            .success());
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(143), "{err}");
        assert!(err.contains("interrupted by SIGTERM: nothing written"), "{err}");
        assert!(hidden(dir.path()).is_empty(), "left: {:?}", hidden(dir.path()));
        assert!(!out.exists(), "nothing written");
    }
}

/// `bench` stopped by SIGINT while it steps a net size: it went on to the end of
/// its 20 s and exited 0 (the measurements step outside the run loop that polls
/// the stop); it now ends within a second with 130 and the one line.
#[test]
fn a_signal_stops_bench_while_it_steps_a_size() {
    let child = netcast()
        .args(["bench", "--sizes", "10", "--seconds", "20", "--no-paper", "--ensemble-flights", "0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800)); // stepping the 10 x 10 net by now
    let (o, took) = signal_and_wait(child, "INT");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(took < Duration::from_secs(1), "bench took {took:?} to stop");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.contains("interrupted by SIGINT"), "{err}");
}

const SWEEP: &str = r#"
name = "signals"
metrics = ["max_area_m2"]
[set]
duration = 0.3
"net.nodes_per_edge" = 4
[[parameter]]
key = "belts.force"
min = 2.0
max = 32.0
count = 200
"#;

fn stored_runs(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("runs")).map_or(0, |d| {
        d.flatten()
            .filter(|e| {
                let n = e.file_name().to_string_lossy().to_string();
                n.starts_with('r') && n.ends_with(".json")
            })
            .count()
    })
}

/// A long optimisation (8 x 50 runs of 1 s) to stop or to collide with.
const OPTIMIZE: &str = "name = \"opt\"\nmetrics = [\"max_area_m2\"]\n[set]\nduration = 1.0\n\
    [[variable]]\nkey = \"belts.force\"\nmin = 2.0\nmax = 40.0\n\
    [[objective]]\nmetric = \"max_area_m2\"\nsense = \"max\"\n\
    [optimizer]\npopulation = 8\ngenerations = 50\n";

/// `sweep` and `optimize` stopped by a signal: within a second, exit 130 or 143, one
/// line naming how many runs are kept and that the same command resumes; the
/// stored runs stay and the same command goes on from them.
#[test]
fn signals_stop_studies_keeping_finished_runs() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, SWEEP).unwrap();
    let opt = dir.path().join("opt.toml");
    std::fs::write(&opt, OPTIMIZE).unwrap();
    for (cmd, file, signal, code) in [("sweep", &plan, "INT", 130), ("optimize", &opt, "TERM", 143)] {
        let out = dir.path().join(cmd);
        let args = [cmd, file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1", "--no-figures"];
        let mut child = netcast().args(args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
        let start = Instant::now();
        while stored_runs(&out) < 2 {
            assert!(start.elapsed() < Duration::from_secs(120), "{cmd}: no run finished in time");
            assert!(child.try_wait().unwrap().is_none(), "{cmd} ended before it could be stopped");
            std::thread::sleep(Duration::from_millis(5));
        }
        let (o, took) = signal_and_wait(child, signal);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(code), "{cmd}: {err}");
        assert!(took < Duration::from_secs(1), "{cmd} took {took:?} to stop");
        let last = err.trim().lines().last().unwrap_or_default().to_string();
        assert!(last.starts_with(&format!("interrupted by SIG{signal}: ")), "{err}");
        assert!(last.contains("the same command resumes"), "{last}");
        let kept = stored_runs(&out);
        assert!(last.contains(&format!("{kept} of ")), "{last} (stored {kept})");
        assert!(!out.join("results.csv").exists(), "stopped before the end");
        if cmd == "sweep" {
            let again = netcast().args(args).output().unwrap();
            let e = stderr(&again);
            assert!(again.status.success(), "{e}");
            assert!(e.contains(&format!("({kept} reused, {} run now)", 200 - kept)), "{e}");
            assert_eq!(std::fs::read_to_string(out.join("results.csv")).unwrap().lines().count(), 201);
        }
    }
}

/// Runs netcast with `args` under a file-size limit of `blocks` (512-byte blocks in
/// POSIX sh): a write past it fails as a full disk would.
fn under_file_limit(blocks: u32, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -f {blocks} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_netcast"))
        .args(args)
        .output()
        .unwrap()
}

fn is_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// One clear line naming `path`, exit 1, no panic.
fn fails_naming(o: &Output, path: &str) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(err.contains(path), "`{path}` not in: {err}");
    err
}

/// An output parent that cannot be written: a read-only folder, or (as root, whom
/// permissions do not stop) a folder under /proc.
#[test]
fn write_failure_read_only_parent() {
    let dir = tempfile::tempdir().unwrap();
    let (parent, _guard);
    if is_root() {
        println!("running as root, which a read-only folder does not stop: using a folder under /proc instead");
        parent = PathBuf::from("/proc/netcast-read-only");
        _guard = None;
    } else {
        use std::os::unix::fs::PermissionsExt;
        parent = dir.path().join("ro");
        std::fs::create_dir(&parent).unwrap();
        std::fs::set_permissions(&parent, std::fs::Permissions::from_mode(0o555)).unwrap();
        _guard = Some(());
    }
    let out = parent.join("out");
    let o = netcast().args(run_args(&out, "0.05")).output().unwrap();
    fails_naming(&o, &parent.display().to_string());
    assert!(!out.exists());
    if parent.starts_with(dir.path()) {
        assert!(hidden(&parent).is_empty());
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&parent, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
}

/// A file-size limit hit midway (as a full disk): the error names the file as it
/// would have been in the output folder, the temporary folder is gone, and an
/// earlier result stays whole.
#[test]
fn write_failure_file_size_limit_midway() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("full");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("earlier.txt"), "kept").unwrap();
    let args = run_args(&out, "2");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = under_file_limit(64, &args);
    let err = fails_naming(&o, &format!("cannot write {}/", out.display()));
    assert!(err.contains("too large"), "{err}");
    assert!(hidden(dir.path()).is_empty(), "left: {:?}", hidden(dir.path()));
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1, "the earlier result only");
    assert_eq!(std::fs::read_to_string(out.join("earlier.txt")).unwrap(), "kept");
}

/// `scenario --out FILE` over an earlier file, under a file-size limit: it wrote
/// in place and left the first 5 kB of the new file over the old one; the old file
/// now stays whole, with no temporary file beside it.
#[test]
fn write_failure_of_scenario_out_keeps_the_earlier_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("sc.toml");
    std::fs::write(&file, "duration = 1.0\n").unwrap();
    let o = under_file_limit(10, &["scenario", "--out", file.to_str().unwrap()]);
    let err = fails_naming(&o, &file.display().to_string());
    assert!(err.contains("too large"), "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "duration = 1.0\n");
    assert!(hidden(dir.path()).is_empty(), "left: {:?}", hidden(dir.path()));
    // Without the limit it writes the whole file, which reads back.
    let o = netcast().args(["scenario", "--quiet", "--out"]).arg(&file).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let o = netcast().arg("check").arg(&file).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

/// An output path that is a file: refused before anything runs, the file untouched.
#[test]
fn write_failure_output_path_is_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "mine").unwrap();
    let o = netcast().args(run_args(&file, "0.05")).output().unwrap();
    let err = fails_naming(&o, &file.display().to_string());
    assert!(err.contains("not a folder"), "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
    let o = netcast().args(run_args(&file.join("out"), "0.05")).output().unwrap();
    fails_naming(&o, &file.display().to_string());
    assert!(hidden(dir.path()).is_empty());
}

/// A study whose results file hits the file-size limit: the error names it, no half
/// file is left, every run already stored stays, and the same command (without the
/// limit) reuses them all.
#[test]
fn write_failure_in_a_study_keeps_the_stored_runs() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, SWEEP).unwrap();
    let out = dir.path().join("study");
    let args = ["sweep", plan.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q", "--no-figures"];
    let o = under_file_limit(8, &args);
    let err = fails_naming(&o, &out.join("results.csv").display().to_string());
    assert!(err.contains("too large"), "{err}");
    assert!(!out.join("results.csv").exists());
    let names: Vec<String> =
        std::fs::read_dir(&out).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.starts_with(".tmp-")), "a half file: {names:?}");
    assert_eq!(stored_runs(&out), 200);
    let again = netcast().args(&args[..4]).output().unwrap();
    let e = stderr(&again);
    assert!(again.status.success(), "{e}");
    assert!(e.contains("(200 reused, 0 run now)"), "{e}");
}

/// A finished study run again under a file-size limit that its figures pass (the
/// same command, e.g. to redraw them): the figure that fails is named, and every
/// figure of the first run stays whole, the same bytes, with no temporary file
/// beside it. The figures were drawn in place: the failed one was left cut short
/// over the good one.
#[test]
fn write_failure_of_a_study_figure_keeps_the_earlier_figures() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, SWEEP.replace("count = 200", "count = 3")).unwrap();
    let out = dir.path().join("study");
    let args = ["sweep", plan.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"];
    let first = netcast().args(args).output().unwrap();
    assert!(first.status.success(), "{}", stderr(&first));
    // Each file of the figures folder: its name, size and bytes.
    let figures = || -> Vec<(String, usize, Vec<u8>)> {
        let mut v: Vec<_> = std::fs::read_dir(out.join("figures"))
            .unwrap()
            .flatten()
            .map(|e| {
                let bytes = std::fs::read(e.path()).unwrap();
                (e.file_name().to_string_lossy().into_owned(), bytes.len(), bytes)
            })
            .collect();
        v.sort();
        v
    };
    let sizes = |v: &[(String, usize, Vec<u8>)]| v.iter().map(|(n, l, _)| format!("{n} {l}")).collect::<Vec<_>>();
    let before = figures();
    assert!(before.iter().any(|(n, l, _)| n.ends_with(".png") && *l > 40 * 512), "{:?}", sizes(&before));
    let o = under_file_limit(40, &args);
    let err = fails_naming(&o, &format!("cannot write {}", out.join("figures").display()));
    assert!(err.contains("too large"), "{err}");
    let after = figures();
    assert!(after == before, "the figures changed: {:?}, before {:?}", sizes(&after), sizes(&before));
    let again = netcast().args(args).output().unwrap();
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(figures() == before, "redrawn: {:?}", sizes(&figures()));
}

/// Two studies into the same folder at once (`sweep` and `optimize`): the second
/// refuses, naming the folder, and leaves the first's runs alone; the lock goes
/// with the first.
#[test]
fn a_second_study_into_a_busy_folder_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.toml");
    std::fs::write(&plan, SWEEP).unwrap();
    let opt = dir.path().join("opt.toml");
    std::fs::write(&opt, OPTIMIZE).unwrap();
    for (cmd, file) in [("sweep", &plan), ("optimize", &opt)] {
        let out = dir.path().join(cmd);
        let args = [cmd, file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1", "--no-figures"];
        let mut first = netcast().args(args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
        let start = Instant::now();
        while stored_runs(&out) < 1 {
            assert!(start.elapsed() < Duration::from_secs(120), "{cmd}: no run finished in time");
            assert!(first.try_wait().unwrap().is_none(), "{cmd} ended too soon");
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(dir.path().join(format!(".{cmd}.lock")).exists(), "{cmd}: no lock");
        let second = netcast().args(args).output().unwrap();
        let err = stderr(&second);
        assert_eq!(second.status.code(), Some(1), "{cmd}: {err}");
        assert!(err.contains(&out.display().to_string()) && err.contains("another netcast run"), "{cmd}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{cmd}: {err}");
        let (o, _) = signal_and_wait(first, "TERM");
        assert_eq!(o.status.code(), Some(143), "{cmd}: {}", stderr(&o));
        assert!(stored_runs(&out) >= 1, "{cmd}: the first's runs stay");
        assert!(hidden(dir.path()).is_empty(), "{cmd}: left {:?}", hidden(dir.path()));
    }
}
