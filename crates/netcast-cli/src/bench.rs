//! `netcast bench`: steps per second, segment evaluations per second and peak
//! memory at the standard net sizes, and the wall time of the 4-case paper
//! comparison.
//!
//! Memory is counted by the binary's global allocator ([`PeakAlloc`]): the peak of
//! live heap bytes while a size's simulation is built and stepped, from a reset
//! just before it. It is exact and does not depend on what else runs.

use netcast_core::{Scenario, Simulation};
use serde::Serialize;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The system allocator, counting live and peak heap bytes.
pub struct PeakAlloc;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for PeakAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc(layout);
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

/// Resets the peak to the bytes live now and returns that baseline.
fn reset_peak() -> usize {
    let live = LIVE.load(Ordering::Relaxed);
    PEAK.store(live, Ordering::Relaxed);
    live
}

/// One size's measurement.
#[derive(Debug, Serialize)]
pub struct SizeResult {
    /// Nodes per edge, N.
    pub nodes_per_edge: usize,
    /// All nodes (mesh, centre, pilots, tether).
    pub nodes: usize,
    /// Thread segments (links).
    pub segments: usize,
    /// Automatic time step, s.
    pub dt_s: f64,
    /// Steps timed.
    pub steps: u64,
    /// Steps per second of wall time.
    pub steps_per_s: f64,
    /// Segment evaluations per second (segments x force evaluations per step x steps/s).
    pub segment_evals_per_s: f64,
    /// Wall time per segment evaluation, ns.
    pub ns_per_segment_eval: f64,
    /// Worker threads of the pool.
    pub threads: usize,
    /// Peak heap bytes of this size's simulation.
    pub peak_memory_bytes: usize,
    /// Peak heap bytes per node.
    pub bytes_per_node: f64,
}

/// The whole benchmark.
#[derive(Debug, Serialize)]
pub struct BenchResult {
    /// netcast version.
    pub version: &'static str,
    /// Wall time of the 4-case, 5 s paper comparison run in parallel, s.
    pub paper_comparison_wall_s: f64,
    /// One entry per size.
    pub sizes: Vec<SizeResult>,
}

/// Times one size: warm-up steps, then steps until `seconds` of wall time pass.
pub fn measure_size(n: usize, seconds: f64) -> Result<SizeResult, netcast_core::SimError> {
    let mut s = Scenario::default();
    s.net.nodes_per_edge = n;
    let base = reset_peak();
    let mut sim = Simulation::new(&s)?;
    // Into the flight, so that the threads are taut and the tether pays out.
    let warm = 200;
    for _ in 0..warm {
        sim.step()?;
    }
    let start = Instant::now();
    let mut steps = 0u64;
    while steps < 10 || start.elapsed().as_secs_f64() < seconds {
        sim.step()?;
        steps += 1;
    }
    let wall = start.elapsed().as_secs_f64();
    let peak = PEAK.load(Ordering::Relaxed) - base;
    let summary = sim.summary();
    let evals_per_step = (summary.force_evaluations - 1) as f64 / summary.steps as f64;
    let segments = sim.model().links.len();
    let steps_per_s = steps as f64 / wall;
    let segment_evals_per_s = segments as f64 * evals_per_step * steps_per_s;
    Ok(SizeResult {
        nodes_per_edge: n,
        nodes: sim.model().node_count,
        segments,
        dt_s: sim.dt(),
        steps,
        steps_per_s,
        segment_evals_per_s,
        ns_per_segment_eval: 1e9 / segment_evals_per_s,
        threads: rayon::current_num_threads(),
        peak_memory_bytes: peak,
        bytes_per_node: peak as f64 / sim.model().node_count as f64,
    })
}

/// Wall time of the four paper cases, 5 s each, run in parallel on the pool.
pub fn paper_comparison_wall() -> Result<f64, netcast_core::SimError> {
    use rayon::prelude::*;
    let cases = Scenario::default().paper_cases();
    let start = Instant::now();
    cases.par_iter().map(|(_, s)| Simulation::new(s)?.run().map(|_| ())).collect::<Result<Vec<()>, _>>()?;
    Ok(start.elapsed().as_secs_f64())
}

/// Runs the benchmark.
pub fn run(sizes: &[usize], seconds: f64, paper: bool) -> Result<BenchResult, netcast_core::SimError> {
    let sizes = sizes.iter().map(|&n| measure_size(n, seconds)).collect::<Result<Vec<_>, _>>()?;
    let paper_comparison_wall_s = if paper { paper_comparison_wall()? } else { f64::NAN };
    Ok(BenchResult { version: netcast_core::VERSION, paper_comparison_wall_s, sizes })
}

/// The result as a table for the terminal.
pub fn table(r: &BenchResult) -> String {
    let mut out = format!(
        "{:>5} {:>7} {:>8} {:>10} {:>10} {:>12} {:>8} {:>7} {:>12} {:>8}\n",
        "N", "nodes", "segments", "dt s", "steps/s", "seg evals/s", "ns/eval", "threads", "peak bytes", "B/node"
    );
    for s in &r.sizes {
        out += &format!(
            "{:>5} {:>7} {:>8} {:>10.3e} {:>10.0} {:>12.3e} {:>8.2} {:>7} {:>12} {:>8.0}\n",
            s.nodes_per_edge,
            s.nodes,
            s.segments,
            s.dt_s,
            s.steps_per_s,
            s.segment_evals_per_s,
            s.ns_per_segment_eval,
            s.threads,
            s.peak_memory_bytes,
            s.bytes_per_node
        );
    }
    if r.paper_comparison_wall_s.is_finite() {
        out += &format!("paper comparison (4 cases x 5 s, in parallel): {:.2} s wall\n", r.paper_comparison_wall_s);
    }
    out
}
