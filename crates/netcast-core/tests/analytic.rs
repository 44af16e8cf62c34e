//! Closed-form checks of the thread law and the integrator on small systems.

mod common;

use common::Stepper;
use glam::DVec3;
use netcast_core::model::{LinkSet, ThreadClass};
use std::f64::consts::PI;

/// Two masses on one tension-only segment, separating at speed `u` from l = l0:
/// the segment is taut for exactly half a period, pi sqrt(mu / k), then goes slack
/// with the relative velocity reversed and never pushes afterwards.
#[test]
fn tension_only_segment_has_half_period_taut_phase_and_never_pushes() {
    let (m1, m2, k, l0, u): (f64, f64, f64, f64, f64) = (0.3, 0.7, 2.0e4, 1.0, 2.0);
    let mu = m1 * m2 / (m1 + m2);
    let half_period = PI * (mu / k).sqrt();
    let mut links = LinkSet::default();
    links.push_spring(0, 1, l0, k, 0.0, ThreadClass::Mesh);
    // Momentum-free start: v1 = -u m2/(m1+m2), v2 = u m1/(m1+m2).
    let v1 = DVec3::X * (-u * m2 / (m1 + m2));
    let v2 = DVec3::X * (u * m1 / (m1 + m2));
    let mut s = Stepper::new(vec![m1, m2], vec![DVec3::ZERO, DVec3::X * l0], vec![v1, v2], links, &[]);
    let dt = half_period / 20000.0;
    let mut slack_at = None;
    let mut prev_len = l0;
    for n in 1..=60000 {
        s.step(dt);
        let len = s.model.link_length(0, &s.state.position);
        let t = n as f64 * dt;
        if slack_at.is_none() && n > 10 && len <= l0 {
            // Interpolate the crossing of l0 between the two steps.
            slack_at = Some(t - dt * (l0 - len) / (prev_len - len));
        }
        if slack_at.is_some() {
            // Slack: no tension at all, and the masses coast.
            assert_eq!(s.current.tension[0], 0.0, "a slack thread pulls at t = {t}");
            assert!(s.current.force.iter().all(|f| *f == DVec3::ZERO), "a slack thread pushes at t = {t}");
        }
        prev_len = len;
    }
    let slack = slack_at.expect("the segment goes slack");
    assert!((slack / half_period - 1.0).abs() < 1e-3, "taut phase {slack} s against half period {half_period} s");
    // Elastic rebound: relative velocity reversed.
    let rel = (s.state.velocity[1] - s.state.velocity[0]).x;
    assert!((rel / -u - 1.0).abs() < 1e-3, "relative velocity after the taut phase: {rel}");
    // And the period itself: 2 pi sqrt(mu/k) = twice the taut phase.
    let period = 2.0 * slack;
    assert!((period / (2.0 * PI * (mu / k).sqrt()) - 1.0).abs() < 1e-3);
}

/// A compressed segment gives no force, whatever its rate; a zero-length one gives
/// no NaN.
#[test]
fn compressed_or_zero_length_segment_gives_no_force() {
    use netcast_core::forces::thread::segment_tension;
    for (len, rate) in [(0.5, 10.0), (0.999, -1e3), (0.0, 5.0), (1.0, 100.0)] {
        let s = segment_tension::<f64>(DVec3::ZERO, DVec3::Y * len, DVec3::ZERO, DVec3::Y * rate, 1.0, 1e5, 10.0);
        assert_eq!(s.tension, 0.0);
        assert_eq!(s.direction, DVec3::ZERO);
        assert!(s.length.is_finite());
    }
    // Taut but shortening fast: the damping would push; the clamp stops it.
    let s = segment_tension::<f64>(DVec3::ZERO, DVec3::Y * 1.001, DVec3::ZERO, DVec3::Y * -50.0, 1.0, 1e5, 10.0);
    assert_eq!(s.tension, 0.0);
    assert!(s.damping_tension < 0.0, "the clamp shows as negative damping tension");
}

/// A mass held between two fixed points by two pre-stretched threads, one damped
/// (coefficient c) and one not: small oscillations decay as exp(-c t / (2 M)).
#[test]
fn damped_thread_decays_at_c_over_two_m() {
    let (mass, k, l0, c): (f64, f64, f64, f64) = (0.5, 1.0e4, 1.0, 4.0);
    let stretch = 0.01; // each thread 1% long: stays taut for amplitudes below 1 cm
    let mut links = LinkSet::default();
    links.push_spring(0, 1, l0, k, c, ThreadClass::Tether);
    links.push_spring(1, 2, l0, k, 0.0, ThreadClass::Tether);
    let span = l0 * (1.0 + stretch);
    let pos = vec![DVec3::ZERO, DVec3::X * span, DVec3::X * 2.0 * span];
    let vel = vec![DVec3::ZERO, DVec3::X * 0.2, DVec3::ZERO];
    let mut s = Stepper::new(vec![1.0, mass, 1.0], pos, vel, links, &[0, 2]);
    let omega = (2.0 * k / mass).sqrt();
    let dt = 2.0 * PI / omega / 2000.0;
    let mut peaks = Vec::new();
    let (mut x_prev2, mut x_prev) = (0.0f64, 0.0f64);
    for n in 1..=40000 {
        s.step(dt);
        let x = s.state.position[1].x - span;
        assert!(x.abs() < stretch * l0, "the threads stay taut");
        if n > 2 && x_prev > x_prev2 && x_prev >= x {
            peaks.push(((n - 1) as f64 * dt, x_prev));
        }
        x_prev2 = x_prev;
        x_prev = x;
    }
    assert!(peaks.len() > 10);
    let (t0, a0) = peaks[1];
    let (t1, a1) = peaks[peaks.len() - 2];
    let rate = (a0 / a1).ln() / (t1 - t0);
    let expected = c / (2.0 * mass);
    assert!((rate / expected - 1.0).abs() < 0.01, "decay rate {rate} 1/s against c/(2M) = {expected} 1/s");
}

/// A step of velocity at one end of a taut chain of 100 thick segments travels at
/// sqrt(E / rho).
#[test]
fn wave_runs_along_taut_chain_at_sqrt_e_over_rho() {
    let m = netcast_core::scenario::Material::THICK;
    let segments = 100;
    let l0 = 0.5;
    let strain = 1e-4;
    let mut links = LinkSet::default();
    let mut mass = vec![0.0; segments + 1];
    let seg_mass = m.linear_density() * l0;
    for i in 0..segments {
        links.push(i, i + 1, l0, &netcast_core::scenario::Material { damping_ratio: 0.0, ..m }, ThreadClass::Tether);
        mass[i] += 0.5 * seg_mass;
        mass[i + 1] += 0.5 * seg_mass;
    }
    let pos: Vec<DVec3> = (0..=segments).map(|i| DVec3::X * (i as f64 * l0 * (1.0 + strain))).collect();
    let u = 0.01; // end speed, m/s: a small tension step
    let mut vel = vec![DVec3::ZERO; segments + 1];
    vel[0] = DVec3::X * -u; // the end node is driven outward at constant speed
    let mut s = Stepper::new(mass, pos, vel, links, &[0, segments]);
    let c = (m.youngs_modulus / m.density).sqrt();
    let dt = 0.1 * l0 / c;
    let probes = [30usize, 90usize];
    let mut arrival = [f64::NAN; 2];
    let mut prev = [0.0f64; 2];
    for n in 1..=((100.0 * l0 / c) / dt) as usize {
        s.step(dt);
        for (p, &node) in probes.iter().enumerate() {
            let v = -s.state.velocity[node].x;
            if arrival[p].is_nan() && v >= 0.5 * u {
                let t = n as f64 * dt;
                arrival[p] = t - dt * (v - 0.5 * u) / (v - prev[p]);
            }
            prev[p] = v;
        }
    }
    let speed = (probes[1] - probes[0]) as f64 * l0 * (1.0 + strain) / (arrival[1] - arrival[0]);
    assert!((speed / c - 1.0).abs() < 0.02, "wave speed {speed} m/s against sqrt(E/rho) = {c} m/s");
}

/// Without slack events (both threads stay taut), velocity Verlet's energy error
/// is second order: halving the step divides the largest error by 4.
#[test]
fn verlet_energy_error_is_second_order_while_threads_stay_taut() {
    let (mass, k, l0): (f64, f64, f64) = (0.5, 1.0e4, 1.0);
    let span = l0 * 1.01;
    let energy_error = |dt: f64| {
        let mut links = LinkSet::default();
        links.push_spring(0, 1, l0, k, 0.0, ThreadClass::Mesh);
        links.push_spring(1, 2, l0, k, 0.0, ThreadClass::Mesh);
        let pos = vec![DVec3::ZERO, DVec3::new(span, 0.0, 0.0), DVec3::X * 2.0 * span];
        let vel = vec![DVec3::ZERO, DVec3::new(0.3, 0.2, 0.0), DVec3::ZERO];
        let mut s = Stepper::new(vec![1.0, mass, 1.0], pos, vel, links, &[0, 2]);
        let energy = |s: &Stepper| {
            let kin = 0.5 * mass * s.state.velocity[1].length_squared();
            let el: f64 =
                (0..2).map(|l| 0.5 * k * (s.model.link_length(l, &s.state.position) - l0).max(0.0).powi(2)).sum();
            kin + el
        };
        let e0 = energy(&s);
        let mut worst = 0.0f64;
        for _ in 0..(0.5 / dt) as usize {
            s.step(dt);
            assert!(s.current.tension.iter().all(|&t| t > 0.0), "both threads stay taut");
            worst = worst.max((energy(&s) / e0 - 1.0).abs());
        }
        worst
    };
    let omega = (2.0 * k / mass).sqrt();
    let dt = 0.05 / omega;
    let order = (energy_error(dt) / energy_error(dt / 2.0)).log2();
    assert!((order - 2.0).abs() < 0.05, "observed order {order}");
}
