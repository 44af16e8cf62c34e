//! Variance-based sensitivity: first-order and total Sobol indices from a Saltelli
//! sample (`[sample] method = "saltelli"`).
//!
//! With `d` parameters and `n` base points, the sample holds `n (d + 2)` points:
//! for each base point j, `A_j`, then `AB_j^(i)` for i = 1..d (`A_j` with its i-th
//! coordinate taken from `B_j`), then `B_j`, where `A` and `B` are the two halves
//! of the first `n` points of the `2 d`-dimensional Sobol sequence after its
//! origin (Saltelli et al., Comput. Phys. Commun. 181, 2010, 259-270, their
//! scheme with `A`, `B` and `A_B^(i)`). For a model output f with total variance V
//! (of every value at A and B):
//!
//! ```text
//! S_i  = (1/n) sum_j f(B_j) (f(AB_j^(i)) - f(A_j)) / V        (Saltelli 2010, eq. (b) of table 2)
//! ST_i = (1/(2n)) sum_j (f(A_j) - f(AB_j^(i)))^2 / V           (Jansen 1999)
//! ```
//!
//! The 95 % intervals are bootstrap percentiles: the n groups (A_j, AB_j, B_j)
//! are drawn with replacement [`RESAMPLES`] times, with netcast's one generator
//! seeded by the plan's `sample.seed`; a resample whose outputs are all equal has
//! no variance and gives no estimate, and is left out of the percentiles. A group
//! with a failed run is left out whole, which keeps the estimator unbiased over the
//! groups that remain.
//!
//! In a Monte Carlo plan f at a point is the mean of the metric over the point's
//! draws (the sensitivity of the mean).

use netcast_core::rng::Rng;

/// Bootstrap resamples of the intervals.
pub const RESAMPLES: usize = 1000;

/// The unit points of a Saltelli sample of `d` parameters on `n` base points, in
/// run order: for each j, `A_j`, `AB_j^(1..d)`, `B_j` (module documentation).
///
/// ```
/// let p = netcast_study::sensitivity::saltelli_points(2, 2).unwrap();
/// assert_eq!(p.len(), 2 * (2 + 2));
/// // AB^(1) is A with its first coordinate from B.
/// assert_eq!(p[1], vec![p[3][0], p[0][1]]);
/// assert_eq!(p[2], vec![p[0][0], p[3][1]]);
/// ```
pub fn saltelli_points(n: usize, d: usize) -> Result<Vec<Vec<f64>>, String> {
    if d == 0 || 2 * d > crate::sobol::MAX_DIMENSIONS {
        return Err(format!(
            "a saltelli sample takes 1..={} parameters (its base is a Sobol sample of twice as many), not {d}",
            crate::sobol::MAX_DIMENSIONS / 2
        ));
    }
    let base = crate::sobol::sobol(n + 1, 2 * d)?;
    let mut out = Vec::with_capacity(n * (d + 2));
    for row in &base[1..] {
        let (a, b) = row.split_at(d);
        out.push(a.to_vec());
        for i in 0..d {
            let mut ab = a.to_vec();
            ab[i] = b[i];
            out.push(ab);
        }
        out.push(b.to_vec());
    }
    Ok(out)
}

/// The indices of one parameter, with their 95 % bootstrap intervals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Indices {
    /// First-order index S_i.
    pub first: f64,
    /// Its 95 % interval.
    pub first_ci: [f64; 2],
    /// Total index ST_i.
    pub total: f64,
    /// Its 95 % interval.
    pub total_ci: [f64; 2],
}

/// The point estimates over the groups `groups` of `f` (run order, `d + 2` values a group).
fn estimate(f: &[f64], d: usize, groups: &[usize]) -> Vec<(f64, f64)> {
    let w = d + 2;
    let n = groups.len() as f64;
    let mut all: Vec<f64> = Vec::with_capacity(2 * groups.len());
    for &j in groups {
        all.push(f[j * w]);
        all.push(f[j * w + d + 1]);
    }
    let mean = all.iter().sum::<f64>() / all.len() as f64;
    let var = all.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / all.len() as f64;
    (0..d)
        .map(|i| {
            let (mut s, mut t) = (0.0, 0.0);
            for &j in groups {
                let (a, ab, b) = (f[j * w], f[j * w + 1 + i], f[j * w + d + 1]);
                s += b * (ab - a);
                t += (a - ab) * (a - ab);
            }
            (s / n / var, t / (2.0 * n) / var)
        })
        .collect()
}

/// First-order and total indices of each of `d` parameters from the outputs `f` of
/// a Saltelli sample in run order ([`saltelli_points`]); a NaN drops its group.
/// Returns the indices and the number of groups used.
pub fn sobol_indices(f: &[f64], d: usize, seed: u64) -> (Vec<Indices>, usize) {
    let w = d + 2;
    let groups: Vec<usize> =
        (0..f.len() / w).filter(|&j| f[j * w..(j + 1) * w].iter().all(|x| x.is_finite())).collect();
    if groups.len() < 2 {
        let nan = Indices { first: f64::NAN, first_ci: [f64::NAN; 2], total: f64::NAN, total_ci: [f64::NAN; 2] };
        return (vec![nan; d], groups.len());
    }
    let point = estimate(f, d, &groups);
    let mut rng = Rng::new(seed);
    let mut boot: Vec<(Vec<f64>, Vec<f64>)> = vec![(Vec::new(), Vec::new()); d];
    for _ in 0..RESAMPLES {
        let pick: Vec<usize> = (0..groups.len())
            .map(|_| groups[((rng.uniform() * groups.len() as f64) as usize).min(groups.len() - 1)])
            .collect();
        for (i, (s, t)) in estimate(f, d, &pick).into_iter().enumerate() {
            boot[i].0.push(s);
            boot[i].1.push(t);
        }
    }
    // A resample of groups whose outputs are all equal has no variance, hence no
    // estimate (0 / 0): the interval is over the resamples that have one.
    let ci = |v: &mut Vec<f64>| {
        v.retain(|x| x.is_finite());
        if v.is_empty() {
            return [f64::NAN; 2];
        }
        v.sort_by(f64::total_cmp);
        [crate::runner::quantile(v, 0.025), crate::runner::quantile(v, 0.975)]
    };
    let out = point
        .into_iter()
        .zip(boot.iter_mut())
        .map(|((first, total), (bs, bt))| Indices { first, first_ci: ci(bs), total, total_ci: ci(bt) })
        .collect();
    (out, groups.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With few groups some resamples repeat one group whose outputs are all equal:
    /// they have no variance, and the intervals are over the others (they held NaN).
    #[test]
    fn a_resample_without_variance_leaves_no_nan_in_the_intervals() {
        // d = 1: A, AB, B a group; group 0 is flat, group 1 varies.
        let f = [1.0, 1.0, 1.0, 0.0, 2.0, 3.0];
        let (ix, groups) = sobol_indices(&f, 1, 7);
        assert_eq!(groups, 2);
        let i = ix[0];
        assert!(i.first.is_finite() && i.total.is_finite(), "{i:?}");
        for v in i.first_ci.iter().chain(&i.total_ci) {
            assert!(v.is_finite(), "{i:?}");
        }
        assert!(i.first_ci[0] <= i.first_ci[1] && i.total_ci[0] <= i.total_ci[1], "{i:?}");
    }
}
