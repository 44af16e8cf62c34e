//! The environment: forces on nodes from the surroundings of the net.
//!
//! An [`Environment`] adds external forces (N) to each node, given positions (m),
//! velocities (m/s) and masses (kg). The energy budget counts their work by the
//! same trapezoidal rule as every other force, so a new environment plugs in
//! without touching the budget. [`Vacuum`] (free space: no gravity, no air) is the
//! reference.

use glam::DVec3;

/// Surroundings that act on the net's nodes.
pub trait Environment: Send + Sync {
    /// Whether this environment exerts no force at all (lets the step skip it).
    fn is_inert(&self) -> bool;
    /// Adds the environment's force on every node to `force`, N.
    fn add_forces(&self, time: f64, position: &[DVec3], velocity: &[DVec3], mass: &[f64], force: &mut [DVec3]);
}

/// Free space: no gravity, no air.
#[derive(Clone, Copy, Debug, Default)]
pub struct Vacuum;

impl Environment for Vacuum {
    fn is_inert(&self) -> bool {
        true
    }
    fn add_forces(&self, _: f64, _: &[DVec3], _: &[DVec3], _: &[f64], _: &mut [DVec3]) {}
}
