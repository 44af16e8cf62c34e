//! Step convergence as a statistical statement (issue 10, docs/validation.md §3).
//!
//! Past about 1 s the flight is chaotic: one flight's effective working time does
//! not converge under step halving (a 1e-9 change of one pilot's speed moves it by
//! 13 %), so a single-flight bound tests nothing. What must converge is its
//! distribution over the launch scatter. 32 draws of the scenario's default
//! dispersion are flown for no control and for both controls, at the automatic step
//! and at half of it (the same draws at both steps). The ensemble means of the
//! effective working time must agree within two combined standard errors, and the
//! mean first-opening peak area within 0.5 %.

use netcast_core::batch::{fly, Lanes};
use netcast_core::model::Model;
use netcast_core::sim::Cadence;
use netcast_core::{Scenario, Summary};

const FLIGHTS: usize = 32;
const SEED: u64 = 2026;

fn summaries(flights: &[Scenario]) -> Vec<Summary> {
    fly(flights, Lanes::Auto, &|| ()).into_iter().map(|r| r.expect("every draw flies").summary).collect()
}

/// Mean and standard error of the mean.
fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

#[test]
fn ensemble_means_converge_under_step_halving() {
    for (name, mut base) in [("no control", Scenario::no_control()), ("both", Scenario::default())] {
        base.duration = 2.5;
        let draws: Vec<Scenario> = (0..FLIGHTS).map(|k| base.draw(SEED, k)).collect();
        let halved: Vec<Scenario> = draws
            .iter()
            .map(|s| {
                let mut h = s.clone();
                h.integrator.dt = Cadence::of(s, &Model::build(s).unwrap()).dt / 2.0;
                h
            })
            .collect();
        let (a, b) = (summaries(&draws), summaries(&halved));
        assert!(b[0].dt_s < 0.51 * a[0].dt_s, "{name}: the second ensemble runs at half the step");
        let time = |s: &[Summary]| mean_se(&s.iter().map(|x| x.effective_time_s).collect::<Vec<_>>());
        let peak = |s: &[Summary]| mean_se(&s.iter().map(|x| x.peak_area_m2).collect::<Vec<_>>());
        let ((ta, sa), (tb, sb)) = (time(&a), time(&b));
        let bound = 2.0 * (sa * sa + sb * sb).sqrt();
        assert!(sa > 0.0, "{name}: the draws scatter");
        assert!((ta - tb).abs() <= bound, "{name}: effective time {ta:.4} ± {sa:.4} s against {tb:.4} ± {sb:.4} s");
        let ((pa, _), (pb, _)) = (peak(&a), peak(&b));
        assert!(pa > 100.0, "{name}: the nets open");
        let dp = (pb / pa - 1.0).abs();
        assert!(dp < 5e-3, "{name}: mean peak {pa:.3} -> {pb:.3} m2 ({dp:.2e})");
        eprintln!(
            "{name}: effective time {ta:.4} ± {sa:.4} s -> {tb:.4} ± {sb:.4} s (bound {bound:.4}); mean peak {pa:.3} -> {pb:.3} m2 ({dp:.2e})"
        );
    }
}
