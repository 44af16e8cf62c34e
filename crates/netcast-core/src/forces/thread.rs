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

use crate::lane::{Mask, Real, Vec3};

/// One segment's tension, evaluated at a state (per lane).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentTension<R: Real = f64> {
    /// Unit vector from the first node to the second (zero for a slack segment).
    pub direction: R::V3,
    /// Tension T >= 0, N.
    pub tension: R,
    /// Length l, m.
    pub length: R,
    /// Damping part of the tension T_d = T - k (l - l0), N.
    pub damping_tension: R,
}

/// Tension of one tension-only spring-damper from `a` to `b`: the force on `a` is
/// `tension * direction`, on `b` its opposite. Generic over the lane type: slack
/// lanes (`l <= l0`) give zero through a mask, so every lane runs the same code.
///
/// ```
/// use glam::DVec3;
/// use netcast_core::forces::thread::segment_tension;
/// // 1 m rest length, stretched to 1.01 m, at rest: T = k * 0.01.
/// let s = segment_tension::<f64>(DVec3::ZERO, DVec3::X * 1.01, DVec3::ZERO, DVec3::ZERO, 1.0, 1000.0, 0.0);
/// assert!((s.tension - 10.0).abs() < 1e-9);
/// assert_eq!(s.direction, DVec3::X); // pulls the first node toward the second
/// // Compressed: no force.
/// let s = segment_tension::<f64>(DVec3::ZERO, DVec3::X * 0.9, DVec3::ZERO, DVec3::ZERO, 1.0, 1000.0, 0.0);
/// assert_eq!(s.tension, 0.0);
/// ```
#[inline(always)]
pub fn segment_tension<R: Real>(
    ra: R::V3,
    rb: R::V3,
    va: R::V3,
    vb: R::V3,
    l0: f64,
    k: f64,
    c: f64,
) -> SegmentTension<R> {
    let d = rb - ra;
    let l2 = d.length_squared();
    let l = l2.sqrt();
    let taut = l2.gt(R::splat(l0 * l0));
    if !taut.any() {
        return SegmentTension {
            direction: R::V3::ZERO,
            tension: R::splat(0.0),
            length: l,
            damping_tension: R::splat(0.0),
        };
    }
    // Slack lanes divide by a length that may be zero: their values are replaced below.
    let e = d / l;
    let elastic = R::splat(k) * (l - R::splat(l0));
    let ldot = (vb - va).dot(e);
    let tension = (elastic + R::splat(c) * ldot).max(R::splat(0.0));
    let zero = R::splat(0.0);
    SegmentTension {
        direction: R::V3::select(taut, e, R::V3::ZERO),
        tension: R::select(taut, tension, zero),
        length: l,
        damping_tension: R::select(taut, tension - elastic, zero),
    }
}

/// Elastic energy of a segment of length `l`, J.
#[inline]
pub fn elastic_energy<R: Real>(l: R, l0: f64, k: f64) -> R {
    let s = l - R::splat(l0);
    R::select(l.gt(R::splat(l0)), R::splat(0.5 * k) * s * s, R::splat(0.0))
}
