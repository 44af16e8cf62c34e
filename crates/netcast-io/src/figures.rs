//! The figures, each in PNG and SVG, and the animated GIF, drawn with plotters.
//!
//! Every figure takes a slice of cases: one case for a single run, several for
//! `paper` and `compare`, where the curves are overlaid (areas) or set in panels
//! (energy, tension, snapshots). Text uses DejaVu Sans, embedded from
//! `assets/fonts` (plotters is built without font discovery).

use crate::case::CaseResult;
use crate::ensemble::{Ensemble, Flight, Stats, Status};
use crate::error::{Error, Result};
use crate::record::{Snapshot, Topology};
use glam::DVec3;
use netcast_core::ThreadClass;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::io::Write;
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
    axes_with(chart, x_desc, y_desc, sizes, grey, None)
}

/// [`axes`], with the y tick labels written by `y_format` when one is given.
fn axes_with<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x_desc: &str,
    y_desc: &str,
    sizes: (u32, u32),
    grey: u8,
    y_format: Option<&dyn Fn(&f64) -> String>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, sizes.0))
        .axis_desc_style((FONT, sizes.1))
        .light_line_style(RGBColor(grey, grey, grey));
    if let Some(f) = y_format {
        mesh.y_label_formatter(f);
    }
    mesh.draw()?;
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
///
/// Each file is drawn whole or not at all: into a temporary file beside it
/// ([`crate::outdir::temporary_file`]), renamed into place once drawn and removed
/// if the drawing fails. A study draws its figures in its own folder, over those of
/// an earlier run: a failed write (a full disk) keeps the earlier figure whole.
#[macro_export]
macro_rules! png_and_svg {
    ($dir:expr, $stem:expr, $size:expr, $draw:ident, $($arg:expr),*) => {{
        $crate::figures::register_fonts();
        std::fs::create_dir_all($dir).map_err(|e| Error::write($dir, e))?;
        let png = $dir.join(format!("{}.png", $stem));
        let tmp = $crate::outdir::temporary_file(&png);
        let drawn: std::result::Result<(), Error> = (|| {
            let root = BitMapBackend::new(&tmp, $size).into_drawing_area();
            $draw(&root, $($arg),*).map_err(|e| Error::write(&png, e))?;
            root.present().map_err(|e| Error::write(&png, e))
        })();
        $crate::figures::put_in_place(&tmp, &png, drawn, |e| Error::write(&png, e))?;
        let svg = $dir.join(format!("{}.svg", $stem));
        let tmp = $crate::outdir::temporary_file(&svg);
        let drawn: std::result::Result<(), Error> = (|| {
            let root = SVGBackend::new(&tmp, $size).into_drawing_area();
            $draw(&root, $($arg),*).map_err(|e| Error::write(&svg, e))?;
            root.present().map_err(|e| Error::write(&svg, e))
        })();
        $crate::figures::put_in_place(&tmp, &svg, drawn, |e| Error::write(&svg, e))?;
    }};
}

/// The end of a figure drawn into the temporary file `tmp` ([`png_and_svg!`]):
/// renamed over `path` if `drawn` is Ok, else removed (as it is when the rename
/// fails, whose error `rename_error` turns into the caller's).
pub fn put_in_place<E>(
    tmp: &Path,
    path: &Path,
    drawn: std::result::Result<(), E>,
    rename_error: impl FnOnce(std::io::Error) -> E,
) -> std::result::Result<(), E> {
    let renamed = drawn.and_then(|()| std::fs::rename(tmp, path).map_err(rename_error));
    if renamed.is_err() {
        let _ = std::fs::remove_file(tmp);
    }
    renamed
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
            .legend(|(x, y)| DashedPathElement::new(vec![(x, y), (x + 24, y)], 7, 4, BLACK.stroke_width(2)));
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
            .legend(|(x, y)| DashedPathElement::new(vec![(x, y), (x + 18, y)], 5, 3, BLACK.stroke_width(2)));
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

/// Colour of the target at snapshot `k` of `n`: light to dark orange.
fn target_colour(k: usize, n: usize) -> RGBColor {
    let f = if n > 1 { k as f64 / (n - 1) as f64 } else { 1.0 };
    let mix = |a: f64, b: f64| (a + (b - a) * f) as u8;
    RGBColor(mix(250.0, 170.0), mix(200.0, 70.0), mix(140.0, 0.0))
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
            let outline = s.target_outline(&case.topology);
            chart.draw_series(outline.iter().map(|l| {
                PathElement::new(l.iter().map(|p| (p.z, p.x)).collect::<Vec<_>>(), target_colour(k, n).stroke_width(2))
            }))?;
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
            let outline = s.target_outline(&case.topology);
            chart.draw_series(outline.iter().map(|l| {
                PathElement::new(l.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>(), target_colour(k, n).stroke_width(2))
            }))?;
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
    const SIZE: (u32, u32) = (640, 640);
    let draw = || -> DrawResult {
        let file = std::io::BufWriter::new(std::fs::File::create(path)?);
        let mut gif = gif::Encoder::new(file, SIZE.0 as u16, SIZE.1 as u16, &[])?;
        gif.set_repeat(gif::Repeat::Infinite)?;
        let mut rgb = vec![0u8; 3 * (SIZE.0 * SIZE.1) as usize];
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
            {
                let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
                root.fill(&WHITE)?;
                let mut chart = ChartBuilder::on(&root)
                    .caption(format!("{}: t = {:.2} s (oblique view, launch axis z up)", case.name, s.t_s), (FONT, 20))
                    .margin(10)
                    .build_cartesian_2d((uc - half)..(uc + half), (vc - half)..(vc + half))?;
                let outline = s.target_outline(&case.topology);
                chart.draw_series(outline.iter().map(|l| {
                    PathElement::new(
                        l.iter().map(|p| project(*p)).collect::<Vec<_>>(),
                        RGBColor(200, 90, 0).stroke_width(2),
                    )
                }))?;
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
            let mut frame = gif_frame(SIZE, &rgb);
            frame.delay = ((delay_ms + 5) / 10) as u16;
            gif.write_frame(&frame)?;
        }
        gif.into_inner()?.flush()?;
        Ok(())
    };
    draw().map_err(|e| Error::write(path, e))
}

/// One GIF frame of an RGB image (3 bytes a pixel, rows top down). A frame with at
/// most 256 colours keeps them exactly. One with more (every frame of the
/// animation: the anti-aliased text and lines blend their colours into the white
/// ground) gets the 256 most frequent colours as its palette, ties
/// broken by the colour's value, and every other colour becomes its nearest
/// palette colour by squared RGB distance (the lowest index on a tie): the figure's
/// own colours stay exact and only rare blends move. The same image gives the same
/// bytes. (plotters' GIF backend quantised each frame with NeuQuant at speed 10,
/// which took some 40 % of a reference `netcast run`.)
pub fn gif_frame(size: (u32, u32), rgb: &[u8]) -> gif::Frame<'static> {
    use std::collections::HashMap;
    assert_eq!(rgb.len(), 3 * size.0 as usize * size.1 as usize, "an RGB image of the given size");
    let colour = |px: &[u8]| [px[0], px[1], px[2]];
    // How often each colour appears; runs of one colour (mostly the white
    // ground) count without a lookup.
    let mut count: HashMap<[u8; 3], u32> = HashMap::new();
    let mut pixels = rgb.chunks_exact(3).map(colour).peekable();
    while let Some(c) = pixels.next() {
        let mut n = 1;
        while pixels.next_if_eq(&c).is_some() {
            n += 1;
        }
        *count.entry(c).or_default() += n;
    }
    let mut by_count: Vec<([u8; 3], u32)> = count.into_iter().collect();
    by_count.sort_unstable_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let palette: Vec<[u8; 3]> = by_count.iter().take(256).map(|&(c, _)| c).collect();
    let distance = |a: [u8; 3], b: [u8; 3]| -> u32 { (0..3).map(|k| (a[k] as i32 - b[k] as i32).pow(2) as u32).sum() };
    let index: HashMap<[u8; 3], u8> = by_count
        .iter()
        .enumerate()
        .map(|(i, &(c, _))| {
            let nearest = if i < 256 {
                i
            } else {
                (0..palette.len()).min_by_key(|&j| (distance(c, palette[j]), j)).expect("a palette of 256")
            };
            (c, nearest as u8)
        })
        .collect();
    let mut buffer = Vec::with_capacity(rgb.len() / 3);
    let mut last: Option<([u8; 3], u8)> = None;
    for c in rgb.chunks_exact(3).map(colour) {
        let i = match last {
            Some((lc, li)) if lc == c => li,
            _ => index[&c],
        };
        last = Some((c, i));
        buffer.push(i);
    }
    gif::Frame {
        width: size.0 as u16,
        height: size.1 as u16,
        buffer: buffer.into(),
        palette: Some(palette.concat()),
        ..gif::Frame::default()
    }
}

/// The figures of an ensemble: file stem and caption.
pub const ENSEMBLE_FIGURES: [(&str, &str); 3] = [
    ("ensemble_area_time", "Spread area against time: every flight, the median and the 5-95 % band"),
    ("ensemble_hist_effective_time", "Effective working time of the flights"),
    ("ensemble_hist_peak_area", "First-opening peak area of the flights"),
];

/// Writes every figure of [`ENSEMBLE_FIGURES`] for `ensembles` (one panel each) into `dir`.
pub fn ensemble(dir: &Path, ensembles: &[Ensemble]) -> Result<()> {
    register_fonts();
    let (r, c) = grid(ensembles.len());
    let size = if ensembles.len() == 1 { (1200, 750) } else { (720 * c, 60 + 460 * r) };
    png_and_svg!(dir, "ensemble_area_time", size, ensemble_area, ensembles);
    let hist = if ensembles.len() == 1 { (1000, 650) } else { (720 * c, 60 + 420 * r) };
    let time = ("effective_time_s", "effective working time (s)", "Effective working time");
    png_and_svg!(dir, "ensemble_hist_effective_time", hist, ensemble_histogram, ensembles, time);
    let peak = ("peak_area_m2", "first-opening peak area (m²)", "First-opening peak area");
    png_and_svg!(dir, "ensemble_hist_peak_area", hist, ensemble_histogram, ensembles, peak);
    Ok(())
}

/// The panels of a figure: the whole area with the title for one ensemble (the
/// title then goes on the chart), or a titled grid of panels.
fn panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    n: usize,
) -> std::result::Result<Vec<DrawingArea<DB, Shift>>, Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    if n == 1 {
        return Ok(vec![root.clone()]);
    }
    let (r, c) = grid(n);
    Ok(root.titled(title, (FONT, 30))?.split_evenly((r as usize, c as usize)))
}

/// Spread area against time of every flight of each ensemble (thin lines), with
/// the median and the 5-95 % band over the flights that ended well, and the
/// effective-working line.
fn ensemble_area<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, ensembles: &[Ensemble]) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let title = "Spread area against time: every flight, median and 5-95 % band";
    let areas = || ensembles.iter().flat_map(|e| e.flights.iter().flat_map(|f| f.area.iter()));
    let t1 = areas().map(|p| p.0).fold(0.0, f64::max).max(1e-3);
    let design = ensembles.iter().map(|e| e.scenario.net.design_area).fold(0.0, f64::max);
    let one = ensembles.len() == 1;
    // Head room for the legend above the curves.
    let y1 = areas().map(|p| p.1).fold(design, f64::max) * if one { 1.3 } else { 1.4 };
    let (label, title_size) = if one { ((18, 22), 30) } else { ((16, 18), 22) };
    for (k, (panel, e)) in panels(root, title, ensembles.len())?.iter().zip(ensembles).enumerate() {
        let col = colour(k);
        let ok: Vec<&Flight> = e.flights.iter().filter(|f| f.status == Status::Ok).collect();
        let caption = format!(
            "{}{} ({} flights{})",
            if one { "Spread area against time: " } else { "" },
            e.name,
            e.flights.len(),
            if e.failed() > 0 { format!(", {} failed", e.failed()) } else { String::new() }
        );
        let mut chart = ChartBuilder::on(panel)
            .caption(caption, (FONT, title_size))
            .margin(if one { 20 } else { 15 })
            .x_label_area_size(if one { 60 } else { 50 })
            .y_label_area_size(if one { 80 } else { 75 })
            .build_cartesian_2d(0.0..t1, 0.0..y1)?;
        axes(&mut chart, "time t (s)", "spread area (m²)", label, 235)?;
        let thin = RGBColor(110, 110, 110).mix(0.4).stroke_width(1);
        for (i, f) in ok.iter().enumerate() {
            let s = chart.draw_series(LineSeries::new(f.area.iter().copied(), thin))?;
            if i == 0 {
                s.label(format!("each flight ({})", ok.len()))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], thin));
            }
        }
        let band = e.area_band();
        let mut outline: Vec<(f64, f64)> = band.iter().map(|b| (b.0, b.3)).collect();
        outline.extend(band.iter().rev().map(|b| (b.0, b.1)));
        if !band.is_empty() {
            chart
                .draw_series(std::iter::once(Polygon::new(outline, col.mix(0.3).filled())))?
                .label("5-95 % band of the flights")
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 24, y + 6)], col.mix(0.3).filled()));
        }
        chart
            .draw_series(LineSeries::new(band.iter().map(|b| (b.0, b.2)), col.stroke_width(3)))?
            .label("median")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], col.stroke_width(3)));
        for edge in [1, 3] {
            let pts = band.iter().map(move |b| (b.0, if edge == 1 { b.1 } else { b.3 }));
            chart.draw_series(LineSeries::new(pts, col.mix(0.8).stroke_width(1)))?;
        }
        let frac = e.scenario.metrics.effective_fraction;
        let t = frac * e.scenario.net.design_area;
        chart
            .draw_series(DashedLineSeries::new(vec![(0.0, t), (t1, t)], 12, 6, BLACK.stroke_width(2)))?
            .label(format!("effective working: {:.0}% of design area ({t:.0} m²)", frac * 100.0))
            .legend(|(x, y)| DashedPathElement::new(vec![(x, y), (x + 24, y)], 7, 4, BLACK.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::UpperRight, if one { 18 } else { 14 })?;
    }
    Ok(())
}

/// A histogram of one metric over the flights of each ensemble, on common bins,
/// with the median and the 5 % and 95 % quantiles marked. `metric` is (name, axis
/// title, figure title).
fn ensemble_histogram<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    ensembles: &[Ensemble],
    metric: (&str, &str, &str),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (name, x_desc, title) = metric;
    let values: Vec<Vec<f64>> =
        ensembles.iter().map(|e| e.values_of(name).into_iter().filter(|v| v.is_finite()).collect()).collect();
    let total: usize = values.iter().map(Vec::len).sum();
    let bins = ((2.0 * (total as f64).sqrt()).ceil() as usize).clamp(8, 40);
    let (lo, hi) = values.iter().flatten().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let (lo, hi) = if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi > lo {
        (lo, hi)
    } else {
        let pad = 0.05 * lo.abs().max(1e-3);
        (lo - pad, hi + pad)
    };
    let w = (hi - lo) / bins as f64;
    let counts: Vec<Vec<usize>> = values
        .iter()
        .map(|v| {
            let mut c = vec![0usize; bins];
            for &x in v {
                c[(((x - lo) / w).floor().max(0.0) as usize).min(bins - 1)] += 1;
            }
            c
        })
        .collect();
    // Head room for the legend above the bars.
    let top = counts.iter().flatten().copied().max().unwrap_or(1) as f64 * 1.5 + 0.5;
    let one = ensembles.len() == 1;
    for (k, ((panel, e), (v, c))) in
        panels(root, title, ensembles.len())?.iter().zip(ensembles).zip(values.iter().zip(&counts)).enumerate()
    {
        let col = colour(k);
        let s = Stats::of(v);
        let caption = format!(
            "{}{}: mean {} (95 % CI), {} flights",
            if one { format!("{title}, ") } else { String::new() },
            e.name,
            plus_minus(s.mean, s.half_width()),
            s.n
        );
        let mut chart = ChartBuilder::on(panel)
            .caption(caption, (FONT, if one { 24 } else { 20 }))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(65)
            .build_cartesian_2d(lo..hi, 0.0..top)?;
        let whole = |y: &f64| if (y - y.round()).abs() < 1e-9 { format!("{y:.0}") } else { String::new() };
        axes_with(&mut chart, x_desc, "flights", (16, 18), 235, Some(&whole))?;
        chart
            .draw_series(c.iter().enumerate().map(|(b, &n)| {
                let a = lo + w * b as f64;
                Rectangle::new([(a, 0.0), (a + w, n as f64)], col.mix(0.75).filled())
            }))?
            .label("flights in the bin")
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 18, y + 6)], col.mix(0.75).filled()));
        chart.draw_series(c.iter().enumerate().filter(|(_, &n)| n > 0).map(|(b, &n)| {
            let a = lo + w * b as f64;
            Rectangle::new([(a, 0.0), (a + w, n as f64)], WHITE.stroke_width(1))
        }))?;
        if s.n > 0 {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(s.p50, 0.0), (s.p50, top)],
                    BLACK.stroke_width(2),
                )))?
                .label(format!("median {}", short(s.p50)))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
            for (i, q) in [s.p05, s.p95].into_iter().enumerate() {
                let line =
                    chart.draw_series(DashedLineSeries::new(vec![(q, 0.0), (q, top)], 8, 5, BLACK.stroke_width(1)))?;
                if i == 0 {
                    line.label(format!("5 % and 95 %: {} and {}", short(s.p05), short(s.p95))).legend(|(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + 18, y)], 5, 3, BLACK.stroke_width(1))
                    });
                }
            }
        }
        // The legend on the side away from the bulk of the flights.
        let side =
            if s.p50 > 0.5 * (lo + hi) { SeriesLabelPosition::UpperLeft } else { SeriesLabelPosition::UpperRight };
        legend(&mut chart, side, 14)?;
    }
    Ok(())
}

/// `mean ± half`, both to the decimals of two significant digits of `half`.
fn plus_minus(mean: f64, half: f64) -> String {
    if !half.is_finite() || half <= 0.0 {
        return short(mean);
    }
    let digits = (1 - half.log10().floor() as i32).max(0) as usize;
    format!("{mean:.digits$} ± {half:.digits$}")
}

/// A number with four significant digits, for captions.
fn short(x: f64) -> String {
    if !x.is_finite() {
        return "-".into();
    }
    let digits = if x == 0.0 { 0 } else { (3 - x.abs().log10().floor() as i32).max(0) as usize };
    format!("{x:.digits$}")
}
