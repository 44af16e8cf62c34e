//! Time integration: one file per scheme, all calling the one force path
//! [`ForceModel::evaluate`].
//!
//! A stepper advances a [`State`] by `dt`. It receives the evaluation at the
//! current committed state and leaves in its place the evaluation at the new
//! committed state, which the run loop uses for the energy budget and the metrics. History (belt
//! maxima, payout) is committed by the run loop after the step, never inside it,
//! so multi-stage schemes see the same history in every stage.
//!
//! The default step comes from [`crate::Model::stable_step`].

pub mod rk4;
pub mod verlet;

use crate::forces::{Evaluation, ForceModel};
use crate::lane::Real;
use crate::state::State;

/// A time-stepping scheme, generic over the lane type (one flight, or a batch).
pub trait TimeStepper<R: Real = f64>: Send {
    /// Advances `state` (positions, velocities, time) by `dt` seconds. `evaluation`
    /// holds the forces at the state on entry, and those at the state on exit on return.
    fn step(&mut self, forces: &ForceModel<'_, R>, state: &mut State<R>, dt: f64, evaluation: &mut Evaluation<R>);
    /// Force evaluations per step (work counter).
    fn evaluations_per_step(&self) -> usize;
    /// The scheme's scenario name (`"verlet"`, `"rk4"`).
    fn name(&self) -> &'static str;
}
