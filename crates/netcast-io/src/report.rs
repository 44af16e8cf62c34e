//! The comparison table (printed by the commands) and `report.md`, the one file
//! that holds the whole result: the table and every figure.

use crate::case::CaseResult;
use crate::ensemble::{describe, Difference, Ensemble, Stats};
use crate::error::{Error, Result};
use crate::figures::{ENSEMBLE_FIGURES, FIGURES};
use std::fmt::Write;
use std::path::Path;

/// The comparison table of the cases, in Markdown.
pub fn table(cases: &[CaseResult]) -> String {
    let mut s = String::from(
        "| case | peak area (m^2) | peak time (s) | max area (m^2) | effective time (s) | effective distance (m) \
         | energy closure (end) | max closure | step (s) | wall (s) |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for c in cases {
        let m = &c.summary;
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.3} | {:.2} | {:.3} | {:.3} | {:.2e} | {:.2e} | {:.3e} | {:.2} |",
            c.name,
            m.peak_area_m2,
            m.peak_time_s,
            m.max_area_m2,
            m.effective_time_s,
            m.effective_distance_m,
            m.energy.closure_rel,
            m.max_closure_rel,
            m.dt_s,
            c.wall_s
        );
    }
    s
}

/// The metrics of the ensemble tables: (summary key, column title, decimals).
pub const HEADLINE: [(&str, &str, usize); 3] = [
    ("effective_time_s", "effective time (s)", 3),
    ("effective_distance_m", "effective distance (m)", 3),
    ("peak_area_m2", "peak area (m^2)", 2),
];

fn mean_ci(s: &Stats, digits: usize) -> String {
    if s.n == 0 {
        return "-".into();
    }
    if !s.half_width().is_finite() {
        return format!("{:.digits$}", s.mean);
    }
    format!("{:.digits$} ± {:.digits$}", s.mean, s.half_width())
}

/// The ensemble table of the cases, in Markdown: flights that ended well and, for
/// each headline metric, mean ± half-width of the 95 % confidence interval, and the
/// 5-95 % range of the effective time.
pub fn ensemble_table(ensembles: &[Ensemble]) -> String {
    let mut s = String::from("| case | flights ok |");
    for (_, title, _) in HEADLINE {
        let _ = write!(s, " {title} |");
    }
    s.push_str(" effective time p05 - p95 (s) |\n| --- | ---: |");
    s.push_str(&" ---: |".repeat(HEADLINE.len() + 1));
    s.push('\n');
    for e in ensembles {
        let _ = write!(s, "| {} | {} of {} |", e.name, e.flights.len() - e.failed(), e.flights.len());
        for (key, _, digits) in HEADLINE {
            let _ = write!(s, " {} |", mean_ci(&e.stats_of(key), digits));
        }
        let t = e.stats_of("effective_time_s");
        if t.n == 0 {
            s.push_str(" - |\n"); // no flight ended well
        } else {
            let _ = writeln!(s, " {:.3} - {:.3} |", t.p05, t.p95);
        }
    }
    s
}

/// Every metric of one ensemble with all its statistics, in Markdown.
pub fn metrics_table(e: &Ensemble) -> String {
    let mut s = String::from(
        "| metric | n | mean | sd | se | p05 | p50 | p95 | 95 % CI of the mean |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n",
    );
    let g = |x: f64| if x.is_finite() { format!("{x:.6}") } else { "-".into() };
    for (name, st) in e.stats() {
        let _ = writeln!(
            s,
            "| `{name}` | {} | {} | {} | {} | {} | {} | {} | [{}, {}] |",
            st.n,
            g(st.mean),
            g(st.sd),
            g(st.se),
            g(st.p05),
            g(st.p50),
            g(st.p95),
            g(st.ci95[0]),
            g(st.ci95[1])
        );
    }
    s
}

/// The paired differences of each case against `reference`, in Markdown: for each
/// headline metric, the mean difference and its 95 % interval, the sd of the
/// per-draw differences (their scatter), the share of draws where the case is
/// higher, and the verdict.
pub fn difference_table(ensembles: &[Ensemble], reference: &Ensemble) -> String {
    let mut s = format!(
        "| case - {0} | metric | mean difference | 95 % CI | sd of the differences | higher in | verdict |\n\
         | --- | --- | ---: | --- | ---: | ---: | --- |\n",
        reference.name
    );
    for e in ensembles.iter().filter(|e| e.name != reference.name) {
        for (key, title, digits) in HEADLINE {
            let d = Difference::of(e, reference, key);
            let st = &d.stats;
            let _ = writeln!(
                s,
                "| {} | {title} | {:+.digits$} | [{:+.digits$}, {:+.digits$}] | {:.digits$} | {} of {} draws | {} |",
                e.name,
                st.mean,
                st.ci95[0],
                st.ci95[1],
                st.sd,
                (d.above_zero * st.n as f64).round(),
                st.n,
                d.verdict()
            );
        }
    }
    s
}

/// One sentence per case: is its effective working time longer than the
/// reference's, and is the difference larger than the scatter?
pub fn answers(ensembles: &[Ensemble], reference: &Ensemble) -> String {
    let mut s = String::new();
    for e in ensembles.iter().filter(|e| e.name != reference.name) {
        let d = Difference::of(e, reference, "effective_time_s");
        let st = &d.stats;
        if !st.mean.is_finite() || !st.sd.is_finite() {
            // No interval (fewer than two draws that ended well in both cases): no
            // verdict, and no "[NaN, NaN]".
            let _ = writeln!(
                s,
                "- **{}**: effective working time against {}: too few flights to compare ({} draw(s) ended well in both; an interval needs two).",
                e.name, reference.name, st.n
            );
            continue;
        }
        let better = if !d.resolved() {
            "not resolved: the interval holds 0, so these flights cannot say whether it is longer or shorter"
        } else if st.mean > 0.0 {
            "longer: the control is better"
        } else {
            "shorter: the control is worse"
        };
        let scatter = if !d.resolved() {
            String::new()
        } else if d.beyond_scatter() {
            format!("; the difference is larger than its scatter (sd {:.3} s), so most draws agree", st.sd)
        } else {
            format!("; but the difference is smaller than its scatter (sd {:.3} s): many draws go the other way", st.sd)
        };
        let _ = writeln!(
            s,
            "- **{}**: effective working time {:+.3} s [{:+.3}, {:+.3}] against {}, {}{scatter} (longer in {} of {} draws).",
            e.name,
            st.mean,
            st.ci95[0],
            st.ci95[1],
            reference.name,
            better,
            (d.above_zero * st.n as f64).round(),
            st.n
        );
    }
    s
}

/// The dispersion line of a report or the terminal.
pub fn dispersion_line(e: &Ensemble) -> String {
    format!("Dispersion (the scenario's `[dispersion]` table, docs/ensembles.md): {}.", describe(e))
}

fn ensemble_figures(s: &mut String) {
    for (stem, caption) in ENSEMBLE_FIGURES {
        let _ = writeln!(s, "\n### {caption}\n\n![{caption}]({stem}.png)\n\n[SVG]({stem}.svg)");
    }
}

/// Writes the `report.md` of `netcast run --ensemble`: the dispersion, the headline
/// table, every metric's statistics and the ensemble figures.
pub fn write_ensemble(dir: &Path, title: &str, e: &Ensemble) -> Result<()> {
    let mut s = format!("# {title}\n\nnetcast {}.\n\n{}\n\n", netcast_core::VERSION, dispersion_line(e));
    s.push_str(&ensemble_table(std::slice::from_ref(e)));
    let _ = writeln!(
        s,
        "\nMean ± half-width of the 95 % confidence interval of the mean, over the flights that ended well. \
         Files: `ensemble.json` (every statistic of every metric), `flights.csv` (one row per flight); \
         `docs/ensembles.md` describes them.\n\n## Every metric ({} metrics)\n",
        e.metric_names().len()
    );
    s.push_str(&metrics_table(e));
    s.push_str("\n## Figures\n");
    ensemble_figures(&mut s);
    let path = dir.join("report.md");
    std::fs::write(&path, s).map_err(|e| Error::write(&path, e))
}

/// Writes `report.md` into `dir`. `case_dirs` says whether each case has its own
/// sub-folder (a comparison) or the case is `dir` itself (a single run).
/// `ensembles` (empty for none) puts the cases under launch scatter first, with
/// each case's paired difference against `no-control` when that case is there.
pub fn write(dir: &Path, title: &str, cases: &[CaseResult], case_dirs: bool, ensembles: &[Ensemble]) -> Result<()> {
    let mut s = format!("# {title}\n\nnetcast {}.\n\n", netcast_core::VERSION);
    if let Some(first) = ensembles.first() {
        let _ = writeln!(
            s,
            "## Under launch scatter: {} flights per case\n\n{}\n",
            first.flights.len(),
            dispersion_line(first)
        );
        s.push_str(&ensemble_table(ensembles));
        s.push_str(
            "\nMean ± half-width of the 95 % confidence interval of the mean (Student's t), over the flights \
             that ended well; each case's `ensemble.json` and `flights.csv` hold every statistic and flight.\n",
        );
        if let Some(reference) = ensembles.iter().find(|e| e.name == crate::ensemble::REFERENCE_CASE) {
            let _ = writeln!(
                s,
                "\n### Each control against {0}\n\nFlight k of every case flies the same draw k of the launch \
                 scatter, so each difference is taken draw by draw (paired) and the launch scatter common to both \
                 cancels. A difference is *resolved* when its 95 % interval excludes 0, and *beyond the scatter* \
                 when its mean exceeds the sd of the per-draw differences.\n",
                reference.name
            );
            s.push_str(&answers(ensembles, reference));
            s.push('\n');
            s.push_str(&difference_table(ensembles, reference));
        }
        ensemble_figures(&mut s);
        s.push_str(
            "\n## The nominal flights\n\nThe nominal launch is perfectly symmetric, which no real launch is: \
             each nominal flight is one atypical sample of a chaotic flight (docs/validation.md). The answer is \
             the ensemble above.\n\n",
        );
    }
    let design: Vec<String> = cases
        .iter()
        .map(|c| format!("{} m^2 ({})", c.topology.design_area * c.scenario.metrics.effective_fraction, c.name))
        .collect();
    let _ = writeln!(
        s,
        "Effective working: spread area at or above {} of the design area: {}. \
         Peak area and its time are those of the first opening; effective time and distance \
         are those of the first spell of effective working.\n",
        cases.first().map_or(0.8, |c| c.scenario.metrics.effective_fraction),
        design.join(", ")
    );
    s.push_str(&table(cases));
    s.push_str("\nFiles: `docs/outputs.md` describes every file and column.\n");
    if case_dirs {
        s.push_str("\nPer case: ");
        let links: Vec<String> = cases
            .iter()
            .map(|c| format!("[{0}]({0}/summary.json) ([time series]({0}/timeseries.csv))", c.name))
            .collect();
        s.push_str(&links.join(", "));
        s.push('\n');
    }
    for (stem, caption) in FIGURES {
        let _ = writeln!(s, "\n## {caption}\n\n![{caption}]({stem}.png)\n\n[SVG]({stem}.svg)");
    }
    s.push_str("\n## Deployment (oblique 3D view)\n\n");
    for c in cases {
        let gif = if case_dirs { format!("{}/deployment.gif", c.name) } else { "deployment.gif".into() };
        let _ = writeln!(s, "![{} deployment]({gif})", c.name);
    }
    let path = dir.join("report.md");
    std::fs::write(&path, s).map_err(|e| Error::write(&path, e))
}
