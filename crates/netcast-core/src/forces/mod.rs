//! Forces: one module per law, and the one evaluation path every integrator calls.
//!
//! [`ForceModel::evaluate`] computes, for a trial state (positions, velocities) with the
//! committed history (belts, payout), the force on every node:
//! `F_i = sum(threads) + sum(belts) + brake + environment` (N). Each thread segment
//! is evaluated once and added to its two end nodes, in the order of the model's
//! [`crate::model::LinkSchedule`]: the blocks of nodes in parallel (their links
//! touch disjoint nodes), then the links between blocks. The partition is fixed by
//! the model, never by the thread count, so every sum is taken in the same order
//! and results are bit-identical on any number of threads.

pub mod brake;
pub mod contact;
pub mod environment;
pub mod tear_belt;
pub mod thread;

use crate::lane::{Mask, Real, Vec3};
use crate::model::{LaneParams, LinkSet, Model};
use crate::state::State;
use environment::Environment;
use glam::DVec3;
use rayon::prelude::*;
use tear_belt::belt_force;
use thread::segment_tension;

/// Link count from which a model's force pass is split into blocks that run in
/// parallel. Measured crossover (docs/performance.md): on two threads a step of the
/// 100 x 100 net (20,124 links) in 16 blocks ran 1.2 to 1.4 times as fast as its
/// serial step (paired medians), and 5 to 10 % slower than it on one thread.
pub const PARALLEL_MIN: usize = 16384;

/// Everything one force evaluation produces, per lane; reused from step to step.
#[derive(Clone, Debug)]
pub struct Evaluation<R: Real = f64> {
    /// Total force on each node, N.
    pub force: Vec<R::V3>,
    /// The threads' damping part of the force on each node, N (for the energy budget).
    pub damping_force: Vec<R::V3>,
    /// Largest thread tension in each class ([`crate::ThreadClass`] order), N.
    pub max_tension: [R; 5],
    /// Each link's tension T, N.
    pub tension: Vec<R>,
    /// Each belt's force magnitude S, N.
    pub belt_force: Vec<R>,
    /// Each belt's elongation e, m.
    pub belt_elongation: Vec<R>,
    /// Each belt's force vector on its first node, N.
    pub belt_vector: Vec<R::V3>,
    /// The brake, per lane: the node it acts on and its force, N.
    pub brake: Vec<Option<(usize, DVec3)>>,
    /// Environment force on each node, N (empty when the environment is inert).
    pub environment_force: Vec<R::V3>,
    /// Spread area at these positions, m^2.
    pub spread_area: R,
    /// The forces on the target, per lane (empty without a target).
    pub target: Vec<TargetForces>,
}

/// The forces on the target in one lane.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TargetForces {
    /// The contacts with the net, and their force and torque on the target.
    pub contact: contact::ContactSet,
    /// The environment's force on the target (its weight on the ground), N.
    pub environment: DVec3,
    /// The factor the forces of `contact` act with at this state
    /// ([`ForceModel::contact_weight`]): 1 with the contact evaluated every step;
    /// with interval m, m where it was evaluated and 0 between, where `contact`
    /// is still the last evaluation's (what the outputs report).
    pub weight: f64,
}

impl TargetForces {
    /// The whole force on the target, N.
    pub fn force(&self) -> DVec3 {
        self.force_at(self.weight)
    }
    /// The whole torque on the target about its centre, N m.
    pub fn torque(&self) -> DVec3 {
        self.torque_at(self.weight)
    }
    /// The whole force on the target with the contact's forces at `weight`, N.
    pub fn force_at(&self, weight: f64) -> DVec3 {
        self.contact.body_force.total() * weight + self.environment
    }
    /// The whole torque on the target with the contact's at `weight`, N m.
    pub fn torque_at(&self, weight: f64) -> DVec3 {
        self.contact.body_torque.total() * weight
    }
    /// The parts of that force and torque whose work the budget keeps apart, as
    /// they act: the contact's damping, its friction, and the environment's force
    /// (no torque), N and N m.
    pub fn parts(&self) -> [(DVec3, DVec3); 3] {
        let (f, tau, w) = (&self.contact.body_force, &self.contact.body_torque, self.weight);
        [(f.damping * w, tau.damping * w), (f.friction * w, tau.friction * w), (self.environment, DVec3::ZERO)]
    }
}

impl<R: Real> Evaluation<R> {
    /// Buffers sized for a model.
    pub fn new(model: &Model) -> Evaluation<R> {
        let zero = R::splat(0.0);
        Evaluation {
            force: vec![R::V3::ZERO; model.node_count],
            damping_force: vec![R::V3::ZERO; model.node_count],
            max_tension: [zero; 5],
            tension: vec![zero; model.links.len()],
            belt_force: vec![zero; model.belts.len()],
            belt_elongation: vec![zero; model.belts.len()],
            belt_vector: vec![R::V3::ZERO; model.belts.len()],
            brake: vec![None; R::LANES],
            environment_force: Vec::new(),
            spread_area: zero,
            target: if model.target.is_some() { vec![TargetForces::default(); R::LANES] } else { Vec::new() },
        }
    }

    /// Takes the lanes `mask` of `other` (an evaluation of the same model), keeping
    /// the other lanes.
    pub fn take_lanes(&mut self, mask: R::Mask, other: &Evaluation<R>) {
        if mask.all() {
            self.clone_from(other);
            return;
        }
        let v3 = |a: &mut Vec<R::V3>, b: &Vec<R::V3>| {
            for (x, y) in a.iter_mut().zip(b) {
                *x = R::V3::select(mask, *y, *x);
            }
        };
        let re = |a: &mut Vec<R>, b: &Vec<R>| {
            for (x, y) in a.iter_mut().zip(b) {
                *x = R::select(mask, *y, *x);
            }
        };
        v3(&mut self.force, &other.force);
        v3(&mut self.damping_force, &other.damping_force);
        for c in 0..5 {
            self.max_tension[c] = R::select(mask, other.max_tension[c], self.max_tension[c]);
        }
        re(&mut self.tension, &other.tension);
        re(&mut self.belt_force, &other.belt_force);
        re(&mut self.belt_elongation, &other.belt_elongation);
        v3(&mut self.belt_vector, &other.belt_vector);
        for k in 0..R::LANES {
            if mask.lane(k) {
                self.brake[k] = other.brake[k];
                if let (Some(t), Some(o)) = (self.target.get_mut(k), other.target.get(k)) {
                    t.clone_from(o);
                }
            }
        }
        v3(&mut self.environment_force, &other.environment_force);
        self.spread_area = R::select(mask, other.spread_area, self.spread_area);
    }
}

/// Evaluates the links `range` and adds their forces to the nodes: `position`,
/// `velocity`, `force` and `damping` hold the nodes from `node_start` on, `tension`
/// the links of `range`.
/// Returns the largest tension in each class.
#[allow(clippy::too_many_arguments)]
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn add_links<R: Real>(
    links: &LinkSet,
    range: (u32, u32),
    node_start: usize,
    position: &[R::V3],
    velocity: &[R::V3],
    force: &mut [R::V3],
    damping: &mut [R::V3],
    tension: &mut [R],
) -> [R; 5] {
    let zero = R::splat(0.0);
    let mut max = [zero; 5];
    for (t, l) in tension.iter_mut().zip(range.0 as usize..range.1 as usize) {
        let (a, b) = (links.a[l] as usize - node_start, links.b[l] as usize - node_start);
        let s = segment_tension::<R>(
            position[a],
            position[b],
            velocity[a],
            velocity[b],
            links.rest_length[l],
            links.stiffness[l],
            links.damping[l],
        );
        *t = s.tension;
        // A slack lane adds zero, which leaves every force sum as it was (the sums
        // start at +0 and never become -0): skipping it when all lanes are slack
        // gives the same bits.
        if (s.tension.eq_lanes(zero) & s.damping_tension.eq_lanes(zero)).all() {
            continue;
        }
        let c = links.class[l] as usize;
        max[c] = max[c].max(s.tension);
        let (f, d) = (s.direction * s.tension, s.direction * s.damping_tension);
        force[a] += f;
        force[b] -= f;
        damping[a] += d;
        damping[b] -= d;
    }
    max
}

/// Runs `block` on each block's task (the blocks in parallel when there are
/// several) and returns, value by value, the largest of what they return (the
/// largest tension per class; velocity Verlet adds the nodes' largest squared
/// speed): the first half of the force pass, for [`ForceModel::evaluate`] and the
/// steppers that fuse their node updates into it.
pub(crate) fn links_of_blocks<R: Real, T: Send, const N: usize>(
    tasks: Vec<T>,
    block: impl Fn(T) -> [R; N] + Sync + Send,
) -> [R; N] {
    let zero = [R::splat(0.0); N];
    if tasks.len() > 1 {
        tasks.into_par_iter().map(block).reduce(|| zero, max_tensions)
    } else {
        tasks.into_iter().map(block).fold(zero, max_tensions)
    }
}

/// The larger of two blocks' maxima, value by value.
fn max_tensions<R: Real, const N: usize>(a: [R; N], b: [R; N]) -> [R; N] {
    std::array::from_fn(|c| a[c].max(b[c]))
}

/// One block's part of a force pass: its index, and its nodes' forces and damping
/// forces and its links' tensions.
type BlockTask<'a, R> = (usize, &'a mut [<R as Real>::V3], &'a mut [<R as Real>::V3], &'a mut [R]);

/// The model with its control and environment laws: everything a force
/// evaluation needs besides the state.
pub struct ForceModel<'a, R: Real = f64> {
    /// The net.
    pub model: &'a Model,
    /// What differs between the lanes: masses, launch, belts and brake.
    pub lanes: &'a LaneParams<R>,
    /// The surroundings.
    pub environment: &'a dyn Environment<R>,
    /// The factor the target's contact forces act with at the state evaluated:
    /// [`Model::contact_weight`] of its step (1 with the contact evaluated every
    /// step, or no target). At 0 the contact is not evaluated and its set is
    /// kept.
    pub contact_weight: f64,
}

impl<R: Real> ForceModel<'_, R> {
    /// Evaluates all forces at time `time` (s) and trial positions and velocities,
    /// with the committed history of `state` (belt maxima, payout), into `out`.
    /// This is the one force path: every integrator and the run loop call it, or
    /// its two halves [`ForceModel::block_links`] and [`ForceModel::finish`].
    pub fn evaluate(
        &self,
        state: &State<R>,
        time: f64,
        position: &[R::V3],
        velocity: &[R::V3],
        out: &mut Evaluation<R>,
    ) {
        let sched = &self.model.schedule;
        // The blocks: each owns its nodes' forces and its links' tensions.
        let mut tasks = Vec::with_capacity(sched.node_ranges.len());
        {
            let (mut force, mut damping) = (&mut out.force[..], &mut out.damping_force[..]);
            let mut tension = &mut out.tension[..];
            for (k, (&(n0, n1), &(l0, l1))) in sched.node_ranges.iter().zip(&sched.link_ranges).enumerate() {
                let (f, rest_f) = std::mem::take(&mut force).split_at_mut((n1 - n0) as usize);
                let (d, rest_d) = std::mem::take(&mut damping).split_at_mut((n1 - n0) as usize);
                let (t, rest_t) = std::mem::take(&mut tension).split_at_mut((l1 - l0) as usize);
                (force, damping, tension) = (rest_f, rest_d, rest_t);
                tasks.push((k, f, d, t));
            }
        }
        let block = |(k, f, d, t): BlockTask<'_, R>| {
            let (n0, n1) = sched.node_ranges[k];
            let r = n0 as usize..n1 as usize;
            f.fill(R::V3::ZERO);
            d.fill(R::V3::ZERO);
            self.block_links(r.start, sched.link_ranges[k], &position[r.clone()], &velocity[r], f, d, t)
        };
        let max = links_of_blocks(tasks, block);
        self.finish(state, time, position, velocity, out, max);
    }

    /// The first half of [`ForceModel::evaluate`]: the links `links` interior to a
    /// node block of the model's [`crate::model::LinkSchedule`] (its nodes from
    /// `node_start` on), added to that block's nodes. `position`, `velocity`,
    /// `force` and `damping` hold the block's nodes (`force` and `damping` zeroed by the caller, in a pass of its
    /// own), `tension` its links. Blocks touch disjoint nodes, so they may run in
    /// parallel. Returns the largest tension in each class.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn block_links(
        &self,
        node_start: usize,
        links: (u32, u32),
        position: &[R::V3],
        velocity: &[R::V3],
        force: &mut [R::V3],
        damping: &mut [R::V3],
        tension: &mut [R],
    ) -> [R; 5] {
        add_links::<R>(&self.model.links, links, node_start, position, velocity, force, damping, tension)
    }

    /// The second half of [`ForceModel::evaluate`], once every block's links are in
    /// `out`: the links between blocks, the belts, the spread area, the brake and
    /// the environment. `block_max` is the largest tension per class over the blocks.
    /// It runs on this thread; for a model of several blocks an idle worker is kept
    /// awake meanwhile for the parallel pass that follows
    /// ([`crate::parallel::keep_awake`]).
    pub fn finish(
        &self,
        state: &State<R>,
        time: f64,
        position: &[R::V3],
        velocity: &[R::V3],
        out: &mut Evaluation<R>,
        block_max: [R; 5],
    ) {
        crate::parallel::keep_awake(self.model.schedule.is_parallel(), || {
            self.finish_here(state, time, position, velocity, out, block_max)
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn finish_here(
        &self,
        state: &State<R>,
        time: f64,
        position: &[R::V3],
        velocity: &[R::V3],
        out: &mut Evaluation<R>,
        block_max: [R; 5],
    ) {
        let (model, lanes, environment) = (self.model, self.lanes, self.environment);
        let links = &model.links;
        let sched = &model.schedule;
        let (b0, b1) = sched.boundary;
        let boundary = add_links::<R>(
            links,
            sched.boundary,
            0,
            position,
            velocity,
            &mut out.force,
            &mut out.damping_force,
            &mut out.tension[b0 as usize..b1 as usize],
        );
        out.max_tension = max_tensions(block_max, boundary);
        // Belts, in order.
        let belts = &model.belts;
        let law = model.belt_params.law;
        let zero = R::splat(0.0);
        for k in 0..belts.len() {
            let (a, b) = (belts.a[k] as usize, belts.b[k] as usize);
            let d = position[b] - position[a];
            let dist = d.length();
            let e = dist - R::splat(belts.folded_length[k]);
            let dir = R::V3::select(dist.gt(zero), d / dist, R::V3::ZERO);
            let edot = (velocity[b] - velocity[a]).dot(dir);
            let s = belt_force(law, &lanes.belt(k), e, edot, state.belt_max_elongation[k]);
            out.belt_force[k] = s;
            out.belt_elongation[k] = e;
            out.belt_vector[k] = dir * s;
            out.force[a] += dir * s;
            out.force[b] -= dir * s;
        }
        out.spread_area = crate::metrics::area::spread_area::<R>(position, &model.perimeter);
        // The brake acts on each lane's own M_N: the law at f64, lane by lane.
        for k in 0..R::LANES {
            out.brake[k] = None;
            if let Some((m, n)) = state.payout_nodes(model, k) {
                let fraction = out.spread_area.lane(k) / model.design_area;
                let fb =
                    lanes.brake[k].force_on(position[m].lane(k) - position[n].lane(k), velocity[m].lane(k), fraction);
                if fb != DVec3::ZERO {
                    let mut f = out.force[m];
                    f.set_lane(k, f.lane(k) + fb);
                    out.force[m] = f;
                    out.brake[k] = Some((m, fb));
                }
            }
        }
        if environment.is_inert() {
            out.environment_force.clear();
        } else {
            out.environment_force.clear();
            out.environment_force.resize(model.node_count, R::V3::ZERO);
            environment.add_forces(model, lanes, time, position, velocity, &mut out.environment_force);
            for (f, fe) in out.force.iter_mut().zip(&out.environment_force) {
                *f += *fe;
            }
        }
        if let Some(t) = &model.target {
            // The target's contact, lane by lane with the one law at f64 (a flight
            // with a target flies alone: crate::batch).
            let w = self.contact_weight;
            for k in 0..R::LANES {
                let tf = &mut out.target[k];
                (tf.environment, tf.weight) = (t.weight, w);
                if w == 0.0 {
                    continue; // between two evaluations (interval m > 1)
                }
                let pose = contact::TargetPose {
                    shape: &t.shape,
                    mass: &t.mass,
                    fixed: t.fixed,
                    body: &state.target[k].trial,
                    travel: state.target[k].travel,
                };
                pose.contacts(
                    &t.law,
                    &t.segments,
                    &t.segment_nodes,
                    &t.lone,
                    |i| position[i].lane(k),
                    |i| velocity[i].lane(k),
                    |i| state.inverse_mass[i].lane(k),
                    &mut tf.contact,
                );
                let force = &mut out.force;
                contact::add_to_nodes(&tf.contact, |i, f| {
                    let mut x = force[i];
                    x.set_lane(k, x.lane(k) + f * w);
                    force[i] = x;
                });
            }
        }
    }
}
