//! Runs are deterministic: the same scenario gives bit-identical results on any
//! thread count (fixed partition and summation order, no float atomics).

use netcast_core::forces::PARALLEL_MIN;
use netcast_core::{Scenario, Simulation};

fn run_on(threads: usize, s: &Scenario) -> (netcast_core::RunOutput, Vec<glam::DVec3>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(s).unwrap();
        while !sim.is_finished() {
            sim.step().unwrap();
        }
        let positions = sim.state().position.clone();
        (Simulation::new(s).unwrap().run().unwrap(), positions)
    })
}

#[test]
fn same_bits_on_one_and_two_threads() {
    let mut s = Scenario::default();
    s.net.nodes_per_edge = 130; // 33,540 links: above PARALLEL_MIN, so the passes split
    s.duration = 0.004;
    s.output.interval = 0.0005;
    let (a, pa) = run_on(1, &s);
    let (b, pb) = run_on(2, &s);
    let m = Simulation::new(&s).unwrap().model().links.len();
    assert!(m >= PARALLEL_MIN, "{m} links do not exercise the parallel path");
    assert_eq!(pa.len(), pb.len());
    for (x, y) in pa.iter().zip(&pb) {
        assert_eq!(x.to_array().map(f64::to_bits), y.to_array().map(f64::to_bits));
    }
    assert_eq!(a.series, b.series);
    assert_eq!(a.summary, b.summary);
    assert!(a.series.rows.last().unwrap().com.velocity.z > 0.0);
}
