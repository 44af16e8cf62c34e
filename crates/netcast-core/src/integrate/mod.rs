//! Time integration: one file per scheme, all calling the one force path
//! [`ForceModel::evaluate`].
//!
//! A stepper advances a [`State`] by `dt`. It receives the evaluation at the
//! current committed state and leaves in its place the evaluation at the new
//! committed state, which the run loop uses for the energy budget and the metrics. History (belt
//! maxima, payout) is committed by the run loop after the step, never inside it,
//! so multi-stage schemes see the same history in every stage.
//!
//! [`TimeStepper::step_with_sums`] also leaves the velocities at the start of the
//! step in a buffer of the caller's and returns the [`NodeSums`] over the step that
//! the energy budget and the metrics take from every node; velocity Verlet takes
//! them in its last kick (one pass over the nodes instead of two).
//!
//! The default step comes from [`crate::Model::stable_step`].

pub mod rk4;
pub mod verlet;

use crate::forces::{Evaluation, ForceModel};
use crate::lane::{Real, Vec3};
use crate::model::{LaneParams, Model};
use crate::state::State;

/// A time-stepping scheme, generic over the lane type (one flight, or a batch).
pub trait TimeStepper<R: Real = f64>: Send {
    /// Advances `state` (positions, velocities, time) by `dt` seconds. `evaluation`
    /// holds the forces at the state on entry, and those at the state on exit on return.
    fn step(&mut self, forces: &ForceModel<'_, R>, state: &mut State<R>, dt: f64, evaluation: &mut Evaluation<R>);

    /// As [`TimeStepper::step`], and on return `start.velocity` holds the velocities
    /// at the start of the step (a stepper may swap that buffer with
    /// `state.velocity` rather than copy it); the return value is the sums over the
    /// nodes at the end of the step, with `start.damping_force` the threads'
    /// damping forces at its start ([`node_sums`]).
    fn step_with_sums(
        &mut self,
        forces: &ForceModel<'_, R>,
        state: &mut State<R>,
        dt: f64,
        evaluation: &mut Evaluation<R>,
        start: StepStart<'_, R>,
    ) -> NodeSums<R> {
        start.velocity.clone_from(&state.velocity);
        self.step(forces, state, dt, evaluation);
        node_sums(forces.model, forces.lanes, dt, start.velocity, start.damping_force, state, evaluation)
    }

    /// Force evaluations per step (work counter).
    fn evaluations_per_step(&self) -> usize;
    /// The scheme's scenario name (`"verlet"`, `"rk4"`).
    fn name(&self) -> &'static str;
}

/// What [`TimeStepper::step_with_sums`] keeps of the start of a step.
pub struct StepStart<'a, R: Real> {
    /// A buffer that holds the velocities at the start of the step on return, m/s.
    pub velocity: &'a mut Vec<R::V3>,
    /// The threads' damping force on each node at the start of the step, N.
    pub damping_force: &'a [R::V3],
}

/// Sums over the nodes at the end of a step, per lane.
#[derive(Clone, Copy, Debug)]
pub struct NodeSums<R: Real> {
    /// The threads' damping work over the step in the scheme's trapezoid,
    /// `-dt/4 sum_i (d_i,n + d_i,n+1) . (v_i,n + v_i,n+1)`, J (see
    /// [`crate::metrics::energy`]).
    pub damping_work: R,
    /// The net's mass `sum m_i` over its nodes (the tether's left out), kg.
    pub net_mass: R,
    /// The net's moment `sum m_i x_i` at the end of the step, kg m.
    pub net_moment: R::V3,
}

impl<R: Real> NodeSums<R> {
    /// No nodes yet.
    pub fn zero() -> Self {
        NodeSums { damping_work: R::splat(0.0), net_mass: R::splat(0.0), net_moment: R::V3::ZERO }
    }

    /// Adds node `i` (`net`: it is one of the net's nodes) with `q = dt/4`, its
    /// velocity `v0` and damping force `d0` at the start of the step, and `v1`, `d1`
    /// and position `x` at its end. The one per-node law of every pass that takes
    /// these sums.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn add_node(
        &mut self,
        model: &Model,
        lanes: &LaneParams<R>,
        i: usize,
        net: bool,
        q: R,
        (v0, d0): (R::V3, R::V3),
        (v1, d1, x): (R::V3, R::V3, R::V3),
    ) {
        self.damping_work -= q * (d0 + d1).dot(v0 + v1);
        if net {
            let mass = lanes.mass(model, i);
            self.net_mass += mass;
            self.net_moment += x * mass;
        }
    }

    /// The sums of two sets of nodes, the first's first.
    pub fn join(self, o: Self) -> Self {
        NodeSums {
            damping_work: self.damping_work + o.damping_work,
            net_mass: self.net_mass + o.net_mass,
            net_moment: self.net_moment + o.net_moment,
        }
    }
}

/// The [`NodeSums`] of a step, in a pass of their own over the model's node blocks
/// (for the steppers that do not take them in a pass of theirs): `v0`, `d0` the
/// velocities and damping forces at the start, `state` and `evaluation` the end.
pub fn node_sums<R: Real>(
    model: &Model,
    lanes: &LaneParams<R>,
    dt: f64,
    v0: &[R::V3],
    d0: &[R::V3],
    state: &State<R>,
    evaluation: &Evaluation<R>,
) -> NodeSums<R> {
    let q = R::splat(0.25 * dt);
    let (v1, d1, x) = (&state.velocity, &evaluation.damping_force, &state.position);
    crate::parallel::reduce_node_blocks(
        model,
        |r| {
            let mut s = NodeSums::zero();
            for i in r {
                s.add_node(model, lanes, i, i < model.net_node_count, q, (v0[i], d0[i]), (v1[i], d1[i], x[i]));
            }
            s
        },
        NodeSums::join,
    )
}
