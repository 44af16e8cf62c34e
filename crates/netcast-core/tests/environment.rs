//! The environments (issue 5): ground gravity and drag, orbital relative motion,
//! their scenario keys, and the energy budget with them.
//!
//! Small systems are built with `Model::from_parts` and stepped with the library's
//! own force path and velocity Verlet, through `EnvStepper` below (the shared
//! `common::Stepper` steps in vacuum only).

use glam::DVec3;
use netcast_core::forces::environment::{Environment, Ground, Orbit, Vacuum};
use netcast_core::forces::Evaluation;
use netcast_core::forces::ForceModel;
use netcast_core::integrate::verlet::VelocityVerlet;
use netcast_core::integrate::TimeStepper;
use netcast_core::model::{LaneParams, LinkSet, Model, ThreadClass};
use netcast_core::scenario::{EnvironmentConfig, EnvironmentKind, LaunchAxis, ThreadsConfig};
use netcast_core::{Scenario, Simulation, State};
use std::f64::consts::PI;

/// A free-form system stepped with velocity Verlet in a given environment; it also
/// sums the environment's work the way the run loop does.
struct EnvStepper {
    model: Model,
    lanes: LaneParams,
    state: State,
    current: Evaluation,
    next: Evaluation,
    verlet: VelocityVerlet,
    environment: Box<dyn Environment>,
    /// Work of the environment, dt/4 sum (F_n + F_n+1) . (v_n + v_n+1), J.
    work: f64,
}

impl EnvStepper {
    fn new(
        mass: Vec<f64>,
        position: Vec<DVec3>,
        velocity: Vec<DVec3>,
        links: LinkSet,
        fixed: &[usize],
        environment: Box<dyn Environment>,
    ) -> Self {
        let model = Model::from_parts(mass, position, velocity, links);
        let lanes = LaneParams::of(&model);
        let mut state = State::initial(&model, &lanes);
        for &i in fixed {
            state.inverse_mass[i] = 0.0;
            state.velocity[i] = DVec3::ZERO;
        }
        let mut current = Evaluation::new(&model);
        let next = Evaluation::new(&model);
        ForceModel { model: &model, lanes: &lanes, environment: environment.as_ref(), contact_weight: 1.0 }.evaluate(
            &state,
            0.0,
            &state.position,
            &state.velocity,
            &mut current,
        );
        EnvStepper { model, lanes, state, current, next, verlet: VelocityVerlet::default(), environment, work: 0.0 }
    }

    fn step(&mut self, dt: f64) {
        let v0 = self.state.velocity.clone();
        let fm = ForceModel {
            model: &self.model,
            lanes: &self.lanes,
            environment: self.environment.as_ref(),
            contact_weight: 1.0,
        };
        // The stepper evaluates in place: keep the forces at the start of the step.
        self.next.clone_from(&self.current);
        self.verlet.step(&fm, &mut self.state, dt, &mut self.current);
        for (i, (f0, f1)) in self.next.environment_force.iter().zip(&self.current.environment_force).enumerate() {
            self.work += 0.25 * dt * (*f0 + *f1).dot(v0[i] + self.state.velocity[i]);
        }
    }
}

/// Ground parameters: default gravity, and the given air density.
fn ground_config(air_density: f64) -> EnvironmentConfig {
    EnvironmentConfig { kind: EnvironmentKind::Ground, air_density, ..EnvironmentConfig::default() }
}

fn ground(cfg: &EnvironmentConfig, spheres: Vec<usize>) -> Box<dyn Environment> {
    Box::new(Ground::new(cfg, &ThreadsConfig::default(), spheres))
}

// ---------------------------------------------------------------- ground: gravity

/// A lone mass under gravity falls 1/2 g t^2. Velocity Verlet integrates a constant
/// force exactly, so the scheme's discrete answer is the closed form itself, and the
/// environment's work equals m g times the drop (W = -dU).
#[test]
fn lone_mass_falls_half_g_t_squared() {
    let (m, g) = (2.5, 9.81);
    let (x0, v0) = (DVec3::new(1.0, 2.0, -3.0), DVec3::new(0.7, 3.0, 12.0));
    let mut s =
        EnvStepper::new(vec![m], vec![x0], vec![v0], LinkSet::default(), &[], ground(&ground_config(0.0), vec![]));
    let dt = 1e-3;
    for n in 1..=2000 {
        s.step(dt);
        let t = n as f64 * dt;
        let want = x0 + v0 * t + DVec3::new(0.0, -0.5 * g * t * t, 0.0);
        let err = (s.state.position[0] - want).length();
        assert!(err < 1e-9, "t = {t}: position {:?}, closed form {want:?}, error {err:e}", s.state.position[0]);
        let verr = (s.state.velocity[0] - (v0 - DVec3::Y * g * t)).length();
        assert!(verr < 1e-9, "t = {t}: velocity error {verr:e}");
    }
    let drop = x0.y - s.state.position[0].y;
    assert!((s.work / (m * g * drop) - 1.0).abs() < 1e-9, "work {} J against m g h = {} J", s.work, m * g * drop);
}

/// The gravity direction is normalised and the magnitude applied as given.
#[test]
fn gravity_direction_is_normalised() {
    let cfg = EnvironmentConfig { gravity: 3.7, gravity_direction: [0.0, 0.0, -5.0], ..ground_config(0.0) };
    let g = Ground::new(&cfg, &ThreadsConfig::default(), vec![]);
    assert_eq!(g.gravity, DVec3::new(0.0, 0.0, -3.7));
    let cfg = EnvironmentConfig { gravity_direction: [1.0, -1.0, 0.0], ..ground_config(0.0) };
    let g = Ground::new(&cfg, &ThreadsConfig::default(), vec![]);
    assert!((g.gravity - DVec3::new(1.0, -1.0, 0.0) * (9.81 / 2f64.sqrt())).length() < 1e-14);
}

// ---------------------------------------------------------------- ground: drag

/// The drag law on one segment, checked term by term: cross-flow, tangential,
/// wind, halves on the end nodes, and the thread diameter of the link's class.
#[test]
fn segment_drag_matches_the_law() {
    let cfg = EnvironmentConfig { gravity: 0.0, ..ground_config(1.225) };
    let threads = ThreadsConfig::default();
    let env = Ground::new(&cfg, &threads, vec![]);
    let len = 2.0;
    let mut links = LinkSet::default();
    links.push(0, 1, len, &threads.mesh, ThreadClass::Mesh);
    let model = Model::from_parts(vec![1.0, 1.0], vec![DVec3::ZERO, DVec3::X * len], vec![DVec3::ZERO; 2], links);
    let q = 0.5 * 1.225;
    let d = threads.mesh.diameter;
    let drag = |v: [DVec3; 2], env: &Ground| {
        let mut f = vec![DVec3::ZERO; 2];
        env.add_forces(&model, &LaneParams::<f64>::of(&model), 0.0, &model.initial_position, &v, &mut f);
        f
    };
    // Broadside at 3 m/s along +y (the ends at 2 and 4 m/s: the mean counts).
    let f = drag([DVec3::Y * 2.0, DVec3::Y * 4.0], &env);
    let want = -q * 1.2 * d * len * 9.0 / 2.0;
    for fi in &f {
        assert!((fi.y / want - 1.0).abs() < 1e-12 && fi.x == 0.0 && fi.z == 0.0, "{fi:?} against {want}");
    }
    // Along the thread at 3 m/s: skin friction on pi d l.
    let f = drag([DVec3::X * 3.0; 2], &env);
    let want = -q * 0.01 * PI * d * len * 9.0 / 2.0;
    assert!((f[0].x / want - 1.0).abs() < 1e-12 && f[0].y == 0.0, "{:?} against {want}", f[0]);
    // At rest in a wind of 3 m/s along -y: pushed along -y as if moving at +3 m/s... reversed.
    let windy = Ground { wind: DVec3::NEG_Y * 3.0, ..env.clone() };
    let f = drag([DVec3::ZERO; 2], &windy);
    let want = q * 1.2 * d * len * 9.0 / 2.0;
    assert!((f[1].y / -want - 1.0).abs() < 1e-12, "{:?}", f[1]);
    // Moving with the wind: no drag.
    let f = drag([DVec3::NEG_Y * 3.0; 2], &windy);
    assert_eq!(f, vec![DVec3::ZERO; 2]);
    // A zero-length segment (stored tether) has no drag and no NaN.
    let mut links = LinkSet::default();
    links.push(0, 1, 0.5, &threads.tether, ThreadClass::Tether);
    let stored = Model::from_parts(vec![1.0, 1.0], vec![DVec3::ZERO; 2], vec![DVec3::ZERO; 2], links);
    let mut f = vec![DVec3::ZERO; 2];
    windy.add_forces(
        &stored,
        &LaneParams::<f64>::of(&stored),
        0.0,
        &stored.initial_position,
        &[DVec3::ZERO; 2],
        &mut f,
    );
    assert_eq!(f, vec![DVec3::ZERO; 2]);
}

/// A sphere falling from rest reaches the terminal speed v_t = sqrt(2 m g / (rho C_d A)),
/// along v(t) = v_t tanh(g t / v_t).
#[test]
fn sphere_reaches_terminal_speed() {
    let cfg = ground_config(1.225);
    let (m, g) = (0.01, 9.81);
    let area = PI * cfg.pilot_diameter * cfg.pilot_diameter / 4.0;
    let vt = (2.0 * m * g / (1.225 * cfg.pilot_drag_coefficient * area)).sqrt();
    let mut s =
        EnvStepper::new(vec![m], vec![DVec3::ZERO], vec![DVec3::ZERO], LinkSet::default(), &[], ground(&cfg, vec![0]));
    let dt = 1e-3;
    let tau = vt / g;
    let steps = (12.0 * tau / dt).ceil() as usize;
    let mut worst_profile: f64 = 0.0;
    for n in 1..=steps {
        s.step(dt);
        let t = n as f64 * dt;
        let v = -s.state.velocity[0].y;
        worst_profile = worst_profile.max((v - vt * (g * t / vt).tanh()).abs() / vt);
    }
    let v = s.state.velocity[0];
    assert!(v.x == 0.0 && v.z == 0.0);
    assert!((-v.y / vt - 1.0).abs() < 0.01, "speed {} m/s after 12 tau, terminal {vt} m/s", -v.y);
    // Second-order scheme at g dt / v_t ~ 1e-3: the profile error is ~1e-6 of v_t.
    assert!(worst_profile < 1e-4, "worst departure from v_t tanh(g t / v_t): {worst_profile:e} of v_t");
}

// ---------------------------------------------------------------- ground: pendulum

/// A heavy bob on one stiff segment swings with the small-angle period 2 pi sqrt(L/g).
#[test]
fn pendulum_has_small_angle_period() {
    let (len, g, m, theta0) = (1.0, 9.81, 1.0, 0.05f64);
    let k = 1e7; // static stretch m g / k = 1e-6 m
    let mut links = LinkSet::default();
    links.push_spring(0, 1, len, k, 0.0, ThreadClass::Riser);
    let bob = DVec3::new(len * theta0.sin(), -len * theta0.cos(), 0.0);
    let mut s = EnvStepper::new(
        vec![1.0, m],
        vec![DVec3::ZERO, bob],
        vec![DVec3::ZERO; 2],
        links,
        &[0],
        ground(&ground_config(0.0), vec![]),
    );
    let dt = 1e-4; // 2 / sqrt(k / m) = 6.3e-4
    let period = 2.0 * PI * (len / g).sqrt();
    let mut crossings = Vec::new();
    let mut prev = s.state.position[1].x;
    let steps = (3.2 * period / dt) as usize;
    for n in 1..=steps {
        s.step(dt);
        let x = s.state.position[1].x;
        if prev < 0.0 && x >= 0.0 {
            // Upward crossing of the vertical, interpolated.
            crossings.push((n as f64 - x / (x - prev)) * dt);
        }
        prev = x;
        assert_eq!(s.state.position[0], DVec3::ZERO, "the fixed end moved");
    }
    assert!(crossings.len() >= 3, "{crossings:?}");
    let measured = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    assert!((measured / period - 1.0).abs() < 0.01, "period {measured} s against 2 pi sqrt(L/g) = {period} s");
    // Finer: with the finite-amplitude correction 1 + theta0^2/16 it agrees to ~1e-5.
    let finite = period * (1.0 + theta0 * theta0 / 16.0);
    assert!((measured / finite - 1.0).abs() < 1e-4, "period {measured} s against {finite} s");
}

// ---------------------------------------------------------------- orbit

/// Clohessy-Wiltshire closed form in the Hill frame (x radial, y along-track, z
/// cross-track): position and velocity at time t from (r0, v0).
fn cw(n: f64, t: f64, r0: DVec3, v0: DVec3) -> (DVec3, DVec3) {
    let (s, c) = (n * t).sin_cos();
    let nt = n * t;
    let r = DVec3::new(
        (4.0 - 3.0 * c) * r0.x + s / n * v0.x + 2.0 / n * (1.0 - c) * v0.y,
        6.0 * (s - nt) * r0.x + r0.y - 2.0 / n * (1.0 - c) * v0.x + (4.0 * s - 3.0 * nt) / n * v0.y,
        c * r0.z + s / n * v0.z,
    );
    let v = DVec3::new(
        3.0 * n * s * r0.x + c * v0.x + 2.0 * s * v0.y,
        -6.0 * n * (1.0 - c) * r0.x - 2.0 * s * v0.x + (4.0 * c - 3.0) * v0.y,
        -n * s * r0.z + c * v0.z,
    );
    (r, v)
}

/// netcast's frame from Hill components, by the table of docs/environments.md
/// (written out here independently of the library).
fn net_from_hill(axis: LaunchAxis, h: DVec3) -> DVec3 {
    match axis {
        // x = cross-track, y = radial, z = along-track
        LaunchAxis::AlongTrack => DVec3::new(h.z, h.x, h.y),
        // x = along-track, y = cross-track, z = radial
        LaunchAxis::Radial => DVec3::new(h.y, h.z, h.x),
        LaunchAxis::CrossTrack => h,
    }
}

fn mean_motion_800km() -> f64 {
    (3.986004418e14f64 / (6.378137e6f64 + 800e3).powi(3)).sqrt()
}

#[test]
fn orbit_mean_motion_is_that_of_the_circular_orbit() {
    let o = Orbit::from_config(&EnvironmentConfig { kind: EnvironmentKind::Orbit, ..EnvironmentConfig::default() });
    assert!((o.mean_motion / mean_motion_800km() - 1.0).abs() < 1e-15);
    // 2 pi sqrt(r^3 / mu), r = 7178.137 km: 6052.4 s, about 100.9 minutes.
    let r: f64 = 6.378137e6 + 800e3;
    assert!((o.period() / (2.0 * PI * (r.powi(3) / 3.986004418e14).sqrt()) - 1.0).abs() < 1e-14);
    assert!((o.period() - 6052.4).abs() < 0.1, "period {} s", o.period());
}

/// A free mass follows the closed-form CW solution within 1e-6 relative over a tenth
/// of an orbit, for each launch axis.
#[test]
fn free_mass_in_orbit_follows_clohessy_wiltshire() {
    let n = mean_motion_800km();
    let t_end = 0.1 * 2.0 * PI / n;
    let (r0, v0) = (DVec3::new(20.0, -10.0, 5.0), DVec3::new(0.05, -0.1, 0.02));
    for axis in [LaunchAxis::AlongTrack, LaunchAxis::Radial, LaunchAxis::CrossTrack] {
        let cfg = EnvironmentConfig { kind: EnvironmentKind::Orbit, launch_axis: axis, ..EnvironmentConfig::default() };
        let env = Box::new(Orbit::from_config(&cfg));
        let (x0, u0) = (net_from_hill(axis, r0), net_from_hill(axis, v0));
        let mut s = EnvStepper::new(vec![3.0], vec![x0], vec![u0], LinkSet::default(), &[], env);
        let steps = 12000;
        let dt = t_end / steps as f64;
        let mut worst: f64 = 0.0;
        for k in 1..=steps {
            s.step(dt);
            if k % 100 == 0 {
                let (r, v) = cw(n, k as f64 * dt, r0, v0);
                let (r, v) = (net_from_hill(axis, r), net_from_hill(axis, v));
                worst = worst.max((s.state.position[0] - r).length() / r.length());
                worst = worst.max((s.state.velocity[0] - v).length() / v.length());
            }
        }
        assert!(worst < 1e-6, "{axis:?}: largest relative departure from CW {worst:e}");
        // The budget: K_end - K_0 = W (Verlet's kinetic-energy identity), and W is the
        // drop of the CW potential U = m(-3/2 n^2 x^2 + 1/2 n^2 z^2) up to the
        // discrete work of the Coriolis force evaluated at predicted velocities.
        let m = 3.0;
        let k0 = 0.5 * m * v0.length_squared();
        let k1 = 0.5 * m * s.state.velocity[0].length_squared();
        assert!((k1 - k0 - s.work).abs() < 1e-12 * k0.max(1.0), "dK {} J against W {} J", k1 - k0, s.work);
        let u = |r: DVec3| m * n * n * (-1.5 * r.x * r.x + 0.5 * r.z * r.z);
        let (r1, _) = cw(n, t_end, r0, v0);
        let du = u(r1) - u(r0);
        assert!((s.work + du).abs() < 1e-6 * du.abs(), "W {} J against -dU {} J", s.work, -du);
    }
}

// ---------------------------------------------------------------- the reference net

fn reference_in(kind: EnvironmentKind, duration: f64) -> Scenario {
    let mut s = Scenario { duration, ..Scenario::default() };
    s.environment.kind = kind;
    s
}

/// The reference net closes its energy budget within 1e-3 on the ground and in orbit
/// over 1 s at the automatic step; gravity and drag do negative work on the ground.
#[test]
fn reference_budget_closes_on_the_ground_and_in_orbit() {
    for kind in [EnvironmentKind::Ground, EnvironmentKind::Orbit] {
        let out = Simulation::new(&reference_in(kind, 1.0)).unwrap().run().unwrap();
        let m = &out.summary;
        assert!(m.max_closure_rel < 1e-3, "{kind:?}: closure {:e}", m.max_closure_rel);
        let w = m.energy.environment_work_j;
        match kind {
            EnvironmentKind::Ground => assert!(w < -10.0, "ground: environment work {w} J"),
            _ => assert!(w.abs() < 1.0, "orbit: environment work {w} J"),
        }
    }
}

/// On the ground, air drag alone (no gravity) only takes energy out: its work is
/// negative and grows in size monotonically.
#[test]
fn drag_only_dissipates() {
    let mut s = reference_in(EnvironmentKind::Ground, 0.5);
    s.environment.gravity = 0.0;
    let out = Simulation::new(&s).unwrap().run().unwrap();
    let mut prev = 0.0;
    for r in &out.series.rows {
        let w = r.energy.environment_work_j;
        assert!(w <= prev + 1e-12, "drag work rose at t = {}: {w} after {prev}", r.t_s);
        prev = w;
    }
    assert!(prev < -1.0, "drag work {prev} J");
    assert!(out.summary.max_closure_rel < 1e-3);
}

/// Fixed nodes are not moved by the environment: the launcher end of the tether stays
/// at the origin on the ground, where gravity and wind push on it.
#[test]
fn environment_does_not_move_fixed_nodes() {
    let mut s = reference_in(EnvironmentKind::Ground, 0.2);
    s.environment.wind = [3.0, 1.0, -2.0];
    let mut sim = Simulation::new(&s).unwrap();
    let last = *sim.model().tether.as_ref().unwrap().nodes.last().unwrap() as usize;
    while !sim.is_finished() {
        sim.step().unwrap();
    }
    assert_eq!(sim.state().position[last], DVec3::ZERO);
    assert_eq!(sim.state().velocity[last], DVec3::ZERO);
    // And a stored node not yet paid out stays there too.
    let r = sim.state().payout[0].released;
    let stored = sim.model().tether.as_ref().unwrap().nodes[r + 2] as usize;
    assert_eq!(sim.state().position[stored], DVec3::ZERO);
}

/// Orbit minus vacuum: the centre-of-mass difference of two runs of a scenario, and
/// the CW closed form applied to the initial COM state, less its straight line.
struct Drift {
    /// Time, s.
    t: Vec<f64>,
    /// COM(orbit) - COM(vacuum), m.
    diff: Vec<DVec3>,
    /// The CW drift of a free COM, m.
    free: Vec<DVec3>,
    /// How far the tether and brake held the COM back in vacuum: the straight line
    /// from the initial COM state less the vacuum COM, m.
    held_back: Vec<DVec3>,
    /// Largest relative change of the vacuum COM velocity.
    slowing: f64,
}

fn drift(s: &Scenario) -> Drift {
    let mut vs = s.clone();
    vs.environment.kind = EnvironmentKind::Vacuum;
    let mut os = s.clone();
    os.environment.kind = EnvironmentKind::Orbit;
    let vac = Simulation::new(&vs).unwrap().run().unwrap().series.rows;
    let orb = Simulation::new(&os).unwrap().run().unwrap().series.rows;
    assert_eq!(vac.len(), orb.len());
    let orbit = Orbit::from_config(&os.environment);
    let c0 = vac[0].com;
    assert_eq!(c0, orb[0].com);
    let (h0, u0) = (orbit.to_hill::<f64>(c0.position), orbit.to_hill::<f64>(c0.velocity));
    let mut d = Drift { t: vec![], diff: vec![], free: vec![], held_back: vec![], slowing: 0.0 };
    for (a, b) in vac.iter().zip(&orb) {
        let line = c0.position + c0.velocity * a.t_s;
        d.t.push(a.t_s);
        d.diff.push(b.com.position - a.com.position);
        d.free.push(orbit.from_hill::<f64>(cw(orbit.mean_motion, a.t_s, h0, u0).0) - line);
        d.held_back.push(line - a.com.position);
        d.slowing = d.slowing.max((a.com.velocity - c0.velocity).length() / c0.velocity.length());
    }
    d
}

/// Untethered, the reference net in orbit differs from its vacuum flight by exactly
/// the CW drift of its centre of mass. The CW force is linear in position and
/// velocity, so the internal forces (threads, belts) cancel from the COM equation
/// and the COM follows CW from its initial state (the mass-weighted mean of the
/// nodes' predicted velocities is the COM's, so even the scheme's Coriolis term
/// is the COM's); the vacuum COM moves on a straight line. What is left is the
/// scheme's error on CW, (n dt)^2 ~ 1e-16, and rounding.
#[test]
fn untethered_net_in_orbit_drifts_by_the_cw_drift_of_its_centre_of_mass() {
    let mut s = Scenario { duration: 2.0, ..Scenario::default() };
    s.tether.enabled = false;
    let d = drift(&s);
    let end = d.free.last().unwrap();
    // Launched along-track at v = 11.3 m/s: the drift is radial (netcast +y), n v t^2.
    assert!(end.y > 0.04 && end.y < 0.05 && end.x == 0.0, "{end:?}");
    for k in 1..d.t.len() {
        let err = (d.diff[k] - d.free[k]).length() / d.free[k].length();
        assert!(err < 1e-6, "t = {}: difference {:?} m against the CW drift {:?} m", d.t[k], d.diff[k], d.free[k]);
    }
}

/// The reference net, tethered, in orbit differs from its vacuum flight by the CW
/// drift of its centre of mass, up to the change in the tether's pull.
///
/// The tether is anchored at the launcher (the Hill origin), so it is the one
/// external force on the net besides CW. Two effects are left out of the free CW
/// drift, and each is of the order of the tether's pull relative to the net's
/// momentum, measured by `slowing` = max |v_COM(t) - v_COM(0)| / |v_COM(0)| of the
/// vacuum run (0.034 over 1.5 s):
/// - the tether slows the COM, and the Coriolis drift 2 n v scales with v;
/// - the drift tilts the tether, whose pull then has a part toward the axis, the
///   pull times the tilt; relative to the drift's own momentum M 2 n v t that is
///   (pull impulse / M v) (local tilt / (n t)), and the tether's local tilt at the
///   net is of the order of the net's drift over its distance, n t, or a few times it.
///
/// So the radial drift must agree within 2 x slowing. The along-track and
/// cross-track parts of the difference are not CW (a free COM launched along-track
/// drifts along-track only by -2/3 n^2 v t^3 ~ 3e-5 m): they come from the tether's
/// pull changing because the flight changed. The folded net's unfolding is
/// sensitive (untethered, a 1e-9 m/s change of one pilot's launch speed moves the
/// spread area at 0.6 s by 0.5%), so the timing of pick-ups and of the brake window shifts; the
/// change is bounded by the tether's whole effect on the COM (`held_back`).
/// Past about 1.6 s the two flights part visibly (cross-track symmetry breaks), so
/// the comparison stops at 1.5 s.
#[test]
fn reference_net_in_orbit_drifts_like_its_centre_of_mass() {
    let s = Scenario { duration: 1.5, ..Scenario::default() };
    let d = drift(&s);
    let tol = 2.0 * d.slowing;
    assert!(d.slowing > 0.01 && d.slowing < 0.1, "slowing {}", d.slowing);
    let mut worst: f64 = 0.0;
    for k in 1..d.t.len() {
        let (diff, free, held) = (d.diff[k], d.free[k], d.held_back[k]);
        if d.t[k] >= 0.5 {
            worst = worst.max((diff.y / free.y - 1.0).abs());
            assert!(
                diff.z.abs() <= held.z.abs(),
                "t = {}: along-track {} m, tether effect {} m",
                d.t[k],
                diff.z,
                held.z
            );
        }
        assert!(diff.x.abs() <= 0.01 * free.y.abs().max(1e-6), "t = {}: cross-track {} m", d.t[k], diff.x);
    }
    let end = (d.diff.last().unwrap(), d.free.last().unwrap());
    println!(
        "after {} s: difference {:?} m, CW drift {:?} m; radial error {worst:.3e}, tolerance {tol:.3e}",
        s.duration, end.0, end.1
    );
    assert!(worst < tol, "radial drift off the CW drift by {worst:.3e} (tolerance 2 x slowing = {tol:.3e})");
}

// ---------------------------------------------------------------- scenario keys and files

#[test]
fn environment_keys_set_and_validate() {
    let mut s = Scenario::default();
    s.set("environment.kind", "ground").unwrap();
    s.set("environment.gravity", "1.62").unwrap();
    s.set("environment.wind.0", "4").unwrap();
    s.set("environment.launch_axis", "radial").unwrap();
    assert_eq!(s.environment.kind, EnvironmentKind::Ground);
    assert_eq!(s.environment.gravity, 1.62);
    assert_eq!(s.environment.wind, [4.0, 0.0, 0.0]);
    assert_eq!(s.environment.launch_axis, LaunchAxis::Radial);
    s.validate().unwrap();
    assert!(s.set("environment.kind", "underwater").is_err());
    assert!(s.set("environment.no_such_key", "1").is_err());
    for (key, value) in [
        ("environment.gravity", "-1"),
        ("environment.gravity_direction", "[0, 0, 0]"),
        ("environment.air_density", "-0.1"),
        ("environment.thread_drag_coefficient", "-1"),
        ("environment.tangential_drag_coefficient", "1000"),
        ("environment.pilot_diameter", "-0.05"),
        ("environment.pilot_drag_coefficient", "-1"),
        ("environment.wind.2", "1e6"),
        ("environment.altitude", "-5"),
        ("environment.earth_radius", "0"),
        ("environment.earth_mu", "-1"),
    ] {
        let mut t = Scenario::default();
        t.set(key, value).unwrap();
        let e = t.validate().expect_err(key);
        assert_eq!(e.key(), key, "{e}");
    }
    // Defaults are valid and a TOML file with only the kind takes every other default.
    let parsed: Scenario = toml::from_str("[environment]\nkind = \"orbit\"\n").unwrap();
    assert_eq!(parsed.environment, EnvironmentConfig { kind: EnvironmentKind::Orbit, ..EnvironmentConfig::default() });
}

#[test]
fn shipped_environment_scenarios_parse() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/");
    for (file, kind) in [("ground-test.toml", EnvironmentKind::Ground), ("orbit-800km.toml", EnvironmentKind::Orbit)] {
        let text = std::fs::read_to_string(format!("{root}{file}")).unwrap();
        let s: Scenario = toml::from_str(&text).unwrap_or_else(|e| panic!("{file}: {e}"));
        s.validate().unwrap();
        assert_eq!(s.environment.kind, kind, "{file}");
        let mut base = s.clone();
        base.environment.kind = EnvironmentKind::Vacuum;
        assert_eq!(base, Scenario::default(), "{file}: only the environment kind differs from the reference");
    }
}

#[test]
fn inert_environments() {
    assert!(Environment::<f64>::is_inert(&Vacuum));
    let cfg = EnvironmentConfig { gravity: 0.0, air_density: 0.0, ..ground_config(0.0) };
    assert!(Ground::new(&cfg, &ThreadsConfig::default(), vec![0]).is_inert());
    assert!(!Ground::new(&ground_config(0.0), &ThreadsConfig::default(), vec![]).is_inert());
    assert!(!Orbit::from_config(&EnvironmentConfig::default()).is_inert());
}
