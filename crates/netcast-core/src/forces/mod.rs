//! Forces: one module per law, and the one evaluation path every integrator calls.
//!
//! [`evaluate`] computes, for a trial state (positions, velocities) with the
//! committed history (belts, payout), the force on every node:
//! `F_i = sum(threads) + sum(belts) + brake + environment` (N). It runs in two
//! passes that are each independent per element: first every link and belt (its
//! tension), then every node (the sum of its incident elements, in the model's fixed
//! incidence order). The partition of work among threads never changes the order
//! of any sum, so results are bit-identical on any thread count.

pub mod brake;
pub mod environment;
pub mod tear_belt;
pub mod thread;

use crate::model::{Model, SECOND_END};
use crate::state::State;
use brake::BrakeLaw;
use environment::Environment;
use glam::DVec3;
use rayon::prelude::*;
use tear_belt::{belt_force, BeltLengths};
use thread::{segment_tension, SegmentTension};

/// Element count from which a pass runs in parallel (below it, rayon's overhead
/// exceeds the work). The results are identical either way.
pub const PARALLEL_MIN: usize = 8192;
/// Smallest chunk a rayon task takes.
const CHUNK: usize = 2048;

/// Everything one force evaluation produces; reused from step to step.
#[derive(Clone, Debug, Default)]
pub struct Evaluation {
    /// Total force on each node, N.
    pub force: Vec<DVec3>,
    /// Each link's tension and geometry.
    pub links: Vec<SegmentTension>,
    /// Each belt's force magnitude S, N.
    pub belt_force: Vec<f64>,
    /// Each belt's elongation e, m.
    pub belt_elongation: Vec<f64>,
    /// Each belt's force vector on its first node, N.
    pub belt_vector: Vec<DVec3>,
    /// The brake: the node it acts on and its force, N.
    pub brake: Option<(usize, DVec3)>,
    /// Environment force on each node, N (empty when the environment is inert).
    pub environment_force: Vec<DVec3>,
    /// Spread area at these positions, m^2.
    pub spread_area: f64,
}

impl Evaluation {
    /// Buffers sized for a model.
    pub fn new(model: &Model) -> Evaluation {
        Evaluation {
            force: vec![DVec3::ZERO; model.node_count],
            links: vec![SegmentTension::default(); model.links.len()],
            belt_force: vec![0.0; model.belts.len()],
            belt_elongation: vec![0.0; model.belts.len()],
            belt_vector: vec![DVec3::ZERO; model.belts.len()],
            brake: None,
            environment_force: Vec::new(),
            spread_area: 0.0,
        }
    }
}

/// Fills `out[i] = f(i)` for every i, in parallel when the slice is long.
fn fill<T: Send>(out: &mut [T], f: impl Fn(usize) -> T + Sync + Send) {
    if out.len() >= PARALLEL_MIN {
        out.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(i, o)| *o = f(i));
    } else {
        for (i, o) in out.iter_mut().enumerate() {
            *o = f(i);
        }
    }
}

/// Per-belt lengths.
#[inline]
pub fn belt_lengths(model: &Model, k: usize) -> BeltLengths {
    BeltLengths { force: model.belt_params.force, l1: model.belts.l1[k], l2: model.belts.l2[k], l3: model.belts.l3[k] }
}

/// Evaluates all forces at time `time` (s) and trial positions and velocities, with the committed
/// history of `state` (belt maxima, payout), into `out`.
pub fn evaluate(
    model: &Model,
    brake: &BrakeLaw,
    environment: &dyn Environment,
    state: &State,
    time: f64,
    position: &[DVec3],
    velocity: &[DVec3],
    out: &mut Evaluation,
) {
    let links = &model.links;
    fill(&mut out.links, |l| {
        let (a, b) = (links.a[l] as usize, links.b[l] as usize);
        segment_tension(
            position[a],
            position[b],
            velocity[a],
            velocity[b],
            links.rest_length[l],
            links.stiffness[l],
            links.damping[l],
        )
    });
    let belts = &model.belts;
    let law = model.belt_params.law;
    for k in 0..belts.len() {
        let (a, b) = (belts.a[k] as usize, belts.b[k] as usize);
        let d = position[b] - position[a];
        let dist = d.length();
        let e = dist - belts.folded_length[k];
        let dir = if dist > 0.0 { d / dist } else { DVec3::ZERO };
        let edot = (velocity[b] - velocity[a]).dot(dir);
        let s = belt_force(law, &belt_lengths(model, k), e, edot, state.belt_max_elongation[k]);
        out.belt_force[k] = s;
        out.belt_elongation[k] = e;
        out.belt_vector[k] = dir * s;
    }
    let link_eval = &out.links;
    let belt_vec = &out.belt_vector;
    fill(&mut out.force, |i| {
        let mut f = DVec3::ZERO;
        let (s, e) = (model.incidence_offsets[i] as usize, model.incidence_offsets[i + 1] as usize);
        for &entry in &model.incidence[s..e] {
            let l = (entry & !SECOND_END) as usize;
            let fl = link_eval[l].direction * link_eval[l].tension;
            if entry & SECOND_END == 0 {
                f += fl;
            } else {
                f -= fl;
            }
        }
        let (s, e) = (model.belt_incidence_offsets[i] as usize, model.belt_incidence_offsets[i + 1] as usize);
        for &entry in &model.belt_incidence[s..e] {
            let k = (entry & !SECOND_END) as usize;
            if entry & SECOND_END == 0 {
                f += belt_vec[k];
            } else {
                f -= belt_vec[k];
            }
        }
        f
    });
    out.spread_area = crate::metrics::area::spread_area(position, &model.perimeter);
    out.brake = None;
    if let Some((m, n)) = state.payout_nodes(model) {
        let fb = brake.force_on(position[m] - position[n], velocity[m], out.spread_area / model.design_area);
        if fb != DVec3::ZERO {
            out.force[m] += fb;
            out.brake = Some((m, fb));
        }
    }
    if environment.is_inert() {
        out.environment_force.clear();
    } else {
        out.environment_force.clear();
        out.environment_force.resize(model.node_count, DVec3::ZERO);
        environment.add_forces(model, time, position, velocity, &mut out.environment_force);
        for (f, fe) in out.force.iter_mut().zip(&out.environment_force) {
            *f += *fe;
        }
    }
}
