//! The state of a run, as structure-of-arrays: everything that changes in time.
//!
//! The [`crate::Model`] is fixed; a [`State`] holds positions, velocities, which
//! nodes are free (payout pins the stored tether nodes), the belts' history and
//! the payout counter. Integrators advance a state; they do not own it.

use crate::model::Model;
use glam::DVec3;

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

/// Everything that changes during a run.
#[derive(Clone, Debug)]
pub struct State {
    /// Simulated time, s.
    pub time: f64,
    /// Node positions, m.
    pub position: Vec<DVec3>,
    /// Node velocities, m/s.
    pub velocity: Vec<DVec3>,
    /// Inverse mass of each node, 1/kg; 0 for a node fixed at the launcher.
    pub inverse_mass: Vec<f64>,
    /// Largest elongation each belt has reached, m (its history).
    pub belt_max_elongation: Vec<f64>,
    /// Tether payout.
    pub payout: Payout,
}

impl State {
    /// The initial (folded) state of a model: every stored tether node is fixed, and
    /// a pilot mass with a firing delay is held at rest.
    pub fn initial(model: &Model) -> State {
        let mut inverse_mass: Vec<f64> = model.mass.iter().map(|m| 1.0 / m).collect();
        if let Some(t) = &model.tether {
            for &n in &t.nodes[1..] {
                inverse_mass[n as usize] = 0.0;
            }
        }
        let mut velocity = vec![DVec3::ZERO; model.node_count];
        for &(i, v) in &model.launch_velocity {
            velocity[i as usize] = v;
        }
        for (k, &p) in model.pilots.iter().enumerate() {
            if model.pilot_delay[k] > 0.0 {
                velocity[p] = DVec3::ZERO;
                inverse_mass[p] = 0.0;
            }
        }
        State {
            time: 0.0,
            position: model.initial_position.clone(),
            velocity,
            inverse_mass,
            belt_max_elongation: vec![0.0; model.belts.len()],
            payout: Payout::default(),
        }
    }

    /// The node `M_N` (last paid-out node) and `N` (fixed, inside the mechanism), if
    /// the model has a tether. `N` is the launcher end once the tether is fully out.
    pub fn payout_nodes(&self, model: &Model) -> Option<(usize, usize)> {
        let t = model.tether.as_ref()?;
        let r = self.payout.released;
        Some((t.nodes[r] as usize, t.nodes[r + 1] as usize))
    }

    /// Released tether length r * l0, m.
    pub fn released_length(&self, model: &Model) -> f64 {
        model.tether.as_ref().map_or(0.0, |t| self.payout.released as f64 * t.segment_length)
    }
}
