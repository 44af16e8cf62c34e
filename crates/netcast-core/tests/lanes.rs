//! Bit identity of the batch engine (issue 10): a flight gives the same bits alone
//! and as a lane of a batch, at every lane width and on any thread count.

use netcast_core::batch::{batch_key, fly, Lanes};
use netcast_core::{RunOutput, Scenario, SimError};

fn short(mut s: Scenario, duration: f64) -> Scenario {
    s.duration = duration;
    s
}

/// Flights whose pilots differ by small launch errors (the kind of scatter an
/// ensemble flies), with the belt force and the brake differing too.
fn dispersed(n: usize, duration: f64) -> Vec<Scenario> {
    (0..n)
        .map(|i| {
            let mut s = short(Scenario::default(), duration);
            let x = i as f64;
            for p in 0..4 {
                let y = (x * 4.0 + p as f64 + 1.0).sin();
                s.pilots.speed[p] += 0.3 * y;
                s.pilots.angle[p] += 0.5 * y;
                s.pilots.azimuth[p] += 0.7 * y;
                s.pilots.mass[p] += 0.01 * y;
            }
            s.pilots.delay[i % 4] = 0.0005 * (i % 3) as f64;
            s.belts.force = 10.0 + x;
            s.brake.force = 2.0 + 0.25 * x;
            s.brake.area_max = 0.6 + 0.01 * x;
            s
        })
        .collect()
}

fn flown(scenarios: &[Scenario], lanes: usize, threads: usize) -> Vec<Result<RunOutput, SimError>> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| fly(scenarios, Lanes::Fixed(lanes), &|| ()))
}

fn assert_same(a: &[Result<RunOutput, SimError>], b: &[Result<RunOutput, SimError>], what: &str) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        let (x, y) = (x.as_ref().unwrap(), y.as_ref().unwrap());
        // PartialEq on f64 would let -0 equal +0: compare the bits of the debug text too.
        assert_eq!(x.summary, y.summary, "{what}: flight {i}");
        assert_eq!(x.series, y.series, "{what}: flight {i}");
        assert_eq!(format!("{:?}", x.summary), format!("{:?}", y.summary), "{what}: flight {i}");
    }
}

#[test]
fn dispersed_flights_give_the_same_bits_alone_and_in_batches_of_every_width() {
    let s = dispersed(8, 0.25);
    let keys: Vec<_> = s.iter().map(batch_key).collect();
    assert!(keys.iter().all(|k| k.is_some() && *k == keys[0]), "the flights share a batch");
    let alone = flown(&s, 1, 1);
    // The flights differ: the test would pass trivially otherwise.
    let t: Vec<f64> = alone.iter().map(|r| r.as_ref().unwrap().summary.energy.damping_j).collect();
    assert!(t.windows(2).all(|w| w[0] != w[1]), "{t:?}");
    for lanes in [2, 4, 8] {
        assert_same(&alone, &flown(&s, lanes, 1), &format!("{lanes} lanes, 1 thread"));
    }
    assert_same(&alone, &flown(&s, 4, 2), "4 lanes, 2 threads");
}

#[test]
fn paper_cases_give_the_same_bits_alone_and_in_batches() {
    let cases: Vec<Scenario> = short(Scenario::default(), 0.3).paper_cases().into_iter().map(|(_, s)| s).collect();
    let alone = flown(&cases, 1, 2);
    for lanes in [2, 4] {
        assert_same(&alone, &flown(&cases, lanes, 2), &format!("{lanes} lanes"));
    }
}

/// A lane that fails (here its energy bound is far below the scheme's closure
/// error) fails alone: the others of its batch finish with the bits they have alone.
#[test]
fn a_failing_lane_does_not_disturb_its_batch() {
    let mut s = dispersed(4, 0.05);
    s[2].integrator.max_energy_error = 1e-15;
    let keys: Vec<_> = s.iter().map(batch_key).collect();
    assert!(keys.iter().all(|k| *k == keys[0]));
    let batch = flown(&s, 4, 1);
    assert!(matches!(batch[2], Err(SimError::EnergyBudget { .. })), "{:?}", batch[2].as_ref().err());
    let alone = flown(&s, 1, 1);
    assert_eq!(format!("{:?}", batch[2]), format!("{:?}", alone[2]), "the same error alone and in the batch");
    for i in [0, 1, 3] {
        assert_eq!(batch[i].as_ref().unwrap().summary, alone[i].as_ref().unwrap().summary, "flight {i}");
    }
}

/// The other code paths that run per lane: the RK4 stages, and the environments'
/// forces (ground gravity and drag with its zero-length masks, orbital CW terms).
#[test]
fn rk4_ground_and_orbit_give_the_same_bits_alone_and_in_batches() {
    use netcast_core::scenario::{EnvironmentKind, IntegratorKind};
    type Setup = (&'static str, fn(&mut Scenario));
    let setups: [Setup; 3] = [
        ("rk4", |s| s.integrator.kind = IntegratorKind::Rk4),
        ("ground", |s| s.environment.kind = EnvironmentKind::Ground),
        ("orbit", |s| s.environment.kind = EnvironmentKind::Orbit),
    ];
    for (name, setup) in setups {
        let mut s = dispersed(4, 0.06);
        for x in &mut s {
            setup(x);
        }
        let alone = flown(&s, 1, 1);
        assert_same(&alone, &flown(&s, 4, 1), &format!("{name}, 4 lanes"));
        let w: Vec<f64> = alone.iter().map(|r| r.as_ref().unwrap().summary.energy.environment_work_j).collect();
        if name != "rk4" {
            assert!(w.iter().all(|&w| w != 0.0), "{name}: the environment does work: {w:?}");
        }
    }
}

/// `end = "first-spell"`: each flight ends at its own first spell's down-crossing.
/// In a batch the lanes end at different steps; each keeps its bits alone, its
/// effective working time is that of the whole flight, and it takes fewer steps.
#[test]
fn flights_ending_at_their_first_spell_keep_their_bits_in_a_batch() {
    let none = Scenario::default().paper_cases()[0].1.clone();
    let full: Vec<Scenario> = (0..4).map(|k| short(none.draw(7, k), 1.3)).collect();
    let early: Vec<Scenario> =
        full.iter().map(|s| Scenario { end: netcast_core::scenario::End::FirstSpell, ..s.clone() }).collect();
    let whole = flown(&full, 1, 2);
    let alone = flown(&early, 1, 2);
    assert_same(&alone, &flown(&early, 4, 1), "4 lanes");
    let steps: Vec<u64> = alone.iter().map(|r| r.as_ref().unwrap().summary.steps).collect();
    assert!(steps.windows(2).any(|w| w[0] != w[1]), "the lanes end at different steps: {steps:?}");
    for (w, a) in whole.iter().zip(&alone) {
        let (w, a) = (&w.as_ref().unwrap().summary, &a.as_ref().unwrap().summary);
        assert_eq!(w.effective_time_s, a.effective_time_s);
        assert_eq!(w.effective_distance_m, a.effective_distance_m);
        assert!(w.effective_time_s > 0.2, "the first spell ended: {}", w.effective_time_s);
        assert!(a.steps < w.steps, "{} steps against {}", a.steps, w.steps);
    }
}
