//! Tension-only spring-damper threads (paper eqs. 1-5).
//!
//! For a segment from node `a` to node `b` with length `l = |r_b - r_a|`, unit
//! vector `e = (r_b - r_a) / l` and extension rate `ldot = (v_b - v_a) . e`:
//!
//! ```text
//! T = max(0, k (l - l0) + c ldot)   if l > l0      (N)
//! T = 0                             otherwise
//! ```
//!
//! with `k = E A / l0` (N/m) and `c = 2 zeta A sqrt(rho E)` (N s/m). The force on
//! `a` is `+T e`, on `b` it is `-T e`. T is clamped at zero: a thread never pushes,
//! even when it shortens fast while taut. A zero-length segment is slack (no force,
//! no NaN).
//!
//! Energy: the elastic part `k (l - l0)` derives from `U = k (l - l0)^2 / 2` (J) for
//! `l > l0`. The rest, `T_d = T - k (l - l0)`, is the damping part; its power
//! `T_d ldot` is never negative, so damping only dissipates.

use glam::DVec3;

/// One segment's tension, evaluated at a state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SegmentTension {
    /// Unit vector from the first node to the second (zero for a slack segment).
    pub direction: DVec3,
    /// Tension T >= 0, N.
    pub tension: f64,
    /// Length l, m.
    pub length: f64,
    /// Damping part of the tension T_d = T - k (l - l0), N.
    pub damping_tension: f64,
}

/// Tension of one tension-only spring-damper from `a` to `b`: the force on `a` is
/// `tension * direction`, on `b` its opposite.
///
/// ```
/// use glam::DVec3;
/// use netcast_core::forces::thread::segment_tension;
/// // 1 m rest length, stretched to 1.01 m, at rest: T = k * 0.01.
/// let s = segment_tension(DVec3::ZERO, DVec3::X * 1.01, DVec3::ZERO, DVec3::ZERO, 1.0, 1000.0, 0.0);
/// assert!((s.tension - 10.0).abs() < 1e-9);
/// assert_eq!(s.direction, DVec3::X); // pulls the first node toward the second
/// // Compressed: no force.
/// let s = segment_tension(DVec3::ZERO, DVec3::X * 0.9, DVec3::ZERO, DVec3::ZERO, 1.0, 1000.0, 0.0);
/// assert_eq!(s.tension, 0.0);
/// ```
#[inline]
pub fn segment_tension(ra: DVec3, rb: DVec3, va: DVec3, vb: DVec3, l0: f64, k: f64, c: f64) -> SegmentTension {
    let d = rb - ra;
    let l2 = d.length_squared();
    if l2 <= l0 * l0 {
        return SegmentTension { direction: DVec3::ZERO, tension: 0.0, length: l2.sqrt(), damping_tension: 0.0 };
    }
    let l = l2.sqrt();
    let e = d / l;
    let elastic = k * (l - l0);
    let ldot = (vb - va).dot(e);
    let tension = (elastic + c * ldot).max(0.0);
    SegmentTension { direction: e, tension, length: l, damping_tension: tension - elastic }
}

/// Elastic energy of a segment of length `l`, J.
#[inline]
pub fn elastic_energy(l: f64, l0: f64, k: f64) -> f64 {
    if l > l0 {
        0.5 * k * (l - l0) * (l - l0)
    } else {
        0.0
    }
}
