//! A ground test: uniform gravity and aerodynamic drag.
//!
//! ```text
//! gravity, every node i:    F_i = m_i g e_g
//! thread segment a-b:       u = (v_a + v_b)/2 - w,  t = (x_b - x_a)/l,
//!                           u_t = (u . t) t,  u_n = u - u_t,
//!                           F = -1/2 rho d l (C_n |u_n| u_n + C_t pi |u_t| u_t),
//!                           half of F on each end node
//! pilot mass (sphere):      F = -1/2 rho C_s (pi D^2 / 4) |v - w| (v - w)
//! ```
//!
//! `g` (m/s^2) and the unit vector `e_g` are the gravity, `rho` (kg/m^3) the air
//! density, `w` (m/s) the wind, `d` (m) the thread's diameter and `l` (m) its
//! current length, `C_n` the cross-flow drag coefficient of a cylinder (on the
//! projected area `d l`), `C_t` the skin-friction coefficient of the tangential
//! flow (on the wetted area `pi d l`), `D` (m) the pilot masses' diameter and `C_s`
//! their drag coefficient as spheres.
//!
//! The drag loop is serial over the links, in link order, so the result does not
//! depend on the number of threads.

use super::Environment;
use crate::lane::{Mask, Real, Vec3};
use crate::model::{LaneParams, Model, ThreadClass};
use crate::scenario::{EnvironmentConfig, Scenario, ThreadsConfig};
use glam::DVec3;
use std::f64::consts::PI;

/// Uniform gravity and air drag on threads and spheres.
#[derive(Clone, Debug, PartialEq)]
pub struct Ground {
    /// Gravitational acceleration `g e_g`, m/s^2.
    pub gravity: DVec3,
    /// Air density rho, kg/m^3.
    pub air_density: f64,
    /// Wind velocity w, m/s.
    pub wind: DVec3,
    /// Cross-flow drag coefficient of a thread, C_n (on `d l`).
    pub thread_drag_coefficient: f64,
    /// Tangential (skin-friction) drag coefficient of a thread, C_t (on `pi d l`).
    pub tangential_drag_coefficient: f64,
    /// Thread diameter of each [`ThreadClass`], by its index, m.
    pub thread_diameter: [f64; 5],
    /// Nodes that carry a sphere (the pilot masses).
    pub spheres: Vec<usize>,
    /// Sphere drag area `C_s pi D^2 / 4`, m^2.
    pub sphere_drag_area: f64,
}

impl Ground {
    /// A ground environment from the `environment.*` keys and the thread materials;
    /// `spheres` are the nodes that get sphere drag.
    pub fn new(env: &EnvironmentConfig, threads: &ThreadsConfig, spheres: Vec<usize>) -> Ground {
        let g = DVec3::from_array(env.gravity_direction);
        let gravity = if g.length() > 0.0 { g.normalize() * env.gravity } else { DVec3::ZERO };
        let mut thread_diameter = [0.0; 5];
        for c in ThreadClass::ALL {
            thread_diameter[c as usize] = match c {
                ThreadClass::Mesh => threads.mesh.diameter,
                ThreadClass::Edge => threads.edge.diameter,
                ThreadClass::Diagonal => threads.diagonal.diameter,
                ThreadClass::Riser => threads.riser.diameter,
                ThreadClass::Tether => threads.tether.diameter,
            };
        }
        Ground {
            gravity,
            air_density: env.air_density,
            wind: DVec3::from_array(env.wind),
            thread_drag_coefficient: env.thread_drag_coefficient,
            tangential_drag_coefficient: env.tangential_drag_coefficient,
            thread_diameter,
            spheres,
            sphere_drag_area: env.pilot_drag_coefficient * PI * env.pilot_diameter * env.pilot_diameter / 4.0,
        }
    }

    /// The ground environment of a scenario: its pilot masses are the spheres.
    pub fn from_scenario(scenario: &Scenario, model: &Model) -> Ground {
        Ground::new(&scenario.environment, &scenario.threads, model.pilots.to_vec())
    }

    /// Whether there is air drag at all.
    fn has_air(&self) -> bool {
        self.air_density > 0.0
            && (self.thread_drag_coefficient > 0.0
                || self.tangential_drag_coefficient > 0.0
                || (self.sphere_drag_area > 0.0 && !self.spheres.is_empty()))
    }
}

impl Ground {
    /// Whether there is neither gravity nor air.
    pub fn is_inert(&self) -> bool {
        self.gravity == DVec3::ZERO && !self.has_air()
    }
}

impl<R: Real> Environment<R> for Ground {
    fn is_inert(&self) -> bool {
        Ground::is_inert(self)
    }

    fn add_forces(
        &self,
        model: &Model,
        lanes: &LaneParams<R>,
        _time: f64,
        position: &[R::V3],
        velocity: &[R::V3],
        force: &mut [R::V3],
    ) {
        if self.gravity != DVec3::ZERO {
            let g = R::V3::splat(self.gravity);
            for (i, f) in force.iter_mut().enumerate() {
                *f += g * lanes.mass(model, i);
            }
        }
        if !self.has_air() {
            return;
        }
        let q = 0.5 * self.air_density;
        let (cn, ct) = (R::splat(self.thread_drag_coefficient), R::splat(self.tangential_drag_coefficient * PI));
        let wind = R::V3::splat(self.wind);
        let links = &model.links;
        for l in 0..links.len() {
            let (a, b) = (links.a[l] as usize, links.b[l] as usize);
            let r = position[b] - position[a];
            let len = r.length();
            // A zero length is no exposed thread (stored tether segments).
            let exposed = !len.eq_lanes(R::splat(0.0));
            if !exposed.any() {
                continue;
            }
            let t = r / len;
            let u = (velocity[a] + velocity[b]) * R::splat(0.5) - wind;
            let ut = t * u.dot(t);
            let un = u - ut;
            let k = R::splat(q * self.thread_diameter[links.class[l] as usize]) * len;
            let half = (un * (cn * un.length()) + ut * (ct * ut.length())) * (R::splat(-0.5) * k);
            let half = R::V3::select(exposed, half, R::V3::ZERO);
            force[a] += half;
            force[b] += half;
        }
        if self.sphere_drag_area > 0.0 {
            let k = R::splat(q * self.sphere_drag_area);
            for &i in &self.spheres {
                let u = velocity[i] - wind;
                force[i] -= u * (k * u.length());
            }
        }
    }
}
