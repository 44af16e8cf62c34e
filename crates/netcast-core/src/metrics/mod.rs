//! Metrics: what a run reports (paper section 3.2), each a named function or a
//! small tracker fed once a step.

pub mod area;
pub mod capture;
pub mod energy;
pub mod working;

use crate::lane::{Real, Vec3};
use crate::model::{LaneParams, Model};
use glam::DVec3;

/// Centre of mass of the net (mesh nodes, centre node and pilot masses; not the
/// tether) and its velocity: positions in m, velocity in m/s. `V` is a lane vector
/// in the generic step, `DVec3` in reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CentreOfMass<V = DVec3> {
    /// Position, m.
    pub position: V,
    /// Velocity, m/s.
    pub velocity: V,
}

impl<V> CentreOfMass<V> {
    /// Lane `k` of a lane centre of mass.
    pub fn lane<R: Real<V3 = V>>(&self, k: usize) -> CentreOfMass
    where
        V: Vec3<R>,
    {
        CentreOfMass { position: self.position.lane(k), velocity: self.velocity.lane(k) }
    }
}

/// Mass-weighted mean position and velocity of the net nodes and pilot masses,
/// with the lanes' masses.
pub fn centre_of_mass<R: Real>(
    model: &Model,
    lanes: &LaneParams<R>,
    position: &[R::V3],
    velocity: &[R::V3],
) -> CentreOfMass<R::V3> {
    let n = model.net_node_count;
    let (m, p, v) = crate::parallel::reduce_node_blocks(
        model,
        |r| {
            let r = r.start.min(n)..r.end.min(n);
            let (mut m, mut p, mut v) = (R::splat(0.0), R::V3::ZERO, R::V3::ZERO);
            for ((i, x), u) in r.clone().zip(&position[r.clone()]).zip(&velocity[r]) {
                let mi = lanes.mass(model, i);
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
