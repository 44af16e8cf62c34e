//! `netcast bench`: steps per second, segment evaluations per second and peak
//! memory at the standard net sizes, and the wall time of the 4-case paper
//! comparison.
//!
//! Memory is counted by the binary's global allocator ([`PeakAlloc`]): the peak of
//! the heap bytes that the measuring thread has live while a size's simulation is
//! built and stepped, from a reset just before it. Each thread keeps its own count,
//! so the allocations of other threads (the idle pool workers' bookkeeping moved
//! a global count by up to 3.8 KB from run to run) do not enter it; the
//! simulation's arrays are all allocated by the thread that builds it.
//!
//! Speed on a shared machine moves from minute to minute, so `--rounds K` measures
//! every size (and the paper comparison) K times, the sizes in turn within a round,
//! and reports the medians; `--against-one-thread` also times each size on a
//! one-thread pool right after the pool's own run, in every round, and reports the
//! median of the per-round ratios: the two are measured in the same minutes.

use netcast_core::batch::{self, Lanes};
use netcast_core::lane::F64x;
use netcast_core::{Scenario, Simulation};
use serde::Serialize;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::Instant;

/// The system allocator, counting live and peak heap bytes per thread.
pub struct PeakAlloc;

thread_local! {
    /// Bytes allocated minus bytes freed by this thread, and their peak since the
    /// last reset. Memory freed by another thread than the one that allocated it
    /// stays counted here: the count errs high, never low.
    static COUNT: Cell<(isize, isize)> = const { Cell::new((0, 0)) };
}

/// Adds `delta` bytes to this thread's live count. Does nothing while the thread
/// is being torn down (its count is gone).
fn count(delta: isize) {
    let _ = COUNT.try_with(|c| {
        let (live, peak) = c.get();
        let live = live + delta;
        c.set((live, peak.max(live)));
    });
}

unsafe impl GlobalAlloc for PeakAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc(layout);
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        count(-(layout.size() as isize));
    }
}

/// Resets this thread's peak to its bytes live now and returns that baseline.
fn reset_peak() -> isize {
    COUNT.with(|c| {
        let (live, _) = c.get();
        c.set((live, live));
        live
    })
}

/// This thread's peak live bytes since the last reset.
fn peak() -> isize {
    COUNT.with(|c| c.get().1)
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
    /// Force evaluations per step over the flight so far: 1 for Verlet, plus one
    /// re-evaluation at each tether node paid out or pilot mass fired.
    pub force_evaluations_per_step: f64,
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
    /// Steps per second in each round, in round order (`steps_per_s` is their median).
    pub steps_per_s_rounds: Vec<f64>,
    /// Median over the rounds of steps/s on the pool against steps/s on one thread
    /// (with `--against-one-thread`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speedup_vs_one_thread: Option<f64>,
}

/// An ensemble of reference flights, batched against alone.
#[derive(Debug, Serialize)]
pub struct EnsembleResult {
    /// Lanes per batch.
    pub lanes: usize,
    /// Flights flown.
    pub flights: usize,
    /// Simulated duration of each flight, s.
    pub flight_duration_s: f64,
    /// Worker threads of the pool.
    pub threads: usize,
    /// Flights per second of wall time, batched (median over the rounds).
    pub flights_per_s: f64,
    /// Flights per second of the same flights with `--lanes 1`, same threads, same rounds.
    pub solo_flights_per_s: f64,
    /// Median over the rounds of the batched against the solo rate, paired in each round.
    pub batch_speedup: f64,
    /// Core time (wall time x threads) per segment-step per flight, batched, ns (median).
    pub ns_per_segment_step_per_flight: f64,
    /// Peak heap of a batch of 8 reference flights (8 lanes), built and stepped,
    /// per node and per flight, bytes.
    pub batch_of_8_bytes_per_node_per_flight: f64,
}

/// Peak heap of a batch of 8 of the `flights` (8 lanes) while it is built and
/// stepped, per node and per flight, bytes.
fn batch_memory(flights: &[Scenario]) -> Result<f64, netcast_core::SimError> {
    let eight: Vec<Scenario> = flights.iter().cycle().take(8).cloned().collect();
    let base = reset_peak();
    let mut sim = Simulation::<F64x<8>>::batch(&eight)?;
    for _ in 0..200 {
        step(&mut sim)?;
    }
    let peak = (peak() - base).max(0) as f64;
    Ok(peak / (sim.model().node_count as f64 * 8.0))
}

/// The whole benchmark.
#[derive(Debug, Serialize)]
pub struct BenchResult {
    /// netcast version.
    pub version: &'static str,
    /// Wall time of the 4-case, 5 s paper comparison run in parallel, s (the median
    /// over the rounds; null with `--no-paper`).
    pub paper_comparison_wall_s: f64,
    /// The paper comparison's wall time in each round, s.
    pub paper_comparison_wall_s_rounds: Vec<f64>,
    /// Rounds measured.
    pub rounds: usize,
    /// One entry per size.
    pub sizes: Vec<SizeResult>,
    /// The ensemble measurement (null with `--ensemble-flights 0`).
    pub ensemble: Option<EnsembleResult>,
}

/// How long each size is stepped for in a round.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Span {
    /// Steps until this much wall time has passed, s (at least 10 steps).
    Wall(f64),
    /// Exactly this many steps. The simulation then does the same work on every
    /// machine, so its peak memory is the same: the records of the flight it keeps
    /// grow with the steps flown, and a wall-time span flies more steps on a faster
    /// machine.
    Steps(u64),
}

impl Span {
    fn done(self, steps: u64, start: Instant) -> bool {
        match self {
            Span::Wall(seconds) => steps >= 10 && start.elapsed().as_secs_f64() >= seconds,
            Span::Steps(k) => steps >= k,
        }
    }
}

/// One step of a measurement, or [`netcast_core::SimError::Interrupted`] once a
/// stop is asked: the measurements step their flights themselves, outside the run
/// loop that polls the stop, so a Ctrl-C was swallowed until the sizes were done.
fn step<R: netcast_core::lane::Real>(sim: &mut Simulation<R>) -> Result<(), netcast_core::SimError> {
    if let Some(signal) = netcast_core::stop::requested() {
        return Err(netcast_core::SimError::Interrupted { signal, time_s: sim.steps_taken() as f64 * sim.dt() });
    }
    sim.step()
}

/// Times one size: warm-up steps, then steps for the span.
pub fn measure_size(n: usize, span: Span) -> Result<SizeResult, netcast_core::SimError> {
    let mut s = Scenario::default();
    s.net.nodes_per_edge = n;
    let base = reset_peak();
    let mut sim = Simulation::new(&s)?;
    // Into the flight, so that the threads are taut and the tether pays out.
    let warm = 200;
    for _ in 0..warm {
        step(&mut sim)?;
    }
    let start = Instant::now();
    let mut steps = 0u64;
    while !span.done(steps, start) {
        step(&mut sim)?;
        steps += 1;
    }
    let wall = start.elapsed().as_secs_f64();
    let peak = (peak() - base).max(0) as usize;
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
        force_evaluations_per_step: evals_per_step,
        segment_evals_per_s,
        ns_per_segment_eval: 1e9 / segment_evals_per_s,
        threads: rayon::current_num_threads(),
        peak_memory_bytes: peak,
        bytes_per_node: peak as f64 / sim.model().node_count as f64,
        steps_per_s_rounds: vec![steps_per_s],
        speedup_vs_one_thread: None,
    })
}

/// Wall time of the four paper cases, 5 s each, flown by the batch engine on the pool.
pub fn paper_comparison_wall(lanes: Lanes) -> Result<f64, netcast_core::SimError> {
    let cases: Vec<Scenario> = Scenario::default().paper_cases().into_iter().map(|(_, s)| s).collect();
    let start = Instant::now();
    for r in batch::fly(&cases, lanes, &|| ()) {
        r?;
    }
    Ok(start.elapsed().as_secs_f64())
}

/// The flights of the ensemble measurement: the reference, its pilots' speeds
/// apart by 1e-4 m/s (flights that differ, as an ensemble's do).
fn ensemble_flights(flights: usize, duration: f64) -> Vec<Scenario> {
    (0..flights)
        .map(|i| {
            let mut s = Scenario { duration, ..Scenario::default() };
            s.pilots.speed[i % 4] += 1e-4 * (i / 4 + 1) as f64;
            s
        })
        .collect()
}

/// Flights per second of `flights` flown at `lanes`, and the wall time, s.
fn flights_per_s(flights: &[Scenario], lanes: Lanes) -> Result<(f64, f64), netcast_core::SimError> {
    let start = Instant::now();
    for r in batch::fly(flights, lanes, &|| ()) {
        r?;
    }
    let wall = start.elapsed().as_secs_f64();
    Ok((flights.len() as f64 / wall, wall))
}

/// What to measure.
#[derive(Clone, Debug)]
pub struct Options {
    /// Nodes per edge of each net.
    pub sizes: Vec<usize>,
    /// How long to step each size for in each round.
    pub span: Span,
    /// Whether to time the 4-case paper comparison.
    pub paper: bool,
    /// Rounds, at least 1.
    pub rounds: usize,
    /// Whether to time each size on one thread too.
    pub against_one_thread: bool,
    /// Lane width of the batched measurements.
    pub lanes: Lanes,
    /// Flights of the ensemble measurement (0: none).
    pub ensemble_flights: usize,
    /// Simulated duration of each ensemble flight, s.
    pub ensemble_duration: f64,
}

/// The median of a non-empty list.
fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// Runs the benchmark.
pub fn run(o: &Options) -> Result<BenchResult, netcast_core::SimError> {
    let one_thread = if o.against_one_thread {
        Some(rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a one-thread pool can be built"))
    } else {
        None
    };
    let mut rounds: Vec<Vec<SizeResult>> = (0..o.sizes.len()).map(|_| Vec::new()).collect();
    let mut ratios: Vec<Vec<f64>> = vec![Vec::new(); o.sizes.len()];
    let mut walls = Vec::new();
    let flights = ensemble_flights(o.ensemble_flights, o.ensemble_duration);
    let (mut batched, mut solo, mut paired, mut per_seg) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let batch_bytes = if flights.is_empty() { 0.0 } else { batch_memory(&flights)? };
    let segment_steps = if flights.is_empty() {
        0.0
    } else {
        let sim = Simulation::new(&flights[0])?;
        sim.total_steps() as f64 * sim.model().links.len() as f64
    };
    for _ in 0..o.rounds.max(1) {
        if !flights.is_empty() {
            let (b, wall) = flights_per_s(&flights, o.lanes)?;
            let (s1, _) = flights_per_s(&flights, Lanes::Fixed(1))?;
            batched.push(b);
            solo.push(s1);
            paired.push(b / s1);
            per_seg.push(wall * rayon::current_num_threads() as f64 / (segment_steps * flights.len() as f64) * 1e9);
        }
        for (k, &n) in o.sizes.iter().enumerate() {
            let r = measure_size(n, o.span)?;
            if let Some(pool) = &one_thread {
                let single = pool.install(|| rayon::scope(|_| measure_size(n, o.span)))?;
                ratios[k].push(r.steps_per_s / single.steps_per_s);
            }
            rounds[k].push(r);
        }
        if o.paper {
            walls.push(paper_comparison_wall(o.lanes)?);
        }
    }
    let sizes = rounds
        .into_iter()
        .zip(ratios)
        .map(|(rs, ratio)| {
            let per_round: Vec<f64> = rs.iter().map(|r| r.steps_per_s).collect();
            let steps_per_s = median(&per_round);
            let first = &rs[0];
            let segment_evals_per_s = first.segment_evals_per_s / first.steps_per_s * steps_per_s;
            let peak = rs.iter().map(|r| r.peak_memory_bytes).max().unwrap_or(0);
            SizeResult {
                steps: rs.iter().map(|r| r.steps).sum(),
                steps_per_s,
                segment_evals_per_s,
                ns_per_segment_eval: 1e9 / segment_evals_per_s,
                peak_memory_bytes: peak,
                bytes_per_node: peak as f64 / first.nodes as f64,
                speedup_vs_one_thread: (!ratio.is_empty()).then(|| median(&ratio)),
                steps_per_s_rounds: per_round,
                ..*first
            }
        })
        .collect();
    let paper_comparison_wall_s = if walls.is_empty() { f64::NAN } else { median(&walls) };
    Ok(BenchResult {
        version: netcast_core::VERSION,
        paper_comparison_wall_s,
        paper_comparison_wall_s_rounds: walls,
        rounds: o.rounds.max(1),
        sizes,
        ensemble: (!flights.is_empty()).then(|| EnsembleResult {
            lanes: o.lanes.width(),
            flights: flights.len(),
            flight_duration_s: o.ensemble_duration,
            threads: rayon::current_num_threads(),
            flights_per_s: median(&batched),
            solo_flights_per_s: median(&solo),
            batch_speedup: median(&paired),
            ns_per_segment_step_per_flight: median(&per_seg),
            batch_of_8_bytes_per_node_per_flight: batch_bytes,
        }),
    })
}

/// The result as a table for the terminal.
pub fn table(r: &BenchResult) -> String {
    let mut out = String::new();
    if r.rounds > 1 {
        out += &format!("medians of {} rounds\n", r.rounds);
    }
    out += &format!(
        "{:>5} {:>7} {:>8} {:>10} {:>10} {:>12} {:>8} {:>7} {:>12} {:>8}",
        "N", "nodes", "segments", "dt s", "steps/s", "seg evals/s", "ns/eval", "threads", "peak bytes", "B/node"
    );
    let against = r.sizes.iter().any(|s| s.speedup_vs_one_thread.is_some());
    out += if against { "  vs 1 thread\n" } else { "\n" };
    for s in &r.sizes {
        out += &format!(
            "{:>5} {:>7} {:>8} {:>10.3e} {:>10.0} {:>12.3e} {:>8.2} {:>7} {:>12} {:>8.0}",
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
        out += &match s.speedup_vs_one_thread {
            Some(x) => format!("  {x:>11.2}\n"),
            None => "\n".to_string(),
        };
    }
    if let Some(e) = &r.ensemble {
        out += &format!(
            "ensemble: {} flights of {} s at {} lanes on {} threads: {:.2} flights/s, alone {:.2} flights/s, batched {:.2}x; {:.2} ns per segment-step per flight (core time); a batch of 8 holds {:.0} bytes per node per flight\n",
            e.flights,
            e.flight_duration_s,
            e.lanes,
            e.threads,
            e.flights_per_s,
            e.solo_flights_per_s,
            e.batch_speedup,
            e.ns_per_segment_step_per_flight,
            e.batch_of_8_bytes_per_node_per_flight
        );
    }
    if r.paper_comparison_wall_s.is_finite() {
        out += &format!("paper comparison (4 cases x 5 s, in parallel): {:.2} s wall\n", r.paper_comparison_wall_s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The count is this thread's: another thread's allocation, made and held
    /// while this one measures, does not enter it.
    #[test]
    fn peak_counts_only_this_threads_allocations() {
        let barrier = std::sync::Barrier::new(2);
        let measured = std::thread::scope(|s| {
            s.spawn(|| {
                barrier.wait(); // this thread has reset its count
                let big = std::hint::black_box(vec![1u8; 1 << 20]);
                barrier.wait(); // held while that thread measures
                barrier.wait();
                drop(big);
            });
            let base = reset_peak();
            barrier.wait();
            barrier.wait(); // the other thread now holds 1 MiB
            let mine = std::hint::black_box(vec![1u8; 1000]);
            let measured = peak() - base;
            drop(mine);
            barrier.wait();
            measured
        });
        assert_eq!(measured, 1000, "only the 1000 bytes this thread allocated");
    }
}
