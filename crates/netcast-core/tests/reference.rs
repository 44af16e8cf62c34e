//! The reference flight: conservation, the energy budget, convergence under step
//! halving, symmetry and the cross-check of the two integrators.

use glam::DVec3;
use netcast_core::scenario::IntegratorKind;
use netcast_core::sim::{Frame, Observer};
use netcast_core::{Scenario, Simulation, Summary};

fn run(s: &Scenario) -> Summary {
    Simulation::new(s).expect("valid scenario").run().expect("run completes").summary
}

fn zero_damping(s: &mut Scenario) {
    for m in
        [&mut s.threads.mesh, &mut s.threads.edge, &mut s.threads.diagonal, &mut s.threads.riser, &mut s.threads.tether]
    {
        m.damping_ratio = 0.0;
    }
}

#[test]
fn energy_budget_closes_within_1e3_in_all_four_cases_over_5_s() {
    for (name, s) in Scenario::default().paper_cases() {
        let m = run(&s);
        assert!(m.max_closure_rel < 1e-3, "{name}: closure {:.3e} (dt {:e})", m.max_closure_rel, m.dt_s);
        // Something was dissipated where it should be, and nothing where it should not.
        assert!(m.energy.damping_j > 0.0);
        assert_eq!(m.energy.tearing_j > 0.0, s.belts.enabled, "{name}: tearing {}", m.energy.tearing_j);
        assert_eq!(m.energy.brake_j > 0.0, s.brake.force > 0.0, "{name}: brake {}", m.energy.brake_j);
        assert!(m.energy.tearing_j >= 0.0 && m.energy.brake_j >= 0.0);
    }
}

/// Records the net's total linear momentum at each output row.
struct Momentum(Vec<DVec3>);
impl Observer for Momentum {
    fn frame(&mut self, f: &Frame<'_>) {
        let p = (0..f.model.node_count).map(|i| f.state.velocity[i] * f.model.mass[i]).sum();
        self.0.push(p);
    }
}

#[test]
fn momentum_is_conserved_in_vacuum_without_tether() {
    let mut s = Scenario::default();
    s.tether.enabled = false;
    // Break the symmetry so that the momentum is not zero by symmetry alone.
    s.pilots.speed = [20.0, 22.0, 19.0, 21.5];
    s.pilots.azimuth = [10.0, -5.0, 0.0, 30.0];
    let mut m = Momentum(Vec::new());
    Simulation::new(&s).unwrap().run_with(&mut m).unwrap();
    let p0 = m.0[0];
    assert!(p0.length() > 1.0);
    let worst = m.0.iter().map(|p| (*p - p0).length() / p0.length()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "momentum drift {worst:.3e}");
}

/// With zeta = 0 and no belts or tether, total energy stays within 1e-3 over 5 s
/// at the automatic step, and halving the step shows the order of the error.
/// Measured: 4.2e-4, 1.5e-4, 4.7e-5, orders 1.49 and 1.67, below the 2 of a smooth
/// problem because threads snap taut and go slack (the elastic force has a kink at
/// l = l0); `analytic::verlet_energy_error_is_second_order_while_threads_stay_taut`
/// shows order 2 for the same scheme without kinks.
#[test]
fn undamped_net_conserves_energy_and_error_is_second_order() {
    let mut s = Scenario::no_control();
    s.tether.enabled = false;
    zero_damping(&mut s);
    let base = run(&s);
    assert!(base.max_closure_rel < 1e-3, "energy error {:.3e} at dt {:e}", base.max_closure_rel, base.dt_s);
    let mut errors = vec![base.max_closure_rel];
    for div in [2.0, 4.0] {
        let mut h = s.clone();
        h.integrator.dt = base.dt_s / div;
        errors.push(run(&h).max_closure_rel);
    }
    let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("energy error {errors:?}, observed orders {orders:.2?}");
    for p in &orders {
        assert!(*p > 1.3 && *p < 2.6, "observed order {p:.2} (errors {errors:?})");
    }
}

/// Halving the step changes the first opening's peak area by < 0.5 % and its time
/// by < 1 %, with and without control. (The effective working time is chaotic in
/// the step: docs/validation.md shows the step sequence.)
#[test]
fn first_opening_converges_under_step_halving() {
    for (name, mut s) in [("no control", Scenario::no_control()), ("both", Scenario::default())] {
        s.duration = 2.0; // the first opening ends before 2 s in both cases
        let a = run(&s);
        let mut h = s.clone();
        h.integrator.dt = a.dt_s / 2.0;
        let b = run(&h);
        let da = (b.peak_area_m2 / a.peak_area_m2 - 1.0).abs();
        let dt = (b.peak_time_s / a.peak_time_s - 1.0).abs();
        assert!(a.peak_area_m2 > 100.0, "{name}: the net opens");
        assert!(da < 5e-3, "{name}: peak area {} -> {} ({da:.2e})", a.peak_area_m2, b.peak_area_m2);
        assert!(dt < 1e-2, "{name}: peak time {} -> {} ({dt:.2e})", a.peak_time_s, b.peak_time_s);
    }
}

#[test]
fn verlet_and_rk4_agree_on_first_opening_peak() {
    let mut s = Scenario::no_control();
    s.duration = 1.5;
    let v = run(&s);
    s.integrator.kind = IntegratorKind::Rk4;
    let r = run(&s);
    assert_eq!(r.integrator, "rk4");
    let d = (r.peak_area_m2 / v.peak_area_m2 - 1.0).abs();
    assert!(d < 5e-3, "verlet {} m2, rk4 {} m2", v.peak_area_m2, r.peak_area_m2);
}

/// Records the four pilot positions at each output row.
struct Pilots(Vec<(f64, [DVec3; 4])>);
impl Observer for Pilots {
    fn frame(&mut self, f: &Frame<'_>) {
        if let Some(row) = f.row {
            self.0.push((row.t_s, f.model.pilots.map(|p| f.state.position[p])));
        }
    }
}

/// The reference is symmetric under a quarter turn about the launch axis: each
/// corner's trajectory is its neighbour's, turned by 90 degrees.
#[test]
fn corner_trajectories_agree_under_quarter_turn_for_first_second() {
    let s = Scenario { duration: 1.0, ..Scenario::default() };
    let mut p = Pilots(Vec::new());
    Simulation::new(&s).unwrap().run_with(&mut p).unwrap();
    let turn = |v: DVec3| DVec3::new(-v.y, v.x, v.z);
    let mut worst = 0.0f64;
    for (_, c) in &p.0 {
        for k in 0..4 {
            let d = (turn(c[k]) - c[(k + 1) % 4]).length() / c[k].length();
            worst = worst.max(d);
        }
    }
    assert!(worst < 1e-9, "largest asymmetry {worst:.3e} relative");
}

/// A step far above the stability bound blows up; the run stops with a typed
/// error that names the time, the element and a smaller step, and does not panic.
#[test]
fn too_large_a_step_stops_with_an_error_naming_time_element_and_step() {
    let mut s = Scenario { duration: 1.0, ..Scenario::default() };
    s.integrator.dt = 2e-3;
    let err = Simulation::new(&s).unwrap().run().unwrap_err();
    match &err {
        netcast_core::SimError::NonFinite { time_s, element, suggested_dt_s, .. } => {
            assert!(*time_s > 0.0 && *time_s <= 1.0);
            assert!(!element.is_empty());
            assert!(*suggested_dt_s < 2e-3);
        }
        netcast_core::SimError::EnergyBudget { time_s, element, suggested_dt_s, closure_rel, bound, .. } => {
            assert!(*time_s > 0.0 && closure_rel.abs() > *bound);
            assert!(element.contains("segment"));
            assert!(*suggested_dt_s < 2e-3);
        }
        other => panic!("unexpected error {other}"),
    }
    let text = err.to_string();
    assert!(text.contains("t = ") && text.contains("integrator.dt"), "{text}");
}

/// The keys that later commands, study plans and users' scripts rely on exist and
/// are spelled so.
#[test]
fn documented_scenario_keys_exist() {
    let mut s = Scenario::default();
    for (k, v) in [
        ("duration", "2.5"),
        ("net.nodes_per_edge", "12"),
        ("net.fold_factor", "0.2"),
        ("belts.enabled", "false"),
        ("belts.force", "12"),
        ("belts.law", "paper"),
        ("belts.law", "elastic-plastic"),
        ("tether.enabled", "false"),
        ("brake.force", "3"),
        ("integrator.kind", "rk4"),
        ("integrator.dt", "0"),
        ("output.interval", "0.02"),
    ] {
        s.set(k, v).unwrap_or_else(|e| panic!("{k}: {e}"));
    }
    for class in ["mesh", "edge", "diagonal", "riser", "tether"] {
        for (field, v) in
            [("diameter", "0.002"), ("density", "1000"), ("youngs_modulus", "1e10"), ("damping_ratio", "0.2")]
        {
            let k = format!("threads.{class}.{field}");
            s.set(&k, v).unwrap_or_else(|e| panic!("{k}: {e}"));
        }
    }
    s.validate().unwrap();
    assert_eq!(s.net.nodes_per_edge, 12);
    assert_eq!(s.threads.riser.youngs_modulus, 1e10);
    assert_eq!(s.integrator.kind, IntegratorKind::Rk4);
    assert!(s.set("belts.law", "plastic").is_err());
    assert!(s.set("threads.rope.diameter", "1").is_err());
}

/// Node kinds follow the documented index layout, for even and odd N.
#[test]
fn node_kinds_follow_the_index_layout() {
    use netcast_core::model::NodeKind;
    for n in [10usize, 11] {
        let mut s = Scenario::default();
        s.net.nodes_per_edge = n;
        let m = netcast_core::Model::build(&s).unwrap();
        assert_eq!(m.kind(0), NodeKind::Mesh { i: 0, j: 0 });
        assert_eq!(m.kind(n + 2), NodeKind::Mesh { i: 2, j: 1 });
        if n % 2 == 0 {
            assert_eq!(m.kind(n * n), NodeKind::Centre);
            assert_eq!(m.centre, n * n);
        } else {
            assert_eq!(m.kind(m.centre), NodeKind::Mesh { i: n / 2, j: n / 2 });
        }
        for (k, &p) in m.pilots.iter().enumerate() {
            assert_eq!(m.kind(p), NodeKind::Pilot(k));
            assert!(m.launch_velocity_of(p).length() > 19.99);
        }
        let t = m.tether.as_ref().unwrap();
        assert_eq!(m.kind(t.nodes[1] as usize), NodeKind::Tether(1));
        assert_eq!(m.kind(*t.nodes.last().unwrap() as usize), NodeKind::Tether(120));
        assert_eq!(m.launch_velocity.len(), 4);
    }
}

/// A flight with no spell of effective working totals +0 s and +0 m: an empty
/// f64 sum is -0, which the summary wrote as `-0.0`.
#[test]
fn a_flight_without_a_spell_totals_positive_zero() {
    let m = run(&Scenario { duration: 0.05, ..Scenario::default() });
    assert!(m.spells.is_empty(), "no spell by 0.05 s");
    for total in [m.effective_time_total_s, m.effective_distance_total_m] {
        assert!(total == 0.0 && total.is_sign_positive(), "{total:?}");
    }
}
