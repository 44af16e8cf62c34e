//! The target, its contact and the capture (docs/capture.md): closed-form checks
//! of the contact law and the rigid body, and the conservation laws through a
//! capture. Each bound is stated in docs/capture.md, "Tests".

use glam::{DQuat, DVec3};
use netcast_core::forces::contact::{ContactLaw, Shape};
use netcast_core::forces::environment::{Environment, Ground, Vacuum};
use netcast_core::forces::{Evaluation, ForceModel};
use netcast_core::integrate::verlet::VelocityVerlet;
use netcast_core::integrate::TimeStepper;
use netcast_core::model::{solid_inertia, LaneParams, LinkSet, Model, TargetModel, ThreadClass};
use netcast_core::rigid::{MassProperties, RigidBody};
use netcast_core::scenario::{EnvironmentConfig, EnvironmentKind, IntegratorKind, TargetShape, ThreadsConfig};
use netcast_core::{Scenario, Simulation, State};
use std::f64::consts::PI;

/// A free-form system with a target, stepped with the library's velocity Verlet.
struct Rig {
    model: Model,
    lanes: LaneParams,
    state: State,
    current: Evaluation,
    verlet: VelocityVerlet,
    environment: Box<dyn Environment>,
    time: f64,
    steps: u64,
}

impl Rig {
    fn new(
        mass: Vec<f64>,
        position: Vec<DVec3>,
        velocity: Vec<DVec3>,
        links: LinkSet,
        target: TargetModel,
        environment: Box<dyn Environment>,
    ) -> Rig {
        let model = Model::from_parts(mass, position, velocity, links).with_target(target);
        let lanes = LaneParams::of(&model);
        let state = State::initial(&model, &lanes);
        let mut current = Evaluation::new(&model);
        let contact_weight = model.contact_weight(0);
        ForceModel { model: &model, lanes: &lanes, environment: environment.as_ref(), contact_weight }.evaluate(
            &state,
            0.0,
            &state.position,
            &state.velocity,
            &mut current,
        );
        Rig { model, lanes, state, current, verlet: VelocityVerlet::default(), environment, time: 0.0, steps: 0 }
    }

    fn step(&mut self, dt: f64) {
        self.steps += 1;
        let fm = ForceModel {
            model: &self.model,
            lanes: &self.lanes,
            environment: self.environment.as_ref(),
            contact_weight: self.model.contact_weight(self.steps),
        };
        self.verlet.step(&fm, &mut self.state, dt, &mut self.current);
        self.time += dt;
    }

    fn touching(&self) -> bool {
        !self.current.target[0].contact.points.is_empty()
    }
}

fn body_at(position: DVec3) -> RigidBody {
    RigidBody { position, velocity: DVec3::ZERO, orientation: DQuat::IDENTITY, momentum_body: DVec3::ZERO }
}

/// A fixed plane z = 0: the top face of a large fixed box.
fn plane(law: ContactLaw) -> TargetModel {
    let shape = Shape::Box { half_extents: DVec3::new(100.0, 100.0, 1.0) };
    TargetModel::new(shape, 1.0, None, true, body_at(DVec3::new(0.0, 0.0, -1.0)), law)
}

/// The bounce of one point mass at `v` along the normal: (restitution, contact
/// time), with the relative velocity taken against the target's.
fn bounce(target: TargetModel, start: DVec3, v: DVec3, m: f64) -> (f64, f64) {
    let mut rig = Rig::new(vec![m], vec![start], vec![v], LinkSet::default(), target, Box::new(Vacuum));
    let dt = 1e-5;
    let (mut t_in, mut t_out) = (None, None);
    for _ in 0..200_000 {
        rig.step(dt);
        match (rig.touching(), t_in) {
            (true, None) => t_in = Some(rig.time),
            (false, Some(_)) => {
                t_out = Some(rig.time);
                break;
            }
            _ => {}
        }
    }
    let duration = t_out.expect("the contact ends") - t_in.expect("the mass touches");
    let relative = rig.state.velocity[0] - rig.state.target[0].body.velocity;
    (relative.length() / v.length(), duration)
}

fn expected(k: f64, zeta: f64, m_eff: f64) -> (f64, f64) {
    let wd = (k / m_eff).sqrt() * (1.0 - zeta * zeta).sqrt();
    ((-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp(), PI / wd)
}

/// Bound: restitution exp(-pi zeta / sqrt(1 - zeta^2)) and contact time pi / omega_d,
/// both within 1 %, off a fixed plane, a fixed sphere and a free sphere.
#[test]
fn a_point_mass_bounces_with_the_restitution_and_contact_time_of_the_spring_dashpot() {
    let law = ContactLaw { stiffness: 1e4, damping_ratio: 0.2, friction: 0.0 };
    let (e0, t0) = expected(1e4, 0.2, 1.0);
    let cases = [
        ("plane", plane(law), DVec3::new(0.3, -0.2, 0.5), 1.0),
        (
            "fixed sphere",
            TargetModel::new(Shape::Sphere { radius: 1.0 }, 1.0, None, true, body_at(DVec3::ZERO), law),
            DVec3::new(0.0, 0.0, 1.5),
            1.0,
        ),
    ];
    for (name, target, start, m) in cases {
        let (e, t) = bounce(target, start, DVec3::new(0.0, 0.0, -1.0), m);
        assert!((e / e0 - 1.0).abs() < 0.01, "{name}: restitution {e} against {e0}");
        assert!((t / t0 - 1.0).abs() < 0.01, "{name}: contact time {t} s against {t0} s");
    }
    // A free sphere of 3 kg: the same figures with the reduced mass.
    let free = TargetModel::new(Shape::Sphere { radius: 1.0 }, 3.0, None, false, body_at(DVec3::ZERO), law);
    let (e1, t1) = expected(1e4, 0.2, 0.75);
    let (e, t) = bounce(free, DVec3::new(0.0, 0.0, 1.5), DVec3::new(0.0, 0.0, -1.0), 1.0);
    assert!((e / e1 - 1.0).abs() < 0.01, "free sphere: restitution {e} against {e1}");
    assert!((t / t1 - 1.0).abs() < 0.01, "free sphere: contact time {t} s against {t1} s");
}

/// A mass on the plane under gravity (tilted by `tilt` deg from the normal), at
/// rest at its equilibrium depth with velocity `vx`: its x velocity at `times`.
fn slide(mu: f64, tilt: f64, vx: f64, times: &[f64]) -> Vec<(f64, f64)> {
    let (m, k, g) = (2.0, 1e5, 9.81);
    let law = ContactLaw { stiffness: k, damping_ratio: 0.5, friction: mu };
    let a = tilt.to_radians();
    let env = EnvironmentConfig {
        kind: EnvironmentKind::Ground,
        gravity: g,
        gravity_direction: [a.sin(), 0.0, -a.cos()],
        air_density: 0.0,
        ..EnvironmentConfig::default()
    };
    let ground = Ground::new(&env, &ThreadsConfig::default(), Vec::new());
    let depth = m * g * a.cos() / k;
    let mut rig = Rig::new(
        vec![m],
        vec![DVec3::new(0.0, 0.0, -depth)],
        vec![DVec3::X * vx],
        LinkSet::default(),
        plane(law),
        Box::new(ground),
    );
    let dt = 1e-5;
    let mut out = Vec::new();
    let mut n = 0u64;
    for &t in times {
        while (n as f64) * dt < t - 1e-12 {
            rig.step(dt);
            n += 1;
        }
        out.push((rig.state.position[0].x, rig.state.velocity[0].x));
    }
    out
}

/// Bound: a mass sliding under a steady normal load decelerates at mu N / m
/// within 1 %; below the static limit (tan a = mu / 2) it holds: it moves less
/// than 1 % of its frictionless slide in 1 s; above it (tan a = 1.5 mu) it slides
/// at g (sin a - mu cos a) within 1 %.
#[test]
fn coulomb_friction_decelerates_a_sliding_mass_and_holds_one_below_the_limit() {
    let (mu, g) = (0.4, 9.81);
    let v = slide(mu, 0.0, 2.0, &[0.1, 0.4]);
    let a = (v[0].1 - v[1].1) / 0.3;
    assert!((a / (mu * g) - 1.0).abs() < 0.01, "deceleration {a} against mu g = {}", mu * g);

    let tilt = (0.5 * mu).atan().to_degrees();
    let x = slide(mu, tilt, 0.0, &[1.0])[0].0;
    let free = 0.5 * g * tilt.to_radians().sin();
    assert!(x.abs() < 0.01 * free, "held mass moved {x} m in 1 s (frictionless {free} m)");

    let tilt = (1.5 * mu).atan();
    let v = slide(mu, tilt.to_degrees(), 0.0, &[0.1, 0.4]);
    let a = (v[1].1 - v[0].1) / 0.3;
    let want = g * (tilt.sin() - mu * tilt.cos());
    assert!((a / want - 1.0).abs() < 0.01, "sliding acceleration {a} against {want}");
}

/// Bound: a taut 2 m segment with its ends held, pressed in its middle at 2 m/s
/// by a free sphere of 1 kg and radius 0.1 m (smaller than the segment), holds
/// it: the depth stays within the undamped spring's `v sqrt(M / k)` = 2 cm, so
/// the centre never comes nearer the segment than `r - 2 cm`; the sphere goes
/// back at the contact's restitution (within 1 %); the contact never sits at a
/// node, and no node comes within `r`.
#[test]
fn a_taut_segment_holds_a_sphere_smaller_than_itself() {
    let mut links = LinkSet::default();
    links.push_spring(0, 1, 1.9, 1000.0, 0.0, ThreadClass::Mesh);
    let law = ContactLaw { stiffness: 1e4, damping_ratio: 0.3, friction: 0.0 };
    let r = 0.1;
    let mut start = body_at(DVec3::new(0.0, 0.0, -0.3));
    start.velocity = DVec3::new(0.0, 0.0, 2.0);
    let sphere = TargetModel::new(Shape::Sphere { radius: r }, 1.0, None, false, start, law);
    let ends = vec![DVec3::new(-1.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0)];
    let mut rig = Rig::new(vec![0.01, 0.01], ends, vec![DVec3::ZERO; 2], links, sphere, Box::new(Vacuum));
    rig.state.inverse_mass = vec![0.0, 0.0];
    let (mut touched, mut deepest, mut highest) = (false, 0.0f64, f64::MIN);
    for _ in 0..50_000 {
        rig.step(1e-5);
        for c in &rig.current.target[0].contact.points {
            touched = true;
            assert!(c.s > 0.0 && c.s < 1.0, "the contact sits at a node (s = {})", c.s);
            deepest = deepest.max(c.depth);
        }
        let x = rig.state.target[0].body.position;
        for p in &rig.state.position {
            assert!((*p - x).length() > r, "a node reached the sphere");
        }
        highest = highest.max(x.z);
    }
    assert!(touched, "the sphere met the segment");
    let bound = 2.0 * (1.0f64 / 1e4).sqrt();
    assert!(deepest < bound, "depth {deepest} m, bound {bound} m");
    assert!(highest < -r + bound, "the sphere went through: its centre reached z = {highest}");
    // It goes back at the restitution of the contact (zeta = 0.3), within 1 %.
    let v = rig.state.target[0].body.velocity;
    let (e, _) = expected(1e4, 0.3, 1.0);
    assert!((v.z / (-2.0 * e) - 1.0).abs() < 0.01, "the sphere goes back at {v}, not at {}", 2.0 * e);
}

/// Bound: a torque-free box tumbling about its intermediate axis for 10 s keeps
/// its kinetic energy and its angular momentum (world frame) to 1e-6 relative,
/// while it flips (the intermediate-axis instability).
#[test]
fn a_free_box_tumbling_about_its_intermediate_axis_keeps_energy_and_angular_momentum() {
    let shape = Shape::Box { half_extents: DVec3::new(0.5, 1.0, 1.5) };
    let m = MassProperties { mass: 10.0, inertia: solid_inertia(&shape, 10.0) };
    assert!(m.inertia.x > m.inertia.y && m.inertia.y > m.inertia.z, "y is the intermediate axis");
    let omega = DVec3::new(0.02, 2.0, 0.02);
    let mut b = RigidBody {
        position: DVec3::ZERO,
        velocity: DVec3::new(0.1, 0.0, 0.0),
        orientation: DQuat::from_rotation_x(0.3),
        momentum_body: omega * m.inertia,
    };
    let (e0, l0) = (b.kinetic_energy(&m), b.angular_momentum());
    let dt = 1e-3;
    let mut flipped = false;
    for _ in 0..10_000 {
        b.drift(&m, dt);
        flipped |= b.omega_body(&m).y < 0.0;
    }
    assert!(flipped, "the box flips about its intermediate axis");
    let de = (b.kinetic_energy(&m) - e0).abs() / e0;
    let dl = (b.angular_momentum() - l0).length() / l0.length();
    assert!(de < 1e-6, "energy drift {de}");
    assert!(dl < 1e-6, "angular momentum drift {dl}");
}

fn scenario_file(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    toml::from_str(&text).unwrap()
}

/// Bound: in vacuum with no tether, the total linear momentum of the net and the
/// target is conserved to 1e-9 of its size through a capture (contact, friction
/// and the drawstring closing).
#[test]
fn momentum_of_net_and_target_is_conserved_through_a_capture() {
    let mut s = scenario_file("capture-sphere.toml");
    s.tether.enabled = false;
    s.duration = 2.0;
    let mut sim = Simulation::new(&s).unwrap();
    let momentum = |sim: &Simulation| {
        let (st, model, lanes) = (sim.state(), sim.model(), sim.lanes());
        let t = model.target.as_ref().unwrap();
        let mut p = st.target[0].body.velocity * t.mass.mass;
        for i in 0..model.node_count {
            p += st.velocity[i] * lanes.mass(model, i);
        }
        p
    };
    let p0 = momentum(&sim);
    while !sim.is_finished() {
        sim.step().unwrap();
    }
    let p1 = momentum(&sim);
    let rel = (p1 - p0).length() / p0.length();
    let st = sim.state();
    assert!(st.target[0].body.velocity.length() > 0.01, "the target was pushed");
    assert!(st.closing[0].fraction < 1.0, "the drawstring closed");
    assert!(rel < 1e-9, "momentum changed by {rel} of {}", p0.length());
}

/// Bound: the energy budget closes within 1e-3 of E_0 over both capture scenarios,
/// and the contact, friction and closing terms are all at work.
#[test]
fn energy_budget_closes_in_both_capture_scenarios() {
    for name in ["capture-sphere.toml", "capture-tumbling-box.toml"] {
        let out = Simulation::new(&scenario_file(name)).unwrap().run().unwrap();
        let e = &out.summary.energy;
        assert!(out.summary.max_closure_rel < 1e-3, "{name}: closure {}", out.summary.max_closure_rel);
        assert!(e.contact_j > 1.0 && e.friction_j > 1.0 && e.closing_j > 1.0, "{name}: {e:?}");
        assert!(out.summary.capture.as_ref().unwrap().first_contact_s.is_some(), "{name}: no contact");
    }
}

/// Bound: bit for bit. A target the net never touches gives no contact and the
/// flight of the net without a target.
#[test]
fn a_missed_target_leaves_the_flight_bit_identical() {
    let alone = Scenario { duration: 1.0, ..Scenario::default() };
    let mut with = alone.clone();
    with.target.shape = TargetShape::Sphere;
    with.target.position = [60.0, 0.0, 12.0];
    let a = Simulation::new(&alone).unwrap().run().unwrap();
    let b = Simulation::new(&with).unwrap().run().unwrap();
    let capture = b.summary.capture.clone().unwrap();
    assert_eq!(capture.first_contact_s, None);
    assert_eq!(capture.max_contact_nodes, 0);
    let mut summary = b.summary.clone();
    (summary.capture, summary.target) = (None, None);
    assert_eq!(summary, a.summary);
    let rows: Vec<_> = b.series.rows.iter().map(|r| netcast_core::sim::Row { capture: None, ..*r }).collect();
    assert_eq!(rows, a.series.rows);
}

/// A target that overlaps the folded net at launch is refused by its pose's key,
/// with the deepest contact named; the same target just clear of it flies. The
/// folded reference net is a 1.41 m square at the launcher, in the plane z = 0.
#[test]
fn a_target_overlapping_the_folded_net_is_refused() {
    let mut s = Scenario::default();
    s.target.shape = TargetShape::Sphere;
    s.target.radius = 2.0;
    s.target.position = [0.0, 0.0, 0.5];
    s.validate().unwrap();
    let Err(netcast_core::SimError::Scenario(e)) = Simulation::new(&s) else { panic!("an overlapping target flew") };
    assert_eq!(e.key(), "target.position", "{e}");
    assert!(e.to_string().contains("1.5000 m inside it"), "the centre segment 1.5 m deep: {e}");
    s.target.position = [0.0, 0.0, 2.01];
    Simulation::new(&s).unwrap();
}

/// The default scenario with the keys `sets` set in turn is refused by
/// `validate`, with the key `named`; the error.
fn refused_by_name(sets: &[(&str, &str)], named: &str) -> netcast_core::scenario::ScenarioError {
    let mut s = Scenario::default();
    for &(key, value) in sets {
        s.set(key, value).unwrap();
    }
    let e = s.validate().expect_err(named);
    assert_eq!(e.key(), named, "{sets:?}: {e}");
    e
}

/// A size key of another shape would be read and then ignored: given with a value
/// other than its default, it is refused by name; left at its default, or given
/// to its own shape, it is taken. A run's scenario.toml (every key written) reads
/// back.
#[test]
fn a_size_key_of_another_shape_is_refused_by_name() {
    let refused: &[(&str, &str, &str)] = &[
        ("sphere", "target.half_extents.0", "target.half_extents"),
        ("sphere", "target.length", "target.length"),
        ("box", "target.radius", "target.radius"),
        ("box", "target.length", "target.length"),
        ("cylinder", "target.half_extents.2", "target.half_extents"),
    ];
    for &(shape, key, named) in refused {
        let e = refused_by_name(&[("target.shape", shape), (key, "0.5")], named);
        assert!(e.to_string().contains(&format!("target.shape = \"{shape}\"")), "{e}");
    }
    let taken: &[(&str, &str)] = &[
        ("sphere", "target.radius"),
        ("box", "target.half_extents.1"),
        ("cylinder", "target.radius"),
        ("cylinder", "target.length"),
        ("none", "target.half_extents.1"),
    ];
    for &(shape, key) in taken {
        let mut s = Scenario::default();
        s.set("target.shape", shape).unwrap();
        s.set(key, "0.5").unwrap();
        s.validate().unwrap_or_else(|e| panic!("{shape} with {key}: {e}"));
    }
    for name in ["capture-sphere.toml", "capture-tumbling-box.toml"] {
        let s = scenario_file(name);
        s.validate().unwrap();
        let back: Scenario = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
        back.validate().unwrap();
    }
}

/// Every capture key out of range is refused with its key named.
#[test]
fn bad_capture_keys_are_refused_by_name() {
    let cases: &[(&str, &str, &str)] = &[
        ("target.mass", "-1", "target.mass"),
        ("target.radius", "0", "target.radius"),
        ("target.half_extents.1", "-2", "target.half_extents.1"),
        ("target.inertia", "[1, 1, 3]", "target.inertia.2"),
        // A moment out of range is named before any triangle inequality it breaks.
        ("target.inertia", "[1, -1, 1]", "target.inertia.1"),
        ("target.inertia", "[2, 1, nan]", "target.inertia.2"),
        ("target.angular_velocity.0", "1e9", "target.angular_velocity.0"),
        ("contact.stiffness", "0", "contact.stiffness"),
        ("contact.damping_ratio", "1", "contact.damping_ratio"),
        ("contact.friction", "-0.1", "contact.friction"),
        ("closing.rate", "0", "closing.rate"),
        ("closing.min_fraction", "1.5", "closing.min_fraction"),
        ("closing.delay", "-1", "closing.delay"),
        ("contact.interval", "0", "contact.interval"),
    ];
    for &(key, value, named) in cases {
        refused_by_name(&[(key, value)], named);
    }
    let mut s = Scenario::default();
    s.set("closing.mechanism", "drawstring").unwrap();
    assert_eq!(s.validate().unwrap_err().key(), "closing.trigger", "contact trigger with no target");
    s.set("closing.trigger", "time").unwrap();
    s.validate().unwrap();
    let mut s = Scenario::default();
    s.target.shape = TargetShape::Box;
    s.integrator.kind = IntegratorKind::Rk4;
    assert_eq!(s.validate().unwrap_err().key(), "target.shape");
    s.integrator.kind = IntegratorKind::Verlet;
    s.environment.kind = EnvironmentKind::Orbit;
    assert_eq!(s.validate().unwrap_err().key(), "target.shape");
    // Impulses every m steps must stay within 1 / omega_max of the fastest thread
    // mode: m dt <= thread_step / 2, m <= 6 for the reference net at the step
    // 8.3195e-6 s (the automatic step of interval 1, safety 0.08). The automatic
    // step never meets it: it shrinks with m to keep m dt within the contact's own
    // stable step.
    let mut s = scenario_file("capture-sphere.toml");
    s.integrator.dt = 8.3195e-6;
    s.contact.interval = 6;
    Simulation::new(&s).unwrap();
    s.contact.interval = 7;
    let Err(netcast_core::SimError::Scenario(e)) = Simulation::new(&s) else { panic!("interval 7 was taken") };
    assert_eq!(e.key(), "contact.interval", "{e}");
}

/// The capture verdict compares the target's speed relative to the net with the
/// approach speed. Taken at t = 0 it was zero when every pilot mass fires a little
/// late (the launch scatter's delays), and no flight counted as captured.
#[test]
fn pilots_fired_late_still_give_a_capture() {
    let mut s = scenario_file("capture-sphere.toml");
    s.pilots.delay = [0.001; 4];
    let out = Simulation::new(&s).unwrap().run().unwrap();
    let c = out.summary.capture.unwrap();
    assert!(c.captured, "{c:?}");
}

/// Regression (issue 12, the capture map's energy closure): the work of the
/// contact's damping and friction over a step is the trapezoid of their forces at
/// both ends of the step against the velocities at both ends,
/// `dt/4 sum (F_0 + F_1) . (v_0 + v_1)`, plus the target's shares of its kicks.
/// It took the velocities at the end of the step twice (the node pass of the
/// budget had already left the next step's start velocities where the contact's
/// pass read them), and the budget of the capture map closed only within 1.2e-3.
/// Bound: over 20 steps of the catch of `capture-sphere.toml` (from 1.3 s, once
/// four contacts hold), each step's
/// contact and friction work to 1e-9 of itself plus 1e-12 J (the error of
/// differencing the accumulated sums; a velocity off by one step's kick misses by
/// about 1e-3 of it).
#[test]
fn contact_work_over_a_step_takes_the_velocities_at_both_ends() {
    let mut sim = Simulation::new(&scenario_file("capture-sphere.toml")).unwrap();
    while sim.state().time < 1.3 || sim.evaluation().target[0].contact.points.len() < 4 {
        sim.step().unwrap();
    }
    let q = 0.25 * sim.dt();
    let mut sliding = 0;
    for _ in 0..20 {
        let (tf0, v0, e0) = (sim.evaluation().target[0].clone(), sim.state().velocity.clone(), sim.energy());
        sim.step().unwrap();
        let (tf1, v1, e1) = (&sim.evaluation().target[0], &sim.state().velocity, sim.energy());
        let set1 = &tf1.contact;
        let (mut damping, mut friction) = (0.0, 0.0);
        // The forces as they acted: the set's times its weight (contact.interval).
        for tf in [&tf0, tf1] {
            for c in &tf.contact.points {
                let (a, b) = (c.a as usize, c.b as usize);
                let v = (v0[a] + v1[a]) * (1.0 - c.s) + (v0[b] + v1[b]) * c.s;
                damping += q * tf.weight * c.force.damping.dot(v);
                friction += q * tf.weight * c.force.friction.dot(v);
            }
        }
        let w = sim.state().target[0].work;
        let (damping, friction) = (-(damping + w[0]), -(friction + w[1]));
        let (dd, df) = (e1.contact_j - e0.contact_j, e1.friction_j - e0.friction_j);
        assert!((dd - damping).abs() <= 1e-9 * damping.abs() + 1e-12, "damping work {dd}, trapezoid {damping}");
        assert!((df - friction).abs() <= 1e-9 * friction.abs() + 1e-12, "friction work {df}, trapezoid {friction}");
        assert!(!set1.points.is_empty(), "no contact at {} s", sim.state().time);
        sliding += usize::from(friction.abs() > 1e-9);
    }
    assert!(sliding > 0, "no friction work to check");
}

/// A chain of three 10 g nodes on stiff threads (1e5 N/m, stretched, so they
/// ring at some 5 times the contact's frequency) pressed into a fixed sphere
/// and sliding over it, flown for 1024 steps of 1 us with the contact (damping
/// ratio `zeta`) every `m` steps (m divides 1024: the flight ends at an
/// evaluation, where the scheme's outer step ends): the final node positions.
/// The contacts hold throughout and everything is continuous (no friction, and a
/// sphere's nearest point moves smoothly along a segment), so the scheme's own
/// order shows; a contact that starts or ends between two evaluations adds an
/// error of the same order whose factor depends on where it falls.
fn chain_on_a_sphere(m: u32, zeta: f64) -> Vec<DVec3> {
    let mut links = LinkSet::default();
    links.push_spring(0, 1, 0.0999, 1e5, 0.0, ThreadClass::Mesh);
    links.push_spring(1, 2, 0.0999, 1e5, 0.0, ThreadClass::Mesh);
    let law = ContactLaw { stiffness: 1e4, damping_ratio: zeta, friction: 0.0 };
    let mut sphere = TargetModel::new(Shape::Sphere { radius: 1.0 }, 1.0, None, true, body_at(DVec3::ZERO), law);
    sphere.interval = m;
    let x = vec![DVec3::new(-0.13, 0.0, 0.999), DVec3::new(-0.03, 0.0, 0.999), DVec3::new(0.07, 0.0, 0.999)];
    let v = vec![DVec3::new(0.2, 0.0, -1.0); 3];
    let mut rig = Rig::new(vec![0.01; 3], x, v, links, sphere, Box::new(Vacuum));
    for _ in 0..1024 {
        rig.step(1e-6);
        let c = &rig.current.target[0].contact.points;
        assert_eq!(c.len(), 2, "both segments stay in contact");
    }
    rig.state.position
}

/// Bound: impulse multiple time stepping (`contact.interval` = m) is second order
/// in its impulse interval m dt. Against the flight with the contact every step
/// (m = 1):
/// - undamped, the error is C (m^2 - 1) dt^2, so each doubling of m from 4 to
///   32 multiplies it by ((2m)^2 - 1) / (m^2 - 1) (4.2, 4.05, 4.01), within 2 %;
/// - with the contact's damping (zeta = 0.3), each doubling multiplies it by 3.5
///   to 4.5. The damping takes the predicted velocity, which must carry the
///   impulse only where it acts: a prediction that kept it one step too long and
///   guessed none before the next gave an error 1000 times larger, and first
///   order (a factor 2.0).
#[test]
fn contact_every_m_steps_is_second_order_in_m_dt() {
    for zeta in [0.0, 0.3] {
        let every = chain_on_a_sphere(1, zeta);
        let error =
            |m: u32| chain_on_a_sphere(m, zeta).iter().zip(&every).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        for m in [4u32, 8, 16] {
            let (e1, e2) = (error(m), error(2 * m));
            let ratio = e2 / e1;
            let expected = f64::from(4 * m * m - 1) / f64::from(m * m - 1);
            let ok = if zeta == 0.0 { (ratio / expected - 1.0).abs() < 0.02 } else { (3.5..=4.5).contains(&ratio) };
            assert!(ok, "zeta {zeta}, m = {m} to {}: the error went from {e1:.3e} to {e2:.3e} m, {ratio} times", 2 * m);
        }
    }
}

/// Bound: the target's `travel` (the sum of each step's bound on the nodes' drift
/// relative to the body's centre, on which the contact's broad phase skips its
/// check of every node) is at least every node's own drift relative to the centre
/// over every step of the tumbling box's capture, as flown: 0.1 s around the first
/// contacts and 0.1 s in the cinch, some 24,000 steps. It fails if the body's
/// speed is left out of the bound (a node then drifts 2.2345e-4 m against a
/// travel of 2.2133e-4 m at 3.3 s).
#[test]
fn the_travel_bounds_every_node_s_drift_relative_to_the_target() {
    let mut s = scenario_file("capture-tumbling-box.toml");
    s.duration = 3.4;
    let mut sim = Simulation::new(&s).unwrap();
    let offsets = |sim: &Simulation| {
        let st = sim.state();
        let c = st.target[0].body.position;
        st.position.iter().map(|&x| x - c).collect::<Vec<_>>()
    };
    let (mut steps, mut tightest) = (0, f64::INFINITY);
    while !sim.is_finished() {
        let t = sim.state().time;
        let measured = (0.85..0.95).contains(&t) || (3.3..3.4).contains(&t);
        let (before, travel0) = (offsets(&sim), sim.state().target[0].travel);
        sim.step().unwrap();
        if !measured {
            continue;
        }
        let travel = sim.state().target[0].travel - travel0;
        let drift = offsets(&sim).iter().zip(&before).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(drift <= travel, "t = {t}: a node drifted {drift} m against a travel of {travel} m");
        (steps, tightest) = (steps + 1, tightest.min(travel / drift));
    }
    assert!(steps > 20_000, "{steps} steps measured");
    // The bound is that of the fastest node (with the rounding's allowance, some
    // 1e-14 m a step): some step's travel is within 1e-6 of its largest drift.
    assert!(tightest < 1.0 + 1e-6, "the travel was at least {tightest} times the drift");
}
