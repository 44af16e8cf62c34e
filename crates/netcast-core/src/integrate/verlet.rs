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
//!
//! A step runs in three phases, the node passes over the model's node blocks
//! ([`crate::model::LinkSchedule`], in parallel for large nets): the first kick, the
//! drift and the prediction of a block followed at once by its own links
//! ([`ForceModel::block_links`]); then, serially, the links between blocks, belts,
//! brake and environment ([`ForceModel::finish`]); then the last kick.

use super::TimeStepper;
use crate::forces::Evaluation;
use crate::forces::ForceModel;
use crate::lane::{Real, Vec3};
use crate::state::State;

/// Velocity Verlet with predicted velocities for the damping forces.
#[derive(Clone, Debug)]
pub struct VelocityVerlet<R: Real = f64> {
    predicted: Vec<R::V3>,
}

impl<R: Real> Default for VelocityVerlet<R> {
    fn default() -> Self {
        VelocityVerlet { predicted: Vec::new() }
    }
}

impl<R: Real> TimeStepper<R> for VelocityVerlet<R> {
    fn step(&mut self, forces: &ForceModel<'_, R>, state: &mut State<R>, dt: f64, evaluation: &mut Evaluation<R>) {
        let n = state.position.len();
        self.predicted.resize(n, R::V3::ZERO);
        let (half, dt_r) = (R::splat(0.5 * dt), R::splat(dt));
        let first = |x: &mut [R::V3], v: &mut [R::V3], p: &mut [R::V3], f: &[R::V3], im: &[R]| {
            first_kick::<R>(x, v, p, f, im, half, dt_r)
        };
        let last = |v: &mut [R::V3], f: &[R::V3], im: &[R]| last_kick::<R>(v, f, im, half);
        target_first_kick(forces, state, dt, evaluation);
        // The first kick, the drift and the prediction run block by block, each block
        // then evaluating its interior links at once (one parallel pass, not two):
        // a block's links touch only its own nodes, and the kick is element-wise, so
        // the bits are those of two separate passes.
        let sched = &forces.model.schedule;
        let mut tasks = Vec::with_capacity(sched.node_ranges.len());
        {
            let (mut x, mut v, mut p) = (&mut state.position[..], &mut state.velocity[..], &mut self.predicted[..]);
            let (mut f, mut d, mut t) =
                (&mut evaluation.force[..], &mut evaluation.damping_force[..], &mut evaluation.tension[..]);
            let mut im = &state.inverse_mass[..];
            for (k, (&(n0, n1), &(l0, l1))) in sched.node_ranges.iter().zip(&sched.link_ranges).enumerate() {
                let (nn, nl) = ((n1 - n0) as usize, (l1 - l0) as usize);
                let (xk, xr) = std::mem::take(&mut x).split_at_mut(nn);
                let (vk, vr) = std::mem::take(&mut v).split_at_mut(nn);
                let (pk, pr) = std::mem::take(&mut p).split_at_mut(nn);
                let (fk, fr) = std::mem::take(&mut f).split_at_mut(nn);
                let (dk, dr) = std::mem::take(&mut d).split_at_mut(nn);
                let (tk, tr) = std::mem::take(&mut t).split_at_mut(nl);
                let (ik, ir) = im.split_at(nn);
                (x, v, p, f, d, t, im) = (xr, vr, pr, fr, dr, tr, ir);
                tasks.push((k, xk, vk, pk, fk, dk, tk, ik));
            }
        }
        #[allow(clippy::type_complexity)]
        let block = |(k, x, v, p, f, d, t, im): (
            usize,
            &mut [R::V3],
            &mut [R::V3],
            &mut [R::V3],
            &mut [R::V3],
            &mut [R::V3],
            &mut [R],
            &[R],
        )| {
            first(x, v, p, f, im);
            forces.block_links(k, x, p, f, d, t)
        };
        let max = crate::forces::links_of_blocks(tasks, block);
        let t = state.time + dt;
        forces.finish(state, t, &state.position, &self.predicted, evaluation, max);
        // The last kick over the same node blocks, so that each thread finds its
        // nodes in its own cache.
        let (f, im) = (&evaluation.force, &state.inverse_mass);
        crate::parallel::reduce_node_blocks_mut(
            forces.model,
            &mut state.velocity,
            |r, v| last(v, &f[r.clone()], &im[r]),
            |_, _| (),
        );
        target_last_kick(forces, state, dt, evaluation);
        state.time = t;
    }
    fn evaluations_per_step(&self) -> usize {
        1
    }
    fn name(&self) -> &'static str {
        "verlet"
    }
}

/// The first kick, the drift and the prediction of velocity Verlet over some nodes:
/// `v += a dt/2`, `x += v dt`, `p = v + a dt/2` with `a = F m^-1`.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn first_kick<R: Real>(x: &mut [R::V3], v: &mut [R::V3], p: &mut [R::V3], f: &[R::V3], im: &[R], half: R, dt: R) {
    for ((((x, v), p), f), &im) in x.iter_mut().zip(v.iter_mut()).zip(p.iter_mut()).zip(f).zip(im) {
        let a = *f * im;
        *v += a * half;
        *x += *v * dt;
        *p = *v + a * half;
    }
}

/// The last kick of velocity Verlet over some nodes: `v += F (m^-1 dt/2)`.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn last_kick<R: Real>(v: &mut [R::V3], f: &[R::V3], im: &[R], half: R) {
    for ((v, f), &im) in v.iter_mut().zip(f).zip(im) {
        *v += *f * (im * half);
    }
}

/// The target's first kick and drift ([`crate::rigid`]) with the forces at the start
/// of the step, and its predicted velocities for the forces at the end, in the
/// same scheme as the nodes: `v~ = v_(n+1/2) + dt/2 F_n / M`.
fn target_first_kick<R: Real>(forces: &ForceModel<'_, R>, state: &mut State<R>, dt: f64, e: &Evaluation<R>) {
    let Some(t) = forces.model.target.as_ref().filter(|t| !t.fixed) else { return };
    for (ts, tf) in state.target.iter_mut().zip(&e.target) {
        let c = &tf.contact;
        let (f, tau) = (tf.force(), tf.torque());
        let parts = [
            (c.body_force.damping, c.body_torque.damping),
            (c.body_force.friction, c.body_torque.friction),
            (tf.environment, glam::DVec3::ZERO),
        ];
        ts.work = ts.body.kick(&t.mass, 0.5 * dt, f, tau, parts);
        ts.body.drift(&t.mass, dt);
        ts.trial = ts.body;
        ts.trial.kick(&t.mass, 0.5 * dt, f, tau, []);
    }
}

/// The target's last kick with the forces at the end of the step; its work shares
/// add to those of the first kick.
fn target_last_kick<R: Real>(forces: &ForceModel<'_, R>, state: &mut State<R>, dt: f64, e: &Evaluation<R>) {
    let Some(t) = forces.model.target.as_ref().filter(|t| !t.fixed) else { return };
    for (ts, tf) in state.target.iter_mut().zip(&e.target) {
        let c = &tf.contact;
        let parts = [
            (c.body_force.damping, c.body_torque.damping),
            (c.body_force.friction, c.body_torque.friction),
            (tf.environment, glam::DVec3::ZERO),
        ];
        let w = ts.body.kick(&t.mass, 0.5 * dt, tf.force(), tf.torque(), parts);
        for (a, b) in ts.work.iter_mut().zip(w) {
            *a += b;
        }
        ts.trial = ts.body;
    }
}
