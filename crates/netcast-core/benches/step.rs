//! Benchmarks: one force evaluation and one full step at N = 10, 50, 100 and 200
//! nodes per edge (reference net with its tether), and the whole 5 s reference
//! flight. `cargo bench -p netcast-core`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use netcast_core::forces::environment::Vacuum;
use netcast_core::forces::{Evaluation, ForceModel};
use netcast_core::{Scenario, Simulation};
use std::time::{Duration, Instant};

/// Runs `f` on a worker of rayon's pool, as the `netcast` program runs its commands,
/// so that the parallel passes of a large net fork and join inside the pool.
fn in_pool(f: impl FnOnce() -> Duration + Send) -> Duration {
    rayon::scope(|_| f())
}

fn sized(n: usize) -> Scenario {
    let mut s = Scenario::default();
    s.net.nodes_per_edge = n;
    s
}

fn force_and_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("force_evaluation");
    for n in [10usize, 50, 100, 200] {
        let mut sim = Simulation::new(&sized(n)).unwrap();
        // Into the flight, so that threads are taut and the tether is paying out.
        for _ in 0..2000 {
            sim.step().unwrap();
        }
        let model = sim.model().clone();
        let state = sim.state().clone();
        let lanes = sim.lanes().clone();
        let mut out = Evaluation::new(&model);
        group.throughput(Throughput::Elements(model.links.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            let forces = ForceModel { model: &model, lanes: &lanes, environment: &Vacuum, contact_weight: 1.0 };
            b.iter(|| forces.evaluate(&state, 0.0, &state.position, &state.velocity, &mut out))
        });
    }
    group.finish();
    let mut group = c.benchmark_group("step");
    for n in [10usize, 50, 100, 200] {
        let mut sim = Simulation::new(&sized(n)).unwrap();
        group.throughput(Throughput::Elements(sim.model().links.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_custom(|iters| {
                in_pool(|| {
                    let start = Instant::now();
                    for _ in 0..iters {
                        sim.step().unwrap();
                    }
                    start.elapsed()
                })
            })
        });
    }
    group.finish();
}

fn reference_flight(c: &mut Criterion) {
    let mut group = c.benchmark_group("reference_flight");
    group.sample_size(10);
    let s = Scenario::default();
    group.bench_function("both_controls_5s", |b| b.iter(|| Simulation::new(&s).unwrap().run().unwrap()));
    group.finish();
}

criterion_group!(benches, force_and_step, reference_flight);
criterion_main!(benches);
