//! The comparison table (printed by the commands) and `report.md`, the one file
//! that holds the whole result: the table and every figure.

use crate::case::CaseResult;
use crate::error::{Error, Result};
use crate::figures::FIGURES;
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

/// Writes `report.md` into `dir`. `case_dirs` says whether each case has its own
/// sub-folder (a comparison) or the case is `dir` itself (a single run).
pub fn write(dir: &Path, title: &str, cases: &[CaseResult], case_dirs: bool) -> Result<()> {
    let mut s = format!("# {title}\n\nnetcast {}.\n\n", netcast_core::VERSION);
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
