//! What a batched flight costs against the size of its net (docs/performance.md,
//! "Ensembles"): the cost per segment-step per flight of the reference flight's
//! net at `N` nodes per edge, flown alone (`f64`) and as 2 and 4 lanes, with the
//! bytes of node arrays a step streams through (the working set of the node
//! passes) beside it.
//!
//! Each round steps one simulation of each width for the same number of steps, in
//! turn, so that a change of the machine's load falls on all; the figure is the
//! median over the rounds. One thread.
//!
//! ```text
//! cargo run --release -p netcast-core --example lane_cost
//! ```

use netcast_core::lane::{F64x, Real};
use netcast_core::{Scenario, Simulation};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A batch of `R::LANES` reference flights at `n` nodes per edge, 0.2 s into the
/// flight (the net opening: most threads taut).
fn batch<R: Real>(n: usize) -> Simulation<R> {
    let flights: Vec<Scenario> = (0..R::LANES)
        .map(|k| {
            let mut s = Scenario::default();
            s.net.nodes_per_edge = n;
            s.pilots.speed[0] += 1e-4 * k as f64;
            s
        })
        .collect();
    let mut sim = Simulation::<R>::batch(&flights).unwrap();
    while sim.lane_state().time < 0.2 {
        sim.step().unwrap();
    }
    sim
}

/// Nanoseconds per segment-step per flight of `steps` steps of `sim`.
fn cost<R: Real>(sim: &mut Simulation<R>, steps: usize) -> f64 {
    let segments = sim.model().links.len() as f64;
    let start = Instant::now();
    for _ in 0..steps {
        sim.step().unwrap();
    }
    start.elapsed().as_secs_f64() * 1e9 / (steps as f64 * segments * R::LANES as f64)
}

fn main() {
    rayon::ThreadPoolBuilder::new().num_threads(1).build_global().unwrap();
    println!("N  nodes  segments  node arrays KiB (1 / 2 / 4 lanes)  ns per segment-step per flight: alone  2 lanes  4 lanes  4 lanes vs alone");
    for n in [4, 6, 8, 10, 14, 20, 30] {
        let (mut s1, mut s2, mut s4) = (batch::<f64>(n), batch::<F64x<2>>(n), batch::<F64x<4>>(n));
        let nodes = s1.model().node_count;
        let segments = s1.model().links.len();
        // The step's node arrays: position, velocity, start velocity, prediction,
        // force, damping force and its start value (seven three-vectors), and the
        // inverse mass, per lane.
        let kib = |lanes: usize| (nodes * lanes * 8 * (7 * 3 + 1)) as f64 / 1024.0;
        let steps = (2_000_000 / segments).max(20);
        let (mut c1, mut c2, mut c4) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..9 {
            c1.push(cost(&mut s1, steps));
            c2.push(cost(&mut s2, steps));
            c4.push(cost(&mut s4, steps));
        }
        let (c1, c2, c4) = (median(c1), median(c2), median(c4));
        println!(
            "{n:>2}  {nodes:>5}  {segments:>8}  {:>6.0} / {:>4.0} / {:>4.0}  {c1:>6.2}  {c2:>6.2}  {c4:>6.2}  {:>5.2}",
            kib(1),
            kib(2),
            kib(4),
            c1 / c4
        );
    }
}
