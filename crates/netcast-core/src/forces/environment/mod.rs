//! The environment: forces on nodes from the surroundings of the net.
//!
//! An [`Environment`] adds external forces (N) to each node, given the model (its
//! masses and links), positions (m) and velocities (m/s). The energy budget counts
//! their work, `W_environment`, as the work the force does in the time scheme, like every other force
//! (see [`crate::metrics::energy`]), so gravity shows up there as `-dU` and no
//! potential term is needed: a new environment plugs in without touching the budget.
//!
//! - [`Vacuum`]: free space, no gravity, no air (the reference; inert, zero cost).
//! - [`Ground`]: uniform gravity and aerodynamic drag on the threads and the pilot
//!   masses, for a ground test.
//! - [`Orbit`]: Clohessy-Wiltshire (Hill) relative dynamics about the launcher on a
//!   circular orbit.
//!
//! Forces on fixed nodes (the launcher end of the tether, stored tether nodes,
//! inverse mass 0) may be non-zero: the integrators ignore them (they multiply by
//! the inverse mass) and, those nodes being at rest, they do no work.
//!
//! The equations and units are in `docs/environments.md`.

pub mod ground;
pub mod orbit;

pub use ground::Ground;
pub use orbit::Orbit;

use crate::lane::Real;
use crate::model::{LaneParams, Model};

/// Surroundings that act on the net's nodes.
/// Generic over the lane type `R`: one flight (`f64`) or a batch, one flight per lane.
pub trait Environment<R: Real = f64>: Send + Sync {
    /// Whether this environment exerts no force at all (lets the step skip it).
    fn is_inert(&self) -> bool;
    /// Adds the environment's force on every node to `force` (N), at time `time` (s)
    /// and trial positions (m) and velocities (m/s), with the lanes' masses
    /// ([`LaneParams::mass`]). `force` has one entry per node of `model`.
    fn add_forces(
        &self,
        model: &Model,
        lanes: &LaneParams<R>,
        time: f64,
        position: &[R::V3],
        velocity: &[R::V3],
        force: &mut [R::V3],
    );
}

/// Free space: no gravity, no air.
#[derive(Clone, Copy, Debug, Default)]
pub struct Vacuum;

impl<R: Real> Environment<R> for Vacuum {
    fn is_inert(&self) -> bool {
        true
    }
    fn add_forces(&self, _: &Model, _: &LaneParams<R>, _: f64, _: &[R::V3], _: &[R::V3], _: &mut [R::V3]) {}
}
