//! replay.html's data: what the page draws is what the run recorded, within the
//! quantisation; a target is drawn when a case has one.

use base64::engine::general_purpose::STANDARD as BASE64;
use base64::Engine as _;
use netcast_core::Scenario;
use netcast_io::replay::{self, ReplayCase, Target, TargetShape, TENSION_CODES};

fn data(html: &str) -> serde_json::Value {
    let start = html.find("id=\"netcast-data\">").unwrap() + "id=\"netcast-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

/// The numbers after the first `"key":` of the page's data, parsed by Rust's own
/// exact parser (serde_json's default float parsing can be 1 ulp off; a browser's
/// JSON.parse is exact).
fn raw_numbers(html: &str, key: &str) -> Vec<f64> {
    let at = html.find(&format!("\"{key}\":")).unwrap() + key.len() + 3;
    let text = &html[at..];
    let end = if text.starts_with('[') { text.find(']').unwrap() + 1 } else { text.find([',', '}']).unwrap() };
    text[..end].trim_matches(['[', ']']).split(',').map(|x| x.parse::<f64>().unwrap()).collect()
}

fn small_run(dir: &std::path::Path) -> netcast_io::CaseResult {
    let mut s = Scenario::default();
    s.set("duration", "0.3").unwrap();
    s.set("net.nodes_per_edge", "6").unwrap();
    netcast_io::run_case("small", &s, dir, true, &|_| {}).unwrap()
}

#[test]
fn positions_and_tensions_decode_to_the_recorded_values_within_the_quantisation() {
    let tmp = tempfile::tempdir().unwrap();
    let case = small_run(tmp.path());
    let frames = case.replay.as_ref().unwrap();
    assert_eq!(frames.len(), case.series.rows.len(), "every row kept");
    let html = replay::page("t", &[ReplayCase::of(&case)]).unwrap();
    let d = data(&html);
    let c = &d["cases"][0];
    let nodes = c["nodes"].as_u64().unwrap() as usize;
    assert_eq!(nodes, case.topology.kinds.len());
    let origin: Vec<f64> = c["origin_m"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let step: Vec<f64> = c["scale_m"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let pos = BASE64.decode(c["positions"].as_str().unwrap()).unwrap();
    assert_eq!(pos.len(), 2 * frames.positions.len());
    let mut worst = 0f64;
    for (f, &released) in frames.released.iter().enumerate() {
        for (i, shown) in case.topology.visible(released).into_iter().enumerate() {
            if !shown {
                continue;
            }
            for k in 0..3 {
                let at = 3 * (f * nodes + i) + k;
                let q = u16::from_le_bytes([pos[2 * at], pos[2 * at + 1]]) as f64;
                let err = (origin[k] + q * step[k] - frames.positions[at] as f64).abs();
                worst = worst.max(err / step[k].max(f64::MIN_POSITIVE));
            }
        }
    }
    assert!(worst <= 0.5 + 1e-6, "a position is off by {worst} quantisation steps (at most half a step)");
    // Tensions: the largest of the page has the top code; a slack thread code 0.
    let ten = BASE64.decode(c["tensions"].as_str().unwrap()).unwrap();
    assert_eq!(ten.len(), frames.tensions.len());
    let hi = frames.tensions.iter().cloned().fold(0f32, f32::max);
    let at_hi = frames.tensions.iter().position(|&t| t == hi).unwrap();
    assert_eq!(ten[at_hi], TENSION_CODES);
    assert_eq!(raw_numbers(&html, "hi_n"), [hi as f64]);
    for (t, code) in frames.tensions.iter().zip(&ten) {
        if *t <= 0.0 {
            assert_eq!(*code, 0);
        }
    }
    // The series are the rows' own numbers, exactly.
    let areas = raw_numbers(&html, "spread_area_m2");
    let rows: Vec<f64> = case.series.rows.iter().map(|r| r.spread_area_m2).collect();
    assert_eq!(areas, rows);
}

#[test]
fn a_case_with_a_target_embeds_its_shape_and_poses() {
    let tmp = tempfile::tempdir().unwrap();
    let case = small_run(tmp.path());
    let target = Target {
        shape: TargetShape::Cylinder { radius: 0.5, length: 2.0 },
        poses: vec![[0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 1.0]],
    };
    let html = replay::page("t", &[ReplayCase { case: &case, target: Some(&target) }, ReplayCase::of(&case)]).unwrap();
    let d = data(&html);
    let t = &d["cases"][0]["target"];
    assert_eq!(t["shape"], "cylinder");
    assert_eq!(t["radius"], 0.5);
    assert_eq!(t["length"], 2.0);
    assert_eq!(t["poses"][0][2], 3.0);
    assert!(d["cases"][1]["target"].is_null());
}

#[test]
fn a_case_run_without_its_replay_frames_is_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let mut case = small_run(tmp.path());
    case.replay = None;
    let err = replay::page("t", &[ReplayCase::of(&case)]).unwrap_err().to_string();
    assert!(err.contains("small") && err.contains("without recording its replay"), "{err}");
}

#[test]
fn names_cannot_close_the_data_script() {
    let tmp = tempfile::tempdir().unwrap();
    let mut case = small_run(tmp.path());
    case.name = "a</script><script>alert(1)</script>".into();
    let html = replay::page("x</title>", &[ReplayCase::of(&case)]).unwrap();
    assert_eq!(html.matches("</script>").count(), 3, "import map, data and the page's module only");
    assert!(html.contains("<title>x&lt;/title&gt;</title>"));
    assert_eq!(data(&html)["cases"][0]["name"], "a</script><script>alert(1)</script>");
}
