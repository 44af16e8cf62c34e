//! `replay.html`: the run as a 3D replay in one self-contained page.
//!
//! The page holds everything it needs: three.js (the pinned npm release, committed
//! under `assets/vendor/three/` and embedded here) as ES modules behind an import
//! map of `data:` URLs, and the run's data as JSON with the per-frame arrays in
//! base64. It opens from disk (`file://`) with no server and no network.
//!
//! The data are compact: each frame stores every node's position quantised to
//! 16 bits per coordinate over the case's bounding box (a step of extent / 65535,
//! about 1 mm for the reference flight) and each thread segment's tension as one
//! byte on a log scale (code 0 = slack, 1..=255 spanning three decades below the
//! page's largest tension). The time, spread area and centre-of-mass position of
//! every output row are kept exact (shortest round-trip decimals), so the page shows
//! the values of `timeseries.csv`. `docs/outputs.md` describes the page.

use crate::case::CaseResult;
use crate::error::{Error, Result};
use crate::record::Topology;
use base64::engine::general_purpose::STANDARD as BASE64;
use base64::Engine as _;
use netcast_core::model::NodeKind;
use serde::Serialize;
use std::path::Path;

/// File name of the page in an output folder.
pub const FILE: &str = "replay.html";

/// Quantised frame data kept per case at most, bytes (2 bytes per coordinate, one
/// per segment tension): a run whose every output row would need more keeps every
/// k-th row (and the last), the smallest k that fits. The reference flight needs
/// about 1 MB at the default output interval, so it keeps every row.
pub const FRAME_BYTES_PER_CASE: usize = 8 << 20;

/// Decades of tension below the page's largest that the colour scale spans; a
/// tension below that (or a slack thread) has code 0.
pub const TENSION_DECADES: f64 = 3.0;

/// Largest tension code: codes 1..=`TENSION_CODES` are log-spaced.
pub const TENSION_CODES: u8 = 255;

/// The frames of one flight kept for the replay: one per kept output row.
#[derive(Clone, Debug, Default)]
pub struct ReplayFrames {
    /// Keep every `stride`-th output row (and the last).
    pub stride: usize,
    /// Output row of each frame.
    pub rows: Vec<usize>,
    /// Time of each frame, s.
    pub t_s: Vec<f64>,
    /// Tether nodes released at each frame.
    pub released: Vec<usize>,
    /// Positions, frame after frame, node after node, x y z, m.
    pub positions: Vec<f32>,
    /// Thread segment tensions, frame after frame, in link order, N.
    pub tensions: Vec<f32>,
    /// The target's pose at each frame, x y z (m) and quaternion x y z w (empty
    /// without a target).
    pub target_poses: Vec<[f64; 7]>,
    /// The latest row seen when it was not kept (it becomes the last frame).
    pending: Option<PendingFrame>,
}

#[derive(Clone, Debug)]
struct PendingFrame {
    row: usize,
    t_s: f64,
    released: usize,
    positions: Vec<f32>,
    tensions: Vec<f32>,
    target: Option<[f64; 7]>,
}

/// Quantised bytes of one frame of a model with `nodes` nodes and `links` segments.
pub fn frame_bytes(nodes: usize, links: usize) -> usize {
    nodes * 6 + links
}

/// The stride that keeps a run of `rows` output rows within [`FRAME_BYTES_PER_CASE`].
pub fn stride_for(rows: usize, nodes: usize, links: usize) -> usize {
    let total = rows.saturating_mul(frame_bytes(nodes, links));
    total.div_ceil(FRAME_BYTES_PER_CASE).max(1)
}

impl ReplayFrames {
    /// Empty frames, keeping every `stride`-th row.
    pub fn new(stride: usize) -> ReplayFrames {
        ReplayFrames { stride: stride.max(1), ..ReplayFrames::default() }
    }

    /// Number of frames kept.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether no frame was kept.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Offers output row `row`; it is kept when it falls on the stride, else held
    /// as the candidate last frame.
    /// `target` is the target's pose, centre (m) and orientation, when there is one.
    pub fn offer(
        &mut self,
        row: usize,
        t_s: f64,
        released: usize,
        position: &[glam::DVec3],
        tension: &[f64],
        target: Option<(glam::DVec3, glam::DQuat)>,
    ) {
        let positions: Vec<f32> = position.iter().flat_map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect();
        let tensions: Vec<f32> = tension.iter().map(|&t| t as f32).collect();
        let target = target.map(|(x, q)| [x.x, x.y, x.z, q.x, q.y, q.z, q.w]);
        let frame = PendingFrame { row, t_s, released, positions, tensions, target };
        if row.is_multiple_of(self.stride) {
            self.pending = None;
            self.push(frame);
        } else {
            self.pending = Some(frame);
        }
    }

    fn push(&mut self, f: PendingFrame) {
        self.rows.push(f.row);
        self.t_s.push(f.t_s);
        self.released.push(f.released);
        self.positions.extend_from_slice(&f.positions);
        self.tensions.extend_from_slice(&f.tensions);
        self.target_poses.extend(f.target);
    }

    /// Ends the recording: the last row seen becomes the last frame.
    pub fn finish(&mut self) {
        if let Some(f) = self.pending.take() {
            self.push(f);
        }
    }
}

/// The shape of a target body, for a scenario that has one.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum TargetShape {
    /// A sphere of `radius`, m.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// A box of `half_extents` along its body axes, m.
    Box {
        /// Half extents along x, y, z, m.
        half_extents: [f64; 3],
    },
    /// A cylinder along its body z axis: `radius` and `length`, m.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Length, m.
        length: f64,
    },
}

/// A target body drawn in the replay: its shape and its pose at each frame.
///
/// This is the drawing hook for a scenario with a target (the scenario of this
/// version has none, so [`ReplayCase::of`] gives `None`): a case with `Some`
/// target is drawn with it, moving and turning frame by frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Target {
    /// Its shape.
    #[serde(flatten)]
    pub shape: TargetShape,
    /// Pose at each frame of the case (one pose: fixed): position x, y, z (m) and
    /// orientation as a unit quaternion x, y, z, w (body to world).
    pub poses: Vec<[f64; 7]>,
}

/// One case of a page: its result and, when its scenario has one, its target.
#[derive(Clone, Copy, Debug)]
pub struct ReplayCase<'a> {
    /// The case.
    pub case: &'a CaseResult,
    /// The target body, if any.
    pub target: Option<&'a Target>,
}

impl<'a> ReplayCase<'a> {
    /// The page case of a result with no target drawn.
    pub fn of(case: &'a CaseResult) -> ReplayCase<'a> {
        ReplayCase { case, target: None }
    }
}

impl Target {
    /// The target of a flown case, from its model's shape and the poses its
    /// replay frames recorded; None when the scenario has no target.
    pub fn of(case: &CaseResult) -> Option<Target> {
        use netcast_core::forces::contact::Shape;
        let shape = match case.topology.target? {
            Shape::Sphere { radius } => TargetShape::Sphere { radius },
            Shape::Box { half_extents } => TargetShape::Box { half_extents: half_extents.to_array() },
            Shape::Cylinder { radius, half_length } => TargetShape::Cylinder { radius, length: 2.0 * half_length },
        };
        let poses = case.replay.as_ref().map(|r| r.target_poses.clone()).unwrap_or_default();
        (!poses.is_empty()).then_some(Target { shape, poses })
    }
}

/// The page's data, serialised to JSON.
#[derive(Serialize)]
struct PageData<'a> {
    title: &'a str,
    netcast: &'a str,
    three: String,
    tension: TensionScale,
    cases: Vec<CaseData<'a>>,
}

/// The tension colour scale, common to every case of a page: code 0 below `lo_n`
/// (or slack), codes 1..=`codes` log-spaced from `lo_n` to `hi_n`.
#[derive(Serialize, Clone, Copy, Debug, PartialEq)]
struct TensionScale {
    lo_n: f64,
    hi_n: f64,
    codes: u8,
}

impl TensionScale {
    fn of(hi: f64) -> TensionScale {
        let hi = if hi.is_finite() && hi > 0.0 { hi } else { 1.0 };
        TensionScale { lo_n: hi / 10f64.powf(TENSION_DECADES), hi_n: hi, codes: TENSION_CODES }
    }

    /// The code of tension `t`, N.
    fn code(&self, t: f32) -> u8 {
        let t = t as f64;
        // Slack, below the floor, or not a number.
        if t.is_nan() || t <= self.lo_n {
            return 0;
        }
        let x = (t / self.lo_n).ln() / (self.hi_n / self.lo_n).ln();
        let c = 1.0 + (x * (self.codes - 1) as f64).round();
        c.clamp(1.0, self.codes as f64) as u8
    }
}

#[derive(Serialize)]
struct CaseData<'a> {
    name: &'a str,
    design_area_m2: f64,
    effective_area_m2: f64,
    nodes: usize,
    /// Segment end nodes, flat: a0, b0, a1, b1, ...
    links: Vec<usize>,
    /// Segment classes: 0 mesh, 1 edge, 2 diagonal, 3 riser, 4 tether.
    class: Vec<u8>,
    /// Release rank of each node: 0 always out, k for tether node t_k (out when
    /// k <= released + 1).
    rank: Vec<usize>,
    pilots: Vec<usize>,
    frames: FramesData<'a>,
    series: SeriesData,
    /// Position of node n at frame f: origin + q * scale, q the u16 at 3 (f nodes + n).
    origin_m: [f64; 3],
    scale_m: [f64; 3],
    positions: String,
    tensions: String,
    stride: usize,
    target: Option<&'a Target>,
}

#[derive(Serialize)]
struct FramesData<'a> {
    row: &'a [usize],
    released: &'a [usize],
}

/// Every output row's time, spread area and centre-of-mass axial position.
#[derive(Serialize)]
struct SeriesData {
    t_s: Vec<f64>,
    spread_area_m2: Vec<f64>,
    com_z_m: Vec<f64>,
}

/// Release rank of each node (see [`CaseData::rank`]): the same rule as
/// [`Topology::visible`].
fn ranks(topo: &Topology) -> Vec<usize> {
    let mut rank = vec![0; topo.kinds.len()];
    for (k, &n) in topo.tether.iter().enumerate().skip(1) {
        rank[n] = k;
    }
    rank
}

/// Bounding box (min, max) of the nodes out at each frame.
fn bounds(topo: &Topology, frames: &ReplayFrames) -> ([f64; 3], [f64; 3]) {
    let n = topo.kinds.len();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for (f, &released) in frames.released.iter().enumerate() {
        for (i, shown) in topo.visible(released).into_iter().enumerate() {
            if shown {
                for d in 0..3 {
                    let x = frames.positions[3 * (f * n + i) + d] as f64;
                    if x.is_finite() {
                        lo[d] = lo[d].min(x);
                        hi[d] = hi[d].max(x);
                    }
                }
            }
        }
    }
    for d in 0..3 {
        // No finite position at all: an empty box at the origin.
        if lo[d] > hi[d] {
            (lo[d], hi[d]) = (0.0, 0.0);
        }
    }
    (lo, hi)
}

/// Quantises `x` to 16 bits on [origin, origin + 65535 scale].
fn quantise(x: f32, origin: f64, scale: f64) -> u16 {
    if scale == 0.0 || !x.is_finite() {
        return 0;
    }
    ((x as f64 - origin) / scale).round().clamp(0.0, 65535.0) as u16
}

fn case_data<'a>(c: &ReplayCase<'a>, frames: &'a ReplayFrames, scale: &TensionScale) -> CaseData<'a> {
    let case = c.case;
    let topo = &case.topology;
    let (lo, hi) = bounds(topo, frames);
    let step = [0, 1, 2].map(|d| (hi[d] - lo[d]) / 65535.0);
    let mut pos = Vec::with_capacity(frames.positions.len() * 2);
    for (k, &x) in frames.positions.iter().enumerate() {
        pos.extend_from_slice(&quantise(x, lo[k % 3], step[k % 3]).to_le_bytes());
    }
    let ten: Vec<u8> = frames.tensions.iter().map(|&t| scale.code(t)).collect();
    let rows = &case.series.rows;
    CaseData {
        name: &case.name,
        design_area_m2: topo.design_area,
        effective_area_m2: topo.design_area * case.scenario.metrics.effective_fraction,
        nodes: topo.kinds.len(),
        links: topo.links.iter().flat_map(|&(a, b, _)| [a, b]).collect(),
        class: topo.links.iter().map(|&(_, _, c)| c as u8).collect(),
        rank: ranks(topo),
        pilots: topo
            .kinds
            .iter()
            .enumerate()
            .filter(|(_, k)| matches!(k, NodeKind::Pilot(_)))
            .map(|(i, _)| i)
            .collect(),
        frames: FramesData { row: &frames.rows, released: &frames.released },
        series: SeriesData {
            t_s: rows.iter().map(|r| r.t_s).collect(),
            spread_area_m2: rows.iter().map(|r| r.spread_area_m2).collect(),
            com_z_m: rows.iter().map(|r| r.com.position.z).collect(),
        },
        origin_m: lo,
        scale_m: step,
        positions: BASE64.encode(pos),
        tensions: BASE64.encode(ten),
        stride: frames.stride,
        target: c.target,
    }
}

/// A vendored file of the three.js package: its path in the package, its text,
/// and the import-map specifier it answers to.
struct Module {
    path: &'static str,
    specifier: &'static str,
    text: &'static str,
}

macro_rules! vendored {
    ($path:literal, $spec:literal) => {
        Module { path: $path, specifier: $spec, text: include_str!(concat!("../../../assets/vendor/three/", $path)) }
    };
}

/// The three.js files the page uses, as committed (byte-identical to the npm
/// package: `scripts/check-vendor` checks it), under the specifiers of the
/// package's own `exports` map (`three`, `three/addons/...`).
fn modules() -> [Module; 7] {
    [
        vendored!("build/three.module.min.js", "three"),
        vendored!("build/three.core.min.js", "three/build/three.core.min.js"),
        vendored!("examples/jsm/controls/OrbitControls.js", "three/addons/controls/OrbitControls.js"),
        vendored!("examples/jsm/math/Lut.js", "three/addons/math/Lut.js"),
        vendored!("examples/jsm/lines/LineSegments2.js", "three/addons/lines/LineSegments2.js"),
        vendored!("examples/jsm/lines/LineSegmentsGeometry.js", "three/addons/lines/LineSegmentsGeometry.js"),
        vendored!("examples/jsm/lines/LineMaterial.js", "three/addons/lines/LineMaterial.js"),
    ]
}

static THREE_PACKAGE_JSON: &str = include_str!("../../../assets/vendor/three/package.json");
static THREE_LICENSE: &str = include_str!("../../../assets/vendor/three/LICENSE");
static TEMPLATE: &str = include_str!("../../../assets/replay/replay.html");
static SCRIPT: &str = include_str!("../../../assets/replay/replay.js");

/// The version of the embedded three.js, from its `package.json`.
pub fn three_version() -> String {
    serde_json::from_str::<serde_json::Value>(THREE_PACKAGE_JSON)
        .ok()
        .and_then(|v| v["version"].as_str().map(str::to_string))
        .unwrap_or_default()
}

/// `text` of the module at package path `path` with each relative import
/// (`from"./X"`, `from './X'`) replaced by the specifier of the vendored module it
/// names: a module behind a `data:` URL has no base to resolve `./X` against.
/// Fails, naming the import, when it names a file that is not vendored.
fn rewrite_imports(path: &str, text: &str, all: &[Module]) -> std::result::Result<String, String> {
    let dir = path.rsplit_once('/').map_or("", |(d, _)| d);
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("from") {
        let (head, tail) = rest.split_at(at + 4);
        out.push_str(head);
        let trimmed = tail.trim_start();
        let gap = &tail[..tail.len() - trimmed.len()];
        let quote = trimmed.chars().next();
        match quote {
            Some(q @ ('"' | '\'')) if trimmed[1..].starts_with("./") => {
                let end = trimmed[1..].find(q).ok_or_else(|| format!("{path}: unterminated import"))? + 1;
                let target = format!("{dir}/{}", &trimmed[3..end]);
                let target = target.trim_start_matches('/');
                let m = all
                    .iter()
                    .find(|m| m.path == target)
                    .ok_or_else(|| format!("{path} imports {target}, which is not vendored"))?;
                out.push_str(gap);
                out.push(q);
                out.push_str(m.specifier);
                out.push(q);
                rest = &trimmed[end + 1..];
            }
            _ => rest = tail,
        }
    }
    out.push_str(rest);
    Ok(out)
}

/// The page's import map: every vendored module as a base64 `data:` URL.
fn import_map() -> String {
    let all = modules();
    let mut imports = serde_json::Map::new();
    for m in &all {
        let text = rewrite_imports(m.path, m.text, &all).expect("the vendored modules import only vendored modules");
        let url = format!("data:text/javascript;base64,{}", BASE64.encode(text));
        imports.insert(m.specifier.to_string(), serde_json::Value::String(url));
    }
    serde_json::json!({ "imports": imports }).to_string()
}

/// JSON safe inside a `<script>` element: `</` written `<\/` (the same string).
fn script_safe(json: &str) -> String {
    json.replace("</", "<\\/")
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Fills the `{{NAME}}` slots of the template, each once, in one pass.
fn fill(template: &str, slots: &[(&str, &str)]) -> String {
    let mut out = String::with_capacity(template.len() + slots.iter().map(|(_, v)| v.len()).sum::<usize>());
    let mut rest = template;
    while let Some(at) = rest.find("{{") {
        out.push_str(&rest[..at]);
        let after = &rest[at + 2..];
        match after.find("}}").and_then(|e| slots.iter().find(|(k, _)| *k == &after[..e]).map(|s| (e, s.1))) {
            Some((e, value)) => {
                out.push_str(value);
                rest = &after[e + 2..];
            }
            None => {
                out.push_str("{{");
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// The page of `cases` (side by side, on one clock), as HTML.
pub fn page(title: &str, cases: &[ReplayCase<'_>]) -> Result<String> {
    let empty = ReplayFrames::default();
    let frames: Vec<&ReplayFrames> = cases.iter().map(|c| c.case.replay.as_ref().unwrap_or(&empty)).collect();
    if let Some((c, _)) = cases.iter().zip(&frames).find(|(_, f)| f.is_empty()) {
        return Err(Error::write(
            Path::new(FILE),
            format!("case {} was run without recording its replay", c.case.name),
        ));
    }
    let hi = frames.iter().flat_map(|f| f.tensions.iter()).fold(0f32, |m, &t| if t > m { t } else { m });
    let scale = TensionScale::of(hi as f64);
    let data = PageData {
        title,
        netcast: netcast_core::VERSION,
        three: three_version(),
        tension: scale,
        cases: cases.iter().zip(&frames).map(|(c, f)| case_data(c, f, &scale)).collect(),
    };
    let json = serde_json::to_string(&data).map_err(|e| Error::write(Path::new(FILE), e))?;
    let licence = format!("three.js {}, {}", three_version(), THREE_LICENSE.trim());
    Ok(fill(
        TEMPLATE,
        &[
            ("TITLE", &html_escape(title)),
            ("IMPORTMAP", &import_map()),
            ("DATA", &script_safe(&json)),
            ("SCRIPT", SCRIPT),
            ("LICENCE", &html_escape(&licence).replace("--", "- -")),
        ],
    ))
}

/// Writes the page of `cases` to `path`.
pub fn write(path: &Path, title: &str, cases: &[ReplayCase<'_>]) -> Result<()> {
    let html = page(title, cases).map_err(|e| match e {
        Error::Write { message, .. } => Error::write(path, message),
        e => e,
    })?;
    std::fs::write(path, html).map_err(|e| Error::write(path, e))
}

/// Writes the page of `cases`, each with its target when its scenario has one, to
/// `dir/replay.html`.
pub fn write_cases(dir: &Path, title: &str, cases: &[CaseResult]) -> Result<()> {
    let targets: Vec<Option<Target>> = cases.iter().map(Target::of).collect();
    let page_cases: Vec<ReplayCase<'_>> =
        cases.iter().zip(&targets).map(|(case, target)| ReplayCase { case, target: target.as_ref() }).collect();
    write(&dir.join(FILE), title, &page_cases)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_imports_of_the_vendored_modules_become_their_specifiers() {
        let all = modules();
        let core = rewrite_imports(all[0].path, all[0].text, &all).unwrap();
        assert_eq!(
            all[0].text.matches("from\"./three.core.min.js\"").count(),
            2,
            "three.module imports its core twice"
        );
        assert_eq!(core.matches("from\"three/build/three.core.min.js\"").count(), 2);
        let lines = rewrite_imports(all[4].path, all[4].text, &all).unwrap();
        assert!(!lines.contains("from './LineSegmentsGeometry.js'"));
        assert!(lines.contains("from 'three/addons/lines/LineSegmentsGeometry.js'"));
        assert!(lines.contains("from 'three/addons/lines/LineMaterial.js'"));
        for m in &all {
            let text = rewrite_imports(m.path, m.text, &all).unwrap();
            for q in ["from\"./", "from './", "from \"./", "from\"../", "from '../"] {
                assert!(!text.contains(q), "{}: a relative import is left", m.path);
            }
            // Only the import specifiers change: the rest is the vendored text.
            let mut expected = m.text.to_string();
            for (rel, spec) in [
                ("./three.core.min.js", "three/build/three.core.min.js"),
                ("./LineSegmentsGeometry.js", "three/addons/lines/LineSegmentsGeometry.js"),
                ("./LineMaterial.js", "three/addons/lines/LineMaterial.js"),
            ] {
                expected = expected
                    .replace(&format!("from\"{rel}\""), &format!("from\"{spec}\""))
                    .replace(&format!("from '{rel}'"), &format!("from '{spec}'"));
            }
            assert!(text == expected, "{}: the rewrite changed more than its relative imports", m.path);
        }
        let bad = rewrite_imports("examples/jsm/x/A.js", "import{B}from'./Missing.js';", &all).unwrap_err();
        assert!(bad.contains("examples/jsm/x/Missing.js") && bad.contains("not vendored"), "{bad}");
    }

    #[test]
    fn tension_codes_are_log_spaced_over_three_decades() {
        let s = TensionScale::of(1000.0);
        assert_eq!(s.lo_n, 1.0);
        assert_eq!(s.code(0.0), 0, "slack");
        assert_eq!(s.code(0.5), 0, "below the floor");
        assert_eq!(s.code(1.0), 0, "at the floor");
        assert_eq!(s.code(1000.0), 255);
        assert_eq!(s.code(5000.0), 255, "clamped");
        // One decade is 254 / 3 codes: 10 N is 1 + round(84.67), 100 N is 1 + round(169.33).
        assert_eq!(s.code(10.0), 86);
        assert_eq!(s.code(100.0), 170);
        assert_eq!(s.code(f32::NAN), 0);
        assert_eq!(TensionScale::of(0.0).hi_n, 1.0, "a page with no tension still has a scale");
    }

    #[test]
    fn ranks_follow_the_visibility_rule() {
        let topo = Topology {
            kinds: vec![NodeKind::Centre; 8],
            net_and_pilots: 3,
            tether: vec![0, 3, 4, 5, 6, 7],
            ..Topology::default()
        };
        let rank = ranks(&topo);
        for released in 0..6 {
            let shown: Vec<bool> = rank.iter().map(|&k| k <= released + 1).collect();
            assert_eq!(shown, topo.visible(released), "released {released}");
        }
    }

    #[test]
    fn frames_keep_the_stride_and_the_last_row() {
        let mut f = ReplayFrames::new(3);
        for row in 0..8 {
            f.offer(row, row as f64 * 0.5, row, &[glam::DVec3::new(row as f64, 0.0, 0.0)], &[1.0], None);
        }
        f.finish();
        assert_eq!(f.rows, vec![0, 3, 6, 7]);
        assert_eq!(f.positions.len(), 4 * 3);
        assert_eq!(f.positions[9], 7.0);
        let mut g = ReplayFrames::new(2);
        for row in 0..5 {
            g.offer(row, 0.0, 0, &[], &[], None);
        }
        g.finish();
        assert_eq!(g.rows, vec![0, 2, 4], "the last row on the stride is not doubled");
        assert_eq!(stride_for(501, 226, 520), 1);
        assert_eq!(stride_for(501, 1_000_000, 2_000_000), 501usize.saturating_mul(8_000_000).div_ceil(8 << 20));
    }

    #[test]
    fn the_template_fills_each_slot_once_and_leaves_other_braces() {
        let t = "a {{X}} b {{Y}} {{Z}} {{X";
        assert_eq!(fill(t, &[("X", "{{Y}}"), ("Y", "2")]), "a {{Y}} b 2 {{Z}} {{X");
        assert_eq!(script_safe("{\"a\":\"</script>\"}"), "{\"a\":\"<\\/script>\"}");
        assert_eq!(three_version(), "0.185.1");
    }
}
