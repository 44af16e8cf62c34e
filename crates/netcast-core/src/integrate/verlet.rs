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
//! A target's contact evaluated every m steps ([`crate::model::TargetModel::interval`])
//! enters `F` as `m F_c` at every m-th state and not at those between
//! ([`crate::model::Model::contact_weight`]): a kick of `m dt/2 F_c` at each end of
//! an outer step of `m dt` with the threads alone between, the impulse multiple
//! time stepping ("Verlet-I", impulse r-RESPA) of Grubmüller et al. (1991) and
//! Tuckerman, Berne and Martyna (1992), second order in `m dt`. The prediction
//! `v~` then holds the contact's impulse only where it acts (`impulse_prediction`).
//!
//! A step runs in three phases, the node passes over the model's node blocks
//! ([`crate::model::LinkSchedule`], in parallel for large nets): the first kick, the
//! drift and the prediction of a block followed at once by its own links
//! ([`ForceModel::block_links`]); then, serially, the links between blocks, belts,
//! brake and environment ([`ForceModel::finish`]); then the last kick, which also
//! takes the energy budget's sums over the nodes ([`super::NodeSums`]).

use super::{NodeSums, StepStart, TimeStepper};
use crate::forces::Evaluation;
use crate::forces::ForceModel;
use crate::lane::{Mask, Real, Vec3};
use crate::model::{LaneParams, Model};
use crate::state::State;

/// Velocity Verlet with predicted velocities for the damping forces.
#[derive(Clone, Debug)]
pub struct VelocityVerlet<R: Real = f64> {
    predicted: Vec<R::V3>,
    /// The velocities at the start of a step, for [`TimeStepper::step`].
    start: Vec<R::V3>,
}

impl<R: Real> Default for VelocityVerlet<R> {
    fn default() -> Self {
        VelocityVerlet { predicted: Vec::new(), start: Vec::new() }
    }
}

impl<R: Real> TimeStepper<R> for VelocityVerlet<R> {
    fn step(&mut self, forces: &ForceModel<'_, R>, state: &mut State<R>, dt: f64, evaluation: &mut Evaluation<R>) {
        let mut start = std::mem::take(&mut self.start);
        self.advance(forces, state, dt, evaluation, &mut start, None);
        self.start = start;
    }
    fn step_with_sums(
        &mut self,
        forces: &ForceModel<'_, R>,
        state: &mut State<R>,
        dt: f64,
        evaluation: &mut Evaluation<R>,
        start: StepStart<'_, R>,
    ) -> NodeSums<R> {
        self.advance(forces, state, dt, evaluation, start.velocity, Some(start.damping_force))
            .expect("the sums were asked for")
    }
    fn evaluations_per_step(&self) -> usize {
        1
    }
    fn name(&self) -> &'static str {
        "verlet"
    }
}

impl<R: Real> VelocityVerlet<R> {
    /// One step. The velocities at the start go to `start` (swapped with
    /// `state.velocity`, not copied); the first kick reads them from there and
    /// writes the half-step velocities to `state.velocity`. With `sums` (the damping
    /// forces at the start) the last kick also takes the [`NodeSums`].
    fn advance(
        &mut self,
        forces: &ForceModel<'_, R>,
        state: &mut State<R>,
        dt: f64,
        evaluation: &mut Evaluation<R>,
        start: &mut Vec<R::V3>,
        sums: Option<&[R::V3]>,
    ) -> Option<NodeSums<R>> {
        let n = state.position.len();
        self.predicted.resize(n, R::V3::ZERO);
        std::mem::swap(start, &mut state.velocity);
        state.velocity.resize(n, R::V3::ZERO);
        let (half, dt_r) = (R::splat(0.5 * dt), R::splat(dt));
        target_first_kick(forces, state, dt, evaluation);
        // The first kick, the drift and the prediction run block by block, each block
        // then evaluating its interior links at once (one parallel pass, not two):
        // a block's links touch only its own nodes, and the kick is element-wise, so
        // the bits are those of two separate passes.
        // The nodes and links the step visits: every block of the schedule, or, while
        // the stored tether past N takes no part ([`Model::active_extent`]; the
        // environment puts no force on it either), one block without it.
        let (model, lanes) = (forces.model, forces.lanes);
        let released = state.payout.iter().map(|p| p.released).max().unwrap_or(0);
        let extent = if forces.environment.is_inert() { model.active_extent(released) } else { (n, model.links.len()) };
        let short = extent != (n, model.links.len());
        let impulse = impulse_prediction(forces, state, dt, evaluation);
        // With a target, the nodes' largest squared speed as well (the last of the
        // six maxima a block returns).
        let speed = model.target.is_some();
        #[allow(clippy::type_complexity)]
        let block = |(n0, links, kick, d, t): (usize, (u32, u32), Kick<'_, R>, &mut [R::V3], &mut [R])| {
            let s2 = first_kick::<R>(kick.x, kick.v0, kick.v, kick.p, kick.f, d, kick.im, half, dt_r, speed);
            let nodes = n0..n0 + kick.p.len();
            for &(i, dp) in impulse.iter().filter(|(i, _)| nodes.contains(i)) {
                kick.p[i - n0] += dp;
            }
            let m = forces.block_links(n0, links, kick.x, kick.p, kick.f, d, t);
            [m[0], m[1], m[2], m[3], m[4], s2]
        };
        let sched = &model.schedule;
        let max = if sched.is_parallel() && !short {
            let mut tasks = Vec::with_capacity(sched.node_ranges.len());
            let (mut x, mut v, mut p) = (&mut state.position[..], &mut state.velocity[..], &mut self.predicted[..]);
            let (mut f, mut d, mut t) =
                (&mut evaluation.force[..], &mut evaluation.damping_force[..], &mut evaluation.tension[..]);
            let (mut im, mut v0) = (&state.inverse_mass[..], &start[..]);
            for (&(n0, n1), &(l0, l1)) in sched.node_ranges.iter().zip(&sched.link_ranges) {
                let (nn, nl) = ((n1 - n0) as usize, (l1 - l0) as usize);
                let (xk, xr) = std::mem::take(&mut x).split_at_mut(nn);
                let (vk, vr) = std::mem::take(&mut v).split_at_mut(nn);
                let (pk, pr) = std::mem::take(&mut p).split_at_mut(nn);
                let (fk, fr) = std::mem::take(&mut f).split_at_mut(nn);
                let (dk, dr) = std::mem::take(&mut d).split_at_mut(nn);
                let (tk, tr) = std::mem::take(&mut t).split_at_mut(nl);
                let (ik, ir) = im.split_at(nn);
                let (v0k, v0r) = v0.split_at(nn);
                (x, v, p, f, d, t, im, v0) = (xr, vr, pr, fr, dr, tr, ir, v0r);
                tasks.push((n0 as usize, (l0, l1), Kick { x: xk, v0: v0k, v: vk, p: pk, f: fk, im: ik }, dk, tk));
            }
            crate::forces::links_of_blocks(tasks, block)
        } else {
            // One block: every node and link, or those of the extent.
            let (nn, nl) = extent;
            let kick = Kick {
                x: &mut state.position[..nn],
                v0: &start[..nn],
                v: &mut state.velocity[..nn],
                p: &mut self.predicted[..nn],
                f: &mut evaluation.force[..nn],
                im: &state.inverse_mass[..nn],
            };
            block((0, (0, nl as u32), kick, &mut evaluation.damping_force[..nn], &mut evaluation.tension[..nl]))
        };
        let (max, speed2) = ([max[0], max[1], max[2], max[3], max[4]], max[5]);
        target_travel(forces, state, dt, speed2);
        let t = state.time + dt;
        forces.finish(state, t, &state.position, &self.predicted, evaluation, max);
        // The last kick over the same node blocks, so that each thread finds its
        // nodes in its own cache; with the sums of the energy budget in the same pass.
        let (f, im, x, d1) = (&evaluation.force, &state.inverse_mass, &state.position, &evaluation.damping_force);
        let v0 = &start[..];
        let q = R::splat(0.25 * dt);
        let velocity = &mut state.velocity;
        let out = match sums {
            Some(d0) => {
                let kick = |r: std::ops::Range<usize>, v: &mut [R::V3]| {
                    let end = (&f[r.clone()], &im[r.clone()], &x[r.clone()], &d1[r.clone()]);
                    last_kick_with_sums::<R>(model, lanes, r.start, half, q, v, end, (&v0[r.clone()], &d0[r]))
                };
                Some(if short {
                    kick(0..extent.0, &mut velocity[..extent.0])
                } else {
                    crate::parallel::reduce_node_blocks_mut(model, velocity, kick, NodeSums::join)
                })
            }
            None => {
                let kick = |r: std::ops::Range<usize>, v: &mut [R::V3]| last_kick::<R>(v, &f[r.clone()], &im[r], half);
                if short {
                    kick(0..extent.0, &mut velocity[..extent.0]);
                } else {
                    crate::parallel::reduce_node_blocks_mut(model, velocity, kick, |_, _| ());
                }
                None
            }
        };
        target_last_kick(forces, state, dt, evaluation);
        state.time = t;
        out
    }
}

/// One block's node arrays for the first kick.
struct Kick<'a, R: Real> {
    x: &'a mut [R::V3],
    v0: &'a [R::V3],
    v: &'a mut [R::V3],
    p: &'a mut [R::V3],
    f: &'a mut [R::V3],
    im: &'a [R],
}

/// The first kick, the drift and the prediction of velocity Verlet over some nodes:
/// `v = v0 + a dt/2`, `x += v dt`, `p = v + a dt/2` with `a = F m^-1`; the force
/// `f` and the damping force `d` are zeroed as they are read, for the links that
/// follow ([`ForceModel::block_links`]). With `speed`, also the largest `|v|^2`
/// over the nodes (m^2/s^2, infinite where one is not finite), from which the
/// target's contact bounds how far the nodes drift ([`crate::state::TargetState::travel`]);
/// else 0.
#[allow(clippy::too_many_arguments)]
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn first_kick<R: Real>(
    x: &mut [R::V3],
    v0: &[R::V3],
    v: &mut [R::V3],
    p: &mut [R::V3],
    f: &mut [R::V3],
    d: &mut [R::V3],
    im: &[R],
    half: R,
    dt: R,
    speed: bool,
) -> R {
    let n = x.len();
    let (v0, v, p, f, d, im) = (&v0[..n], &mut v[..n], &mut p[..n], &mut f[..n], &mut d[..n], &im[..n]);
    // The largest square, and whether every square is finite (a chain of one
    // `and` a node, where a running sum would add its latency to the loop's).
    let zero = R::splat(0.0);
    let (mut largest, mut finite) = (zero, <R::Mask as Mask>::splat(true));
    for i in 0..n {
        let a = f[i] * im[i];
        f[i] = R::V3::ZERO;
        d[i] = R::V3::ZERO;
        v[i] = v0[i] + a * half;
        x[i] += v[i] * dt;
        p[i] = v[i] + a * half;
        if speed {
            let s2 = v[i].length_squared();
            largest = largest.max(s2);
            finite = finite & s2.le(R::splat(f64::MAX));
        }
    }
    if !speed {
        return zero;
    }
    R::select(finite, largest, R::splat(f64::INFINITY))
}

/// The last kick of velocity Verlet over some nodes: `v += F (m^-1 dt/2)`.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn last_kick<R: Real>(v: &mut [R::V3], f: &[R::V3], im: &[R], half: R) {
    for ((v, f), &im) in v.iter_mut().zip(f).zip(im) {
        *v += *f * (im * half);
    }
}

/// The last kick over the nodes from `first` on, taking their [`NodeSums`]
/// ([`NodeSums::add_node`]) as it goes: `end` holds their forces, inverse masses,
/// positions and damping forces at the end of the step, `start` their velocities
/// and damping forces at its start.
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn last_kick_with_sums<R: Real>(
    model: &Model,
    lanes: &LaneParams<R>,
    first: usize,
    half: R,
    q: R,
    v: &mut [R::V3],
    (f, im, x, d1): (&[R::V3], &[R], &[R::V3], &[R::V3]),
    (v0, d0): (&[R::V3], &[R::V3]),
) -> NodeSums<R> {
    let n = v.len();
    let (f, im, x, d1, v0, d0) = (&f[..n], &im[..n], &x[..n], &d1[..n], &v0[..n], &d0[..n]);
    let mut sums = NodeSums::zero();
    // The net's nodes (which count in its centre of mass) come first: two loops in
    // index order, without a test per node.
    let split = model.net_node_count.clamp(first, first + n) - first;
    for j in 0..split {
        v[j] += f[j] * (im[j] * half);
        sums.add_node(model, lanes, first + j, true, q, (v0[j], d0[j]), (v[j], d1[j], x[j]));
    }
    for j in split..n {
        v[j] += f[j] * (im[j] * half);
        sums.add_node(model, lanes, first + j, false, q, (v0[j], d0[j]), (v[j], d1[j], x[j]));
    }
    sums
}

/// The change that the contact's impulses make to the nodes' predicted velocities,
/// `(node, dv)`: none while the contact's weight stays as it was (every step
/// with `contact.interval` = 1). With interval m the prediction
/// `v~ = v_(n+1/2) + dt/2 F / m` is for the force at the end of the step, so it
/// takes the contact's impulse out after the state where it acted (weight m, then
/// 0), and puts it in, with the last evaluation's forces, before the state where
/// it acts next (weight 0, then m): `dv = (w_(n+1) - w_n) F_c dt/2 / m_i`.
fn impulse_prediction<R: Real>(
    forces: &ForceModel<'_, R>,
    state: &State<R>,
    dt: f64,
    e: &Evaluation<R>,
) -> Vec<(usize, R::V3)> {
    let mut out: Vec<(usize, R::V3)> = Vec::new();
    for (k, tf) in e.target.iter().enumerate() {
        let change = forces.contact_weight - tf.weight;
        if change == 0.0 {
            continue;
        }
        crate::forces::contact::add_to_nodes(&tf.contact, |i, f| {
            let mut dv = R::V3::ZERO;
            dv.set_lane(k, f * (change * 0.5 * dt * state.inverse_mass[i].lane(k)));
            out.push((i, dv));
        });
    }
    out
}

/// The target's first kick and drift ([`crate::rigid`]) with the forces at the start
/// of the step, and its predicted velocities for the forces at the end, in the
/// same scheme as the nodes: `v~ = v_(n+1/2) + dt/2 F / M`, with the contact's
/// force at the weight it will have there (as [`impulse_prediction`]).
fn target_first_kick<R: Real>(forces: &ForceModel<'_, R>, state: &mut State<R>, dt: f64, e: &Evaluation<R>) {
    let Some(t) = forces.model.target.as_ref().filter(|t| !t.fixed) else { return };
    for (ts, tf) in state.target.iter_mut().zip(&e.target) {
        let (f, tau) = (tf.force(), tf.torque());
        ts.work = ts.body.kick(&t.mass, 0.5 * dt, f, tau, tf.parts());
        ts.body.drift(&t.mass, dt);
        ts.trial = ts.body;
        let w = forces.contact_weight;
        let (f, tau) = if w == tf.weight { (f, tau) } else { (tf.force_at(w), tf.torque_at(w)) };
        ts.trial.kick(&t.mass, 0.5 * dt, f, tau, []);
    }
}

/// The bound on the drift of the nodes relative to the target's centre over the
/// step, added to each lane's [`crate::state::TargetState::travel`]: with `speed2`
/// the nodes' largest squared half-step speed and `V` the body's, no node has
/// drifted more than `dt (sqrt(speed2) + |V|)` relative to the centre; the
/// rounding of the drifts and of the offsets from the centre adds some units in
/// the last place of `|c| + 4 r` (for the nodes within `4 r` of the centre, which
/// are those whose clearances the contact keeps: [`crate::forces::contact`]; a
/// farther node's rounding is far inside its clearance and the list's margin).
fn target_travel<R: Real>(forces: &ForceModel<'_, R>, state: &mut State<R>, dt: f64, speed2: R) {
    let Some(t) = forces.model.target.as_ref() else { return };
    let r = t.shape.bounding_radius();
    for (k, ts) in state.target.iter_mut().enumerate() {
        let body = if t.fixed { 0.0 } else { ts.body.velocity.length() };
        // The rounding of a node's drift, of the centre's and of the two offsets
        // is some 3.5 eps (|c| + 6 r) a step for a node within 4 r of the centre.
        let reach = ts.body.position.length() + 4.0 * r;
        let drift = dt * (speed2.lane(k).sqrt() + body);
        ts.travel += drift * (1.0 + 1e-12) + 8.0 * f64::EPSILON * reach;
    }
}

/// The target's last kick with the forces at the end of the step; its work shares
/// add to those of the first kick.
fn target_last_kick<R: Real>(forces: &ForceModel<'_, R>, state: &mut State<R>, dt: f64, e: &Evaluation<R>) {
    let Some(t) = forces.model.target.as_ref().filter(|t| !t.fixed) else { return };
    for (ts, tf) in state.target.iter_mut().zip(&e.target) {
        let w = ts.body.kick(&t.mass, 0.5 * dt, tf.force(), tf.torque(), tf.parts());
        for (a, b) in ts.work.iter_mut().zip(w) {
            *a += b;
        }
        ts.trial = ts.body;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lane::F64x;
    use glam::DVec3;

    /// The first kick's largest squared half-step speed is that of the fastest
    /// node, in each lane apart, and infinite in a lane where a speed is NaN; the
    /// kick itself is the same with it or without it.
    #[test]
    fn the_first_kick_finds_the_largest_half_step_speed() {
        type L = F64x<4>;
        let n = 7;
        let v0: Vec<<L as Real>::V3> = (0..n)
            .map(|i| {
                let mut v = <L as Real>::V3::ZERO;
                for k in 0..4 {
                    v.set_lane(k, DVec3::new(i as f64 - 3.0, (k * i) as f64 * 0.5, 1.0 - k as f64));
                }
                v
            })
            .collect();
        let force: Vec<<L as Real>::V3> =
            (0..n).map(|i| <L as Real>::V3::splat(DVec3::new(0.0, i as f64, -2.0))).collect();
        let mut im: Vec<L> = (0..n).map(|i| L::splat(1.0 / (1.0 + i as f64))).collect();
        im[5] = L::from_fn(|k| if k == 2 { f64::NAN } else { 0.5 });
        let (half, dt) = (0.05, 0.1);
        let kick = |speed: bool| {
            let (mut x, mut v, mut p) =
                (vec![<L as Real>::V3::ZERO; n], vec![<L as Real>::V3::ZERO; n], vec![<L as Real>::V3::ZERO; n]);
            let (mut f, mut d) = (force.clone(), force.clone());
            let s2 =
                first_kick::<L>(&mut x, &v0, &mut v, &mut p, &mut f, &mut d, &im, L::splat(half), L::splat(dt), speed);
            (s2, x, v, p)
        };
        let (s2, x, v, p) = kick(true);
        let (none, x1, v1, p1) = kick(false);
        assert_eq!(none, L::splat(0.0));
        for k in 0..4 {
            for i in 0..n {
                let same = |a: DVec3, b: DVec3| a == b || (a.is_nan() && b.is_nan());
                assert!(
                    same(x[i].lane(k), x1[i].lane(k))
                        && same(v[i].lane(k), v1[i].lane(k))
                        && same(p[i].lane(k), p1[i].lane(k))
                );
            }
            let largest = (0..n)
                .map(|i| (v0[i].lane(k) + force[i].lane(k) * im[i].lane(k) * half).length_squared())
                .fold(0.0, f64::max);
            if k == 2 {
                assert_eq!(s2.lane(k), f64::INFINITY, "lane {k}");
            } else {
                assert_eq!(s2.lane(k), largest, "lane {k}");
                assert!(largest > 0.0);
            }
        }
    }
}
