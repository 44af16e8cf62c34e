//! Forces: one module per law, and the one evaluation path every integrator calls.
//!
//! [`ForceModel::evaluate`] computes, for a trial state (positions, velocities) with the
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
    /// The threads' damping part of the force on each node, N (for the energy budget).
    pub damping_force: Vec<DVec3>,
    /// Largest thread tension in each class ([`crate::ThreadClass`] order), N.
    pub max_tension: [f64; 5],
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
            damping_force: vec![DVec3::ZERO; model.node_count],
            max_tension: [0.0; 5],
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

/// Runs `f(first_index, chunk)` over fixed chunks of `out`, in parallel when the
/// slice is long, and combines the chunks' results with `join`. The chunks do not
/// depend on the thread count, and `join` must be exact in any order (a maximum).
fn chunked<T: Send, R>(
    out: &mut [T],
    identity: R,
    f: impl Fn(usize, &mut [T]) -> R + Sync + Send,
    join: impl Fn(R, R) -> R + Sync + Send,
) -> R
where
    R: Copy + Send + Sync,
{
    if out.len() >= PARALLEL_MIN {
        out.par_chunks_mut(CHUNK).enumerate().map(|(c, chunk)| f(c * CHUNK, chunk)).reduce(|| identity, &join)
    } else {
        f(0, out)
    }
}

/// Per-belt lengths.
#[inline]
pub fn belt_lengths(model: &Model, k: usize) -> BeltLengths {
    BeltLengths { force: model.belt_params.force, l1: model.belts.l1[k], l2: model.belts.l2[k], l3: model.belts.l3[k] }
}

/// The model with its control and environment laws: everything a force
/// evaluation needs besides the state.
pub struct ForceModel<'a> {
    /// The net.
    pub model: &'a Model,
    /// The tether brake.
    pub brake: &'a BrakeLaw,
    /// The surroundings.
    pub environment: &'a dyn Environment,
}

impl ForceModel<'_> {
    /// Evaluates all forces at time `time` (s) and trial positions and velocities,
    /// with the committed history of `state` (belt maxima, payout), into `out`.
    /// This is the one force path: every integrator and the run loop call it.
    pub fn evaluate(&self, state: &State, time: f64, position: &[DVec3], velocity: &[DVec3], out: &mut Evaluation) {
        let (model, brake, environment) = (self.model, self.brake, self.environment);

        let links = &model.links;
        out.max_tension = chunked(
            &mut out.links,
            [0.0f64; 5],
            |first, chunk| {
                let mut max = [0.0f64; 5];
                for (k, o) in chunk.iter_mut().enumerate() {
                    let l = first + k;
                    let (a, b) = (links.a[l] as usize, links.b[l] as usize);
                    *o = segment_tension(
                        position[a],
                        position[b],
                        velocity[a],
                        velocity[b],
                        links.rest_length[l],
                        links.stiffness[l],
                        links.damping[l],
                    );
                    let c = links.class[l] as usize;
                    max[c] = max[c].max(o.tension);
                }
                max
            },
            |a, b| std::array::from_fn(|c| a[c].max(b[c])),
        );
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
        let gather = |first: usize, force: &mut [DVec3], damping: &mut [DVec3]| {
            for (k, (fo, fd)) in force.iter_mut().zip(damping.iter_mut()).enumerate() {
                let i = first + k;
                let (mut f, mut d) = (DVec3::ZERO, DVec3::ZERO);
                let (s, e) = (model.incidence_offsets[i] as usize, model.incidence_offsets[i + 1] as usize);
                for &entry in &model.incidence[s..e] {
                    let link = &link_eval[(entry & !SECOND_END) as usize];
                    let (fl, dl) = (link.direction * link.tension, link.direction * link.damping_tension);
                    if entry & SECOND_END == 0 {
                        f += fl;
                        d += dl;
                    } else {
                        f -= fl;
                        d -= dl;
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
                *fo = f;
                *fd = d;
            }
        };
        if out.force.len() >= PARALLEL_MIN {
            out.force
                .par_chunks_mut(CHUNK)
                .zip(out.damping_force.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, (f, d))| gather(c * CHUNK, f, d));
        } else {
            gather(0, &mut out.force, &mut out.damping_force);
        }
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
}
