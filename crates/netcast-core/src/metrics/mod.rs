//! Metrics: what a run reports (paper section 3.2), each a named function or a
//! small tracker fed once a step.

pub mod area;
pub mod energy;
pub mod working;

use crate::model::Model;
use glam::DVec3;

/// Centre of mass of the net (mesh nodes, centre node and pilot masses; not the
/// tether) and its velocity: positions in m, velocity in m/s.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CentreOfMass {
    /// Position, m.
    pub position: DVec3,
    /// Velocity, m/s.
    pub velocity: DVec3,
}

/// Mass-weighted mean position and velocity of the net nodes and pilot masses.
pub fn centre_of_mass(model: &Model, position: &[DVec3], velocity: &[DVec3]) -> CentreOfMass {
    let n = model.net_node_count;
    let (m, p, v) = crate::parallel::reduce_node_blocks(
        model,
        |r| {
            let r = r.start.min(n)..r.end.min(n);
            let (mut m, mut p, mut v) = (0.0, DVec3::ZERO, DVec3::ZERO);
            for ((&mi, x), u) in model.mass[r.clone()].iter().zip(&position[r.clone()]).zip(&velocity[r]) {
                m += mi;
                p += *x * mi;
                v += *u * mi;
            }
            (m, p, v)
        },
        |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2),
    );
    CentreOfMass { position: p / m, velocity: v / m }
}
