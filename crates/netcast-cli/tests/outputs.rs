//! End-to-end: the files every command promises, and deterministic output.

use assert_cmd::Command;
use std::path::Path;

fn netcast() -> Command {
    Command::cargo_bin("netcast").unwrap()
}

/// A minimal XML well-formedness check: tags nest and close, attributes are quoted.
fn well_formed(xml: &str) -> bool {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = xml;
    while let Some(i) = rest.find('<') {
        let Some(j) = rest[i..].find('>') else { return false };
        let tag = &rest[i + 1..i + j];
        rest = &rest[i + j + 1..];
        if !tag.matches('"').count().is_multiple_of(2) {
            return false;
        }
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            if stack.pop().as_deref() != Some(name.trim()) {
                return false;
            }
        } else if !tag.ends_with('/') {
            stack.push(tag.split_whitespace().next().unwrap_or("").to_string());
        }
    }
    stack.is_empty() && !rest.contains('>')
}

fn non_empty(p: &Path) {
    let len = std::fs::metadata(p).unwrap_or_else(|_| panic!("{} is missing", p.display())).len();
    assert!(len > 0, "{} is empty", p.display());
}

fn check_case(dir: &Path, duration: f64) {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "peak_area_m2",
        "peak_time_s",
        "max_area_m2",
        "effective_time_s",
        "effective_distance_m",
        "effective_time_total_s",
        "dt_s",
        "wall_s",
    ] {
        assert!(summary[key].is_number(), "summary.json lacks {key}");
    }
    assert!(summary["energy"]["initial_j"].as_f64().unwrap() > 0.0);
    assert!(summary["energy"]["closure_rel"].as_f64().unwrap().abs() < 1e-2);
    assert_eq!(summary["version"], netcast_core::VERSION);
    assert_eq!(summary["scenario"]["duration"].as_f64(), Some(duration));

    let mut ts = csv::Reader::from_path(dir.join("timeseries.csv")).unwrap();
    let header: Vec<String> = ts.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header, netcast_io::writers::TIMESERIES_COLUMNS);
    let rows: Vec<csv::StringRecord> = ts.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), (duration / 0.01).round() as usize + 1);
    for r in &rows {
        assert!(r.iter().all(|v| v.parse::<f64>().is_ok_and(f64::is_finite)), "{r:?}");
    }

    let mut snaps = csv::Reader::from_path(dir.join("snapshots.csv")).unwrap();
    assert_eq!(snaps.headers().unwrap(), vec!["t_s", "snapshot", "node", "kind", "x_m", "y_m", "z_m"]);
    let last = snaps.records().map(|r| r.unwrap()[1].parse::<usize>().unwrap()).max();
    assert_eq!(last, Some(12));

    let pvd = std::fs::read_to_string(dir.join("frames.pvd")).unwrap();
    assert!(well_formed(&pvd), "frames.pvd is not well-formed");
    let frames: Vec<&str> = pvd.split("file=\"").skip(1).map(|s| s.split('"').next().unwrap()).collect();
    assert_eq!(frames.len(), rows.len());
    for f in [frames[0], frames[frames.len() / 2], frames[frames.len() - 1]] {
        let vtp = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(well_formed(&vtp), "{f} is not well-formed");
        assert!(vtp.contains("Name=\"tension_n\"") && vtp.contains("Name=\"group\""));
    }
    assert!(std::fs::read_to_string(dir.join("scenario.toml")).unwrap().contains("nodes_per_edge"));
    non_empty(&dir.join("deployment.gif"));
    figures(dir);
}

fn figures(dir: &Path) {
    for (stem, _) in netcast_io::figures::FIGURES {
        non_empty(&dir.join(format!("{stem}.png")));
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && well_formed(&svg), "{stem}.svg");
    }
}

#[test]
fn paper_writes_every_promised_file() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("paper");
    let assert = netcast()
        .args(["paper", "--out", out.to_str().unwrap(), "--set", "duration=0.6", "--ensemble", "2"])
        .assert()
        .success();
    let stdout = String::from_utf8_lossy(&assert.get_output().stdout).into_owned();
    for case in ["no-control", "belts", "brake", "both"] {
        assert!(stdout.contains(&format!("| {case} |")), "table lacks {case}: {stdout}");
        check_case(&out.join(case), 0.6);
    }
    figures(&out);
    for (stem, _) in netcast_io::figures::ENSEMBLE_FIGURES {
        non_empty(&out.join(format!("{stem}.png")));
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && well_formed(&svg), "{stem}.svg");
    }
    for case in ["no-control", "belts", "brake", "both"] {
        non_empty(&out.join(case).join("flights.csv"));
        non_empty(&out.join(case).join("ensemble.json"));
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("| both |") && report.contains("(area_time.png)") && report.contains("both/deployment.gif")
    );
    // Only the result is left beside it: no temporary folder.
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
}

#[test]
fn run_and_compare() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    netcast()
        .args(["run", "../../scenarios/strong-brake.toml", "--quiet", "--out", run.to_str().unwrap()])
        .args(["--set", "duration=0.3"])
        .assert()
        .success()
        .stdout("");
    check_case(&run, 0.3);
    assert!(std::fs::read_to_string(run.join("report.md")).unwrap().contains("| strong-brake |"));
    let cmp = tmp.path().join("cmp");
    netcast()
        .args(["compare", "../../scenarios/paper.toml", "../../scenarios/strong-brake.toml", "--quiet"])
        .args(["--out", cmp.to_str().unwrap(), "--set", "duration=0.2"])
        .assert()
        .success();
    figures(&cmp);
    assert!(cmp.join("paper/summary.json").exists() && cmp.join("strong-brake/summary.json").exists());
    let data = replay_data(&cmp.join("replay.html"));
    assert_eq!(data["cases"].as_array().unwrap().len(), 2, "compare: one page of its cases");
}

fn timeseries(args: &[&str]) -> Vec<u8> {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    netcast().args(args).args(["--quiet", "--set", "duration=0.25", "--out", out.to_str().unwrap()]).assert().success();
    std::fs::read(out.join("timeseries.csv")).unwrap()
}

#[test]
fn runs_are_byte_identical() {
    let a = timeseries(&["run"]);
    assert_eq!(a, timeseries(&["run"]));
    assert_eq!(a, timeseries(&["run", "--threads", "1"]));
    assert_eq!(a, timeseries(&["run", "--threads", "2"]));
}

#[test]
fn scenario_writes_a_valid_commented_file() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("s.toml");
    netcast().args(["scenario", "--out", f.to_str().unwrap()]).assert().success();
    let text = std::fs::read_to_string(&f).unwrap();
    assert!(text.contains("# unit: kg; default: [1.0, 1.0, 1.0, 1.0]; allowed: > 0 each"));
    assert_eq!(text, std::fs::read_to_string("../../scenarios/paper.toml").unwrap());
    netcast().args(["check", f.to_str().unwrap()]).assert().success();
    let stdout = netcast().arg("scenario").assert().success().get_output().stdout.clone();
    assert_eq!(String::from_utf8(stdout).unwrap(), text);
}

#[test]
fn help_on_every_command() {
    for cmd in [&[][..], &["paper"], &["run"], &["compare"], &["scenario"], &["check"]] {
        let out = netcast().args(cmd).arg("--help").assert().success().get_output().stdout.clone();
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("--quiet") && text.contains("--threads"), "{cmd:?}: {text}");
    }
}

/// The embedded data of a replay page, parsed.
fn replay_data(page: &Path) -> serde_json::Value {
    let html = std::fs::read_to_string(page).unwrap();
    let start = html.find("<script type=\"application/json\" id=\"netcast-data\">").unwrap();
    let body = &html[start..];
    let json = &body[body.find('>').unwrap() + 1..body.find("</script>").unwrap()];
    serde_json::from_str(json).unwrap()
}

#[test]
fn run_writes_the_replay_page_and_prints_its_address() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let assert = netcast().args(["run", "--out", out.to_str().unwrap(), "--set", "duration=0.2"]).assert().success();
    let stdout = String::from_utf8_lossy(&assert.get_output().stdout).into_owned();
    let page = std::fs::canonicalize(out.join("replay.html")).unwrap();
    let last = stdout.lines().last().unwrap();
    assert_eq!(last, format!("3D replay: file://{}", page.display()), "{stdout}");
    let data = replay_data(&page);
    let case = &data["cases"][0];
    assert_eq!(case["name"], "reference");
    // One frame per output row (0.2 s at 0.01 s: 21 rows), and the rows' own values.
    let rows = csv::Reader::from_path(out.join("timeseries.csv")).unwrap().records().count();
    assert_eq!(case["frames"]["row"].as_array().unwrap().len(), rows);
    assert_eq!(rows, 21);
    assert!(case["target"].is_null());
    assert_eq!(data["three"], "0.185.1");
    // --no-replay: no page, no address.
    let bare = tmp.path().join("bare");
    let assert = netcast()
        .args(["run", "--no-replay", "--out", bare.to_str().unwrap(), "--set", "duration=0.1"])
        .assert()
        .success();
    assert!(!String::from_utf8_lossy(&assert.get_output().stdout).contains("3D replay"));
    assert!(bare.join("timeseries.csv").exists() && !bare.join("replay.html").exists());
}

#[test]
fn paper_writes_one_replay_page_of_its_four_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("paper");
    netcast()
        .args(["paper", "--quiet", "--ensemble", "0", "--out", out.to_str().unwrap(), "--set", "duration=0.1"])
        .assert()
        .success();
    let data = replay_data(&out.join("replay.html"));
    let names: Vec<&str> = data["cases"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["no-control", "belts", "brake", "both"]);
    for case in names {
        assert!(!out.join(case).join("replay.html").exists(), "one page for the paper, not one per case");
    }
    let none = tmp.path().join("none");
    netcast()
        .args(["paper", "--quiet", "--ensemble", "0", "--no-replay", "--out", none.to_str().unwrap()])
        .args(["--set", "duration=0.05"])
        .assert()
        .success();
    assert!(none.join("report.md").exists() && !none.join("replay.html").exists());
}

#[test]
fn no_replay_with_an_ensemble_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("e");
    let assert = netcast()
        .args(["run", "--ensemble", "2", "--no-replay", "--out", out.to_str().unwrap(), "--set", "duration=0.05"])
        .assert()
        .failure()
        .code(1);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).into_owned();
    assert!(stderr.contains("--no-replay") && stderr.contains("ensemble"), "{stderr}");
    assert!(!out.exists());
}

#[test]
fn replay_pages_are_byte_identical() {
    let page = |threads: &str| {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("r");
        netcast()
            .args(["run", "--quiet", "--threads", threads, "--set", "duration=0.2", "--out", out.to_str().unwrap()])
            .assert()
            .success();
        std::fs::read(out.join("replay.html")).unwrap()
    };
    let a = page("1");
    assert!(a == page("2"), "the same run gives the same page on any thread count");
}

/// A scenario with a target draws it in replay.html: its shape, and one pose per
/// frame that follows the body (issue 15's target, from issue 12's capture).
#[test]
fn replay_draws_the_target_of_a_capture_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cap");
    netcast()
        .args(["run", "../../scenarios/capture-sphere.toml", "--set", "duration=0.05", "--quiet", "--out"])
        .arg(&out)
        .assert()
        .success();
    let html = std::fs::read_to_string(out.join("replay.html")).unwrap();
    assert!(html.contains("\"shape\":\"sphere\""), "the page names the target's shape");
    let at = html.find("\"poses\":[[").expect("the target's poses are in the page");
    let poses = &html[at..html[at..].find("]]").map(|e| at + e).unwrap()];
    let frames = poses.matches("],[").count() + 1;
    assert_eq!(frames, 6, "one pose per output row of a 0.05 s flight at 0.01 s");
    // A flight without a target has none.
    let plain = tmp.path().join("plain");
    netcast().args(["run", "--set", "duration=0.02", "--quiet", "--out"]).arg(&plain).assert().success();
    assert!(!std::fs::read_to_string(plain.join("replay.html")).unwrap().contains("\"poses\":[["));
}

/// The rows of `timeseries.csv` as column name to values.
fn columns(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r.records().map(|row| row.unwrap().iter().map(|x| x.parse().unwrap()).collect()).collect();
    (head, rows)
}

/// With a target or a drawstring, `timeseries.csv` carries every term of the
/// budget, so that `closure_rel` is recomputed on every row from the row alone
/// (outputs.md's formula); before, the target's five terms were in the summary
/// only, and the row's own terms missed its closure by up to 0.48 of E0.
#[test]
fn the_budget_closes_row_by_row_from_the_timeseries_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: [(&str, &[&str], bool); 3] = [
        (
            "cap",
            &[
                "../../scenarios/capture-sphere.toml",
                "--set",
                "duration=0.5",
                "--set",
                "target.position=[0,0,4]",
                "--set",
                "closing.trigger=time",
                "--set",
                "closing.delay=0.3",
            ],
            true,
        ),
        (
            "draw",
            &[
                "--set",
                "duration=0.3",
                "--set",
                "closing.mechanism=drawstring",
                "--set",
                "closing.trigger=time",
                "--set",
                "closing.delay=0.1",
            ],
            false,
        ),
        ("plain", &["--set", "duration=0.1"], false),
    ];
    for (name, args, target) in cases {
        let out = tmp.path().join(name);
        netcast().arg("run").args(args).args(["--quiet", "--no-replay", "--out"]).arg(&out).assert().success();
        let (head, rows) = columns(&out.join("timeseries.csv"));
        let at = |c: &str| head.iter().position(|h| h == c);
        assert_eq!(at("contacts").is_some(), target, "{name}: the target's columns");
        assert_eq!(at("closing_j").is_some(), name != "plain", "{name}: the budget's columns");
        if name == "plain" {
            continue;
        }
        let get = |row: &[f64], c: &str| row[at(c).unwrap_or_else(|| panic!("{name}: no column {c}"))];
        let mut contact = 0.0f64;
        for row in &rows {
            let stored = [
                "kinetic_j",
                "elastic_threads_j",
                "elastic_belts_j",
                "damping_j",
                "tearing_j",
                "brake_j",
                "target_kinetic_j",
                "contact_elastic_j",
                "contact_j",
                "friction_j",
            ];
            let sum: f64 = stored.iter().map(|c| get(row, c)).sum::<f64>()
                - get(row, "environment_work_j")
                - get(row, "closing_j")
                - get(row, "launched_j");
            let closure = sum / get(row, "initial_j");
            assert!(
                (closure - get(row, "closure_rel")).abs() < 1e-12,
                "{name} at t = {}: {closure} from the row against closure_rel {}",
                get(row, "t_s"),
                get(row, "closure_rel")
            );
            contact = contact.max(get(row, "contact_j") + get(row, "friction_j"));
        }
        let last = rows.last().unwrap();
        assert!(get(last, "closing_j") > 1.0, "{name}: the drawstring worked");
        assert_eq!(contact > 1.0, target, "{name}: the contact dissipated");
    }
}
