//! Penalty contact of the net's segments (and of lone nodes) with the rigid target,
//! with Coulomb friction (docs/capture.md).
//!
//! # Geometry
//! The target's surface is the zero set of its signed distance `phi` (m, negative
//! inside), in body axes: a sphere, a box or a cylinder (its axis on body z). Each
//! thread segment `a-b` touches the target at its deepest point
//! `p* = a + s* (b - a)`, where `s*` minimises `phi` along the segment (`phi` of a
//! convex body is convex: closed form for a sphere, exact for a box from the
//! crossings of its face planes, `box_deepest` (four segments at a time), and for
//! a cylinder from a handful of candidates, `cylinder_deepest`). Its
//! depth is `delta = -phi(p*)` and its normal `n = grad phi(p*)`, outward. A node
//! with no segment (a lone point mass) touches with its own depth. A segment whose ends are outside can be held in its middle:
//! a target smaller than a mesh cell does not slip through between the nodes.
//!
//! # Force (Botta, Sharf and Misra, JGCD 40(2), 2017: penalty normal force with
//! friction; linear spring-dashpot, Cundall and Strack, Geotechnique 29, 1979)
//! With the relative velocity `u = v_net(p*) - v_target(p*)`, the net point's
//! velocity `v_net = (1 - s) v_a + s v_b`:
//!
//! ```text
//! N   = k delta + c ddelta/dt,   ddelta/dt = -u . n,   c = 2 zeta sqrt(k m_eff)
//! F_t = -u_t min(c_t, mu max(N, 0) / |u_t|),            c_t = 2 sqrt(k m_eff)
//! F   = N n + F_t   on the net point,  -F on the target at p*
//! ```
//!
//! `k` (N/m) is the stiffness, `zeta` the damping ratio, `mu` the Coulomb
//! coefficient, `u_t = u - (u . n) n` the slip velocity, and
//! `1 / m_eff = (1 - s)^2 / m_a + s^2 / m_b + 1 / M` the contact point's effective
//! mass (the target's rotation left out; a fixed body or node counts as infinite).
//! A contact bounces with the restitution `exp(-pi zeta / sqrt(1 - zeta^2))` and
//! lasts `pi / omega_d`, `omega_d = sqrt(k / m_eff) sqrt(1 - zeta^2)`: the normal
//! force is not clamped at zero, which is what gives those two figures exactly.
//! Friction is Coulomb's: `mu N` against the slip, regularised below the slip speed
//! `mu N / c_t` by a critically damped viscous stick, so that a load below
//! `mu N` holds the point (it creeps at `F / c_t`). The net point's force goes to
//! `a` and `b` with weights `1 - s*` and `s*`.
//!
//! # Energy
//! The elastic part derives from `U = k delta^2 / 2` (J) per contact; the damping
//! part (`c ddelta/dt n`) and friction are reported apart, for the energy budget.

use crate::lane::{F64x, Mask, Real, Vec3, V3};
use crate::rigid::{MassProperties, RigidBody};
use glam::{DQuat, DVec3};

/// The target's shape, in body axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A sphere of radius r, m.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// A box of half extents (m) along the body axes.
    Box {
        /// Half extents, m.
        half_extents: DVec3,
    },
    /// A cylinder along body z: radius (m) and half length (m).
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Half length, m.
        half_length: f64,
    },
}

impl Shape {
    /// Signed distance (m, negative inside) and outward unit normal of body point `p`.
    pub fn distance(&self, p: DVec3) -> (f64, DVec3) {
        match *self {
            Shape::Sphere { radius } => {
                let l = p.length();
                let n = if l > 0.0 { p / l } else { DVec3::Z };
                (l - radius, n)
            }
            Shape::Box { half_extents } => {
                let q = p.abs() - half_extents;
                let sign = DVec3::new(sign(p.x), sign(p.y), sign(p.z));
                let outside = q.max(DVec3::ZERO);
                let lo = outside.length();
                if lo > 0.0 {
                    (lo, outside * sign / lo)
                } else {
                    // Inside: the nearest face.
                    let i = if q.x >= q.y && q.x >= q.z {
                        0
                    } else if q.y >= q.z {
                        1
                    } else {
                        2
                    };
                    let mut n = DVec3::ZERO;
                    n[i] = sign[i];
                    (q[i], n)
                }
            }
            Shape::Cylinder { radius, half_length } => {
                let rho = (p.x * p.x + p.y * p.y).sqrt();
                let radial = if rho > 0.0 { DVec3::new(p.x / rho, p.y / rho, 0.0) } else { DVec3::X };
                let axial = DVec3::Z * sign(p.z);
                let (dr, dz) = (rho - radius, p.z.abs() - half_length);
                if dr > 0.0 && dz > 0.0 {
                    let l = (dr * dr + dz * dz).sqrt();
                    (l, (radial * dr + axial * dz) / l)
                } else if dr > dz {
                    (dr, radial)
                } else {
                    (dz, axial)
                }
            }
        }
    }

    /// Radius of the smallest sphere about the centre that holds the shape, m.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Shape::Sphere { radius } => radius,
            Shape::Box { half_extents } => half_extents.length(),
            Shape::Cylinder { radius, half_length } => (radius * radius + half_length * half_length).sqrt(),
        }
    }

    /// The smallest area of a cross-section through the centre, m^2 (what a closed
    /// mouth must be smaller than to hold the target).
    pub fn smallest_section(&self) -> f64 {
        match *self {
            Shape::Sphere { radius } => std::f64::consts::PI * radius * radius,
            Shape::Box { half_extents: h } => 4.0 * (h.x * h.y).min(h.y * h.z).min(h.x * h.z),
            Shape::Cylinder { radius, half_length } => {
                (std::f64::consts::PI * radius * radius).min(4.0 * radius * half_length)
            }
        }
    }

    /// Outline of the shape as polylines in body axes, m (for drawing): a box's 12
    /// edges; a sphere's three great circles; a cylinder's two end circles and
    /// four lines along it.
    pub fn wireframe(&self) -> Vec<Vec<DVec3>> {
        let circle = |r: f64, f: &dyn Fn(f64, f64) -> DVec3| -> Vec<DVec3> {
            (0..=48)
                .map(|k| {
                    let a = k as f64 / 48.0 * std::f64::consts::TAU;
                    f(r * a.cos(), r * a.sin())
                })
                .collect()
        };
        match *self {
            Shape::Sphere { radius } => vec![
                circle(radius, &|u, v| DVec3::new(u, v, 0.0)),
                circle(radius, &|u, v| DVec3::new(u, 0.0, v)),
                circle(radius, &|u, v| DVec3::new(0.0, u, v)),
            ],
            Shape::Box { half_extents: h } => {
                let corner = |i: usize| {
                    DVec3::new(
                        if i & 1 == 0 { -h.x } else { h.x },
                        if i & 2 == 0 { -h.y } else { h.y },
                        if i & 4 == 0 { -h.z } else { h.z },
                    )
                };
                let mut lines = Vec::new();
                for i in 0..8 {
                    for bit in [1, 2, 4] {
                        if i & bit == 0 {
                            lines.push(vec![corner(i), corner(i | bit)]);
                        }
                    }
                }
                lines
            }
            Shape::Cylinder { radius, half_length } => {
                let mut lines: Vec<Vec<DVec3>> =
                    [-half_length, half_length].iter().map(|&z| circle(radius, &|u, v| DVec3::new(u, v, z))).collect();
                for (x, y) in [(radius, 0.0), (0.0, radius), (-radius, 0.0), (0.0, -radius)] {
                    lines.push(vec![DVec3::new(x, y, -half_length), DVec3::new(x, y, half_length)]);
                }
                lines
            }
        }
    }

    /// Points of the body (body axes, m) whose share inside the net's hull is the
    /// enclosed fraction: the centre and 14 points at 3/4 of the way to the surface
    /// along the axes and the diagonals.
    pub fn samples(&self) -> Vec<DVec3> {
        let mut dirs = vec![DVec3::ZERO];
        for i in 0..3 {
            for s in [-1.0, 1.0] {
                let mut d = DVec3::ZERO;
                d[i] = s;
                dirs.push(d);
            }
        }
        for x in [-1.0, 1.0] {
            for y in [-1.0, 1.0] {
                for z in [-1.0, 1.0] {
                    dirs.push(DVec3::new(x, y, z));
                }
            }
        }
        dirs.into_iter()
            .map(|d| match *self {
                Shape::Sphere { radius } => d.normalize_or_zero() * (0.75 * radius),
                Shape::Box { half_extents } => d * half_extents * 0.75,
                Shape::Cylinder { radius, half_length } => {
                    let xy = DVec3::new(d.x, d.y, 0.0).normalize_or_zero() * radius;
                    (xy + DVec3::Z * (d.z * half_length)) * 0.75
                }
            })
            .collect()
    }
}

fn sign(x: f64) -> f64 {
    if x < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// The contact law's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    /// Stiffness k, N/m.
    pub stiffness: f64,
    /// Damping ratio zeta.
    pub damping_ratio: f64,
    /// Coulomb coefficient mu (static and kinetic).
    pub friction: f64,
}

/// The force of one contact on the net point, split in its three parts, N.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForce {
    /// Elastic part `k delta n`.
    pub elastic: DVec3,
    /// Damping part `c ddelta/dt n`.
    pub damping: DVec3,
    /// Friction.
    pub friction: DVec3,
}

impl ContactForce {
    /// The whole force, N.
    pub fn total(&self) -> DVec3 {
        self.elastic + self.damping + self.friction
    }
}

impl ContactLaw {
    /// The force on the net point of a contact of depth `delta` (m) and outward
    /// normal `n`, with relative velocity `u` (m/s, net point less target point)
    /// and effective mass `m_eff` (kg, finite): the law of the module documentation.
    ///
    /// ```
    /// use glam::DVec3;
    /// use netcast_core::forces::contact::ContactLaw;
    /// let law = ContactLaw { stiffness: 100.0, damping_ratio: 0.0, friction: 0.5 };
    /// // 1 cm deep, sliding along x at 1 m/s: 1 N out, 0.5 N against the slip.
    /// let f = law.force(0.01, DVec3::Z, DVec3::X, 1.0);
    /// assert!((f.elastic - DVec3::Z).length() < 1e-12);
    /// assert!((f.friction + DVec3::X * 0.5).length() < 1e-12);
    /// ```
    #[inline]
    pub fn force(&self, delta: f64, n: DVec3, u: DVec3, m_eff: f64) -> ContactForce {
        let (elastic, damping, friction) = self.parts(delta, n, u, m_eff);
        ContactForce { elastic: n * elastic, damping: n * damping, friction }
    }

    /// [`ContactLaw::force`] as the normal force's elastic and damping magnitudes
    /// (N, along `n`) and the friction (N).
    #[inline]
    fn parts(&self, delta: f64, n: DVec3, u: DVec3, m_eff: f64) -> (f64, f64, DVec3) {
        let un = u.dot(n);
        let root = (self.stiffness * m_eff).sqrt();
        let elastic = self.stiffness * delta;
        let damping = -2.0 * self.damping_ratio * root * un;
        let normal = elastic + damping;
        let friction = if self.friction > 0.0 && normal > 0.0 {
            let ut = u - n * un;
            let (stick, limit, slip2) = (2.0 * root, self.friction * normal, ut.length_squared());
            // The stick force c_t |u_t| below the limit mu N, compared squared: the
            // slip speed's square root only when sliding.
            if stick * stick * slip2 <= limit * limit {
                -ut * stick
            } else {
                -ut * (limit / slip2.sqrt())
            }
        } else {
            DVec3::ZERO
        };
        (elastic, damping, friction)
    }
}

/// One contact: the net point of segment `a-b` (or lone node `a == b`), N on the net.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPoint {
    /// First node.
    pub a: u32,
    /// Second node (`a` for a lone node).
    pub b: u32,
    /// Position of the contact point on the segment, 0 at `a`, 1 at `b`.
    pub s: f64,
    /// Depth, m.
    pub depth: f64,
    /// The force on the net point, N.
    pub force: ContactForce,
}

/// Everything the contact of one flight produces at one state.
#[derive(Debug, Default)]
pub struct ContactSet {
    /// The contacts, in link order then lone-node order.
    pub points: Vec<ContactPoint>,
    /// Force on the target by part (elastic, damping, friction), N.
    pub body_force: ContactForce,
    /// Torque on the target about its centre by part, N m (world frame).
    pub body_torque: ContactForce,
    /// Elastic energy of the contacts, J.
    pub elastic_energy: f64,
    /// The broad phase's memory for the next pass into this set (not part of the
    /// result: a clone starts without it, and equality ignores it).
    candidates: Candidates,
    /// The segments of a pass that reach the contact law: their nodes and their
    /// deepest point (scratch, not part of the result).
    hits: Vec<(u32, u32, Found)>,
    /// The box's candidates that reach its narrow phase in a pass: their index in
    /// the list, nodes and ends' offsets from the centre (scratch).
    tests: Vec<(u32, u32, u32, DVec3, DVec3)>,
    /// The candidates of a pass that the quick test leaves awake (scratch).
    awake: Vec<u32>,
}

impl Clone for ContactSet {
    fn clone(&self) -> ContactSet {
        let mut c = ContactSet::default();
        c.clone_from(self);
        c
    }
    /// Copies the result into `self`'s buffers; `self` forgets its broad phase.
    fn clone_from(&mut self, source: &ContactSet) {
        self.points.clone_from(&source.points);
        self.body_force = source.body_force;
        self.body_torque = source.body_torque;
        self.elastic_energy = source.elastic_energy;
        self.candidates.radius = 0.0;
    }
}

impl PartialEq for ContactSet {
    fn eq(&self, other: &ContactSet) -> bool {
        self.points == other.points
            && self.body_force == other.body_force
            && self.body_torque == other.body_torque
            && self.elastic_energy == other.elastic_energy
    }
}

/// Margin of the broad phase's candidate list, as a fraction of the target's
/// bounding radius: a segment farther than `(1 + BROAD_MARGIN) r` from the centre
/// is left out of the passes until some node has moved `BROAD_MARGIN r / 2`
/// relative to the centre (a Verlet list: at the reference net's 10 m/s a 1 m
/// target's list lasts some 0.005 s, 500 steps of 1e-5 s; narrower margins,
/// 0.05 and 0.02, took the wrapped net's contact pass only from 1.66 to 1.59 and
/// 1.54 us in `examples/contact_cost`, which leaves out the rebuilds they add).
const BROAD_MARGIN: f64 = 0.1;

/// How far, as a fraction of the broad phase's margin (`BROAD_MARGIN r`), the
/// nodes may have drifted by their [`TargetPose::travel`] since the last check of
/// every node before a pass checks them all again: the bound it gives the
/// clearances is looser than that check's by at most this.
const TRAVEL_UNCHECKED: f64 = 1.0 / 8.0;

/// The most passes between two checks of every node, whatever the travel (which
/// bounds the rounding of the positions the passes between take on trust).
const PASSES_UNCHECKED: u32 = 1024;

/// How much farther than its rounding (some 1e-15 m at a net's sizes) a segment
/// must be from the target, m, to be left out of the passes while it cannot
/// have reached it (the clearances of [`Candidates`]).
const CLEARANCE_TOLERANCE: f64 = 1e-9;

/// The broad phase's memory: the segments (by index) that lay within `radius` of
/// the target's centre when it was built, and the net's nodes and the centre then.
///
/// For a box or a cylinder, also each candidate's clearance: a segment found
/// clear of the target by `phi > 0` (or a lower bound of it) cannot touch it
/// while neither end has moved `phi` relative to the body, since `phi` is
/// 1-Lipschitz in the body-axes positions of the ends (the largest of 1-Lipschitz
/// functions, [`box_deepest`], [`cylinder_deepest`], and a segment's points move
/// no farther than its ends). An end at `x` (world) has the body-axes position
/// `p = R^T (x - c)`, so that, with `o = x - c` its offset from the centre,
/// `|p - p_j| <= |o - o_j| + |R - R_j| |o_j|`. The orientation's change is
/// bounded without trigonometry: for unit quaternions with `q . q' >= 0`,
/// `|R - R'| = 2 sin(theta / 2) <= 4 sin(theta / 4) = 2 |q - q'|`, and the sum of
/// `2 min(|q - q'|, |q + q'|)` over the passes (`turned`) bounds it across many.
/// A candidate is then skipped while
/// `max(|o_a - o_aj|, |o_b - o_bj|) < phi_j - (turned - turned_j) max(|o_aj|, |o_bj|)`,
/// with `phi_j` less [`CLEARANCE_TOLERANCE`]: the pass's result is exactly that
/// of testing it. Before its ends are read, `|o - o_j| <= F + F_j` bounds that
/// motion, `F` the farthest any node has moved relative to the centre since the
/// list was built (the list's own check finds it, or between two checks bounds it
/// by that at the last check and the nodes' [`TargetPose::travel`] since, which
/// is at least as large) and `F_j` that farthest at the
/// test (`Clearance::moved`): within the budget, the candidate is skipped so
/// (by one scan of two arrays, `Clearance::wake`).
#[derive(Clone, Debug, Default)]
struct Candidates {
    /// Indices into the segments, in order.
    segments: Vec<u32>,
    /// Positions of the segments' nodes, m.
    nodes: Vec<DVec3>,
    /// The target's centre, m.
    centre: DVec3,
    /// The bounding radius it was built for, m (0: none built).
    radius: f64,
    /// How many segments there were.
    count: usize,
    /// The shape it was built for (the clearances hold for it alone).
    shape: Option<Shape>,
    /// Each candidate's clearance at its last test (a box or a cylinder).
    clearance: Vec<Clearance>,
    /// Each candidate's quick test apart, as two arrays that one loop scans:
    /// it sleeps while `F + turned reach < wake` (`F` the farthest any node has
    /// moved since the list was built), [`Clearance::wake`].
    wake: Vec<f64>,
    /// See `wake`: [`Clearance::reach`] (0 where there is no clearance), m.
    reach: Vec<f64>,
    /// The target's orientation at the last pass.
    orientation: DQuat,
    /// The farthest any node had moved relative to the centre since the list was
    /// built, at the last check of every node, m.
    checked: f64,
    /// [`TargetPose::travel`] at that check (infinite: none).
    checked_travel: f64,
    /// The passes since that check.
    unchecked: u32,
    /// How many times every node was checked (for the tests).
    checks: u64,
    /// The bound on the body's turning since the list was built (the sum of
    /// `2 min(|q - q'|, |q + q'|)` over the passes).
    turned: f64,
}

/// A candidate segment's clearance from the target at its last test.
#[derive(Clone, Copy, Debug, Default)]
struct Clearance {
    /// A lower bound of its distance from the target, less [`CLEARANCE_TOLERANCE`],
    /// m (not positive: test it).
    clear: f64,
    /// Its ends' offsets from the target's centre, m (world axes).
    offset_a: DVec3,
    /// See `offset_a`.
    offset_b: DVec3,
    /// The larger of their lengths, m.
    reach: f64,
    /// [`Candidates::turned`] then.
    turned: f64,
    /// The farthest any node had moved relative to the centre since the list was
    /// built, then, m (so that no end has moved more than this and the current
    /// farthest since its test: it is skipped without looking at its ends while
    /// that sum is within its clearance).
    moved: f64,
}

impl Clearance {
    /// The quick test's constant and its reach: the candidate cannot have reached
    /// the target while `F + turned reach < wake`, with
    /// `wake = clear - moved + turned_j reach` (`-inf` without a clearance). That
    /// is `F + moved < clear - (turned - turned_j) reach`, an end's motion within
    /// the clearance, rearranged so that the scan reads two numbers a candidate;
    /// the rearrangement moves the rounding by some 1e-15 m at a net's sizes,
    /// well inside [`CLEARANCE_TOLERANCE`].
    fn wake(&self) -> (f64, f64) {
        if self.clear > 0.0 {
            (self.clear - self.moved + self.turned * self.reach, self.reach)
        } else {
            (f64::NEG_INFINITY, 0.0)
        }
    }
}

/// A segment's deepest point as the contact law takes it.
#[derive(Clone, Copy, Debug)]
enum Found {
    /// A sphere's: `s` and the point's offset from the centre, m.
    Sphere(f64, DVec3),
    /// `s`, `phi` (m), the world normal and the depth's gradient length (1 but on
    /// a ridge).
    Solid(f64, f64, DVec3, f64),
}

/// What the narrow phase finds of a segment and a box or a cylinder.
#[derive(Clone, Copy)]
enum Narrow {
    /// Clear of the target by at least this, m (a positive `phi` or a lower bound).
    Clear(f64),
    /// The deepest point ([`Found::Solid`]).
    Deepest(Found),
}

impl ContactSet {
    /// The nodes that carry a contact force, counted once each.
    pub fn nodes(&self) -> usize {
        self.nodes_with(&mut NodeMarks::default())
    }

    /// [`ContactSet::nodes`], with marks kept from call to call (one pass over the
    /// contacts, no sort).
    pub fn nodes_with(&self, marks: &mut NodeMarks) -> usize {
        marks.next();
        let mut count = 0;
        for c in &self.points {
            if c.s < 1.0 {
                count += marks.mark(c.a) as usize;
            }
            if c.s > 0.0 && c.b != c.a {
                count += marks.mark(c.b) as usize;
            }
        }
        count
    }
}

/// Scratch for counting distinct nodes: the count in which each node was last
/// marked, so that a new count needs no clearing.
#[derive(Clone, Debug, Default)]
pub struct NodeMarks {
    /// This count's stamp.
    stamp: u32,
    /// The stamp of each node's last mark (0: never).
    marked: Vec<u32>,
}

impl NodeMarks {
    /// Starts a new count.
    fn next(&mut self) {
        if self.stamp == u32::MAX {
            self.marked.fill(0);
            self.stamp = 0;
        }
        self.stamp += 1;
    }

    /// Marks node `i`; whether it was not yet marked in this count.
    #[inline]
    fn mark(&mut self, i: u32) -> bool {
        let i = i as usize;
        if i >= self.marked.len() {
            self.marked.resize(i + 1, 0);
        }
        let new = self.marked[i] != self.stamp;
        self.marked[i] = self.stamp;
        new
    }
}

/// The target as the contact sees it: shape, pose, velocities and mass.
#[derive(Clone, Copy, Debug)]
pub struct TargetPose<'a> {
    /// Shape.
    pub shape: &'a Shape,
    /// Mass properties.
    pub mass: &'a MassProperties,
    /// Whether the body is fixed (infinite mass, at rest).
    pub fixed: bool,
    /// The body's state: its pose and the velocities the forces use.
    pub body: &'a RigidBody,
    /// A bound on the path any node has drifted relative to the centre since the
    /// flight's start, m, never decreasing from one pass into a set to the next
    /// ([`crate::state::TargetState::travel`]); `f64::INFINITY` where none is
    /// known, and then every pass checks every node.
    pub travel: f64,
}

/// The deepest point of the segment `pa + s d`, `s` in [0, 1], in a box of half
/// extents `h` centred on the origin (body axes): `(s, phi, g)`, exact, in every
/// lane of `R` (the segments of one flight, four at a time in
/// [`TargetPose::contacts`]; every branch a select, so that a lane has the bits
/// of the scalar code).
///
/// `phi >= m = max_i (|p_i| - h_i)` everywhere, with equality inside the box, so
/// where the segment enters the box its deepest point minimises `m` along it: the
/// largest of six affine functions of `s`, the face planes' signed distances
/// `f_j(s) = c_j + e_j s` (`c_j = sigma pa_i - h_i`, `e_j = sigma d_i`). That
/// minimum `v` lies at an end when an end is provably the lowest (the computed
/// `f_j` are monotone in `s`: see the code), else where a decreasing `f_j` meets
/// an increasing one: at the pair whose crossing is highest (linear-programming
/// duality; of at most 9 pairs, compared without a division). The points
/// where every `f_j` is at most `v` form an interval (a single point unless the
/// segment runs parallel to the deepest face), and `s` is its middle. At an end, or on a face,
/// `g` is that face's normal; where a decreasing and an increasing face meet, `g`
/// is the combination of their normals that is normal to the segment
/// (`g . d = 0`, the stationarity of the minimum). When `m >= 0` along the whole
/// segment it misses the box's interior, and `phi = v >= 0` says so.
#[inline(always)]
fn box_deepest<R: Real>(h: DVec3, pa: R::V3, d: R::V3) -> (R, R, R::V3) {
    let (zero, one) = (R::splat(0.0), R::splat(1.0));
    let (p, dd) = ([pa.x(), pa.y(), pa.z()], [d.x(), d.y(), d.z()]);
    let (mut c, mut e) = ([zero; 6], [zero; 6]);
    for i in 0..3 {
        let hi = R::splat(h[i]);
        (c[2 * i], e[2 * i], c[2 * i + 1], e[2 * i + 1]) = (p[i] - hi, dd[i], -p[i] - hi, -dd[i]);
    }
    // The largest face function at s, and with it the face (the first of equals).
    let top = |s: R| {
        let mut v = c[0] + e[0] * s;
        for j in 1..6 {
            let x = c[j] + e[j] * s;
            v = R::select(x.gt(v), x, v);
        }
        v
    };
    let top_face = |s: R| {
        let (mut v, mut face) = (c[0] + e[0] * s, zero);
        for j in 1..6 {
            let x = c[j] + e[j] * s;
            let higher = x.gt(v);
            v = R::select(higher, x, v);
            face = R::select(higher, R::splat(j as f64), face);
        }
        (v, face)
    };
    // The lower end, then the crossings of a decreasing and an increasing face
    // function. The computed f_j are monotone in s, as rounding is, and m is at
    // least each of them: with a face not decreasing on top at 0,
    // m(x) >= f_j(x) >= f_j(0) = m(0) for every x, so no crossing is lower than
    // that end; likewise with a face not increasing on top at 1.
    let (m0, m1) = (top(zero), top(one));
    let at_one = m1.lt(m0);
    let (mut s, mut v) = (R::select(at_one, one, zero), R::select(at_one, m1, m0));
    let mut end = <R::Mask as Mask>::splat(false);
    for j in 0..6 {
        end = end | (c[j].eq_lanes(m0) & e[j].ge(zero)) | ((c[j] + e[j]).eq_lanes(m1) & e[j].le(zero));
    }
    // Otherwise the lowest point lies between the ends, where the crossing of a
    // decreasing and an increasing face is highest (the dual of the linear program
    // min_s max_j f_j: the largest over the pairs of their crossing's value
    // `(c_k e_l - c_l e_k) / (e_l - e_k)`, compared without dividing). Axis a's
    // decreasing face has `c = down_a`, `e = -|d_a|`, axis b's increasing one
    // `c = up_b`, `e = |d_b|`; a face parallel to the segment takes no part
    // (the flat minimum below).
    let ad = [dd[0].abs(), dd[1].abs(), dd[2].abs()];
    let (mut down, mut up) = ([zero; 3], [zero; 3]);
    for i in 0..3 {
        let rising = dd[i].gt(zero);
        (down[i], up[i]) = (R::select(rising, c[2 * i + 1], c[2 * i]), R::select(rising, c[2 * i], c[2 * i + 1]));
    }
    let (mut num, mut den, mut pair) = (R::splat(-1.0), zero, zero);
    for a in 0..3 {
        for b in 0..3 {
            let (n, w) = (down[a] * ad[b] + up[b] * ad[a], ad[a] + ad[b]);
            let higher = ad[a].gt(zero) & ad[b].gt(zero) & (n * den).gt(num * w);
            num = R::select(higher, n, num);
            den = R::select(higher, w, den);
            pair = R::select(higher, R::splat((3 * a + b) as f64), pair);
        }
    }
    // The pair's axes, and their faces' constants and slopes.
    let is = |k: usize, m: usize| {
        let mut any = <R::Mask as Mask>::splat(false);
        for o in 0..3 {
            any = any | pair.eq_lanes(R::splat(if m == 0 { 3 * k + o } else { 3 * o + k } as f64));
        }
        any
    };
    let pick = |v: &[R; 3], m: usize| R::select(is(0, m), v[0], R::select(is(1, m), v[1], v[2]));
    let (axis_a, axis_b) = (pick(&[zero, one, R::splat(2.0)], 0), pick(&[zero, one, R::splat(2.0)], 1));
    let (best_down, best_up, slope_a, slope_b) = (pick(&down, 0), pick(&up, 1), pick(&ad, 0), pick(&ad, 1));
    let x = (best_down - best_up) / (slope_b + slope_a);
    let mx = top(x);
    let crossing = !end & x.gt(zero) & x.lt(one) & mx.lt(v);
    s = R::select(crossing, x, s);
    v = R::select(crossing, mx, v);
    // A flat minimum: where a face parallel to the segment (some d_i = 0) is on
    // top, the middle of the interval where every face function is at most v.
    let mut parallel = <R::Mask as Mask>::splat(false);
    for &di in &dd {
        parallel = parallel | di.eq_lanes(zero);
    }
    let lone = dd[0].eq_lanes(zero) & dd[1].eq_lanes(zero) & dd[2].eq_lanes(zero);
    let mut flat = parallel & !lone & v.lt(zero);
    if flat.any() {
        let (mut lo, mut hi) = (zero, one);
        for j in 0..6 {
            let bound = (v - c[j]) / e[j];
            hi = R::select(e[j].gt(zero), hi.min(bound), hi);
            lo = R::select(e[j].lt(zero), lo.max(bound), lo);
        }
        let mid = R::splat(0.5) * (lo + hi);
        let (vm, km) = top_face(mid);
        let mut on_top = <R::Mask as Mask>::splat(false);
        for (j, &ej) in e.iter().enumerate() {
            on_top = on_top | (km.eq_lanes(R::splat(j as f64)) & ej.eq_lanes(zero));
        }
        flat = flat & hi.gt(lo) & on_top;
        s = R::select(flat, mid, s);
        v = R::select(flat, vm, v);
    }
    // At a crossing of two axes' faces (a ridge), g is the combination of their
    // normals that is normal to the segment; elsewhere, and where opposite faces
    // are equally near (a saddle, where that combination vanishes), the normal of
    // the face on top at s.
    let ridge = crossing & !flat & !axis_a.eq_lanes(axis_b) & v.lt(zero);
    let lambda = slope_b / (slope_b + slope_a);
    let (_, face) = top_face(s);
    let mut g = [zero; 3];
    for (i, g) in g.iter_mut().enumerate() {
        let (axis, sign) = (R::splat(i as f64), R::select(dd[i].gt(zero), one, -one));
        let combined = R::select(axis_a.eq_lanes(axis), -sign, zero) * lambda
            + R::select(axis_b.eq_lanes(axis), sign, zero) * (one - lambda);
        let (plus, minus) = (face.eq_lanes(R::splat((2 * i) as f64)), face.eq_lanes(R::splat((2 * i + 1) as f64)));
        *g = R::select(ridge, combined, R::select(plus, one, R::select(minus, -one, zero)));
    }
    (s, v, R::V3::new(g[0], g[1], g[2]))
}

/// A lower bound of how far the segment `pa + s d`, `s` in [0, 1], lies outside
/// the box of half extents `h` (body axes), positive when it lies wholly outside
/// one face plane: the largest over the faces of the face function
/// `f_j(s) = c_j + e_j s` of [`box_deepest`] at the nearer end, computed as it
/// computes them. Then every `f_j(s)` it evaluates for that face is at least
/// this (the rounding of `c_j + e_j s` is monotone in `s`), so its `phi` is: a
/// miss, found with six tests instead of the search.
#[inline(always)]
fn box_clearance<R: Real>(h: DVec3, pa: R::V3, d: R::V3) -> R {
    let (p, dd) = ([pa.x(), pa.y(), pa.z()], [d.x(), d.y(), d.z()]);
    let mut clear = R::splat(f64::NEG_INFINITY);
    for i in 0..3 {
        let hi = R::splat(h[i]);
        let (up, down) = (p[i] - hi, -p[i] - hi);
        clear = clear.max(up.min(up + dd[i])).max(down.min(down + -dd[i]));
    }
    clear
}

/// glam's `DQuat * DVec3` in lanes, operation by operation (the same bits in
/// every lane as the scalar rotation).
#[inline(always)]
fn rotate<R: Real>(q: DQuat, v: R::V3) -> R::V3 {
    let b = DVec3::new(q.x, q.y, q.z);
    let (k, w2) = (R::splat(q.w * q.w - b.dot(b)), R::splat(q.w * 2.0));
    let (bx, by, bz) = (R::splat(b.x), R::splat(b.y), R::splat(b.z));
    let (x, y, z) = (v.x(), v.y(), v.z());
    let t = (x * bx + y * by + z * bz) * R::splat(2.0);
    let (cx, cy, cz) = (by * z - y * bz, bz * x - z * bx, bx * y - x * by);
    R::V3::new(x * k + bx * t + cx * w2, y * k + by * t + cy * w2, z * k + bz * t + cz * w2)
}

/// The narrow phase of a box for the segments whose ends lie at `oa` and `ob`
/// from its centre (world axes), `to_body` the inverse of its `orientation`:
/// [`box_clearance`] of the segment in body axes, and its deepest point
/// ([`box_deepest`]) as `s`, `phi`, the world normal and the depth's gradient
/// length. One flight's segments in lanes: [`box_narrow_x4`].
#[inline(always)]
fn box_narrow<R: Real>(h: DVec3, to_body: DQuat, orientation: DQuat, oa: R::V3, ob: R::V3) -> (R, R, R, R::V3, R) {
    let (pa, pb) = (rotate::<R>(to_body, oa), rotate::<R>(to_body, ob));
    let d = pb - pa;
    let clear = box_clearance::<R>(h, pa, d);
    let (s, phi, g) = box_deepest::<R>(h, pa, d);
    let gl = g.length();
    (clear, s, phi, rotate::<R>(orientation, g / gl), gl)
}

/// [`box_narrow`] in four lanes, with AVX2 where the machine has it.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn box_narrow_x4(
    h: DVec3,
    to_body: DQuat,
    orientation: DQuat,
    oa: V3<F64x<4>>,
    ob: V3<F64x<4>>,
) -> (F64x<4>, F64x<4>, F64x<4>, V3<F64x<4>>, F64x<4>) {
    box_narrow::<F64x<4>>(h, to_body, orientation, oa, ob)
}

/// What a candidate for the deepest point of a segment in a cylinder is.
#[derive(Clone, Copy, PartialEq)]
enum CylinderPoint {
    /// An end of the segment.
    End,
    /// The point nearest the axis.
    Radial,
    /// Where the segment crosses the mid-plane `z = 0` (the end caps equally near).
    Middle,
    /// Where the side's distance meets the end cap `sigma z = h`'s.
    Rim(f64),
}

/// The deepest point of the segment `pa + s d`, `s` in [0, 1], in a cylinder of
/// `radius` and `half_length` along body z: `(s, phi, g)`, exact (as
/// [`box_deepest`]).
///
/// `phi >= m = max(rho - R, |z| - h)` everywhere, with equality inside. Along the
/// segment `rho(s) - R` is convex (the distance from a line) and `|z(s)| - h` is
/// two affine pieces, so the minimum of `m` lies at an end, at the point nearest
/// the axis, at `z = 0`, or where `rho(s) = sigma z(s) - h + R` (a quadratic in
/// `s` once squared: at most 4 points); all of them are tried. A segment parallel
/// to the deepest surface (an end cap, or the side when it runs along the axis)
/// takes the middle of its flat part. On the rim, `g` is the combination of the
/// side's and the cap's normals that is normal to the segment.
fn cylinder_deepest(radius: f64, half_length: f64, pa: DVec3, d: DVec3) -> (f64, f64, DVec3) {
    let shape = Shape::Cylinder { radius, half_length };
    // m at s, and whether an end cap is on top there (else the side).
    let m = |s: f64| -> (f64, bool) {
        let p = pa + d * s;
        let (dr, dz) = ((p.x * p.x + p.y * p.y).sqrt() - radius, p.z.abs() - half_length);
        if dr > dz {
            (dr, false)
        } else {
            (dz, true)
        }
    };
    if d == DVec3::ZERO {
        let (phi, n) = shape.distance(pa);
        return (0.0, phi, n); // a lone node
    }
    let (a_xy, e_xy) = (pa.x * pa.x + pa.y * pa.y, d.x * d.x + d.y * d.y);
    let ae = pa.x * d.x + pa.y * d.y;
    let mut candidates = [(f64::NAN, CylinderPoint::End); 6];
    let mut count = 0;
    let mut push = |s: f64, kind: CylinderPoint| {
        if s > 0.0 && s < 1.0 {
            candidates[count] = (s, kind);
            count += 1;
        }
    };
    if e_xy > 0.0 {
        push(-ae / e_xy, CylinderPoint::Radial);
    }
    if d.z != 0.0 {
        push(-pa.z / d.z, CylinderPoint::Middle);
    }
    for sigma in [1.0, -1.0] {
        // rho(s)^2 = (w0 + w1 s)^2: A s^2 + 2 B s + C = 0.
        let (w0, w1) = (sigma * pa.z - half_length + radius, sigma * d.z);
        let (qa, qb, qc) = (e_xy - w1 * w1, ae - w0 * w1, a_xy - w0 * w0);
        if qa == 0.0 {
            if qb != 0.0 {
                push(-qc / (2.0 * qb), CylinderPoint::Rim(sigma));
            }
            continue;
        }
        let disc = qb * qb - qa * qc;
        if disc >= 0.0 {
            // The two roots without cancellation.
            let q = -(qb + disc.sqrt().copysign(qb));
            push(q / qa, CylinderPoint::Rim(sigma));
            if q != 0.0 {
                push(qc / q, CylinderPoint::Rim(sigma));
            }
        }
    }
    let (mut s, mut v, mut kind) = (0.0, m(0.0).0, CylinderPoint::End);
    let m1 = m(1.0).0;
    if m1 < v {
        (s, v) = (1.0, m1);
    }
    for &(x, k) in &candidates[..count] {
        let mx = m(x).0;
        if mx < v {
            (s, v, kind) = (x, mx, k);
        }
    }
    let normal = |s: f64| shape.distance(pa + d * s).1;
    if v >= 0.0 {
        return (s, v, normal(s)); // no point inside
    }
    // A flat minimum: the interval where both the side's and the caps' distances
    // are at most v, when the one on top in its middle is parallel to the segment.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    if d.z != 0.0 {
        let (z0, z1) = ((-(v + half_length) - pa.z) / d.z, ((v + half_length) - pa.z) / d.z);
        (lo, hi) = (lo.max(z0.min(z1)), hi.min(z0.max(z1)));
    }
    if e_xy > 0.0 {
        let rr = (v + radius) * (v + radius);
        let disc = ae * ae - e_xy * (a_xy - rr);
        if disc >= 0.0 {
            let root = disc.sqrt();
            (lo, hi) = (lo.max((-ae - root) / e_xy), hi.min((-ae + root) / e_xy));
        } else {
            hi = lo; // rounding: no interval
        }
    }
    if hi > lo {
        let mid = 0.5 * (lo + hi);
        let (vm, cap) = m(mid);
        if (cap && d.z == 0.0) || (!cap && e_xy == 0.0) {
            return (mid, vm, normal(mid));
        }
    }
    let p = pa + d * s;
    let rho = (p.x * p.x + p.y * p.y).sqrt();
    let radial = if rho > 0.0 { DVec3::new(p.x / rho, p.y / rho, 0.0) } else { DVec3::X };
    match kind {
        CylinderPoint::Radial if !m(s).1 => (s, v, radial),
        CylinderPoint::Rim(sigma) => {
            // The side's and the cap's slopes along the segment, of opposite signs
            // at a minimum on the rim.
            let (n_cap, e_side, e_cap) = (DVec3::Z * sigma, radial.dot(d), sigma * d.z);
            if e_side * e_cap < 0.0 {
                let (down, up, e_down, e_up) =
                    if e_side < 0.0 { (radial, n_cap, e_side, e_cap) } else { (n_cap, radial, e_cap, e_side) };
                let lambda = e_up / (e_up - e_down);
                (s, v, down * lambda + up * (1.0 - lambda))
            } else {
                (s, v, normal(s))
            }
        }
        // An end, or the mid-plane (the caps equally near, a saddle: keep a normal).
        _ => (s, v, normal(s)),
    }
}

impl TargetPose<'_> {
    /// The deepest point of the body-axes segment `pa + s (pb - pa)`: `(s, phi, g)`,
    /// with `g` the gradient of `phi` there along the segment's normal plane (the
    /// outward unit normal, but on a ridge a shorter combination of two).
    fn deepest(&self, pa: DVec3, pb: DVec3) -> (f64, f64, DVec3) {
        let d = pb - pa;
        match *self.shape {
            Shape::Sphere { .. } => {
                let l2 = d.length_squared();
                let s = if l2 > 0.0 { (-pa.dot(d) / l2).clamp(0.0, 1.0) } else { 0.0 };
                let (phi, n) = self.shape.distance(pa + d * s);
                (s, phi, n)
            }
            Shape::Box { half_extents } => box_deepest::<f64>(half_extents, pa, d),
            Shape::Cylinder { radius, half_length } => cylinder_deepest(radius, half_length, pa, d),
        }
    }

    /// The contacts of a net: its `segments` as (a, b) node pairs with their end
    /// nodes `segment_nodes`, node positions and velocities (m, m/s) and inverse
    /// masses (1/kg, 0 = fixed) by node index, the lone nodes (no segment) after.
    /// Only the segments of the broad phase's list are looked at (those within
    /// `(1 + BROAD_MARGIN) r` of the centre when it was made; it is made again
    /// once a node has moved `BROAD_MARGIN r / 2` relative to the centre). For a
    /// sphere, those away from it are skipped by two tests against it that need
    /// no square root: the segment's own bounding sphere, then its distance from
    /// the centre. A box or a cylinder skips the segments whose clearance at
    /// their last test the ends have not yet used up (`Candidates`), and tests the
    /// rest: its face planes (a box), a Lipschitz bound (a cylinder), then the
    /// deepest point; a segment found clear keeps that clearance, whether it lies
    /// inside the bounding sphere or not. The result is that of testing every
    /// segment.
    #[allow(clippy::too_many_arguments)]
    pub fn contacts(
        &self,
        law: &ContactLaw,
        segments: &[(u32, u32)],
        segment_nodes: &[u32],
        lone: &[u32],
        position: impl Fn(usize) -> DVec3,
        velocity: impl Fn(usize) -> DVec3,
        inverse_mass: impl Fn(usize) -> f64,
        out: &mut ContactSet,
    ) {
        out.points.clear();
        out.body_force = ContactForce::default();
        out.body_torque = ContactForce::default();
        out.elastic_energy = 0.0;
        let b = self.body;
        let r = self.shape.bounding_radius();
        // The candidate list: kept while no node has moved half the margin
        // relative to the centre since it was built (no segment outside it can
        // then come within r), else built again.
        let mut list = std::mem::take(&mut out.candidates);
        let margin = BROAD_MARGIN * r;
        let shift = b.position - list.centre;
        let limit = 0.25 * margin * margin;
        let fits = list.radius == r
            && list.shape == Some(*self.shape)
            && list.count == segments.len()
            && list.nodes.len() == segment_nodes.len();
        // The farthest any node has moved relative to the centre since the list was
        // built: bounded by that at the last check of every node and the travel
        // since, while that bound keeps the list valid and the travel is within
        // `TRAVEL_UNCHECKED` of the margin, for at most `PASSES_UNCHECKED` passes;
        // else found by a check of every node (squared; without a branch: NaN
        // counts as too far).
        let since = self.travel - list.checked_travel; // NaN when either is infinite
        let bound = list.checked + since;
        let trusted = fits
            && since >= 0.0
            && since <= TRAVEL_UNCHECKED * margin
            && bound <= 0.5 * margin
            && list.unchecked < PASSES_UNCHECKED;
        let (valid, farthest) = if trusted {
            list.unchecked += 1;
            (true, bound)
        } else {
            let farthest = farthest_squared(segment_nodes, &list.nodes, &position, shift);
            (list.checked, list.checked_travel, list.unchecked) = (farthest.sqrt(), self.travel, 0);
            list.checks += 1;
            (fits && farthest <= limit, farthest.sqrt())
        };
        // Since the list was built, now (nothing, when it is built again below).
        let farthest = if valid { farthest } else { 0.0 };
        if !valid {
            let far = (r + margin) * (r + margin);
            list.segments.clear();
            for (j, &(a, bn)) in segments.iter().enumerate() {
                let (ra, d) = (position(a as usize) - b.position, position(bn as usize) - position(a as usize));
                let l2 = d.length_squared();
                let s = if l2 > 0.0 { (-ra.dot(d) / l2).clamp(0.0, 1.0) } else { 0.0 };
                if (ra + d * s).length_squared() < far {
                    list.segments.push(j as u32);
                }
            }
            list.nodes.clear();
            list.nodes.extend(segment_nodes.iter().map(|&i| position(i as usize)));
            list.clearance.clear();
            list.clearance.resize(list.segments.len(), Clearance::default());
            list.wake.clear();
            list.wake.resize(list.segments.len(), f64::NEG_INFINITY);
            list.reach.clear();
            list.reach.resize(list.segments.len(), 0.0);
            (list.orientation, list.turned) = (b.orientation, 0.0);
            (list.checked, list.checked_travel, list.unchecked) = (0.0, self.travel, 0);
            (list.centre, list.radius, list.count) = (b.position, r, segments.len());
            list.shape = Some(*self.shape);
        }
        let to_body: DQuat = b.orientation.inverse();
        let im_body = if self.fixed { 0.0 } else { 1.0 / self.mass.mass };
        let omega = if self.fixed { DVec3::ZERO } else { b.omega_world(self.mass) };
        let radius = if let Shape::Sphere { radius } = *self.shape { radius } else { 0.0 };
        // The contact of a segment (or lone node, `a == bn`) at its deepest point:
        // `s`, `phi` there, the world normal `n` and the depth's gradient length.
        let mut add = |a: u32, bn: u32, xa: DVec3, xb: DVec3, found: Found| {
            let (s, phi, n, gl) = match found {
                Found::Sphere(s, q) => {
                    let l = q.length();
                    (s, l - radius, if l > 0.0 { q * (1.0 / l) } else { DVec3::Z }, 1.0)
                }
                Found::Solid(s, phi, n, gl) => (s, phi, n, gl),
            };
            if phi >= 0.0 {
                return;
            }
            let (ia, ib) = (inverse_mass(a as usize), inverse_mass(bn as usize));
            let inv = if a == bn { ia + im_body } else { (1.0 - s) * (1.0 - s) * ia + s * s * ib + im_body };
            if inv == 0.0 {
                return; // nothing here can move
            }
            let depth = -phi;
            let p = xa + (xb - xa) * s;
            let v_net = if a == bn {
                velocity(a as usize)
            } else {
                velocity(a as usize) * (1.0 - s) + velocity(bn as usize) * s
            };
            let arm = p - b.position;
            let v_body = if self.fixed { DVec3::ZERO } else { b.velocity + omega.cross(arm) };
            // The elastic force k delta g: the gradient of k delta^2 / 2.
            let (elastic, damping, friction) = law.parts(depth * gl, n, v_net - v_body, 1.0 / inv);
            let f = ContactForce { elastic: n * elastic, damping: n * damping, friction };
            out.body_force.elastic -= f.elastic;
            out.body_force.damping -= f.damping;
            out.body_force.friction -= f.friction;
            // The normal parts' torques share arm x n.
            let an = arm.cross(n);
            out.body_torque.elastic -= an * elastic;
            out.body_torque.damping -= an * damping;
            out.body_torque.friction -= arm.cross(f.friction);
            out.elastic_energy += 0.5 * law.stiffness * depth * depth;
            out.points.push(ContactPoint { a, b: bn, s, depth, force: f });
        };
        // The segments that reach the law, with their deepest point.
        let mut hits = std::mem::take(&mut out.hits);
        hits.clear();
        if let Shape::Sphere { radius } = *self.shape {
            // A sphere is the same in every orientation: it works in the world
            // frame, and the broad phase's distance test is its exact test, which
            // finds the deepest point.
            near_segments(&list.segments, segments, &position, b.position, radius, &mut hits);
        } else {
            // A box or a cylinder: the candidates whose clearance the ends may have
            // used up, within the bounding sphere, through the narrow phase.
            let (q, q0) = (b.orientation, list.orientation);
            list.turned += 2.0 * (q - q0).length().min((q + q0).length());
            list.orientation = q;
            let c = b.position;
            let turned = list.turned;
            // A candidate's clearance and hit from its narrow phase.
            let settle = |w: &mut Clearance,
                          narrow: Narrow,
                          (a, bn): (u32, u32),
                          (oa, ob): (DVec3, DVec3),
                          hits: &mut Vec<(u32, u32, Found)>| {
                w.clear = match narrow {
                    Narrow::Clear(phi) | Narrow::Deepest(Found::Solid(_, phi, _, _)) if phi > 0.0 => {
                        phi - CLEARANCE_TOLERANCE
                    }
                    _ => 0.0,
                };
                if w.clear > 0.0 {
                    (w.offset_a, w.offset_b) = (oa, ob);
                    // The larger length: the square root of the larger square (the
                    // same bits, as the root is monotone and correctly rounded).
                    w.reach = oa.length_squared().max(ob.length_squared()).sqrt();
                    (w.turned, w.moved) = (turned, farthest);
                }
                // Only a point inside reaches the law (`add` takes no other).
                if let Narrow::Deepest(found @ Found::Solid(_, phi, _, _)) = narrow {
                    if phi < 0.0 {
                        hits.push((a, bn, found));
                    }
                }
            };
            let boxed = matches!(self.shape, Shape::Box { .. });
            let mut tests = std::mem::take(&mut out.tests);
            tests.clear();
            // An end has moved no more than `farthest + w.moved` since the
            // candidate's test (both relative to the centre when the list was
            // built): within its budget it is skipped without its ends. One scan
            // of two arrays (`Clearance::wake`), without a branch, leaves the
            // others' indices.
            let mut awake = std::mem::take(&mut out.awake);
            awake.clear();
            awake.resize(list.segments.len(), 0);
            let mut woken = 0;
            for (i, (&wake, &reach)) in list.wake.iter().zip(&list.reach).enumerate() {
                awake[woken] = i as u32;
                let asleep = farthest + turned * reach < wake; // false for a NaN: awake
                woken += usize::from(!asleep);
            }
            awake.truncate(woken);
            for &i in &awake {
                let (w, j) = (&mut list.clearance[i as usize], list.segments[i as usize]);
                let budget = w.clear - (turned - w.turned) * w.reach;
                let (a, bn) = segments[j as usize];
                let (xa, xb) = (position(a as usize), position(bn as usize));
                let (oa, ob) = (xa - c, xb - c);
                if w.clear > 0.0 {
                    let moved = (oa - w.offset_a).length_squared().max((ob - w.offset_b).length_squared());
                    if budget > 0.0 && moved < budget * budget {
                        continue; // it cannot have reached the target
                    }
                }
                // No bounding-sphere test: the narrow phase's clearance (a positive
                // `phi`, or a lower bound of it) also rejects a segment outside the
                // sphere, and keeps it asleep while its ends cannot have crossed that
                // clearance, which is mostly larger than the sphere's.
                if boxed && a != bn {
                    tests.push((i, a, bn, oa, ob));
                    continue;
                }
                let narrow = self.narrow(to_body, oa, ob, a == bn);
                settle(w, narrow, (a, bn), (oa, ob), &mut hits);
                (list.wake[i as usize], list.reach[i as usize]) = w.wake();
            }
            out.awake = awake;
            // A box's narrow phase four segments at a time (box_narrow_x4), in the
            // candidates' order.
            for chunk in tests.chunks(4) {
                let narrow = self.box_narrow_chunk(to_body, chunk);
                for (&(i, a, bn, oa, ob), narrow) in chunk.iter().zip(narrow) {
                    let w = &mut list.clearance[i as usize];
                    settle(w, narrow, (a, bn), (oa, ob), &mut hits);
                    (list.wake[i as usize], list.reach[i as usize]) = w.wake();
                }
            }
            out.tests = tests;
        }
        // Then the lone nodes within the bounding sphere, in one stream (one call
        // of `add`, which the compiler then inlines).
        let segment_hits =
            hits.iter().map(|&(a, bn, found)| (a, bn, position(a as usize), position(bn as usize), found));
        let lone_hits = lone.iter().filter_map(|&i| {
            let x = position(i as usize);
            let o = x - b.position;
            if o.length_squared() > r * r {
                return None;
            }
            let found = if let Shape::Sphere { .. } = *self.shape {
                let (s, phi, g) = self.deepest(o, o);
                let gl = g.length();
                Found::Solid(s, phi, g / gl, gl)
            } else {
                match self.narrow(to_body, o, o, true) {
                    Narrow::Deepest(found) => found,
                    Narrow::Clear(_) => return None,
                }
            };
            Some((i, i, x, x, found))
        });
        for (a, bn, xa, xb, found) in segment_hits.chain(lone_hits) {
            add(a, bn, xa, xb, found);
        }
        out.hits = hits;
        out.candidates = list;
    }

    /// The narrow phase of a box or a cylinder for the segment whose ends lie at
    /// `oa` and `ob` from the centre (world axes; `lone`: a lone node, `oa == ob`),
    /// `to_body` the inverse of the body's orientation.
    #[inline]
    fn narrow(&self, to_body: DQuat, oa: DVec3, ob: DVec3, lone: bool) -> Narrow {
        if let Shape::Box { half_extents } = *self.shape {
            let (clear, s, phi, n, gl) = box_narrow::<f64>(half_extents, to_body, self.body.orientation, oa, ob);
            return if clear > 0.0 { Narrow::Clear(clear) } else { Narrow::Deepest(Found::Solid(s, phi, n, gl)) };
        }
        let (pa, pb) = (to_body * oa, to_body * ob);
        match *self.shape {
            Shape::Cylinder { .. } if !lone => {
                // Lipschitz test: phi >= (phi_a + phi_b - l) / 2 along the segment.
                let l = (pb - pa).length();
                let (fa, fb) = (self.shape.distance(pa).0, self.shape.distance(pb).0);
                if fa + fb - l > 0.0 {
                    return Narrow::Clear(0.5 * (fa + fb - l));
                }
            }
            _ => {}
        }
        let (s, phi, g) = self.deepest(pa, pb);
        let gl = g.length();
        Narrow::Deepest(Found::Solid(s, phi, self.body.orientation * (g / gl), gl))
    }

    /// [`TargetPose::narrow`] of a box for up to four segments (not lone nodes),
    /// `(index, a, b, offset of a, offset of b)`, in four lanes: the same bits.
    fn box_narrow_chunk(&self, to_body: DQuat, chunk: &[(u32, u32, u32, DVec3, DVec3)]) -> [Narrow; 4] {
        let Shape::Box { half_extents } = *self.shape else { unreachable!("a box's chunk") };
        let lane = |k: usize| chunk[k.min(chunk.len() - 1)];
        let ends = |end: fn(&(u32, u32, u32, DVec3, DVec3)) -> DVec3| {
            let v = |k: usize| end(&lane(k));
            V3::new(F64x::from_fn(|k| v(k).x), F64x::from_fn(|k| v(k).y), F64x::from_fn(|k| v(k).z))
        };
        let (oa, ob) = (ends(|t| t.3), ends(|t| t.4));
        let (clear, s, phi, n, gl) = box_narrow_x4(half_extents, to_body, self.body.orientation, oa, ob);
        std::array::from_fn(|k| {
            if clear.lane(k) > 0.0 {
                Narrow::Clear(clear.lane(k))
            } else {
                Narrow::Deepest(Found::Solid(s.lane(k), phi.lane(k), n.lane(k), gl.lane(k)))
            }
        })
    }
}

/// The point nearest `centre` of the segment `xa`-`xb`, when it comes within `r`
/// of it: `(s, offset from the centre)`.
/// First |m - X| > r + l/2 is out, tested as |m - X|^2 > 2 r^2 + l^2 / 2
/// (>= (r + l/2)^2), m the segment's middle; then the segment's squared distance
/// from the centre against r^2 (exact for a sphere, and no square root). With
/// t = -ra . d, inside the segment |q|^2 = |ra|^2 - t^2 / l^2, tested multiplied
/// by l^2: the division only for a segment that passes.
#[inline(always)]
fn nearest_within(xa: DVec3, xb: DVec3, centre: DVec3, r: f64) -> Option<(f64, DVec3)> {
    let m = (xa + xb) * 0.5 - centre;
    let d = xb - xa;
    let l2 = d.length_squared();
    if m.length_squared() > 2.0 * r * r + 0.5 * l2 {
        return None;
    }
    let ra = xa - centre;
    let t = -ra.dot(d);
    let (s, q) = if t <= 0.0 || l2 == 0.0 {
        (0.0, ra)
    } else if t >= l2 {
        (1.0, ra + d)
    } else {
        if ra.length_squared() * l2 - t * t >= r * r * l2 {
            return None;
        }
        let s = t / l2;
        (s, ra + d * s)
    };
    (q.length_squared() < r * r).then_some((s, q))
}

/// The largest of `|x_i - x0_i - shift|^2` over the nodes `nodes` (positions by
/// `position`) and their positions `x0` when the list was built, m^2; infinite
/// when one is NaN. Meaningful only when `x0` is as long as `nodes` (else the
/// caller builds the list again and does not use it). Four running maxima and a running sum (NaN if any term is)
/// keep the loop free of branches and of one long chain of dependent selects;
/// the maximum is exact, so the order does not change it.
#[inline]
fn farthest_squared(nodes: &[u32], x0: &[DVec3], position: impl Fn(usize) -> DVec3, shift: DVec3) -> f64 {
    let d = |i: u32, x0: DVec3| (position(i as usize) - x0 - shift).length_squared();
    let (mut m, mut sum) = ([0.0f64; 4], [0.0f64; 4]);
    let (heads, tails) = (nodes.chunks_exact(4), x0.chunks_exact(4));
    let (rest, rest0) = (heads.remainder(), tails.remainder());
    for (i, x) in heads.zip(tails) {
        for k in 0..4 {
            let dk = d(i[k], x[k]);
            m[k] = if dk > m[k] { dk } else { m[k] };
            sum[k] += dk;
        }
    }
    for (k, (&i, &x)) in rest.iter().zip(rest0).enumerate() {
        let dk = d(i, x);
        m[k] = if dk > m[k] { dk } else { m[k] };
        sum[k] += dk;
    }
    let largest = m[0].max(m[1]).max(m[2].max(m[3]));
    if (sum[0] + sum[1] + sum[2] + sum[3]).is_nan() {
        f64::INFINITY
    } else {
        largest
    }
}

/// The `candidates` (indices into `segments`) that come within `radius` of
/// `centre`, a sphere's, into `hits` with their point nearest the centre
/// ([`nearest_within`]). A loop of its own, apart from the contacts' arithmetic.
#[inline(never)]
fn near_segments(
    candidates: &[u32],
    segments: &[(u32, u32)],
    position: &impl Fn(usize) -> DVec3,
    centre: DVec3,
    radius: f64,
    hits: &mut Vec<(u32, u32, Found)>,
) {
    for &j in candidates {
        let (a, bn) = segments[j as usize];
        let (xa, xb) = (position(a as usize), position(bn as usize));
        if let Some((s, q)) = nearest_within(xa, xb, centre, radius) {
            hits.push((a, bn, Found::Sphere(s, q)));
        }
    }
}

/// Adds the contacts' forces to the nodes: `1 - s` of each to `a`, `s` to `b`.
pub fn add_to_nodes(set: &ContactSet, mut add: impl FnMut(usize, DVec3)) {
    for c in &set.points {
        let f = c.force.total();
        if c.a == c.b {
            add(c.a as usize, f);
        } else {
            add(c.a as usize, f * (1.0 - c.s));
            add(c.b as usize, f * c.s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body at rest at the origin, in world axes.
    fn body_at_rest() -> RigidBody {
        RigidBody {
            position: DVec3::ZERO,
            velocity: DVec3::ZERO,
            orientation: DQuat::IDENTITY,
            momentum_body: DVec3::ZERO,
        }
    }

    /// The clearances leave the passes' result exactly that of testing every
    /// segment: a net of 14 x 14 nodes about a box and about a cylinder, breathing
    /// in and out across its surface, turning about another axis than the body
    /// or neither turning, gives over 3000 passes the same contacts, forces and energy as a
    /// fresh set (no list, no clearances) at every pass; and the clearances are
    /// in use (at least a third of the candidates have one as a pass begins).
    #[test]
    fn clearances_leave_the_contacts_those_of_testing_every_segment() {
        let law = ContactLaw { stiffness: 1000.0, damping_ratio: 0.5, friction: 0.3 };
        let mass = MassProperties { mass: 400.0, inertia: DVec3::new(100.0, 150.0, 200.0) };
        let shapes =
            [Shape::Box { half_extents: DVec3::new(1.0, 0.8, 0.6) }, Shape::Cylinder { radius: 0.8, half_length: 1.0 }];
        for (shape, spin) in shapes.into_iter().flat_map(|s| [(s, 1.0), (s, 0.0)]) {
            let mut rng = crate::rng::Rng::new(5);
            let n = 14;
            // Each node: its direction from the centre, its distance to the surface
            // along it, and its offset and phase across the surface.
            let nodes: Vec<(DVec3, f64, f64, f64)> = (0..n * n)
                .map(|k| {
                    let (u, v) = ((k % n) as f64 / (n - 1) as f64, (k / n) as f64 / (n - 1) as f64);
                    let (lat, lon) = ((u - 0.5) * 2.8, v * 5.5);
                    let dir = DVec3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin());
                    let (mut lo, mut hi) = (0.0, 3.0);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        if shape.distance(dir * mid).0 < 0.0 {
                            lo = mid
                        } else {
                            hi = mid
                        }
                    }
                    (dir, lo, rng.uniform_in(-0.05, 0.15), rng.uniform_in(0.0, 6.0))
                })
                .collect();
            let mut segments = Vec::new();
            for k in 0..n * n {
                if k % n + 1 < n {
                    segments.push((k as u32, k as u32 + 1));
                }
                if k + n < n * n {
                    segments.push((k as u32, (k + n) as u32));
                }
            }
            let segment_nodes: Vec<u32> = (0..(n * n) as u32).collect();
            let mut kept = ContactSet::default();
            let (mut contacts, mut tests, mut skipped) = (0, 0, 0);
            let dt = 1e-3;
            // The nodes' travel relative to the centre: the sum over the passes of
            // the largest offset's change (what the flight's speed bound bounds).
            let (mut travel, mut last): (f64, Option<Vec<DVec3>>) = (0.0, None);
            for step in 0..3000 {
                let t = step as f64 * dt;
                let body = RigidBody {
                    position: DVec3::new(0.3 * t, -0.2 * t, 12.0 + 0.1 * t),
                    velocity: DVec3::new(0.3, -0.2, 0.1),
                    orientation: DQuat::from_scaled_axis(DVec3::new(0.3, 3.0, 0.2) * (spin * t))
                        * DQuat::from_euler(glam::EulerRot::XYZ, 0.2, 0.3, 0.5),
                    momentum_body: DVec3::new(10.0, 300.0, 5.0),
                };
                let net = DQuat::from_scaled_axis(DVec3::new(2.5, 0.0, 0.7) * (spin * t));
                let at = |k: usize, t: f64| {
                    let (dir, surface, offset, phase) = nodes[k];
                    body.position + net * (dir * (surface + offset + 0.1 * (2.0 * t + phase).sin()))
                };
                let position: Vec<DVec3> = (0..n * n).map(|k| at(k, t)).collect();
                let velocity: Vec<DVec3> = (0..n * n).map(|k| (at(k, t + 1e-6) - position[k]) * 1e6).collect();
                let offsets: Vec<DVec3> = position.iter().map(|&x| x - body.position).collect();
                if let Some(last) = &last {
                    let moved = offsets.iter().zip(last).map(|(o, l)| (*o - *l).length()).fold(0.0, f64::max);
                    travel += moved * (1.0 + 1e-12) + 1e-14;
                }
                last = Some(offsets);
                let pose = TargetPose { shape: &shape, mass: &mass, fixed: false, body: &body, travel };
                let before = kept.candidates.clearance.iter().filter(|w| w.clear > 0.0).count();
                let mut fresh = ContactSet::default();
                for set in [&mut kept, &mut fresh] {
                    let (x, v) = (|i| position[i], |i| velocity[i]);
                    pose.contacts(&law, &segments, &segment_nodes, &[], x, v, |_| 1.0, set);
                }
                assert_eq!(kept, fresh, "{shape:?} spin {spin}: pass {step}");
                // The quick test's arrays are those of the clearances they stand for.
                let list = &kept.candidates;
                for (k, w) in list.clearance.iter().enumerate() {
                    let (wake, reach) = w.wake();
                    assert_eq!((list.wake[k], list.reach[k]), (wake, reach), "{shape:?} spin {spin}: pass {step}");
                }
                contacts += kept.points.len();
                tests += kept.candidates.segments.len();
                skipped += before;
            }
            assert!(contacts > 100_000, "{shape:?} spin {spin}: {contacts} contacts");
            // The travel spares a third of the passes the check of every node at
            // the least (the net turning at 2.6 rad/s moves its nodes up to 5 mm
            // a pass, against the 18 mm of travel a check allows the box).
            let checks = kept.candidates.checks;
            assert!(3 * checks < 2 * 3000, "{shape:?} spin {spin}: every node checked in {checks} of 3000 passes");
            assert!(3 * skipped > tests, "{shape:?} spin {spin}: {skipped} of {tests} candidates with a clearance");
        }
    }

    /// A segment in the candidate list but outside the bounding sphere keeps the
    /// box's clearance (its `phi`, 0.5 m here, less the tolerance), so that it
    /// sleeps like any other clear segment, where a bounding-sphere test alone
    /// would leave it none and read its ends at every pass.
    #[test]
    fn a_segment_outside_the_bounding_sphere_keeps_its_clearance() {
        let law = ContactLaw { stiffness: 1000.0, damping_ratio: 0.5, friction: 0.3 };
        let mass = MassProperties { mass: 400.0, inertia: DVec3::new(100.0, 150.0, 200.0) };
        let shape = Shape::Box { half_extents: DVec3::new(1.0, 0.8, 0.6) };
        let body = RigidBody {
            position: DVec3::ZERO,
            velocity: DVec3::ZERO,
            orientation: DQuat::IDENTITY,
            momentum_body: DVec3::ZERO,
        };
        let pose = TargetPose { shape: &shape, mass: &mass, fixed: false, body: &body, travel: f64::INFINITY };
        // 1.5 m from the centre: outside the bounding radius sqrt(2) m, inside the
        // list's 1.1 sqrt(2) = 1.556 m.
        let x = [DVec3::new(1.5, -0.1, 0.0), DVec3::new(1.5, 0.1, 0.0)];
        let mut set = ContactSet::default();
        pose.contacts(&law, &[(0, 1)], &[0, 1], &[], |i| x[i], |_| DVec3::ZERO, |_| 1.0, &mut set);
        assert!(set.points.is_empty());
        assert_eq!(set.candidates.segments, [0], "the segment is a candidate");
        let clear = set.candidates.clearance[0].clear;
        assert!((clear - (0.5 - CLEARANCE_TOLERANCE)).abs() < 1e-12, "clearance {clear} m");
    }

    /// A set's clearances hold for the shape they were found for alone: a segment
    /// 0.1 m clear of a 1.6 x 2 x 1.2 m box lies inside a 2 x 1.6 x 1.2 m box of
    /// the same bounding radius, and the same set, passed the second box at the
    /// same state, finds its contact.
    #[test]
    fn clearances_are_dropped_for_another_shape() {
        let law = ContactLaw { stiffness: 1000.0, damping_ratio: 0.5, friction: 0.3 };
        let mass = MassProperties { mass: 400.0, inertia: DVec3::ONE };
        let body = body_at_rest();
        let position = [DVec3::new(0.9, -0.5, 0.0), DVec3::new(0.9, 0.5, 0.0)];
        let mut set = ContactSet::default();
        for (h, touching) in [(DVec3::new(0.8, 1.0, 0.6), 0), (DVec3::new(1.0, 0.8, 0.6), 1)] {
            let shape = Shape::Box { half_extents: h };
            let pose = TargetPose { shape: &shape, mass: &mass, fixed: true, body: &body, travel: f64::INFINITY };
            pose.contacts(&law, &[(0, 1)], &[0, 1], &[], |i| position[i], |_| DVec3::ZERO, |_| 1.0, &mut set);
            assert_eq!(set.points.len(), touching, "{h}");
        }
    }

    /// The face-plane test only rejects what `box_deepest` finds outside: over
    /// 20,000 random segments about a box (ends up to 2.5 half extents out, some
    /// of zero length), every segment it rejects has phi >= 0; and it rejects most
    /// of those that miss.
    #[test]
    fn box_face_test_rejects_only_misses() {
        let h = DVec3::new(1.0, 0.8, 0.6);
        let mut rng = crate::rng::Rng::new(11);
        let mut point = || DVec3::new(rng.uniform_in(-1.0, 1.0), rng.uniform_in(-1.0, 1.0), rng.uniform_in(-1.0, 1.0));
        let (mut rejected, mut misses, mut hits) = (0, 0, 0);
        for n in 0..20_000 {
            let pa = point() * h * 2.5;
            let pb = if n % 10 == 0 { pa } else { point() * h * 2.5 };
            let (_, phi, _) = box_deepest::<f64>(h, pa, pb - pa);
            let reject = box_clearance::<f64>(h, pa, pb - pa) > 0.0;
            assert!(!reject || phi >= 0.0, "rejected a contact: {pa} {pb} phi {phi}");
            if phi >= 0.0 {
                misses += 1;
                rejected += reject as usize;
            } else {
                hits += 1;
            }
        }
        assert!(hits > 1000 && misses > 1000, "{hits} hits, {misses} misses");
        assert!(rejected * 2 > misses, "rejected {rejected} of {misses} misses");
    }

    /// The list's check finds the largest squared motion (exact, in any order), at
    /// every remainder of its chunks of four, and infinity for a NaN anywhere.
    #[test]
    fn farthest_motion_is_the_largest_and_infinite_for_nan() {
        // Every count of nodes up to 10 (each remainder of the chunks of 4), the
        // nodes in reverse order, the largest motion at each place in turn, then
        // a NaN there.
        let shift = DVec3::new(0.1, -0.2, 0.3);
        for n in 0..=10usize {
            let nodes: Vec<u32> = (0..n as u32).rev().collect();
            let x0: Vec<DVec3> = (0..n).map(|k| DVec3::new(k as f64, 0.5 * k as f64, -1.0)).collect();
            for big in 0..n {
                // Node `nodes[k]` moves by `motion(k)` from `x0[k]`.
                let motion = |k: usize| DVec3::splat(if k == big { 2.0 } else { 0.01 * k as f64 });
                let mut x = vec![DVec3::ZERO; n];
                for (k, &i) in nodes.iter().enumerate() {
                    x[i as usize] = x0[k] + shift + motion(k);
                }
                let brute = (0..n).map(|k| (x[nodes[k] as usize] - x0[k] - shift).length_squared()).fold(0.0, f64::max);
                assert_eq!(farthest_squared(&nodes, &x0, |i| x[i], shift), brute);
                x[nodes[big] as usize].y = f64::NAN;
                assert_eq!(farthest_squared(&nodes, &x0, |i| x[i], shift), f64::INFINITY);
            }
            // No motion at all: nothing has moved.
            assert_eq!(farthest_squared(&nodes, &x0, |i| x0[n - 1 - i], DVec3::ZERO), 0.0);
        }
    }

    /// The marks count each node once, across many counts with one scratch, as a
    /// sort and dedup of the nodes does; a contact at an end counts that end only.
    #[test]
    fn node_count_with_marks_equals_sort_and_dedup() {
        let mut marks = NodeMarks::default();
        let mut rng = crate::rng::Rng::new(7);
        for round in 0..200 {
            let mut set = ContactSet::default();
            for _ in 0..rng.below(40) {
                let a = rng.below(30) as u32;
                let b = if rng.below(4) == 0 { a } else { rng.below(30) as u32 };
                let s = [0.0, 0.25, 1.0][rng.below(3)];
                set.points.push(ContactPoint { a, b, s, depth: 0.0, force: ContactForce::default() });
            }
            let mut nodes: Vec<u32> = Vec::new();
            for c in &set.points {
                if c.s < 1.0 {
                    nodes.push(c.a);
                }
                if c.s > 0.0 && c.b != c.a {
                    nodes.push(c.b);
                }
            }
            nodes.sort_unstable();
            nodes.dedup();
            assert_eq!(set.nodes_with(&mut marks), nodes.len(), "round {round}");
            assert_eq!(set.nodes(), nodes.len());
        }
    }

    #[test]
    fn distances_of_the_shapes() {
        let s = Shape::Sphere { radius: 1.0 };
        assert_eq!(s.distance(DVec3::new(0.0, 2.0, 0.0)), (1.0, DVec3::Y));
        let b = Shape::Box { half_extents: DVec3::new(1.0, 2.0, 3.0) };
        assert_eq!(b.distance(DVec3::new(0.0, 0.0, 2.5)), (-0.5, DVec3::Z));
        assert_eq!(b.distance(DVec3::new(-3.0, 0.0, 0.0)), (2.0, -DVec3::X));
        let (d, n) = b.distance(DVec3::new(2.0, 3.0, 0.0));
        assert!((d - 2f64.sqrt()).abs() < 1e-15 && (n - DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-15);
        let c = Shape::Cylinder { radius: 1.0, half_length: 2.0 };
        assert_eq!(c.distance(DVec3::new(0.0, 0.5, 0.0)), (-0.5, DVec3::Y));
        assert_eq!(c.distance(DVec3::new(0.0, 0.0, -2.5)), (0.5, -DVec3::Z));
    }

    /// The deepest point of a segment across a box's face: the segment runs
    /// parallel to it, and the deepest point is the middle of its flat part.
    #[test]
    fn deepest_point_of_a_segment_across_a_box() {
        let shape = Shape::Box { half_extents: DVec3::ONE };
        let mass = MassProperties { mass: 1.0, inertia: DVec3::ONE };
        let body = body_at_rest();
        let t = TargetPose { shape: &shape, mass: &mass, fixed: true, body: &body, travel: f64::INFINITY };
        // A segment bent over the top face at z = 0.9, from x = -3 to x = 5.
        let (s, phi, n) = t.deepest(DVec3::new(-3.0, 0.0, 0.9), DVec3::new(5.0, 0.0, 0.9));
        assert!((phi + 0.1).abs() < 1e-9, "{phi}");
        assert_eq!(n, DVec3::Z);
        // Flat along x in [-0.9, 0.9]: its middle.
        let x = -3.0 + 8.0 * s;
        assert!(x.abs() <= 1e-15, "{x}");
    }

    /// The smallest signed distance on the segment `pa + s d` by brute force: 4001
    /// evenly spaced samples, then 8 rounds that sample the two cells about the best
    /// sample so far at 401 points (each round shrinks the bracket 200-fold, to
    /// below 1e-16 of the segment; valid because `phi` of a convex body is convex
    /// along a line, so its minimum lies within a cell of the best sample).
    fn brute_force_min(shape: &Shape, pa: DVec3, d: DVec3) -> f64 {
        let f = |s: f64| shape.distance(pa + d * s).0;
        let (mut lo, mut hi, mut n) = (0.0f64, 1.0f64, 4000);
        let (mut best, mut at) = (f64::INFINITY, 0.0);
        for _ in 0..9 {
            let h = (hi - lo) / n as f64;
            for i in 0..=n {
                let s = (lo + h * i as f64).min(1.0);
                let v = f(s);
                if v < best {
                    (best, at) = (v, s);
                }
            }
            (lo, hi, n) = ((at - h).max(0.0), (at + h).min(1.0), 400);
        }
        best
    }

    use proptest::prelude::*;

    /// A segment against a box of half extents `h`: `kind` 0 has both ends inside,
    /// 1 one end inside, 2 both anywhere within three times the box, 3 the same but
    /// parallel to the z faces (a flat minimum); `u`, `w` in [-1, 1]^3 place them.
    fn box_segment(h: DVec3, kind: u8, u: DVec3, w: DVec3) -> (DVec3, DVec3) {
        match kind {
            0 => (u * h * 0.999, w * h * 0.999),
            1 => (u * h * 0.999, w * h * 3.0),
            2 => (u * h * 3.0, w * h * 3.0),
            _ => (u * h * 3.0, DVec3::new(w.x * h.x * 3.0, w.y * h.y * 3.0, u.z * h.z * 3.0)),
        }
    }

    fn unit_cube() -> impl Strategy<Value = DVec3> {
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y, z)| DVec3::new(x, y, z))
    }

    /// The checks of an exact deepest point `(s, phi, g)` of the segment `pa + s d`
    /// against [`brute_force_min`]: the depth within 1e-12 m, `phi` that of the
    /// point at `s`, and `g` the gradient of the segment's depth under a
    /// translation `t` (one-sided differences of the brute force at 1e-6 m, within
    /// 1e-6; where the depth has a kink, g . t lies between them). A segment that
    /// stays outside gives no contact (`phi >= 0`).
    fn check_deepest(
        shape: &Shape,
        pa: DVec3,
        d: DVec3,
        found: (f64, f64, DVec3),
        t: DVec3,
    ) -> Result<(), TestCaseError> {
        let (s, phi, g) = found;
        let reference = brute_force_min(shape, pa, d);
        prop_assert!((0.0..=1.0).contains(&s));
        if reference > 1e-12 {
            prop_assert!(phi >= 0.0, "outside, yet phi = {phi}");
            return Ok(());
        }
        if phi >= 0.0 {
            prop_assert!(reference >= -1e-12, "missed a depth of {reference}");
            return Ok(());
        }
        let at = shape.distance(pa + d * s).0;
        prop_assert!((at - phi).abs() <= 1e-12, "phi {phi} but {at} at s = {s}");
        prop_assert!((phi - reference).abs() <= 1e-12, "phi {phi}, brute force {reference}");
        let eps = 1e-6;
        let ahead = (brute_force_min(shape, pa + t * eps, d) - reference) / eps;
        let behind = (reference - brute_force_min(shape, pa - t * eps, d)) / eps;
        // Opposite faces equally near (a saddle on the plane through the centre
        // normal to g), where g keeps a face normal.
        let saddle = g.length() == 1.0 && s > 0.0 && s < 1.0 && (pa + d * s).dot(g).abs() < 1e-9;
        let gt = g.dot(t);
        if !saddle {
            prop_assert!(
                gt >= ahead.min(behind) - 1e-6 && gt <= ahead.max(behind) + 1e-6,
                "g {g} . t = {gt}, slopes {behind} and {ahead}"
            );
        }
        Ok(())
    }

    /// A segment against a cylinder of radius `r` and half length `h`: `kind` 0
    /// has both ends inside, 1 one end inside, 2 both anywhere within three times
    /// the cylinder, 3 the same but parallel to the end caps, 4 parallel to the
    /// axis (flat minima); `u`, `w` in [-1, 1]^3 place them.
    fn cylinder_segment(r: f64, h: f64, kind: u8, u: DVec3, w: DVec3) -> (DVec3, DVec3) {
        // 0.7 < 1 / sqrt 2: the square in the disc.
        let (inside, around) = (DVec3::new(0.7 * r, 0.7 * r, 0.999 * h), DVec3::new(3.0 * r, 3.0 * r, 3.0 * h));
        match kind {
            0 => (u * inside, w * inside),
            1 => (u * inside, w * around),
            2 => (u * around, w * around),
            3 => (u * around, DVec3::new(w.x, w.y, u.z) * around),
            _ => (u * around, DVec3::new(u.x, u.y, w.z) * around),
        }
    }

    /// `box_deepest` in four lanes returns the bits of one lane: 200,000 segments
    /// across boxes in body axes, among them segments with one end or both inside,
    /// segments parallel to a face or to an axis (flat minima), and lone nodes.
    /// The test can fail: a lane taking another branch than the scalar code
    /// changes bits here.
    #[test]
    fn box_deepest_in_lanes_returns_the_bits_of_one_lane() {
        let mut rng = crate::rng::Rng::new(17);
        let (mut ends, mut flats, mut ridges) = (0, 0, 0);
        for _ in 0..50_000 {
            let mut u = || DVec3::new(rng.uniform_in(-1.0, 1.0), rng.uniform_in(-1.0, 1.0), rng.uniform_in(-1.0, 1.0));
            let h = u().abs() * 1.8 + DVec3::splat(0.2);
            let segments: [(DVec3, DVec3); 4] = std::array::from_fn(|k| {
                let (a, b) = (u(), u());
                let (pa, mut pb) = box_segment(h, k as u8, a, b);
                match (a.x * 1e6) as i64 % 5 {
                    1 => pb.x = pa.x,
                    2 => (pb.x, pb.y) = (pa.x, pa.y),
                    3 => pb = pa,
                    _ => {}
                }
                (pa, pb - pa)
            });
            let lanes = |f: fn(&(DVec3, DVec3)) -> DVec3| {
                let v = |k: usize| f(&segments[k]);
                V3::new(F64x::<4>::from_fn(|k| v(k).x), F64x::from_fn(|k| v(k).y), F64x::from_fn(|k| v(k).z))
            };
            let (s, phi, g) = box_deepest::<F64x<4>>(h, lanes(|t| t.0), lanes(|t| t.1));
            for (k, &(pa, d)) in segments.iter().enumerate() {
                let one = box_deepest::<f64>(h, pa, d);
                let bits =
                    |(s, phi, g): (f64, f64, DVec3)| (s.to_bits(), phi.to_bits(), g.to_array().map(f64::to_bits));
                assert_eq!(bits((s.lane(k), phi.lane(k), g.lane(k))), bits(one), "h {h}, pa {pa}, d {d}");
                let (s, phi, g) = one;
                ends += (phi < 0.0 && (s == 0.0 || s == 1.0)) as usize;
                flats += (phi < 0.0 && d.to_array().contains(&0.0) && g.length() == 1.0 && s > 0.0 && s < 1.0) as usize;
                ridges += (phi < 0.0 && g.length() < 1.0) as usize;
            }
        }
        assert!(
            ends > 10_000 && flats > 1_000 && ridges > 10_000,
            "{ends} at an end, {flats} flat, {ridges} on a ridge"
        );
    }

    /// The box's narrow phase in four lanes returns the bits of the scalar one:
    /// 400,000 segments against turned boxes, among them segments with one end or
    /// both inside, segments parallel to a face or to an axis in body axes (the
    /// scalar path), and short ones near a corner. A miss is its `phi` alone (its
    /// point is not used). The test can fail: a lane computed in another order
    /// than the scalar code changes bits here.
    #[test]
    fn box_narrow_in_lanes_returns_the_bits_of_the_scalar_one() {
        let mut rng = crate::rng::Rng::new(29);
        let (mut inside, mut clear, mut ridges) = (0, 0, 0);
        let mass = MassProperties { mass: 1.0, inertia: DVec3::ONE };
        for round in 0..100_000 {
            let mut u = || DVec3::new(rng.uniform_in(-1.0, 1.0), rng.uniform_in(-1.0, 1.0), rng.uniform_in(-1.0, 1.0));
            let h = u().abs() * 1.8 + DVec3::splat(0.2);
            let q = DQuat::from_scaled_axis(u() * 3.0).normalize();
            let shape = Shape::Box { half_extents: h };
            let body = RigidBody { position: u(), velocity: DVec3::ZERO, orientation: q, momentum_body: DVec3::ZERO };
            let pose = TargetPose { shape: &shape, mass: &mass, fixed: false, body: &body, travel: f64::INFINITY };
            let to_body = q.inverse();
            let chunk: Vec<(u32, u32, u32, DVec3, DVec3)> = (0..4)
                .map(|k| {
                    let (a, b) = (u(), u());
                    let (pa, mut pb) = box_segment(h, ((round + k) % 4) as u8, a, b);
                    match (round + k) % 11 {
                        4 => pb.x = pa.x,
                        5 => (pb.x, pb.y) = (pa.x, pa.y),
                        6 => pb = pa + (pb - pa) * 1e-3,
                        _ => {}
                    }
                    // Offsets from the centre in world axes.
                    (k as u32, 0, 1, q * pa, q * pb)
                })
                .collect();
            let lanes = pose.box_narrow_chunk(to_body, &chunk);
            for (t, lane) in chunk.iter().zip(lanes) {
                let scalar = pose.narrow(to_body, t.3, t.4, false);
                let bits = |n: Narrow| match n {
                    Narrow::Clear(x) => (0, x.to_bits(), None),
                    Narrow::Deepest(Found::Solid(s, phi, n, gl)) => {
                        let point = (phi < 0.0).then_some((s.to_bits(), n.to_array().map(f64::to_bits), gl.to_bits()));
                        (1, phi.to_bits(), point)
                    }
                    Narrow::Deepest(Found::Sphere(..)) => unreachable!("a box"),
                };
                let (b0, b1) = (bits(lane), bits(scalar));
                assert_eq!(b0, b1, "h {h}, q {q}, ends {} {}", t.3, t.4);
                clear += (b0.0 == 0) as usize;
                if let Narrow::Deepest(Found::Solid(s, phi, _, gl)) = scalar {
                    inside += (phi < 0.0) as usize;
                    ridges += (phi < 0.0 && gl < 1.0 && s > 0.0 && s < 1.0) as usize;
                }
            }
        }
        assert!(
            inside > 100_000 && clear > 50_000 && ridges > 20_000,
            "{inside} inside, {clear} clear, {ridges} on a ridge"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]

        /// Bound: the exact deepest point of a segment in a box agrees with a
        /// brute-force search within 1e-12 m (boxes of 0.2 to 2 m, segments up to
        /// 21 m), and its `g` is the depth's gradient ([`check_deepest`]).
        #[test]
        fn exact_deepest_point_in_a_box_matches_brute_force(
            h in (0.2f64..2.0, 0.2f64..2.0, 0.2f64..2.0).prop_map(|(x, y, z)| DVec3::new(x, y, z)),
            kind in 0u8..4,
            u in unit_cube(),
            w in unit_cube(),
            t in unit_cube(),
        ) {
            let (pa, pb) = box_segment(h, kind, u, w);
            check_deepest(&Shape::Box { half_extents: h }, pa, pb - pa, box_deepest::<f64>(h, pa, pb - pa), t)?;
        }

        /// Bound: the same for a cylinder (radius and half length 0.2 to 2 m),
        /// within 1e-12 m.
        #[test]
        fn exact_deepest_point_in_a_cylinder_matches_brute_force(
            r in 0.2f64..2.0,
            h in 0.2f64..2.0,
            kind in 0u8..5,
            u in unit_cube(),
            w in unit_cube(),
            t in unit_cube(),
        ) {
            let (pa, pb) = cylinder_segment(r, h, kind, u, w);
            let shape = Shape::Cylinder { radius: r, half_length: h };
            check_deepest(&shape, pa, pb - pa, cylinder_deepest(r, h, pa, pb - pa), t)?;
        }
    }
}
