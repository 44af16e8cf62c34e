//! Fixed-force tear belts (paper section 2.3, eqs. 8-10).
//!
//! A belt runs in parallel with a diagonal segment between nodes `a` and `b`. Its
//! elongation is `e = |r_b - r_a| - d_folded` (m), the distance of its ends minus
//! their folded distance; it pulls only along itself, with force `S >= 0` (N) on `a`
//! toward `b` (eq. 9 with the direction taken along the belt). Its history is the
//! largest elongation reached so far, `e_max` (m). With tearing force `f` (N),
//! elastic stiffness `k_b = f / l1` (N/m) and lengths `0 < l1 < l2 <= l3` (m):
//!
//! The loading envelope is
//! ```text
//! S_env(e) = f e / l1                   0 <= e < l1
//!          = f                          l1 <= e <= l2
//!          = f (l3 - e) / (l3 - l2)     l2 < e < l3
//!          = 0                          e >= l3 (broken for good)
//! ```
//!
//! **Elastic-plastic law** (default, [`BeltLaw::ElasticPlastic`]): on the envelope
//! while `e >= e_max` (stitches tear); below it, it unloads elastically along slope
//! `k_b` and then goes slack: `S = max(0, S_env(e_max) - k_b (e_max - e))`. Its stored
//! elastic energy is `S^2 / (2 k_b)` and the energy absorbed by tearing is the work
//! along the envelope up to `e_max` less that recoverable energy; on the plateau this
//! is exactly `f (e_max - l1)`, f times the torn length ([`absorbed_energy`]).
//!
//! **Paper law** ([`BeltLaw::Paper`], eq. 10 with its typo corrected so that the third
//! branch falls from f at l2 to 0 at l3): reversible `f e / l1` while the belt has
//! never passed `l1`; once torn, `S = S_env(e)` for `e >= l1` only while the belt
//! lengthens (`edot > 0`) and 0 otherwise. A torn belt never heals: its elastic
//! branch is gone, so the `f l1 / 2` stored at the first tear is lost as well.
//! Both laws break for good once `e_max >= l3`.

use crate::lane::Real;
pub use crate::scenario::BeltLaw;

/// The lengths and force of one belt (per lane).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeltLengths<R: Real = f64> {
    /// Tearing force f, N.
    pub force: R,
    /// End of the elastic branch, m.
    pub l1: R,
    /// Start of softening, m.
    pub l2: R,
    /// Breaking elongation, m.
    pub l3: R,
}

impl<R: Real> BeltLengths<R> {
    /// Elastic stiffness k_b = f / l1, N/m.
    #[inline]
    pub fn stiffness(&self) -> R {
        self.force / self.l1
    }

    /// The loading envelope S_env(e), N.
    #[inline]
    pub fn envelope(&self, e: R) -> R {
        let zero = R::splat(0.0);
        let soft = self.force * (self.l3 - e) / (self.l3 - self.l2);
        let s = R::select(e.lt(self.l3), soft, zero);
        let s = R::select(e.le(self.l2), self.force, s);
        let s = R::select(e.lt(self.l1), self.force * e / self.l1, s);
        R::select(e.le(zero), zero, s)
    }
}

impl BeltLengths<f64> {
    /// Work along the envelope from 0 to `e`, J.
    pub fn envelope_work(&self, e: f64) -> f64 {
        let f = self.force;
        let e = e.clamp(0.0, self.l3);
        let elastic = 0.5 * f * e.min(self.l1).powi(2) / self.l1;
        let plateau = f * (e.min(self.l2) - self.l1).max(0.0);
        let soft = if e > self.l2 {
            let s = self.l3 - self.l2;
            f * ((e - self.l2) - 0.5 * (e - self.l2).powi(2) / s)
        } else {
            0.0
        };
        elastic + plateau + soft
    }
}

/// Force of a belt, N, at elongation `e` (m) and rate `edot` (m/s), with history
/// `e_max` (m). Pure: the caller commits `e_max = max(e_max, e)` after a step.
/// Generic over the lane type; the law's branches are masks.
///
/// ```
/// use netcast_core::forces::tear_belt::{belt_force, BeltLaw, BeltLengths};
/// let b = BeltLengths { force: 10.0, l1: 0.1, l2: 0.9, l3: 1.0 };
/// let law = BeltLaw::ElasticPlastic;
/// assert_eq!(belt_force(law, &b, 0.05, 1.0, 0.0), 5.0);     // elastic
/// assert_eq!(belt_force(law, &b, 0.5, 1.0, 0.5), 10.0);     // tearing at f
/// assert!((belt_force(law, &b, 0.45, -1.0, 0.5) - 5.0).abs() < 1e-12); // unloading elastically
/// assert_eq!(belt_force(law, &b, 0.3, 1.0, 0.5), 0.0);      // slack below the torn length
/// assert_eq!(belt_force(law, &b, 0.5, 1.0, 1.0), 0.0);      // broken for good
/// ```
#[inline]
pub fn belt_force<R: Real>(law: BeltLaw, b: &BeltLengths<R>, e: R, edot: R, e_max: R) -> R {
    let zero = R::splat(0.0);
    let broken = e_max.ge(b.l3) | e.ge(b.l3);
    let s = match law {
        BeltLaw::ElasticPlastic => {
            let unloading = (b.envelope(e_max) - b.stiffness() * (e_max - e)).max(zero);
            R::select(e.ge(e_max), b.envelope(e), unloading)
        }
        BeltLaw::Paper => {
            let torn = e_max.max(e).ge(b.l1);
            let on_envelope = !torn | (edot.gt(zero) & e.ge(b.l1));
            R::select(on_envelope, b.envelope(e), zero)
        }
    };
    R::select(broken, zero, s)
}

/// Elastic (recoverable) energy stored in a belt, J.
#[inline]
pub fn belt_elastic_energy<R: Real>(law: BeltLaw, b: &BeltLengths<R>, e: R, e_max: R) -> R {
    let zero = R::splat(0.0);
    match law {
        BeltLaw::ElasticPlastic => {
            let s = belt_force(law, b, e, zero, e_max);
            R::splat(0.5) * s * s / b.stiffness()
        }
        BeltLaw::Paper => {
            let gone = e_max.max(e).ge(b.l1) | e.le(zero);
            R::select(gone, zero, R::splat(0.5) * b.stiffness() * e * e)
        }
    }
}

/// Energy absorbed for good by an elastic-plastic belt whose largest elongation is
/// `e_max`, J: the envelope work less the recoverable elastic energy. On the plateau
/// (`l1 <= e_max <= l2`) it is `f (e_max - l1)`; past `l3` it is the whole envelope.
pub fn absorbed_energy(b: &BeltLengths, e_max: f64) -> f64 {
    if e_max >= b.l3 {
        return b.envelope_work(b.l3);
    }
    let s = b.envelope(e_max);
    b.envelope_work(e_max) - 0.5 * s * s / b.stiffness()
}

/// State of a belt, for counts in reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BeltStatus {
    /// Never passed l1.
    Intact,
    /// Torn past l1, not broken.
    Torn,
    /// Broken past l3.
    Broken,
}

/// Status of a belt from its history.
pub fn belt_status(b: &BeltLengths, e_max: f64) -> BeltStatus {
    if e_max >= b.l3 {
        BeltStatus::Broken
    } else if e_max > b.l1 {
        BeltStatus::Torn
    } else {
        BeltStatus::Intact
    }
}
