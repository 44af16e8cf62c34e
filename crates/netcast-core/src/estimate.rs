//! What a run will cost before it starts: its heap and its wall time, from the
//! size of its model and its number of steps (issue 16: warn before a huge run).
//!
//! The constants are the figures `netcast bench` measured (docs/performance.md):
//! 292 to 298 heap bytes per node at N = 10 to 200, and 7.2 to 10.1 ns of one
//! core per segment-step (a whole step, every force evaluation included, divided
//! by the segments). An estimate is good to a factor of about 1.5 on the build
//! machine; a slower machine takes longer.

use crate::forces::PARALLEL_MIN;
use crate::sim::Cadence;
use crate::{Model, Scenario};

/// Heap bytes per node of a flight (`netcast bench`: 292 to 298).
pub const BYTES_PER_NODE: f64 = 300.0;
/// Core time per segment and per step, ns (`netcast bench`: 7.2 to 10.1).
pub const NS_PER_SEGMENT_STEP: f64 = 9.0;
/// Core time per segment and per step of a flight batched in SIMD lanes, ns
/// (`netcast bench`, 4 lanes: 4.5 to 5.0 per flight).
pub const NS_PER_SEGMENT_STEP_BATCHED: f64 = 5.0;
/// Above this estimated heap a run is warned about, bytes (4 GB).
pub const WARN_MEMORY_BYTES: f64 = 4e9;
/// Above this estimated wall time a run is warned about, s (30 minutes).
pub const WARN_WALL_S: f64 = 1800.0;

/// The estimated cost of one or more flights run together.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Nodes, summed over the flights.
    pub nodes: usize,
    /// Thread segments, summed over the flights.
    pub segments: usize,
    /// Steps of the longest flight.
    pub steps: u64,
    /// Estimated peak heap, bytes.
    pub memory_bytes: f64,
    /// Estimated wall time, s.
    pub wall_s: f64,
    /// Threads the wall time assumes.
    pub threads: usize,
}

impl Estimate {
    /// The estimate of one flight of `steps` steps of a model of `nodes` nodes and
    /// `segments` segments on `threads` threads (a net of fewer than
    /// [`PARALLEL_MIN`] segments steps on one).
    pub fn from_counts(nodes: usize, segments: usize, steps: u64, threads: usize) -> Estimate {
        let threads = if segments >= PARALLEL_MIN { threads.max(1) } else { 1 };
        Estimate {
            nodes,
            segments,
            steps,
            memory_bytes: nodes as f64 * BYTES_PER_NODE,
            wall_s: steps as f64 * segments as f64 * NS_PER_SEGMENT_STEP * 1e-9 / threads as f64,
            threads,
        }
    }

    /// The estimate of flying `scenario` on its `model` on `threads` threads.
    pub fn of(scenario: &Scenario, model: &Model, threads: usize) -> Estimate {
        let steps = Cadence::of(scenario, model).total_steps;
        Estimate::from_counts(model.node_count, model.links.len(), steps, threads)
    }

    /// Several flights run side by side on `threads` threads (one thread each, as
    /// `paper` and `compare` run their cases): the heaps add up, and the core time
    /// is shared by the threads.
    pub fn side_by_side(flights: &[Estimate], threads: usize) -> Estimate {
        let threads = threads.max(1).min(flights.len().max(1));
        let core_s: f64 = flights.iter().map(|e| e.wall_s * e.threads as f64).sum();
        let longest = flights.iter().map(|e| e.wall_s * e.threads as f64).fold(0.0, f64::max);
        Estimate {
            nodes: flights.iter().map(|e| e.nodes).sum(),
            segments: flights.iter().map(|e| e.segments).sum(),
            steps: flights.iter().map(|e| e.steps).max().unwrap_or(0),
            memory_bytes: flights.iter().map(|e| e.memory_bytes).sum(),
            wall_s: (core_s / threads as f64).max(longest),
            threads,
        }
    }

    /// An ensemble of `draws` flights like `flight` (its estimate on one thread) on
    /// `threads` threads, `batched` when they fly in SIMD lanes (a flight with a
    /// target or a drawstring flies alone): the core time of every draw shared by
    /// the threads, and the heap of the flights in the air at once, some eight a
    /// thread.
    ///
    /// ```
    /// use netcast_core::estimate::Estimate;
    /// let one = Estimate::from_counts(121, 400, 600_000, 1);
    /// let e = Estimate::ensemble(&one, 100_000, true, 2);
    /// assert!(e.wall_s > 30.0 * 60.0 && e.memory_bytes < 1e7);
    /// ```
    pub fn ensemble(flight: &Estimate, draws: usize, batched: bool, threads: usize) -> Estimate {
        let threads = threads.max(1).min(draws.max(1));
        let ns = if batched { NS_PER_SEGMENT_STEP_BATCHED } else { NS_PER_SEGMENT_STEP };
        let core_s = draws as f64 * flight.steps as f64 * flight.segments as f64 * ns * 1e-9;
        let aloft = draws.min(8 * threads);
        Estimate {
            nodes: flight.nodes * draws,
            segments: flight.segments * draws,
            steps: flight.steps,
            memory_bytes: flight.memory_bytes * aloft as f64,
            wall_s: core_s / threads as f64,
            threads,
        }
    }

    /// Two phases run one after the other (the nominal flights, then the
    /// ensembles): the wall times add up, the heap is the larger.
    pub fn then(&self, next: &Estimate) -> Estimate {
        Estimate {
            nodes: self.nodes + next.nodes,
            segments: self.segments + next.segments,
            steps: self.steps.max(next.steps),
            memory_bytes: self.memory_bytes.max(next.memory_bytes),
            wall_s: self.wall_s + next.wall_s,
            threads: self.threads.max(next.threads),
        }
    }

    /// Whether the run is over 4 GB or 30 minutes.
    pub fn is_huge(&self) -> bool {
        self.memory_bytes > WARN_MEMORY_BYTES || self.wall_s > WARN_WALL_S
    }

    /// One line: "1,000,125 nodes, 2,000,124 segments, 1.2e8 steps: about 300 MB
    /// and 25 h on 2 threads".
    pub fn describe(&self) -> String {
        format!(
            "{} nodes, {} segments, {:.2e} steps: about {} and {} on {} thread{}",
            thousands(self.nodes),
            thousands(self.segments),
            self.steps as f64,
            bytes(self.memory_bytes),
            duration(self.wall_s),
            self.threads,
            if self.threads == 1 { "" } else { "s" }
        )
    }

    /// The warning to print before a huge run starts, or None.
    pub fn warning(&self) -> Option<String> {
        let mut why = Vec::new();
        if self.memory_bytes > WARN_MEMORY_BYTES {
            why.push("over 4 GB of memory");
        }
        if self.wall_s > WARN_WALL_S {
            why.push("over 30 minutes");
        }
        (!why.is_empty()).then(|| {
            format!(
                "warning: a huge run ({}): estimated {} ({:.0} ns per segment-step, {:.0} batched, and {:.0} bytes per node, as `netcast bench` measured); Ctrl-C stops it",
                why.join(" and "),
                self.describe(),
                NS_PER_SEGMENT_STEP,
                NS_PER_SEGMENT_STEP_BATCHED,
                BYTES_PER_NODE
            )
        })
    }
}

fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn bytes(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", (b / 1e6).max(1.0))
    }
}

fn duration(s: f64) -> String {
    if s >= 86_400.0 {
        format!("{:.1} days", s / 86_400.0)
    } else if s >= 3600.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s >= 60.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.0} s", s.max(1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_is_small() {
        let s = Scenario::default();
        let e = Estimate::of(&s, &Model::build(&s).unwrap(), 2);
        assert_eq!((e.nodes, e.segments, e.threads), (225, 324, 1));
        assert!(e.memory_bytes < 1e6 && e.wall_s < 60.0, "{e:?}");
        assert!(!e.is_huge() && e.warning().is_none());
    }

    #[test]
    fn a_large_net_for_long_is_huge() {
        // N = 1000 (the largest allowed): 1,000,125 nodes, 2,000,124 segments.
        let e = Estimate::from_counts(1_000_125, 2_000_124, 1_200_000_000, 2);
        assert_eq!(e.threads, 2);
        assert!((e.memory_bytes - 3.000375e8).abs() < 1.0);
        assert!((e.wall_s - 1.2e9 * 2_000_124.0 * 9e-9 / 2.0).abs() < 1.0);
        let w = e.warning().expect("huge");
        assert!(w.contains("over 30 minutes") && !w.contains("4 GB of memory"), "{w}");
        assert!(w.contains("1,000,125 nodes") && w.contains("300 MB") && w.contains("days"), "{w}");
    }

    #[test]
    fn memory_alone_makes_a_run_huge() {
        let e = Estimate::from_counts(20_000_000, 100, 1, 1);
        assert!(
            e.is_huge()
                && e.warning().unwrap().contains("a huge run (over 4 GB of memory): estimated 20,000,000 nodes")
                && e.wall_s < 1.0
        );
    }

    #[test]
    fn side_by_side_adds_heaps_and_shares_cores() {
        let one = Estimate::from_counts(1000, 1000, 1_000_000, 2);
        let four = Estimate::side_by_side(&[one; 4], 2);
        assert_eq!(four.nodes, 4000);
        assert!((four.memory_bytes - 4.0 * one.memory_bytes).abs() < 1e-6);
        assert!((four.wall_s - 2.0 * one.wall_s).abs() < 1e-9, "{four:?} {one:?}");
    }
}
