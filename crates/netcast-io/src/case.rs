//! One case of a command: run a scenario while recording it, then write its data
//! files and figures into a folder. The paper's four cases are defined here too.

use crate::error::{Error, Result};
use crate::figures;
use crate::keys::commented_toml;
use crate::record::{Recorder, Snapshot, Topology};
use crate::replay::ReplayFrames;
use crate::writers::{write_pvd, write_snapshots, write_summary, write_timeseries, SummaryFile};
use netcast_core::{Scenario, Simulation, Summary, TimeSeries};
use std::path::Path;
use std::time::Instant;

/// Everything a finished case holds, for its files, the figures and the report.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// Case name (folder name under a comparison).
    pub name: String,
    /// The resolved scenario.
    pub scenario: Scenario,
    /// Summary metrics.
    pub summary: Summary,
    /// Time series.
    pub series: TimeSeries,
    /// The model's topology.
    pub topology: Topology,
    /// Net snapshots at equal time steps.
    pub snapshots: Vec<Snapshot>,
    /// Animation frames.
    pub animation: Vec<Snapshot>,
    /// Wall time of the simulation, s.
    pub wall_s: f64,
    /// The frames of `replay.html` (`None` when the run was told not to record them).
    pub replay: Option<ReplayFrames>,
}

/// Why `name` cannot be a case's folder `DIR/<name>/` beside a comparison's own
/// files, if it cannot: empty; hidden (`.`, `..` and `.x` name the parent, `DIR`
/// itself or a staging folder); a path; or the name of a file at the top of
/// `DIR` (`report.md`, `replay.html`, a figure such as `area_time.png`).
pub fn unfit_case_name(name: &str) -> Option<String> {
    if name.is_empty() {
        return Some("is empty".into());
    }
    if name.starts_with('.') {
        return Some("begins with a dot (`.` and `..` are folders already, `.x` hidden)".into());
    }
    if name.contains(['/', '\\']) {
        return Some("holds a path separator".into());
    }
    let figures = figures::FIGURES.iter().flat_map(|(stem, _)| [format!("{stem}.png"), format!("{stem}.svg")]);
    let mut top = ["report.md".to_string(), crate::replay::FILE.to_string()].into_iter().chain(figures);
    top.any(|f| f == name)
        .then(|| format!("is the name of the comparison's own `{name}` at the top of the output folder"))
}

/// Runs one case and writes its data files and figures into `dir` (created).
/// With `replay`, it also keeps the frames of `replay.html` (the caller writes the
/// page: one case alone, or several on one page). `progress` is told the fraction
/// done, 0..=1, as the run goes.
pub fn run_case(
    name: &str,
    scenario: &Scenario,
    dir: &Path,
    replay: bool,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<CaseResult> {
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    let sim_err = |source| Error::Simulation { case: name.to_string(), source };
    let sim = Simulation::new(scenario).map_err(sim_err)?;
    let rows = (scenario.duration / scenario.output.interval).ceil() as usize + 1;
    let mut recorder = Recorder::new(dir, rows, progress)?;
    if replay {
        recorder = recorder.with_replay();
    }
    let start = Instant::now();
    let out = sim.run_with(&mut recorder).map_err(sim_err)?;
    let wall_s = start.elapsed().as_secs_f64();
    let recorder = recorder.finish()?;
    write_pvd(&dir.join("frames.pvd"), &recorder.pvd)?;
    if !recorder.target_pvd.is_empty() {
        write_pvd(&dir.join("target.pvd"), &recorder.target_pvd)?;
    }
    let case = CaseResult {
        name: name.to_string(),
        scenario: scenario.clone(),
        summary: out.summary,
        series: out.series,
        topology: recorder.topology,
        snapshots: recorder.snapshots,
        animation: recorder.animation,
        wall_s,
        replay: recorder.replay,
    };
    write_timeseries(&dir.join("timeseries.csv"), &case.scenario, &case.series)?;
    let file = SummaryFile {
        case: name,
        version: netcast_core::VERSION,
        wall_s,
        summary: &case.summary,
        scenario: &case.scenario,
    };
    write_summary(&dir.join("summary.json"), &file)?;
    write_snapshots(&dir.join("snapshots.csv"), &case.topology, &case.snapshots)?;
    let toml_path = dir.join("scenario.toml");
    std::fs::write(&toml_path, commented_toml(&case.scenario)).map_err(|e| Error::write(&toml_path, e))?;
    figures::all(dir, std::slice::from_ref(&case))?;
    figures::animation(&dir.join("deployment.gif"), &case)?;
    Ok(case)
}
