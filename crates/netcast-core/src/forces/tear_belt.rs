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
//!
//! **Fitted law** ([`BeltLaw::Fitted`], the paper's reading of section 2.3: "least
//! square fitting is adopted" so that the branches on the extension rate go away;
//! its Fig. 9 is not in the text). With `x = e / l3`, a polynomial
//! `S(e) = f p(x)`, `p(x) = sum_{j=1..8} c_j B_{j,8}(x)` in the Bernstein basis of
//! degree 8 with `c_j >= 0` (so `p >= 0`: tension only, and `p(0) = 0`), fitted by
//! least squares to the envelope `S_env / f` on 2,001 even points of [0, 1]
//! ([`fit_envelope`]; the nonnegative fit by active set: the most negative
//! coefficient is dropped and the rest refitted, until none is negative). It has no
//! history: it stores `U(e) = f l3 P(x)`, `P' = p`, and gives it all back, so it
//! absorbs nothing while intact; at `l3` it breaks, and the `U(l3)` it held is lost
//! (booked as tearing). For the default fractions (0.1, 0.9) the fit's RMS residual
//! is 0.037 f ([`BeltFit::rms_residual`]).
//!
//! All three laws break for good once `e_max >= l3`.

use crate::lane::Real;
pub use crate::scenario::BeltLaw;

/// Terms of the fitted law's polynomial (its degree).
pub const FIT_TERMS: usize = 8;

/// The fitted law's polynomial for one pair of length fractions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeltFit {
    /// Power-basis coefficients: `p(x) = sum_k power[k] x^(k+1)`, x = e / l3.
    pub power: [f64; FIT_TERMS],
    /// The Bernstein coefficients `c_1..c_8` (all >= 0), for the record.
    pub bernstein: [f64; FIT_TERMS],
    /// RMS of `p - S_env / f` over [0, 1] (a fraction of f).
    pub rms_residual: f64,
    /// Largest `|p - S_env / f|` over [0, 1] (a fraction of f).
    pub max_residual: f64,
}

/// The least-squares fit of the fitted law to the envelope with `l1 = l1_fraction
/// l3` and `l2 = l2_fraction l3` (0 < l1_fraction < l2_fraction <= 1); see the
/// module documentation. Deterministic: the same fractions give the same bits.
///
/// ```
/// use netcast_core::forces::tear_belt::fit_envelope;
/// let fit = fit_envelope(0.1, 0.9);
/// assert!(fit.rms_residual < 0.05 && fit.bernstein.iter().all(|&c| c >= 0.0));
/// ```
pub fn fit_envelope(l1_fraction: f64, l2_fraction: f64) -> BeltFit {
    const POINTS: usize = 2001;
    let unit = BeltLengths::<f64> { force: 1.0, l1: l1_fraction, l2: l2_fraction, l3: 1.0, fit: [0.0; FIT_TERMS] };
    let xs: Vec<f64> = (0..POINTS).map(|i| i as f64 / (POINTS - 1) as f64).collect();
    let target: Vec<f64> = xs.iter().map(|&x| unit.envelope(x)).collect();
    // binomial(8, j) x^j (1 - x)^(8 - j), j = 1..=8.
    let basis = |x: f64| -> [f64; FIT_TERMS] {
        std::array::from_fn(|i| {
            let j = i as i32 + 1;
            binomial(FIT_TERMS, i + 1) * x.powi(j) * (1.0 - x).powi(FIT_TERMS as i32 - j)
        })
    };
    let rows: Vec<[f64; FIT_TERMS]> = xs.iter().map(|&x| basis(x)).collect();
    let mut active = [true; FIT_TERMS];
    let c = loop {
        let idx: Vec<usize> = (0..FIT_TERMS).filter(|&i| active[i]).collect();
        let n = idx.len();
        let mut g = vec![vec![0.0; n + 1]; n];
        for (row, &y) in rows.iter().zip(&target) {
            for (a, &i) in idx.iter().enumerate() {
                for (b, &j) in idx.iter().enumerate() {
                    g[a][b] += row[i] * row[j];
                }
                g[a][n] += row[i] * y;
            }
        }
        let sol = solve(g);
        let mut c = [0.0; FIT_TERMS];
        for (a, &i) in idx.iter().enumerate() {
            c[i] = sol[a];
        }
        match (0..FIT_TERMS).filter(|&i| active[i] && c[i] < 0.0).min_by(|&a, &b| c[a].total_cmp(&c[b])) {
            Some(worst) => active[worst] = false,
            None => break c,
        }
    };
    // Bernstein to power basis: B_{j,n}(x) = sum_{k=j..n} (-1)^(k-j) C(n,k) C(k,j) x^k.
    let mut power = [0.0; FIT_TERMS];
    for (i, &cj) in c.iter().enumerate() {
        let j = i + 1;
        for k in j..=FIT_TERMS {
            let sign = if (k - j) % 2 == 0 { 1.0 } else { -1.0 };
            power[k - 1] += cj * sign * binomial(FIT_TERMS, k) * binomial(k, j);
        }
    }
    let fitted = BeltLengths::<f64> { fit: power, ..unit };
    let (mut sum, mut max) = (0.0f64, 0.0f64);
    for (&x, &y) in xs.iter().zip(&target) {
        let r = fitted.fitted(x) - y;
        sum += r * r;
        max = max.max(r.abs());
    }
    BeltFit { power, bernstein: c, rms_residual: (sum / POINTS as f64).sqrt(), max_residual: max }
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// Solves the augmented system `[A | b]` by Gaussian elimination with partial pivoting.
fn solve(mut a: Vec<Vec<f64>>) -> Vec<f64> {
    let n = a.len();
    for i in 0..n {
        let p = (i..n).max_by(|&x, &y| a[x][i].abs().total_cmp(&a[y][i].abs())).expect("a row");
        a.swap(i, p);
        let (top, rest) = a.split_at_mut(i + 1);
        let pivot = &top[i];
        for row in rest.iter_mut() {
            let f = row[i] / pivot[i];
            for (x, p) in row[i..].iter_mut().zip(&pivot[i..]) {
                *x -= f * p;
            }
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let tail: f64 = (i + 1..n).map(|j| a[i][j] * x[j]).sum();
        x[i] = (a[i][n] - tail) / a[i][i];
    }
    x
}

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
    /// The fitted law's power-basis coefficients ([`BeltFit::power`]); used by
    /// [`BeltLaw::Fitted`] only.
    pub fit: [R; FIT_TERMS],
}

impl BeltLengths<f64> {
    /// A belt with its fitted-law polynomial computed from `l1 / l3` and `l2 / l3`.
    pub fn new(force: f64, l1: f64, l2: f64, l3: f64) -> Self {
        BeltLengths { force, l1, l2, l3, fit: fit_envelope(l1 / l3, l2 / l3).power }
    }
}

impl<R: Real> BeltLengths<R> {
    /// Lane `k` of the belt.
    pub fn lane(&self, k: usize) -> BeltLengths<f64> {
        BeltLengths {
            force: self.force.lane(k),
            l1: self.l1.lane(k),
            l2: self.l2.lane(k),
            l3: self.l3.lane(k),
            fit: std::array::from_fn(|j| self.fit[j].lane(k)),
        }
    }

    /// The fitted polynomial p(x) = `sum_k fit[k] x^(k+1)` (Horner), a fraction of f.
    #[inline]
    pub fn fitted(&self, x: R) -> R {
        let mut p = self.fit[FIT_TERMS - 1];
        for k in (0..FIT_TERMS - 1).rev() {
            p = p * x + self.fit[k];
        }
        p * x
    }

    /// Its integral P(x) = `sum_k fit[k] x^(k+2) / (k+2)`, with P(0) = 0.
    #[inline]
    pub fn fitted_integral(&self, x: R) -> R {
        let mut p = self.fit[FIT_TERMS - 1] / R::splat((FIT_TERMS + 1) as f64);
        for k in (0..FIT_TERMS - 1).rev() {
            p = p * x + self.fit[k] / R::splat((k + 2) as f64);
        }
        p * x * x
    }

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
/// let b = BeltLengths::new(10.0, 0.1, 0.9, 1.0);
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
        BeltLaw::Fitted => {
            let s = b.force * b.fitted(e / b.l3);
            R::select(e.gt(zero), s.max(zero), zero)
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
        BeltLaw::Fitted => {
            let gone = e_max.ge(b.l3) | e.ge(b.l3) | e.le(zero);
            R::select(gone, zero, b.force * b.l3 * b.fitted_integral(e / b.l3))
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
