//! The Sobol low-discrepancy sequence, unscrambled, with the direction numbers of
//! Joe and Kuo (new-joe-kuo-6.21201, "D(6)" family) for up to [`MAX_DIMENSIONS`]
//! dimensions. Point 0 is the origin; the first 2^m points of every dimension fall
//! one in each interval of width 2^-m, so counts that are powers of two balance best.

/// Rows `(s, a, m_1..m_s)` of new-joe-kuo-6.21201 for dimensions 2..=19.
const DIRECTIONS: [(u32, u32, &[u32]); 18] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
    (6, 19, &[1, 1, 1, 15, 7, 5]),
    (6, 22, &[1, 3, 1, 15, 13, 25]),
    (6, 25, &[1, 1, 5, 5, 19, 61]),
];

/// The most dimensions this table supports.
pub const MAX_DIMENSIONS: usize = DIRECTIONS.len() + 1;

const BITS: usize = 32;

/// Direction numbers V_1..V_32 of one dimension (0-based: `v[i]` is V_{i+1}).
fn direction_numbers(dim: usize) -> [u32; BITS] {
    let mut v = [0u32; BITS];
    if dim == 0 {
        for (i, vi) in v.iter_mut().enumerate() {
            *vi = 1u32 << (BITS - 1 - i);
        }
        return v;
    }
    let (s, a, m) = DIRECTIONS[dim - 1];
    let s = s as usize;
    for i in 0..BITS {
        if i < s {
            v[i] = m[i] << (BITS - 1 - i);
        } else {
            let mut x = v[i - s] ^ (v[i - s] >> s);
            for k in 1..s {
                if (a >> (s - 1 - k)) & 1 == 1 {
                    x ^= v[i - k];
                }
            }
            v[i] = x;
        }
    }
    v
}

/// The first `n` points of the `d`-dimensional Sobol sequence in [0, 1)^d.
///
/// ```
/// let p = netcast_study::sobol::sobol(4, 2).unwrap();
/// assert_eq!(p, vec![vec![0.0, 0.0], vec![0.5, 0.5], vec![0.75, 0.25], vec![0.25, 0.75]]);
/// ```
pub fn sobol(n: usize, d: usize) -> Result<Vec<Vec<f64>>, String> {
    if d == 0 || d > MAX_DIMENSIONS {
        return Err(format!("a Sobol sample takes 1..={MAX_DIMENSIONS} dimensions, not {d}"));
    }
    if n as u64 > 1u64 << BITS {
        return Err(format!("a Sobol sample takes at most 2^{BITS} points"));
    }
    let v: Vec<[u32; BITS]> = (0..d).map(direction_numbers).collect();
    let mut x = vec![0u32; d];
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        if i > 0 {
            // Gray-code order: flip the direction number of the lowest zero bit of i - 1.
            let c = (!(i as u64 - 1)).trailing_zeros() as usize;
            for j in 0..d {
                x[j] ^= v[j][c];
            }
        }
        out.push(x.iter().map(|&xi| xi as f64 / (1u64 << BITS) as f64).collect());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_dimension_is_stratified_at_powers_of_two() {
        let d = MAX_DIMENSIONS;
        for m in 1..=8 {
            let n = 1usize << m;
            let p = sobol(n, d).unwrap();
            for j in 0..d {
                let mut seen = vec![false; n];
                for q in &p {
                    let cell = (q[j] * n as f64) as usize;
                    assert!(!seen[cell], "dimension {j}, n = {n}: two points in cell {cell}");
                    seen[cell] = true;
                }
            }
        }
    }

    #[test]
    fn two_dimensional_projections_are_nets() {
        // The first two dimensions form a (0, m, 2)-net: 16 points, one in every 4 x 4 box.
        let p = sobol(16, 2).unwrap();
        let mut boxes = [[0; 4]; 4];
        for q in &p {
            boxes[(q[0] * 4.0) as usize][(q[1] * 4.0) as usize] += 1;
        }
        assert!(boxes.iter().flatten().all(|&c| c == 1), "{boxes:?}");
    }

    #[test]
    fn known_third_dimension() {
        // Dimension 3 of Joe-Kuo (as SciPy's unscrambled `qmc.Sobol` gives it).
        let p = sobol(8, 3).unwrap();
        let third: Vec<f64> = p.iter().map(|q| q[2]).collect();
        assert_eq!(third, vec![0.0, 0.5, 0.25, 0.75, 0.625, 0.125, 0.875, 0.375]);
    }

    #[test]
    fn rejects_too_many_dimensions() {
        assert!(sobol(4, MAX_DIMENSIONS + 1).is_err());
    }
}
