//! The study figures, each as PNG and SVG, drawn with plotters. Text uses the DejaVu
//! Sans that netcast-io embeds (plotters is built without font discovery).

use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

use netcast_io::figures::{legend, DrawResult, FONT, PALETTE};
use netcast_io::png_and_svg;

const BLUE_: RGBColor = RGBColor(31, 119, 180);
const RED_: RGBColor = RGBColor(214, 39, 40);
const GREY_: RGBColor = RGBColor(170, 170, 170);

/// A file-name-safe form of a key or metric name.
pub fn stem(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' { c } else { '_' }).collect()
}

/// A padded span of values (never empty).
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1e-9) };
    (lo - pad, hi + pad)
}

/// A scatter of `y` against `x`, one series per group (`(label, points)`).
pub fn scatter(
    dir: &Path,
    stem: &str,
    title: &str,
    x: &str,
    y: &str,
    groups: &[(String, Vec<(f64, f64)>)],
) -> Result<()> {
    png_and_svg!(dir, stem, (900, 620), draw_scatter, title, x, y, groups);
    Ok(())
}

fn draw_scatter<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x: &str,
    y: &str,
    groups: &[(String, Vec<(f64, f64)>)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    {
        root.fill(&WHITE)?;
        let (x0, x1) = span(groups.iter().flat_map(|g| g.1.iter().map(|p| p.0)));
        let (y0, y1) = span(groups.iter().flat_map(|g| g.1.iter().map(|p| p.1)));
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 22))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart.configure_mesh().x_desc(x).y_desc(y).label_style((FONT, 15)).draw()?;
        for (k, (label, pts)) in groups.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            let s = chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
            if groups.len() > 1 {
                s.label(label.as_str()).legend(move |(a, b)| Circle::new((a + 8, b), 4, c.filled()));
            }
        }
        if groups.len() > 1 {
            // plotters' default place for a legend
            legend(&mut chart, SeriesLabelPosition::MiddleRight, 14)?;
        }
        Ok(())
    }
}

/// A colour from a perceptual map (viridis, by its anchors), t in [0, 1].
fn viridis(t: f64) -> RGBColor {
    const A: [(f64, f64, f64); 5] =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let s = t * 4.0;
    let i = (s.floor() as usize).min(3);
    let f = s - i as f64;
    let (a, b) = (A[i], A[i + 1]);
    let m = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

/// A heat map of `values[i][j]` over the grid `xs[i]` x `ys[j]` (None: no value).
pub fn heatmap(
    dir: &Path,
    stem: &str,
    title: &str,
    (xk, xs): (&str, &[f64]),
    (yk, ys): (&str, &[f64]),
    values: &[Vec<Option<f64>>],
) -> Result<()> {
    png_and_svg!(dir, stem, (900, 720), draw_heatmap, title, (xk, xs), (yk, ys), values);
    Ok(())
}

fn draw_heatmap<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    (xk, xs): (&str, &[f64]),
    (yk, ys): (&str, &[f64]),
    values: &[Vec<Option<f64>>],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    {
        root.fill(&WHITE)?;
        let (lo, hi) = span(values.iter().flatten().flatten().copied());
        let (lo, hi) = (lo + (hi - lo) / 22.0, hi - (hi - lo) / 22.0); // undo the padding
        let (nx, ny) = (xs.len(), ys.len());
        let mut chart = ChartBuilder::on(root)
            .caption(format!("{title}  (colour: {lo:.4} .. {hi:.4})"), (FONT, 20))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(-0.5f64..nx as f64 - 0.5, -0.5f64..ny as f64 - 0.5)?;
        // Cells are centred on whole numbers; label only those.
        let fmt = |v: &[f64], p: &f64| {
            let i = p.round();
            if (p - i).abs() < 1e-9 && i >= 0.0 {
                v.get(i as usize).map_or(String::new(), |x| format!("{x}"))
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(xk)
            .y_desc(yk)
            .x_labels(nx + 1)
            .y_labels(ny + 1)
            .x_label_formatter(&|p| fmt(xs, p))
            .y_label_formatter(&|p| fmt(ys, p))
            .label_style((FONT, 14))
            .draw()?;
        for (i, column) in values.iter().enumerate().take(nx) {
            for (j, cell) in column.iter().enumerate().take(ny) {
                let (x, y) = (i as f64 - 0.5, j as f64 - 0.5);
                match *cell {
                    Some(v) => {
                        let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
                        chart.draw_series(std::iter::once(Rectangle::new(
                            [(x, y), (x + 1.0, y + 1.0)],
                            viridis(t).filled(),
                        )))?;
                        if nx <= 12 && ny <= 12 {
                            let ink = if t > 0.6 { BLACK } else { WHITE };
                            chart.draw_series(std::iter::once(Text::new(
                                format!("{v:.3}"),
                                (x + 0.25, y + 0.55),
                                (FONT, 13).into_font().color(&ink),
                            )))?;
                        }
                    }
                    None => {
                        chart.draw_series(std::iter::once(Rectangle::new(
                            [(x, y), (x + 1.0, y + 1.0)],
                            GREY_.filled(),
                        )))?;
                    }
                }
            }
        }
        Ok(())
    }
}

/// A histogram of values with `bins` bins, with the quantiles marked.
pub fn histogram(dir: &Path, stem: &str, title: &str, x: &str, values: &[f64], marks: &[(String, f64)]) -> Result<()> {
    png_and_svg!(dir, stem, (900, 620), draw_histogram, title, x, values, marks);
    Ok(())
}

fn draw_histogram<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x: &str,
    values: &[f64],
    marks: &[(String, f64)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    {
        root.fill(&WHITE)?;
        let bins = ((values.len() as f64).sqrt().ceil() as usize).clamp(5, 40);
        let (mut lo, mut hi) = span(values.iter().copied());
        if values.len() > 1 {
            let (a, b) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            if b > a {
                (lo, hi) = (a, b);
            }
        }
        let w = (hi - lo) / bins as f64;
        let mut counts = vec![0usize; bins];
        for &v in values {
            let k = (((v - lo) / w).floor().max(0.0) as usize).min(bins - 1);
            counts[k] += 1;
        }
        let top = *counts.iter().max().unwrap_or(&1) as f64 * 1.1 + 0.5;
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 22))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d(lo..hi, 0f64..top)?;
        chart.configure_mesh().x_desc(x).y_desc("runs").label_style((FONT, 15)).draw()?;
        chart.draw_series(counts.iter().enumerate().map(|(k, &c)| {
            let a = lo + w * k as f64;
            Rectangle::new([(a, 0.0), (a + w, c as f64)], BLUE_.mix(0.7).filled())
        }))?;
        for (label, q) in marks {
            chart.draw_series(std::iter::once(PathElement::new(vec![(*q, 0.0), (*q, top)], RED_.stroke_width(2))))?;
            chart.draw_series(std::iter::once(Text::new(label.clone(), (*q, top * 0.97), (FONT, 13))))?;
        }
        Ok(())
    }
}

/// The Pareto front: every feasible evaluation in grey, the front in red;
/// `connect` joins the front's points (for a front of exactly two objectives).
pub fn pareto(
    dir: &Path,
    stem: &str,
    title: &str,
    (x, y): (&str, &str),
    all: &[(f64, f64)],
    front: &[(f64, f64)],
    connect: bool,
) -> Result<()> {
    png_and_svg!(dir, stem, (900, 620), draw_pareto, title, x, y, all, front, connect);
    Ok(())
}

fn draw_pareto<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x: &str,
    y: &str,
    all: &[(f64, f64)],
    front: &[(f64, f64)],
    connect: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    {
        root.fill(&WHITE)?;
        let (x0, x1) = span(all.iter().chain(front).map(|p| p.0));
        let (y0, y1) = span(all.iter().chain(front).map(|p| p.1));
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 22))
            .margin(14)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart.configure_mesh().x_desc(x).y_desc(y).label_style((FONT, 15)).draw()?;
        chart
            .draw_series(all.iter().map(|&p| Circle::new(p, 3, GREY_.filled())))?
            .label("evaluated (feasible)")
            .legend(|(a, b)| Circle::new((a + 8, b), 3, GREY_.filled()));
        let mut f = front.to_vec();
        f.sort_by(|a, b| a.0.total_cmp(&b.0));
        if connect {
            chart.draw_series(std::iter::once(PathElement::new(f.clone(), RED_.mix(0.5).stroke_width(1))))?;
        }
        chart
            .draw_series(f.iter().map(|&p| Circle::new(p, 5, RED_.filled())))?
            .label("Pareto set")
            .legend(|(a, b)| Circle::new((a + 8, b), 5, RED_.filled()));
        // plotters' default place for a legend
        legend(&mut chart, SeriesLabelPosition::MiddleRight, 14)?;
        Ok(())
    }
}

/// Sobol indices as bars: for each parameter its first-order (blue) and total (red)
/// index, each with its 95 % interval as a whisker.
pub fn sensitivity(
    dir: &Path,
    stem: &str,
    title: &str,
    parameters: &[String],
    indices: &[crate::sensitivity::Indices],
) -> Result<()> {
    png_and_svg!(dir, stem, (1000, 620), draw_sensitivity, title, parameters, indices);
    Ok(())
}

fn draw_sensitivity<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    parameters: &[String],
    indices: &[crate::sensitivity::Indices],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    {
        root.fill(&WHITE)?;
        let n = parameters.len();
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let top = indices
            .iter()
            .flat_map(|i| [i.first_ci[1], i.total_ci[1], i.first, i.total])
            .filter(|v| v.is_finite())
            .fold(1.0f64, f64::max)
            * 1.05;
        let bottom = indices
            .iter()
            .flat_map(|i| [i.first_ci[0], i.total_ci[0]])
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::min)
            * 1.05;
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 20))
            .margin(14)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..n as f64, bottom..top)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n * 2 + 1)
            .x_label_formatter(&|x| {
                let k = x.floor() as usize;
                if (x - k as f64 - 0.5).abs() < 1e-9 && k < n {
                    parameters[k].clone()
                } else {
                    String::new()
                }
            })
            .x_label_style((FONT, 13))
            .y_desc("index")
            .label_style((FONT, 15))
            .draw()?;
        for (k, ix) in indices.iter().enumerate() {
            let x = k as f64;
            for (off, value, ci, colour) in [(0.15, ix.first, ix.first_ci, BLUE_), (0.55, ix.total, ix.total_ci, RED_)]
            {
                let v = finite(value);
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x + off, 0.0), (x + off + 0.3, v)],
                    colour.mix(0.75).filled(),
                )))?;
                if ci.iter().all(|c| c.is_finite()) {
                    let mid = x + off + 0.15;
                    chart.draw_series(std::iter::once(PathElement::new(
                        vec![(mid, ci[0]), (mid, ci[1])],
                        BLACK.stroke_width(2),
                    )))?;
                }
            }
        }
        chart
            .draw_series(std::iter::once(Rectangle::new([(0.0, 0.0), (0.0, 0.0)], BLUE_.mix(0.75).filled())))?
            .label("first order S_i")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], BLUE_.mix(0.75).filled()));
        chart
            .draw_series(std::iter::once(Rectangle::new([(0.0, 0.0), (0.0, 0.0)], RED_.mix(0.75).filled())))?
            .label("total ST_i")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], RED_.mix(0.75).filled()));
        legend(&mut chart, SeriesLabelPosition::UpperRight, 14)?;
        Ok(())
    }
}
