//! The figures, each in PNG and SVG, and the animated GIF, drawn with plotters.
//!
//! Every figure takes a slice of cases: one case for a single run, several for
//! `paper` and `compare`, where the curves are overlaid (areas) or set in panels
//! (energy, tension, snapshots). Text uses DejaVu Sans, embedded from
//! `assets/fonts` (plotters is built without font discovery).

use crate::case::CaseResult;
use crate::error::{Error, Result};
use crate::record::{Snapshot, Topology};
use glam::DVec3;
use netcast_core::ThreadClass;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::Path;
use std::sync::Once;

/// The figures of a run: file stem and caption.
pub const FIGURES: [(&str, &str); 5] = [
    ("area_time", "Spread area against time (paper Fig. 11)"),
    ("area_distance", "Spread area against distance travelled (paper Fig. 12)"),
    ("snapshots", "Net snapshots at equal time steps, side and front views (paper Fig. 13)"),
    ("energy", "Energy budget over time, stacked"),
    ("tension", "Largest tension in each thread class over time"),
];

static DEJAVU_SANS: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
/// The family name under which the embedded DejaVu Sans is registered.
pub const FONT: &str = "sans-serif";

/// Registers the embedded DejaVu Sans (normal and bold) with plotters, once; every
/// figure of netcast calls it before drawing text.
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            assert!(register_font(FONT, style, DEJAVU_SANS).is_ok(), "the embedded font is a valid TTF");
        }
    });
}

/// What drawing a figure returns.
pub type DrawResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// Draws a chart's legend in the house style: at `position`, labels of `size`
/// points on a white, black-bordered box.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    size: u32,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, size))
        .draw()?;
    Ok(())
}

/// Draws a chart's axes in the house style: tick labels and axis titles of
/// `sizes` = (label, title) points, and a light grey grid of level `grey`.
fn axes<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x_desc: &str,
    y_desc: &str,
    sizes: (u32, u32),
    grey: u8,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, sizes.0))
        .axis_desc_style((FONT, sizes.1))
        .light_line_style(RGBColor(grey, grey, grey))
        .draw()?;
    Ok(())
}

/// Line colours of the cases and of a study's series (Tableau 10).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// Colour of a thread class in the tension figure and the animation.
fn class_colour(c: ThreadClass) -> RGBColor {
    match c {
        ThreadClass::Mesh => RGBColor(31, 119, 180),
        ThreadClass::Edge => RGBColor(214, 39, 40),
        ThreadClass::Diagonal => RGBColor(44, 160, 44),
        ThreadClass::Riser => RGBColor(255, 127, 14),
        ThreadClass::Tether => RGBColor(110, 110, 110),
    }
}

/// Draws one figure twice, as `stem.png` and `stem.svg` in `dir` (created if it is
/// missing), with the embedded fonts registered: `$draw(&root, $args...)` draws on
/// either backend. For the figures of this crate and of the design studies; the
/// caller has `plotters::prelude::*` in scope and an `Error::write(path, cause)`,
/// into which a failure turns, naming the file.
#[macro_export]
macro_rules! png_and_svg {
    ($dir:expr, $stem:expr, $size:expr, $draw:ident, $($arg:expr),*) => {{
        $crate::figures::register_fonts();
        std::fs::create_dir_all($dir).map_err(|e| Error::write($dir, e))?;
        let png = $dir.join(format!("{}.png", $stem));
        {
            let root = BitMapBackend::new(&png, $size).into_drawing_area();
            $draw(&root, $($arg),*).map_err(|e| Error::write(&png, e))?;
            root.present().map_err(|e| Error::write(&png, e))?;
        }
        let svg = $dir.join(format!("{}.svg", $stem));
        {
            let root = SVGBackend::new(&svg, $size).into_drawing_area();
            $draw(&root, $($arg),*).map_err(|e| Error::write(&svg, e))?;
            root.present().map_err(|e| Error::write(&svg, e))?;
        }
    }};
}

/// Writes every figure of [`FIGURES`] for `cases` into `dir`.
pub fn all(dir: &Path, cases: &[CaseResult]) -> Result<()> {
    register_fonts();
    png_and_svg!(dir, "area_time", (1200, 750), area_plot, cases, false);
    png_and_svg!(dir, "area_distance", (1200, 750), area_plot, cases, true);
    let rows = cases.len() as u32;
    png_and_svg!(dir, "snapshots", (1500, 60 + 420 * rows), snapshots, cases);
    let (r, c) = grid(cases.len());
    png_and_svg!(dir, "energy", (720 * c, 60 + 460 * r), energy, cases);
    png_and_svg!(dir, "tension", (720 * c, 60 + 460 * r), tension, cases);
    Ok(())
}

/// Rows and columns of a panel grid for `n` cases.
fn grid(n: usize) -> (u32, u32) {
    match n {
        0 | 1 => (1, 1),
        2 => (1, 2),
        _ => (n.div_ceil(2) as u32, 2),
    }
}

fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 1.0, lo + 1.0)
    } else {
        (0.0, 1.0)
    }
}

/// Spread area against time (`distance` false) or against the centre of mass's
/// axial position, with the effective-working line of each distinct threshold.
fn area_plot<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, cases: &[CaseResult], distance: bool) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let x_of = |r: &netcast_core::sim::Row| if distance { r.com.position.z } else { r.t_s };
    let rows = || cases.iter().flat_map(|c| c.series.rows.iter());
    let (x0, x1) = span(rows().map(x_of));
    let thresholds: Vec<f64> = {
        let mut t: Vec<f64> =
            cases.iter().map(|c| c.scenario.metrics.effective_fraction * c.topology.design_area).collect();
        t.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        t
    };
    let design = cases.iter().map(|c| c.topology.design_area).fold(0.0, f64::max);
    let y1 = rows().map(|r| r.spread_area_m2).fold(design, f64::max) * 1.08;
    let (title, xdesc) = if distance {
        ("Spread area against distance travelled", "centre-of-mass axial position z (m)")
    } else {
        ("Spread area against time", "time t (s)")
    };
    let x0 = if distance { x0 } else { 0.0 };
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 30))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, 0.0..y1)?;
    axes(&mut chart, xdesc, "spread area (m²)", (18, 22), 235)?;
    for (k, c) in cases.iter().enumerate() {
        let col = colour(k);
        chart
            .draw_series(LineSeries::new(
                c.series.rows.iter().map(|r| (x_of(r), r.spread_area_m2)),
                col.stroke_width(2),
            ))?
            .label(c.name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], col.stroke_width(3)));
    }
    for &t in &thresholds {
        let frac = cases.first().map_or(0.8, |c| c.scenario.metrics.effective_fraction);
        chart
            .draw_series(DashedLineSeries::new(vec![(x0, t), (x1, t)], 12, 6, BLACK.stroke_width(2)))?
            .label(format!("effective working: {:.0}% of design area ({t:.0} m²)", frac * 100.0))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(2)));
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight, 18)?;
    Ok(())
}

/// One layer of the energy stack: name, colour and the term it shows.
type Layer = (&'static str, RGBColor, fn(&netcast_core::metrics::energy::EnergyBudget) -> f64);

/// The energy budget of each case as stacked areas, with the initial energy E0.
fn energy<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, cases: &[CaseResult]) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled("Energy budget (stacked)", (FONT, 30))?;
    let (r, c) = grid(cases.len());
    let layers: [Layer; 6] = [
        ("kinetic", RGBColor(31, 119, 180), |e| e.kinetic_j),
        ("elastic, threads", RGBColor(44, 160, 44), |e| e.elastic_threads_j),
        ("elastic, belts", RGBColor(188, 189, 34), |e| e.elastic_belts_j),
        ("thread damping", RGBColor(255, 127, 14), |e| e.damping_j),
        ("belt tearing", RGBColor(214, 39, 40), |e| e.tearing_j),
        ("tether brake", RGBColor(148, 103, 189), |e| e.brake_j),
    ];
    for (panel, case) in root.split_evenly((r as usize, c as usize)).iter().zip(cases) {
        let rows = &case.series.rows;
        let e0 = rows.first().map_or(1.0, |r| r.energy.initial_j);
        let top = rows.iter().map(|r| layers.iter().map(|l| l.2(&r.energy)).sum::<f64>()).fold(e0, f64::max);
        let t1 = rows.last().map_or(1.0, |r| r.t_s);
        let mut chart = ChartBuilder::on(panel)
            .caption(&case.name, (FONT, 24))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(75)
            .build_cartesian_2d(0.0..t1, 0.0..top * 1.12)?;
        axes(&mut chart, "time t (s)", "energy (J)", (16, 18), 235)?;
        // Draw the cumulative sums from the top layer down, each filled to zero.
        for n in (1..=layers.len()).rev() {
            let (name, col, _) = layers[n - 1];
            let pts = rows.iter().map(|r| (r.t_s, layers[..n].iter().map(|l| l.2(&r.energy)).sum::<f64>()));
            chart
                .draw_series(AreaSeries::new(pts, 0.0, col.mix(0.85)).border_style(col.stroke_width(1)))?
                .label(name)
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 18, y + 6)], col.filled()));
        }
        chart
            .draw_series(DashedLineSeries::new(vec![(0.0, e0), (t1, e0)], 10, 6, BLACK.stroke_width(2)))?
            .label("initial energy E0")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::LowerRight, 14)?;
    }
    Ok(())
}

/// The largest tension of each thread class over each output interval.
fn tension<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, cases: &[CaseResult]) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled("Largest tension in each thread class", (FONT, 30))?;
    let (r, c) = grid(cases.len());
    let all =
        || cases.iter().flat_map(|c| c.series.rows.iter()).flat_map(|r| ThreadClass::ALL.map(|k| r.max_tension.get(k)));
    let hi = all().fold(1e-3, f64::max) * 1.08;
    for (panel, case) in root.split_evenly((r as usize, c as usize)).iter().zip(cases) {
        let rows = &case.series.rows;
        let t1 = rows.last().map_or(1.0, |r| r.t_s);
        let mut chart = ChartBuilder::on(panel)
            .caption(&case.name, (FONT, 24))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(75)
            .build_cartesian_2d(0.0..t1, 0.0..hi)?;
        axes(&mut chart, "time t (s)", "largest tension (N)", (16, 18), 235)?;
        for class in ThreadClass::ALL {
            if rows.iter().all(|r| r.max_tension.get(class) <= 0.0) {
                continue;
            }
            let col = class_colour(class);
            let pts = rows.iter().map(|r| (r.t_s, r.max_tension.get(class)));
            chart
                .draw_series(LineSeries::new(pts, col.stroke_width(2)))?
                .label(class.name())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(3)));
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight, 14)?;
    }
    Ok(())
}

/// Colour of snapshot `k` of `n`: light blue at launch to dark blue at the end.
fn time_colour(k: usize, n: usize) -> RGBColor {
    let f = if n > 1 { k as f64 / (n - 1) as f64 } else { 1.0 };
    let mix = |a: f64, b: f64| (a + (b - a) * f) as u8;
    RGBColor(mix(150.0, 8.0), mix(200.0, 29.0), mix(240.0, 88.0))
}

/// The thread segments of a snapshot that are out of the mechanism, as point pairs.
fn segments(topo: &Topology, s: &Snapshot) -> Vec<(DVec3, DVec3, ThreadClass)> {
    let vis = topo.visible(s.released);
    topo.links
        .iter()
        .filter(|(a, b, _)| vis[*a] && vis[*b])
        .map(|&(a, b, c)| (s.position[a], s.position[b], c))
        .collect()
}

/// Fig. 13: for each case, the net at every snapshot time seen from the side (x
/// against the launch axis z) and from the front (y against x, along the axis; edge
/// lines, diagonals and risers only, so that the snapshots stay apart).
fn snapshots<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, cases: &[CaseResult]) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let root = root.titled("Net snapshots at equal time steps (colour: light = launch, dark = end)", (FONT, 26))?;
    let rows = root.split_evenly((cases.len().max(1), 1));
    // Common ranges over all cases, so that rows compare.
    let pts = || cases.iter().flat_map(|c| c.snapshots.iter().flat_map(move |s| net_points(&c.topology, s)));
    let (z0, z1) = span(pts().map(|p| p.z));
    let r = pts().map(|p| p.x.abs().max(p.y.abs())).fold(1.0, f64::max) * 1.05;
    for (row, case) in rows.iter().zip(cases) {
        let (side, front) = row.split_horizontally(row.dim_in_pixel().0 as i32 - 440);
        let n = case.snapshots.len();
        let mut chart = ChartBuilder::on(&side)
            .caption(format!("{}: side view", case.name), (FONT, 22))
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(65)
            .build_cartesian_2d((z0 - 1.0)..(z1 + 1.0), -r..r)?;
        axes(&mut chart, "axial position z (m)", "x (m)", (16, 18), 240)?;
        for (k, s) in case.snapshots.iter().enumerate() {
            let col = time_colour(k, n);
            let segs = segments(&case.topology, s);
            chart.draw_series(segs.iter().map(|(a, b, c)| {
                let style = if *c == ThreadClass::Tether {
                    RGBColor(160, 160, 160).stroke_width(1)
                } else {
                    col.stroke_width(1)
                };
                PathElement::new(vec![(a.z, a.x), (b.z, b.x)], style)
            }))?;
        }
        let mut chart = ChartBuilder::on(&front)
            .caption(format!("{}: front view", case.name), (FONT, 22))
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(-r..r, -r..r)?;
        axes(&mut chart, "x (m)", "y (m)", (16, 18), 240)?;
        for (k, s) in case.snapshots.iter().enumerate() {
            let col = time_colour(k, n);
            let segs = segments(&case.topology, s);
            chart.draw_series(
                segs.iter()
                    .filter(|(_, _, c)| matches!(c, ThreadClass::Edge | ThreadClass::Diagonal | ThreadClass::Riser))
                    .map(|(a, b, _)| PathElement::new(vec![(a.x, a.y), (b.x, b.y)], col.stroke_width(1))),
            )?;
        }
    }
    Ok(())
}

/// Positions of the net and pilot masses in a snapshot.
fn net_points<'a>(topo: &'a Topology, s: &'a Snapshot) -> impl Iterator<Item = DVec3> + 'a {
    s.position[..topo.net_and_pilots].iter().copied()
}

/// Oblique projection of the animation: turned 35 degrees about the launch axis,
/// seen from 20 degrees below the z = const plane, with z up.
fn project(p: DVec3) -> (f64, f64) {
    let (sa, ca) = 35f64.to_radians().sin_cos();
    let (se, ce) = 20f64.to_radians().sin_cos();
    let u = p.x * ca - p.y * sa;
    let depth = p.x * sa + p.y * ca;
    (u, p.z * ce + depth * se)
}

/// The animated GIF of a case's deployment in an oblique 3D view.
pub fn animation(path: &Path, case: &CaseResult) -> Result<()> {
    register_fonts();
    let frames = &case.animation;
    let step_s = match &frames[..] {
        [a, b, ..] => b.t_s - a.t_s,
        _ => 0.1,
    };
    let delay_ms = ((step_s * 1000.0).round() as u32).clamp(20, 1000);
    let draw =
        || -> DrawResult {
            let root = BitMapBackend::gif(path, (640, 640), delay_ms)?.into_drawing_area();
            let projected = || {
                frames.iter().flat_map(|s| {
                    let vis = case.topology.visible(s.released);
                    s.position.iter().zip(vis).filter(|(_, v)| *v).map(|(p, _)| project(*p)).collect::<Vec<_>>()
                })
            };
            let (u0, u1) = span(projected().map(|p| p.0));
            let (v0, v1) = span(projected().map(|p| p.1));
            let half = (u1 - u0).max(v1 - v0) * 0.55;
            let (uc, vc) = ((u0 + u1) / 2.0, (v0 + v1) / 2.0);
            for s in frames {
                root.fill(&WHITE)?;
                let mut chart = ChartBuilder::on(&root)
                    .caption(format!("{}: t = {:.2} s (oblique view, launch axis z up)", case.name, s.t_s), (FONT, 20))
                    .margin(10)
                    .build_cartesian_2d((uc - half)..(uc + half), (vc - half)..(vc + half))?;
                let segs = segments(&case.topology, s);
                chart.draw_series(segs.iter().map(|(a, b, c)| {
                    PathElement::new(vec![project(*a), project(*b)], class_colour(*c).stroke_width(1))
                }))?;
                let pilots = case
                    .topology
                    .kinds
                    .iter()
                    .enumerate()
                    .filter(|(_, k)| matches!(k, netcast_core::model::NodeKind::Pilot(_)));
                chart.draw_series(pilots.map(|(i, _)| Circle::new(project(s.position[i]), 4, RED.filled())))?;
                chart.draw_series(std::iter::once(Circle::new(project(DVec3::ZERO), 5, BLACK.filled())))?;
                root.present()?;
            }
            Ok(())
        };
    draw().map_err(|e| Error::write(path, e))
}
