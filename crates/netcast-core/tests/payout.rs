//! The tether: payout node by node, paid-out mass, the brake window and the
//! fully paid-out tether holding the net back.

use netcast_core::sim::{Frame, Observer};
use netcast_core::{Scenario, Simulation};

#[test]
fn node_is_released_exactly_when_distance_passes_l0() {
    let mut s = Scenario::no_control();
    s.duration = 1.2;
    let mut sim = Simulation::new(&s).unwrap();
    let l0 = s.tether.segment_length;
    let mut released = 0;
    while !sim.is_finished() {
        let before = sim.state().payout[0].released;
        let t = sim.model().tether.clone().unwrap();
        let len_before = sim.model().link_length(t.links[before] as usize, &sim.state().position);
        sim.step().unwrap();
        let after = sim.state().payout[0].released;
        if after > before {
            assert_eq!(after, before + 1, "one node per step at this speed");
            let len = sim.model().link_length(t.links[before] as usize, &sim.state().position);
            assert!(len_before <= l0 && len > l0, "released at {len} m (was {len_before} m)");
            released += 1;
        } else {
            let len = sim.model().link_length(t.links[before] as usize, &sim.state().position);
            assert!(len <= l0, "segment at {len} m > l0 but not released");
        }
        // The paid-out mass equals the paid-out length times the linear density.
        let paid: f64 = t.nodes[1..=after].iter().map(|&n| sim.model().mass[n as usize]).sum();
        let expected = sim.state().released_length(sim.model(), 0) * t.linear_density;
        assert!((paid - expected).abs() <= 1e-12 * expected.max(1.0));
        // Stored nodes stay at the launcher.
        for &n in &t.nodes[after + 1..] {
            assert_eq!(sim.state().position[n as usize], glam::DVec3::ZERO);
        }
    }
    assert!(released > 5, "the tether paid out {released} nodes");
}

/// Checks at every output row that the brake acts only while paying out and in the
/// area window.
struct BrakeWindow {
    window: (f64, f64),
    acted: usize,
}
impl Observer for BrakeWindow {
    fn frame(&mut self, f: &Frame<'_>) {
        let (m, n) = f.state.payout_nodes(f.model, 0).unwrap();
        let r = f.state.position[m] - f.state.position[n];
        let paying_out = r.dot(f.state.velocity[m]) > 0.0;
        let frac = f.evaluation.spread_area / f.model.design_area;
        let inside = frac >= self.window.0 && frac <= self.window.1;
        match f.evaluation.brake[0] {
            Some((node, force)) => {
                assert_eq!(node, m, "the brake acts on M_N");
                assert!(inside && paying_out, "brake at area fraction {frac} while paying out = {paying_out}");
                assert!((force.length() - 2.0).abs() < 1e-12);
                assert!(force.dot(r) < 0.0, "the brake pulls back toward the launcher");
                self.acted += 1;
            }
            None => assert!(!(inside && paying_out && r.length() > 0.0), "no brake at fraction {frac}"),
        }
    }
}

#[test]
fn brake_acts_only_while_paying_out_inside_area_window() {
    let mut s = Scenario::default();
    s.belts.enabled = false;
    s.duration = 2.0;
    let mut w = BrakeWindow { window: (s.brake.area_min, s.brake.area_max), acted: 0 };
    let out = Simulation::new(&s).unwrap().run_with(&mut w).unwrap();
    assert!(w.acted > 5);
    assert!(out.summary.energy.brake_j > 0.0);
    // A window the net never reaches: no brake work at all.
    s.brake.area_min = 5.0;
    s.brake.area_max = 6.0;
    let out = Simulation::new(&s).unwrap().run().unwrap();
    assert_eq!(out.summary.energy.brake_j, 0.0);
}

#[test]
fn fully_paid_out_tether_holds_the_net_back() {
    let mut s = Scenario::no_control();
    s.tether.length = 5.0;
    s.duration = 2.0;
    let out = Simulation::new(&s).unwrap().run().unwrap();
    let free = {
        let mut f = s.clone();
        f.tether.enabled = false;
        Simulation::new(&f).unwrap().run().unwrap()
    };
    // Without the tether the net flies on at a constant speed; held by 5 m of
    // tether, its centre of mass stays within reach of the launcher.
    let z_free = free.summary.final_com.position.z;
    let z = out.summary.final_com.position.z;
    assert!(z_free > 15.0, "free net at {z_free} m");
    let reach = s.tether.length + 10.0 + s.net.riser_length + 1.0; // tether + corner distance + riser
    assert!(out.series.rows.iter().all(|r| r.com.position.length() < reach), "tethered net beyond reach");
    assert_eq!(out.summary.released_length_m, 4.5, "all but the anchored node released");
    assert!(z < 0.5 * z_free);
}

/// Velocity Verlet leaves the stored tether past N out of its passes
/// (`Model::active_extent`) while the environment is inert. The same flight with an
/// environment that is not inert but puts no force on anything visits every node
/// and link; both must give the same bits, through the payout of many nodes.
#[test]
fn leaving_the_stored_tether_out_of_a_step_changes_no_bit() {
    use netcast_core::forces::environment::{Environment, Vacuum};
    use netcast_core::forces::{Evaluation, ForceModel};
    use netcast_core::integrate::verlet::VelocityVerlet;
    use netcast_core::integrate::TimeStepper;
    use netcast_core::model::{LaneParams, Model};
    use netcast_core::State;

    /// Not inert, and no force: the step visits everything.
    struct Nothing;
    impl Environment<f64> for Nothing {
        fn is_inert(&self) -> bool {
            false
        }
        fn add_forces(
            &self,
            _: &Model,
            _: &LaneParams,
            _: f64,
            _: &[glam::DVec3],
            _: &[glam::DVec3],
            _: &mut [glam::DVec3],
        ) {
        }
    }

    let s = Scenario::default();
    let model = Model::build(&s).unwrap();
    assert!(model.active_extent(0).0 < model.node_count, "the reference model has stored nodes to leave out");
    let lanes = LaneParams::of(&model);
    let t = model.tether.clone().unwrap();
    let dt = model.stable_step(s.integrator.safety);
    let fly = |environment: &dyn Environment<f64>| {
        let fm = ForceModel { model: &model, lanes: &lanes, environment, contact_weight: 1.0 };
        let mut state = State::initial(&model, &lanes);
        let mut e = Evaluation::new(&model);
        fm.evaluate(&state, 0.0, &state.position, &state.velocity, &mut e);
        let mut verlet = VelocityVerlet::default();
        for _ in 0..120_000 {
            verlet.step(&fm, &mut state, dt, &mut e);
            // Pay out as the run loop does: release N while |r_NM| > l0.
            let mut released = false;
            while state.payout[0].released + 2 < t.nodes.len() {
                let r = state.payout[0].released;
                if model.link_length(t.links[r] as usize, &state.position) <= t.segment_length {
                    break;
                }
                let n = t.nodes[r + 1] as usize;
                state.inverse_mass[n] = 1.0 / model.mass[n];
                state.payout[0].released += 1;
                released = true;
            }
            if released {
                fm.evaluate(&state, state.time, &state.position, &state.velocity, &mut e);
            }
        }
        (state, e.force, e.tension)
    };
    let (a, fa, ta) = fly(&Vacuum);
    let (b, fb, tb) = fly(&Nothing);
    assert!(a.payout[0].released > 10, "the tether paid out {} nodes", a.payout[0].released);
    assert_eq!(a.payout, b.payout);
    let bits = |v: &[glam::DVec3]| v.iter().flat_map(|p| p.to_array().map(f64::to_bits)).collect::<Vec<_>>();
    assert_eq!(bits(&a.position), bits(&b.position));
    assert_eq!(bits(&a.velocity), bits(&b.velocity));
    assert_eq!(bits(&fa), bits(&fb));
    assert_eq!(ta.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), tb.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
}
