//! The tear-belt laws: load, unload, reload, tear at constant f, break at l3,
//! never heal; the energy they absorb; and the fitted law's fit.

use netcast_core::forces::tear_belt::{
    absorbed_energy, belt_elastic_energy, belt_force, fit_envelope, BeltLaw, BeltLengths, FIT_TERMS,
};
use std::sync::LazyLock;

static B: LazyLock<BeltLengths> = LazyLock::new(|| BeltLengths::new(10.0, 0.1, 0.9, 1.0));

/// Drives a belt quasi-statically through elongations `path` (m) in fine steps,
/// committing its history as the run loop does; returns the work done on it (J,
/// midpoint rule: exact for a force linear within a step, whatever its jumps
/// between steps), its history and its force at each step.
fn drive(law: BeltLaw, path: &[f64]) -> (f64, f64, Vec<(f64, f64)>) {
    let (mut work, mut e_max) = (0.0, 0.0f64);
    let mut e = path[0];
    let mut trace = Vec::new();
    for w in path.windows(2) {
        let n = 200_000;
        let de = (w[1] - w[0]) / n as f64;
        for _ in 0..n {
            let f = belt_force(law, &B, e + 0.5 * de, de.signum(), e_max);
            work += f * de;
            e += de;
            e_max = e_max.max(e);
            trace.push((e, f));
        }
    }
    (work, e_max, trace)
}

#[test]
fn elastic_plastic_belt_loads_tears_unloads_reloads_and_breaks() {
    let law = BeltLaw::ElasticPlastic;
    // Elastic and reversible below l1.
    assert_eq!(belt_force(law, &B, 0.05, 1.0, 0.05), 5.0);
    assert!((belt_force(law, &B, 0.02, -1.0, 0.05) - 2.0).abs() < 1e-12);
    // Tears at constant f past its largest earlier elongation.
    for e in [0.1, 0.3, 0.6, 0.9] {
        assert_eq!(belt_force(law, &B, e, 1.0, e - 1e-6), 10.0);
    }
    // Unloads elastically from e_max = 0.5 with slope f/l1, then goes slack.
    assert!((belt_force(law, &B, 0.45, -1.0, 0.5) - 5.0).abs() < 1e-12);
    assert_eq!(belt_force(law, &B, 0.39, -1.0, 0.5), 0.0);
    // Reloads along the same line (no heal: slack up to e_max - l1 = 0.4).
    assert!(belt_force(law, &B, 0.4, 1.0, 0.5) < 1e-12);
    assert!((belt_force(law, &B, 0.48, 1.0, 0.5) - 8.0).abs() < 1e-12);
    // Softens from l2 to l3 and then is broken for good, even if it shortens.
    assert!((belt_force(law, &B, 0.95, 1.0, 0.95) - 5.0).abs() < 1e-12);
    assert_eq!(belt_force(law, &B, 1.0, 1.0, 1.0), 0.0);
    assert_eq!(belt_force(law, &B, 0.5, 1.0, 1.0), 0.0);
    assert_eq!(belt_force(law, &B, 0.05, 1.0, 1.2), 0.0);
}

#[test]
fn paper_belt_law_tears_only_while_lengthening_and_breaks() {
    let law = BeltLaw::Paper;
    assert_eq!(belt_force(law, &B, 0.05, 1.0, 0.05), 5.0);
    assert_eq!(belt_force(law, &B, 0.05, -1.0, 0.05), 5.0); // reversible before tearing
    assert_eq!(belt_force(law, &B, 0.5, 1.0, 0.5), 10.0);
    assert_eq!(belt_force(law, &B, 0.5, -1.0, 0.5), 0.0); // eq. 10: 0 when shortening
    assert_eq!(belt_force(law, &B, 0.05, 1.0, 0.5), 0.0); // torn: the elastic branch is gone
                                                          // The corrected third branch falls from f at l2 to 0 at l3.
    assert!((belt_force(law, &B, 0.92, 1.0, 0.92) - 8.0).abs() < 1e-12);
    assert!((belt_force(law, &B, 0.98, 1.0, 0.98) - 2.0).abs() < 1e-12);
    assert_eq!(belt_force(law, &B, 0.5, 1.0, 1.0), 0.0); // broken for good
}

#[test]
fn quasi_static_pull_absorbs_f_times_torn_length() {
    // Pull to 0.7, release to 0.3, pull again to 0.8, release to 0: torn length 0.7.
    let path = [0.0, 0.7, 0.3, 0.8, 0.0];
    let (work, e_max, trace) = drive(BeltLaw::ElasticPlastic, &path);
    let torn = e_max - B.l1;
    assert!((torn - 0.7).abs() < 1e-9);
    let elastic = belt_elastic_energy(BeltLaw::ElasticPlastic, &B, 0.0, e_max);
    assert_eq!(elastic, 0.0);
    assert!(
        (work - elastic - B.force * torn).abs() < 1e-9,
        "absorbed {} J, f x torn {} J",
        work - elastic,
        B.force * torn
    );
    assert!((absorbed_energy(&B, e_max) - B.force * torn).abs() < 1e-12);
    // Never above f, never negative.
    assert!(trace.iter().all(|&(_, f)| (0.0..=B.force).contains(&f)));
}

#[test]
fn paper_law_quasi_static_pull_also_loses_the_elastic_energy_at_first_tear() {
    let path = [0.0, 0.7, 0.3, 0.8, 0.0];
    let (work, e_max, _) = drive(BeltLaw::Paper, &path);
    // Eq. 10 tears at f whenever it lengthens past l1: 0.6 on the first pull and
    // 0.8 - 0.3 = 0.5 on the second (it has no memory of the torn length), plus the
    // f l1 / 2 of the elastic branch, lost at the first tear.
    let expected = 0.5 * B.force * B.l1 + B.force * (0.6 + 0.5);
    assert!((work - expected).abs() < 1e-9, "work {work} J, expected {expected} J");
    assert!(e_max < B.l3);
}

#[test]
fn both_laws_break_past_l3_and_absorb_the_whole_envelope() {
    let path = [0.0, 1.2, 0.0];
    let (work, _, _) = drive(BeltLaw::ElasticPlastic, &path);
    let envelope = B.envelope_work(B.l3);
    assert!((work - envelope).abs() < 1e-9);
    assert!((envelope - (0.5 * 10.0 * 0.1 + 10.0 * 0.8 + 0.5 * 10.0 * 0.1)).abs() < 1e-12);
    let (work_paper, _, _) = drive(BeltLaw::Paper, &path);
    assert!((work_paper - envelope).abs() < 1e-9);
}

/// RMS of the fit's residual against the envelope for coefficients `power`.
fn rms(power: [f64; FIT_TERMS], l1: f64, l2: f64) -> f64 {
    let b = BeltLengths { fit: power, ..BeltLengths::new(1.0, l1, l2, 1.0) };
    let n = 2001;
    let sum: f64 = (0..n)
        .map(|i| {
            let x = i as f64 / (n - 1) as f64;
            (b.fitted(x) - b.envelope(x)).powi(2)
        })
        .sum();
    (sum / n as f64).sqrt()
}

#[test]
fn fitted_law_is_a_nonnegative_least_squares_fit_of_the_envelope() {
    for (l1, l2) in [(0.1, 0.9), (0.02, 0.5), (0.4, 1.0), (0.3, 0.5), (0.05, 0.95)] {
        let fit = fit_envelope(l1, l2);
        assert!(fit.bernstein.iter().all(|&c| c >= 0.0), "{l1} {l2}: {:?}", fit.bernstein);
        let b = BeltLengths::new(1.0, l1, l2, 1.0);
        // Tension only and zero at zero elongation.
        assert_eq!(b.fitted(0.0), 0.0);
        assert!((0..=1000).all(|i| b.fitted(i as f64 / 1000.0) >= -1e-12));
        // The residual is the one reported, and no coefficient of the power basis
        // can be moved to lower it at first order where the fit is unconstrained
        // (every Bernstein coefficient positive): a least-squares optimum.
        assert!((rms(fit.power, l1, l2) - fit.rms_residual).abs() < 1e-12);
        if fit.bernstein.iter().all(|&c| c > 0.0) {
            for k in 0..FIT_TERMS {
                for h in [1e-4, -1e-4] {
                    let mut p = fit.power;
                    p[k] += h;
                    assert!(rms(p, l1, l2) > fit.rms_residual, "{l1} {l2}: moving term {k} by {h} lowers it");
                }
            }
        }
    }
    // The default fractions: the residual the docs state.
    let fit = fit_envelope(0.1, 0.9);
    assert!((fit.rms_residual - 0.037).abs() < 0.0005, "rms {}", fit.rms_residual);
}

#[test]
fn fitted_law_stores_and_returns_its_energy_and_loses_it_only_at_the_break() {
    let law = BeltLaw::Fitted;
    // Out to 0.7 and back: no net work, and the work out is the stored energy.
    let (work, e_max, trace) = drive(law, &[0.0, 0.7, 0.0]);
    assert!(work.abs() < 1e-9, "net work {work} J");
    assert!(trace.iter().all(|&(_, f)| f >= 0.0));
    let (work_out, _, _) = drive(law, &[0.0, 0.7]);
    let stored = belt_elastic_energy(law, &B, 0.7, e_max);
    assert!((work_out - stored).abs() < 1e-9, "work {work_out} J, stored {stored} J");
    // It has no history: the same force loading and unloading.
    assert_eq!(belt_force(law, &B, 0.5, 1.0, 0.7), belt_force(law, &B, 0.5, -1.0, 0.7));
    // Past l3 it breaks for good; what it held is lost.
    let (work, _, _) = drive(law, &[0.0, 1.2, 0.0]);
    let held = B.force * B.l3 * B.fitted_integral(1.0);
    assert!((work - held).abs() < 1e-9, "absorbed {work} J, held at l3 {held} J");
    assert_eq!(belt_force(law, &B, 0.5, 1.0, 1.2), 0.0);
    assert_eq!(belt_elastic_energy(law, &B, 0.5, 1.2), 0.0);
}
