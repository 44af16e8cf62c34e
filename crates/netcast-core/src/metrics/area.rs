//! Spread area of the net (paper section 3.2).
//!
//! The spread area is the area of the polygon through the perimeter nodes, in
//! order, projected onto the plane normal to the launch axis (+z): the shoelace
//! formula `A = |sum_k (x_k y_(k+1) - x_(k+1) y_k)| / 2` (m^2). The convex-hull area
//! of all projected net nodes is reported beside it.

use crate::lane::{Real, Vec3};
use glam::{DVec2, DVec3};

/// Shoelace area of the polygon through `ring` (indices into `position`), projected
/// on the x-y plane, m^2.
///
/// ```
/// use glam::DVec3;
/// use netcast_core::metrics::area::spread_area;
/// let p = [DVec3::new(0.0, 0.0, 1.0), DVec3::new(2.0, 0.0, 5.0), DVec3::new(2.0, 3.0, 0.0), DVec3::new(0.0, 3.0, 0.0)];
/// assert_eq!(spread_area::<f64>(&p, &[0, 1, 2, 3]), 6.0);
/// ```
pub fn spread_area<R: Real>(position: &[R::V3], ring: &[u32]) -> R {
    let n = ring.len();
    let mut twice = R::splat(0.0);
    for k in 0..n {
        let a = position[ring[k] as usize];
        let b = position[ring[(k + 1) % n] as usize];
        twice += a.x() * b.y() - b.x() * a.y();
    }
    R::splat(0.5) * twice.abs()
}

/// Area of the convex hull of the points' x-y projections, m^2 (Andrew's monotone chain).
///
/// ```
/// use glam::DVec3;
/// use netcast_core::metrics::area::hull_area;
/// let p = [DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0, 1.0, 0.0),
///          DVec3::new(0.0, 1.0, 0.0), DVec3::new(0.5, 0.5, 9.0)];
/// assert!((hull_area(&p) - 1.0).abs() < 1e-15);
/// ```
pub fn hull_area(points: &[DVec3]) -> f64 {
    let mut p: Vec<DVec2> = points.iter().map(|q| DVec2::new(q.x, q.y)).collect();
    if p.len() < 3 {
        return 0.0;
    }
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * p.len());
    for &q in &p {
        while hull.len() >= 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0 {
            hull.pop();
        }
        hull.push(q);
    }
    let lower = hull.len() + 1;
    for &q in p.iter().rev().skip(1) {
        while hull.len() >= lower && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0 {
            hull.pop();
        }
        hull.push(q);
    }
    hull.pop();
    let n = hull.len();
    let mut twice = 0.0;
    for k in 0..n {
        twice += hull[k].perp_dot(hull[(k + 1) % n]);
    }
    0.5 * twice.abs()
}
