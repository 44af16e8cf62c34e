//! The state of a run, as structure-of-arrays: everything that changes in time.
//!
//! The [`crate::Model`] is fixed; a [`State`] holds positions, velocities, which
//! nodes are free (payout pins the stored tether nodes), the belts' history and
//! the payout counter. Integrators advance a state; they do not own it.

use crate::lane::{Real, Vec3};
use crate::model::{LaneParams, Model};
use crate::rigid::RigidBody;

/// Payout of the connecting tether.
///
/// With `released = r`, `M_N = t_r` is the last node outside the mechanism and
/// `N = t_(r+1)` the node inside it, fixed at the launcher. `r = 0` means `M_N` is the
/// net centre C itself.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Payout {
    /// Number of tether nodes released so far, r.
    pub released: usize,
}

/// Everything that changes during a run, per lane (one flight per lane).
#[derive(Clone, Debug)]
pub struct State<R: Real = f64> {
    /// Simulated time, s (the same for every lane).
    pub time: f64,
    /// Node positions, m.
    pub position: Vec<R::V3>,
    /// Node velocities, m/s.
    pub velocity: Vec<R::V3>,
    /// Inverse mass of each node, 1/kg; 0 for a node fixed at the launcher.
    pub inverse_mass: Vec<R>,
    /// Largest elongation each belt has reached, m (its history).
    pub belt_max_elongation: Vec<R>,
    /// Tether payout of each lane.
    pub payout: Vec<Payout>,
    /// The target of each lane (empty without a target).
    pub target: Vec<TargetState>,
    /// The closing of each lane (empty without a closing mechanism).
    pub closing: Vec<ClosingState>,
}

/// The target's state in one lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetState {
    /// The committed body.
    pub body: RigidBody,
    /// The body as the forces see it: the committed pose, with the velocities the
    /// step predicts (velocity Verlet's `v~`) while a step evaluates its forces.
    pub trial: RigidBody,
    /// Work on the body over the last step by the contact's damping, its friction
    /// and the environment, J (exact shares of its kicks, [`RigidBody::kick`]).
    pub work: [f64; 3],
    /// A bound on the path any node has drifted relative to the body's centre since
    /// the start, m: the sum over the steps of the step's bound (the nodes' largest
    /// speed and the body's, with the drift's rounding). The contact's broad phase
    /// ([`crate::forces::contact::TargetPose::contacts`]) skips its check of every
    /// node while the travel since that check leaves its list valid. Whatever
    /// moves the nodes otherwise than by the integrator's drift adds its move, or
    /// sets this infinite (then every pass checks every node).
    pub travel: f64,
}

/// The closing mechanism's state in one lane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ClosingState {
    /// When the closing started, s.
    pub started: Option<f64>,
    /// The perimeter's natural length now, as a fraction of its own.
    pub fraction: f64,
}

impl<R: Real> State<R> {
    /// The initial (folded) state of a model with the lanes' parameters: every
    /// stored tether node is fixed, and a pilot mass with a firing delay is held at
    /// rest.
    pub fn initial(model: &Model, lanes: &LaneParams<R>) -> State<R> {
        let one = R::splat(1.0);
        let mut inverse_mass: Vec<R> = (0..model.node_count).map(|i| one / lanes.mass(model, i)).collect();
        if let Some(t) = &model.tether {
            for &n in &t.nodes[1..] {
                inverse_mass[n as usize] = R::splat(0.0);
            }
        }
        let mut velocity = vec![R::V3::ZERO; model.node_count];
        for &(i, v) in &lanes.launch_velocity {
            velocity[i as usize] = v;
        }
        for (p, &node) in model.pilots.iter().enumerate() {
            for k in 0..R::LANES {
                if lanes.pilot_delay[k][p] > 0.0 {
                    velocity[node].set_lane(k, glam::DVec3::ZERO);
                    inverse_mass[node].set_lane(k, 0.0);
                }
            }
        }
        State {
            time: 0.0,
            position: model.initial_position.iter().map(|&p| R::V3::splat(p)).collect(),
            velocity,
            inverse_mass,
            belt_max_elongation: vec![R::splat(0.0); model.belts.len()],
            payout: vec![Payout::default(); R::LANES],
            target: model.target.as_ref().map_or_else(Vec::new, |t| {
                vec![TargetState { body: t.initial, trial: t.initial, work: [0.0; 3], travel: 0.0 }; R::LANES]
            }),
            closing: model
                .closing
                .as_ref()
                .map_or_else(Vec::new, |_| vec![ClosingState { started: None, fraction: 1.0 }; R::LANES]),
        }
    }

    /// The nodes `M_N` (last paid-out node) and `N` (fixed, inside the mechanism) of
    /// lane `k`, if the model has a tether. `N` is the launcher end once the tether
    /// is fully out.
    pub fn payout_nodes(&self, model: &Model, k: usize) -> Option<(usize, usize)> {
        let t = model.tether.as_ref()?;
        let r = self.payout[k].released;
        Some((t.nodes[r] as usize, t.nodes[r + 1] as usize))
    }

    /// Released tether length r * l0 of lane `k`, m.
    pub fn released_length(&self, model: &Model, k: usize) -> f64 {
        model.tether.as_ref().map_or(0.0, |t| self.payout[k].released as f64 * t.segment_length)
    }
}
