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
use crate::parallel::PARALLEL_NODES;
use crate::state::State;
use glam::DVec3;
use rayon::prelude::*;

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
        let first = |x: &mut [DVec3], v: &mut [DVec3], p: &mut [DVec3], f: &[DVec3], im: &[f64]| {
            for ((((x, v), p), f), &im) in x.iter_mut().zip(v.iter_mut()).zip(p.iter_mut()).zip(f).zip(im) {
                let a = *f * im;
                *v += a * half;
                *x += *v * dt;
                *p = *v + a * half;
            }
        };
        let last = |v: &mut [DVec3], f: &[DVec3], im: &[f64]| {
            for ((v, f), &im) in v.iter_mut().zip(f).zip(im) {
                *v += *f * (im * half);
            }
        };
        if n >= PARALLEL_NODES {
            // Element-wise: any partition gives the same bits.
            const C: usize = 4096;
            state
                .position
                .par_chunks_mut(C)
                .zip(state.velocity.par_chunks_mut(C))
                .zip(self.predicted.par_chunks_mut(C))
                .zip(evaluation.force.par_chunks(C))
                .zip(state.inverse_mass.par_chunks(C))
                .for_each(|((((x, v), p), f), im)| first(x, v, p, f, im));
        } else {
            first(
                &mut state.position,
                &mut state.velocity,
                &mut self.predicted,
                &evaluation.force,
                &state.inverse_mass,
            );
        }
        let t = state.time + dt;
        forces.evaluate(state, t, &state.position, &self.predicted, evaluation);
        if n >= PARALLEL_NODES {
            const C: usize = 4096;
            state
                .velocity
                .par_chunks_mut(C)
                .zip(evaluation.force.par_chunks(C))
                .zip(state.inverse_mass.par_chunks(C))
                .for_each(|((v, f), im)| last(v, f, im));
        } else {
            last(&mut state.velocity, &evaluation.force, &state.inverse_mass);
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
