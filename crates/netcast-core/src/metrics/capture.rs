//! Capture metrics (docs/capture.md): whether the target lies inside the net's
//! hull, how far the mouth has closed, and the capture quality index.
//!
//! After Endo, Kojima and Trivailo (Adv. Space Res. 2022), who score a capture by
//! how much of the target lies inside the net and how far its mouth has closed:
//!
//! ```text
//! f_in    = share of the target's sample points inside the convex hull of the
//!           net's nodes and pilot masses        (Shape::samples: 15 points)
//! closure = 1 - A_mouth / A_d, in [0, 1]        (A_mouth: the vector area of the
//!           perimeter ring, |sum r_i x r_(i+1)| / 2)
//! quality = f_in closure
//! ```
//!
//! The target is *enclosed* when all its sample points are inside the hull, and
//! *captured* when it is enclosed, the mouth is closed (its area smaller than the
//! target's smallest central cross-section, so the target cannot pass it) and the
//! target moves with the net: the mean speed of the centre of mass of the net's
//! sheet (its mesh nodes, without the pilot masses, which swing about the catch)
//! relative to the target over the last half second of the flight (from the
//! output rows) is at most a fifth of the approach speed: the largest speed of
//! the net's centre of mass relative to the target over the rows before the first
//! contact.
//!
//! The hull test is exact up to its tolerance: a point is outside when a
//! separating plane is found (a certificate), inside when the Frank-Wolfe descent
//! of its distance to the hull gets within 1e-6 of the node set's size.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Iterations of the hull test at most (a point not decided by then counts as
/// inside: no separating plane was found).
pub const HULL_ITERATIONS: usize = 20_000;

/// The capture metrics of a flight, for its summary (`capture.*` keys).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CaptureSummary {
    /// Time of the first contact, s (null if none).
    pub first_contact_s: Option<f64>,
    /// Largest magnitude of the resultant contact force on the target, N.
    pub max_contact_force_n: f64,
    /// Largest number of nodes in contact at once.
    pub max_contact_nodes: usize,
    /// Whether the target lies inside the net's hull at the end.
    pub enclosed: bool,
    /// Share of the target's sample points inside the net's hull at the end.
    pub enclosed_fraction: f64,
    /// Closure of the mouth at the end, 1 - A_mouth / A_d.
    pub mouth_closure: f64,
    /// Area of the mouth (the perimeter ring) at the end, m^2.
    pub mouth_area_m2: f64,
    /// Mean speed of the sheet's centre of mass relative to the target over the
    /// last half second of the flight, m/s.
    pub relative_speed_m_s: f64,
    /// Enclosed, the mouth closed, and the target moving with the net.
    pub captured: bool,
    /// Capture quality index f_in closure, in [0, 1].
    pub quality: f64,
}

/// The target at the end of a flight (`target.*` keys).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TargetSummary {
    /// Position of the centre of mass, m.
    pub final_position: [f64; 3],
    /// Velocity of the centre of mass, m/s.
    pub final_velocity: [f64; 3],
    /// Angular velocity in body axes, deg/s (as `target.angular_velocity`).
    pub final_angular_velocity: [f64; 3],
}

/// For each point of `points`, whether it lies inside the convex hull of `nodes`:
/// the Frank-Wolfe (conditional gradient) descent of the distance from the point
/// to the hull, which stops outside as soon as it finds a separating plane (the
/// plane through the point normal to its last step, with every node beyond it:
/// a certificate), and inside once the distance is below 1e-6 of the node set's
/// size from the point.
pub fn inside_hull(nodes: &[DVec3], points: &[DVec3]) -> Vec<bool> {
    points.iter().map(|p| in_hull(nodes, *p)).collect()
}

fn in_hull(nodes: &[DVec3], p: DVec3) -> bool {
    let Some(&first) = nodes.first() else { return false };
    let scale = nodes.iter().map(|x| (*x - p).length()).fold(0.0, f64::max);
    let mut x = first;
    for _ in 0..HULL_ITERATIONS {
        let d = x - p;
        if d.length() <= 1e-6 * scale {
            return true;
        }
        // The node farthest along -d.
        let s = nodes.iter().copied().fold(first, |best, y| if y.dot(d) < best.dot(d) { y } else { best });
        if d.dot(s - p) > 0.0 {
            return false; // every node lies beyond the plane through p normal to d
        }
        let e = s - x;
        let ee = e.length_squared();
        if ee == 0.0 {
            return true;
        }
        x += e * (-d.dot(e) / ee).clamp(0.0, 1.0);
    }
    true
}

/// The vector area of a closed ring of points, m^2: `|sum r_i x r_(i+1)| / 2`.
pub fn ring_area(ring: &[DVec3]) -> f64 {
    let mut s = DVec3::ZERO;
    for (i, p) in ring.iter().enumerate() {
        s += p.cross(ring[(i + 1) % ring.len()]);
    }
    0.5 * s.length()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hull_of_a_cube_holds_its_centre_and_not_a_point_beyond_a_face() {
        let mut cube = Vec::new();
        for x in [-1.0, 1.0] {
            for y in [-1.0, 1.0] {
                for z in [-1.0, 1.0] {
                    cube.push(DVec3::new(x, y, z));
                }
            }
        }
        let r = inside_hull(&cube, &[DVec3::ZERO, DVec3::new(0.99, 0.99, 0.99), DVec3::new(1.01, 0.0, 0.0)]);
        assert_eq!(r, vec![true, true, false]);
        // A flat net holds nothing off its plane.
        let flat = [DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, -1.0, 0.0), DVec3::new(0.0, 1.0, 0.0)];
        assert_eq!(inside_hull(&flat, &[DVec3::new(0.0, 0.0, 0.01)]), vec![false]);
    }

    #[test]
    fn ring_area_of_a_square_in_any_plane() {
        let sq = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 2.0),
            DVec3::new(0.0, 0.0, 2.0),
        ];
        assert!((ring_area(&sq) - 4.0).abs() < 1e-12);
    }
}
