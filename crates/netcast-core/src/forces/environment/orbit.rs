//! Orbital relative motion: the Clohessy-Wiltshire (Hill) equations about the
//! launcher on a circular orbit.
//!
//! ```text
//! n = sqrt(mu / (R + h)^3)                      mean motion, rad/s
//! Hill frame: X radial (outward), Y along-track, Z cross-track (orbit normal)
//! a = (3 n^2 X + 2 n dY/dt,  -2 n dX/dt,  -n^2 Z)   per unit mass, m/s^2
//! ```
//!
//! The launcher stays at the origin of the Hill frame. netcast's own frame (launch
//! axis +z) is mapped to the Hill axes by a fixed rotation, a cyclic permutation
//! of the axes chosen by [`LaunchAxis`]:
//!
//! | launch axis | netcast x | netcast y | netcast z |
//! | --- | --- | --- | --- |
//! | `along-track` (default) | cross-track Z | radial X | along-track Y |
//! | `radial` | along-track Y | cross-track Z | radial X |
//! | `cross-track` | radial X | along-track Y | cross-track Z |
//!
//! The force on node i is `m_i R^T a(R x_i, R v_i)`. The Coriolis part does no work
//! in exact arithmetic; the rest is the work of the potential
//! `U = m (-3/2 n^2 X^2 + 1/2 n^2 Z^2)`, which the budget counts as environment work.

use super::Environment;
use crate::lane::{Real, Vec3};
use crate::model::{LaneParams, Model};
use crate::scenario::{EnvironmentConfig, LaunchAxis};

/// Clohessy-Wiltshire relative dynamics about a circular orbit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// Mean motion n of the circular orbit, rad/s.
    pub mean_motion: f64,
    /// The local axis along which netcast's launch axis (+z) points.
    pub launch_axis: LaunchAxis,
}

impl Orbit {
    /// The orbit of radius `earth_radius + altitude` (m) about a body of
    /// gravitational parameter `mu` (m^3/s^2).
    pub fn new(altitude: f64, earth_radius: f64, mu: f64, launch_axis: LaunchAxis) -> Orbit {
        let r = earth_radius + altitude;
        Orbit { mean_motion: (mu / (r * r * r)).sqrt(), launch_axis }
    }

    /// The orbit of the `environment.*` keys.
    pub fn from_config(env: &EnvironmentConfig) -> Orbit {
        Orbit::new(env.altitude, env.earth_radius, env.earth_mu, env.launch_axis)
    }

    /// Whether the orbit exerts nothing (mean motion 0).
    pub fn is_inert(&self) -> bool {
        self.mean_motion == 0.0
    }

    /// Orbital period 2 pi / n, s.
    pub fn period(&self) -> f64 {
        std::f64::consts::TAU / self.mean_motion
    }

    /// A vector of netcast's frame in Hill components (X radial, Y along-track, Z cross-track).
    #[inline]
    pub fn to_hill<R: Real>(&self, v: R::V3) -> R::V3 {
        match self.launch_axis {
            LaunchAxis::AlongTrack => R::V3::new(v.y(), v.z(), v.x()),
            LaunchAxis::Radial => R::V3::new(v.z(), v.x(), v.y()),
            LaunchAxis::CrossTrack => v,
        }
    }

    /// A vector in Hill components, in netcast's frame (the inverse of [`Orbit::to_hill`]).
    #[inline]
    pub fn from_hill<R: Real>(&self, h: R::V3) -> R::V3 {
        match self.launch_axis {
            LaunchAxis::AlongTrack => R::V3::new(h.z(), h.x(), h.y()),
            LaunchAxis::Radial => R::V3::new(h.y(), h.z(), h.x()),
            LaunchAxis::CrossTrack => h,
        }
    }

    /// The CW acceleration at a Hill position (m) and velocity (m/s), m/s^2.
    #[inline]
    pub fn hill_acceleration<R: Real>(&self, x: R::V3, v: R::V3) -> R::V3 {
        let n = self.mean_motion;
        let n2 = n * n;
        R::V3::new(
            R::splat(3.0 * n2) * x.x() + R::splat(2.0 * n) * v.y(),
            R::splat(-2.0 * n) * v.x(),
            R::splat(-n2) * x.z(),
        )
    }
}

impl<R: Real> Environment<R> for Orbit {
    fn is_inert(&self) -> bool {
        Orbit::is_inert(self)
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
        for i in 0..force.len() {
            let a = self.hill_acceleration::<R>(self.to_hill::<R>(position[i]), self.to_hill::<R>(velocity[i]));
            force[i] += self.from_hill::<R>(a) * lanes.mass(model, i);
        }
    }
}
