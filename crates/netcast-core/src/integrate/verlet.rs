//! Velocity Verlet, the default scheme: symplectic and second order, one force
//! evaluation a step.
//!
//! ```text
//! v_(n+1/2) = v_n + dt/2 F_n / m
//! x_(n+1)   = x_n + dt v_(n+1/2)
//! F_(n+1)   = F(x_(n+1), v~)          with v~ = v_n + dt F_n / m
//! v_(n+1)   = v_(n+1/2) + dt/2 F_(n+1) / m
//! ```
//!
//! The damping forces depend on velocity, which is not yet known at `x_(n+1)`; they
//! are evaluated at the predicted `v~`, whose error is O(dt^2), so the scheme stays
//! second order (Groot and Warren's modified velocity Verlet with lambda = 1).
//! Without damping it is the plain symplectic velocity Verlet.

use super::TimeStepper;
use crate::forces::Evaluation;
use crate::forces::ForceModel;
use crate::state::State;
use glam::DVec3;

/// Velocity Verlet with predicted velocities for the damping forces.
#[derive(Clone, Debug, Default)]
pub struct VelocityVerlet {
    predicted: Vec<DVec3>,
}

impl TimeStepper for VelocityVerlet {
    fn step(&mut self, forces: &ForceModel<'_>, state: &mut State, dt: f64, evaluation: &mut Evaluation) {
        let n = state.position.len();
        self.predicted.resize(n, DVec3::ZERO);
        let half = 0.5 * dt;
        for ((((x, v), p), f), &im) in state
            .position
            .iter_mut()
            .zip(state.velocity.iter_mut())
            .zip(self.predicted.iter_mut())
            .zip(&evaluation.force)
            .zip(&state.inverse_mass)
        {
            let a = *f * im;
            *v += a * half;
            *x += *v * dt;
            *p = *v + a * half;
        }
        let t = state.time + dt;
        forces.evaluate(state, t, &state.position, &self.predicted, evaluation);
        for ((v, f), &im) in state.velocity.iter_mut().zip(&evaluation.force).zip(&state.inverse_mass) {
            *v += *f * (im * half);
        }
        state.time = t;
    }
    fn evaluations_per_step(&self) -> usize {
        1
    }
    fn name(&self) -> &'static str {
        "verlet"
    }
}
