//! Firing delays of the pilot masses and the placement of the tear belts.

use glam::DVec3;
use netcast_core::sim::{Frame, Observer};
use netcast_core::{Model, Scenario, Simulation};

struct Pilot0(Vec<(f64, DVec3, DVec3, f64)>);
impl Observer for Pilot0 {
    fn frame(&mut self, f: &Frame<'_>) {
        if let Some(r) = f.row {
            let p = f.model.pilots[0];
            self.0.push((r.t_s, f.state.position[p], f.state.velocity[p], r.energy.launched_j));
        }
    }
}

#[test]
fn delayed_pilot_is_held_until_it_fires_and_the_budget_still_closes() {
    let mut s = Scenario { duration: 0.6, ..Scenario::default() };
    s.pilots.delay = [0.1, 0.0, 0.0, 0.0];
    let model = Model::build(&s).unwrap();
    let p0 = model.pilots[0];
    let (x0, v_launch) = (model.initial_position[p0], model.launch_velocity_of(p0));
    let mut obs = Pilot0(Vec::new());
    let out = Simulation::new(&s).unwrap().run_with(&mut obs).unwrap();
    let e0 = out.summary.energy.initial_j;
    let per_pilot = 0.5 * 20.0f64.powi(2) * model.mass[p0];
    assert!((e0 - 4.0 * per_pilot).abs() < 1e-9 * e0);
    for &(t, x, v, launched) in &obs.0 {
        if t < 0.1 - 1e-12 {
            assert_eq!(x, x0, "held at t = {t}");
            assert_eq!(v, DVec3::ZERO);
            assert!((launched - 3.0 * per_pilot).abs() < 1e-9 * e0, "three pilots launched at t = {t}");
        } else {
            assert!((launched - e0).abs() < 1e-9 * e0, "all launched at t = {t}");
        }
    }
    // Fired with its launch velocity: just after 0.1 s it moves at about that speed.
    let after = obs.0.iter().find(|r| r.0 >= 0.1 + 1e-9).unwrap();
    assert!((after.2 - v_launch).length() < 0.1 * v_launch.length(), "velocity {:?} after firing", after.2);
    assert!(out.summary.max_closure_rel < 1e-3, "closure {}", out.summary.max_closure_rel);
    // The delay breaks the symmetry: the net drifts away from the late corner.
    assert!(out.summary.final_com.position.x > 0.0 || out.summary.final_com.position.y > 0.0);
}

#[test]
fn belts_fitted_only_inside_the_placement_band() {
    let s = Scenario::default();
    let all = Model::build(&s).unwrap();
    assert_eq!(all.belts.len(), 20, "N = 10: two diagonals of 9 segments, the middle one split");
    let mut outer = s.clone();
    outer.belts.inner_fraction = 0.5;
    let m = Model::build(&outer).unwrap();
    let half_diagonal = s.net.design_area.sqrt() / std::f64::consts::SQRT_2;
    let design = |i: u32| m.initial_position[i as usize] / s.net.fold_factor;
    for k in 0..m.belts.len() {
        let r = (0.5 * (design(m.belts.a[k]) + design(m.belts.b[k]))).length() / half_diagonal;
        assert!(r >= 0.5 - 1e-12, "belt {k} at r = {r}");
    }
    // Segment k (k = 0..9) of a diagonal has its midpoint at |k - 4| / 4.5 of the half
    // diagonal (the halves of the split middle one at 0.25 / 4.5): 4/4.5 and 3/4.5 are
    // at or past 0.5, two segments at each end of each diagonal.
    assert_eq!(m.belts.len(), 8);
    let mut bad = s.clone();
    bad.belts.inner_fraction = 0.8;
    bad.belts.outer_fraction = 0.3;
    let e = Model::build(&bad).unwrap_err();
    assert_eq!(e.key(), "belts.inner_fraction");
}
