//! The model: topology, lumped masses and element constants, built once from a
//! [`Scenario`] and then shared immutably by every step.
//!
//! # Nodes
//! All nodes live in one index space, in this order:
//! 1. the `N x N` mesh nodes, node `(i, j)` at index `j * N + i`, design position
//!    `((i - (N-1)/2) h, (j - (N-1)/2) h, 0)` with `h = a / (N - 1)` and `a = sqrt(A_d)`;
//! 2. for even `N`, the centre node C where the diagonals cross (for odd `N`, C is the
//!    middle mesh node);
//! 3. the four pilot masses, in corner order (-x-y, +x-y, +x+y, -x+y);
//! 4. the stored tether nodes `t_1 .. t_K` (C is `t_0`); `t_K` is fixed to the launcher.
//!
//! # Links
//! A link is a tension-only spring-damper between two nodes (eqs. 1-5). Its
//! stiffness is `k = E A / l0` (N/m) and its damping coefficient
//! `c = 2 zeta sqrt(m_seg k) = 2 zeta A sqrt(rho E)` (N s/m), with `m_seg = rho A l0`.
//! Each link's mass goes half to each end node; pilot masses add to their nodes.
//!
//! # Belts
//! One tear belt in parallel with every diagonal segment (C included), massless.

use crate::forces::brake::BrakeLaw;
use crate::forces::contact::{ContactLaw, Shape};
use crate::forces::tear_belt::{fit_envelope, BeltLengths, FIT_TERMS};
use crate::lane::{v3_from_lanes, Real};
use crate::rigid::{MassProperties, RigidBody};
use crate::scenario::{BeltLaw, ClosingMechanism, ClosingTrigger, Material, Scenario, TargetShape, PILOT_COUNT};
use glam::{DQuat, DVec3};

/// Class of a thread, for materials and per-class reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ThreadClass {
    /// Inner mesh threads (thin).
    Mesh = 0,
    /// Edge lines on the perimeter.
    Edge = 1,
    /// Diagonal lines.
    Diagonal = 2,
    /// Pilot risers.
    Riser = 3,
    /// The connecting tether.
    Tether = 4,
}

impl ThreadClass {
    /// All classes, in index order.
    pub const ALL: [ThreadClass; 5] =
        [ThreadClass::Mesh, ThreadClass::Edge, ThreadClass::Diagonal, ThreadClass::Riser, ThreadClass::Tether];
    /// Lower-case name, as used in scenario keys and output columns.
    pub fn name(self) -> &'static str {
        match self {
            ThreadClass::Mesh => "mesh",
            ThreadClass::Edge => "edge",
            ThreadClass::Diagonal => "diagonal",
            ThreadClass::Riser => "riser",
            ThreadClass::Tether => "tether",
        }
    }
}

/// What a node is, for error messages and writers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeKind {
    /// Mesh node `(i, j)`.
    Mesh {
        /// Column index, 0..N.
        i: usize,
        /// Row index, 0..N.
        j: usize,
    },
    /// The added centre node of an even-N net.
    Centre,
    /// Pilot mass `k` (0..4).
    Pilot(usize),
    /// Tether node `t_k` (k >= 1; `t_0` is the net centre).
    Tether(usize),
    /// Point mass `k` of a free-form model ([`Model::from_parts`]).
    Point(usize),
}

impl std::fmt::Display for NodeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NodeKind::Mesh { i, j } => write!(f, "mesh node ({i}, {j})"),
            NodeKind::Centre => write!(f, "centre node C"),
            NodeKind::Pilot(k) => write!(f, "pilot mass {k}"),
            NodeKind::Tether(k) => write!(f, "tether node t{k}"),
            NodeKind::Point(k) => write!(f, "point mass {k}"),
        }
    }
}

/// Tension-only spring-damper elements, as structure-of-arrays.
#[derive(Clone, Debug, Default)]
pub struct LinkSet {
    /// First end node.
    pub a: Vec<u32>,
    /// Second end node.
    pub b: Vec<u32>,
    /// Natural length l0, m.
    pub rest_length: Vec<f64>,
    /// Stiffness k = E A / l0, N/m.
    pub stiffness: Vec<f64>,
    /// Damping coefficient c = 2 zeta A sqrt(rho E), N s/m.
    pub damping: Vec<f64>,
    /// Thread class.
    pub class: Vec<ThreadClass>,
}

impl LinkSet {
    /// Number of links.
    pub fn len(&self) -> usize {
        self.a.len()
    }
    /// Whether there are no links.
    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }
    /// Adds a link of material `m` and natural length `l0` (m) between nodes `a` and `b`.
    pub fn push(&mut self, a: usize, b: usize, l0: f64, m: &Material, class: ThreadClass) {
        let area = m.area();
        self.push_spring(
            a,
            b,
            l0,
            m.youngs_modulus * area / l0,
            2.0 * m.damping_ratio * area * (m.density * m.youngs_modulus).sqrt(),
            class,
        );
    }

    /// Adds a link with natural length `l0` (m), stiffness `k` (N/m) and damping
    /// coefficient `c` (N s/m).
    pub fn push_spring(&mut self, a: usize, b: usize, l0: f64, k: f64, c: f64, class: ThreadClass) {
        self.a.push(a as u32);
        self.b.push(b as u32);
        self.rest_length.push(l0);
        self.stiffness.push(k);
        self.damping.push(c);
        self.class.push(class);
    }
}

/// Constants of the tear-belt law, shared by all belts except the lengths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeltParams {
    /// Force law.
    pub law: BeltLaw,
    /// Tearing force f, N.
    pub force: f64,
    /// The fitted law's polynomial for this scenario's length fractions
    /// ([`crate::forces::tear_belt::fit_envelope`]); zeros unless the law is fitted.
    pub fit: [f64; FIT_TERMS],
}

/// Tear belts, one per diagonal segment, as structure-of-arrays.
#[derive(Clone, Debug, Default)]
pub struct BeltSet {
    /// First end node.
    pub a: Vec<u32>,
    /// Second end node.
    pub b: Vec<u32>,
    /// Distance of the ends in the folded state, m (elongation is measured from it).
    pub folded_length: Vec<f64>,
    /// End of the elastic branch, l1, m.
    pub l1: Vec<f64>,
    /// Start of softening, l2, m.
    pub l2: Vec<f64>,
    /// Breaking elongation, l3, m.
    pub l3: Vec<f64>,
}

impl BeltSet {
    /// Number of belts.
    pub fn len(&self) -> usize {
        self.a.len()
    }
    /// Whether there are no belts.
    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }
}

/// The connecting tether's chain, in payout order.
#[derive(Clone, Debug, Default)]
pub struct TetherChain {
    /// Node indices `t_0 = C, t_1, ..., t_K`; `t_K` is fixed to the launcher.
    pub nodes: Vec<u32>,
    /// Natural length of each segment, m.
    pub segment_length: f64,
    /// Linear density, kg/m.
    pub linear_density: f64,
    /// Index in [`LinkSet`] of segment `(t_k, t_{k+1})`, for k = 0..K.
    pub links: Vec<u32>,
}

/// The whole model, immutable during a run.
#[derive(Clone, Debug)]
pub struct Model {
    /// Nodes on each edge, N.
    pub nodes_per_edge: usize,
    /// Total node count.
    pub node_count: usize,
    /// Index of the first tether node `t_1` (the tether nodes come last).
    pub first_tether_node: usize,
    /// Lumped mass of each node, kg.
    pub mass: Vec<f64>,
    /// Folded (initial) position of each node, m.
    pub initial_position: Vec<DVec3>,
    /// The nodes that are launched, with their launch velocity, m/s (the pilot
    /// masses, at firing); every other node starts at rest.
    pub launch_velocity: Vec<(u32, DVec3)>,
    /// Spring-damper links.
    pub links: LinkSet,
    /// Tear belts (empty when disabled).
    pub belts: BeltSet,
    /// Shared belt constants.
    pub belt_params: BeltParams,
    /// The tether brake's law.
    pub brake: BrakeLaw,
    /// The tether chain (None when disabled).
    pub tether: Option<TetherChain>,
    /// Index of the centre node C.
    pub centre: usize,
    /// Indices of the pilot masses.
    pub pilots: [usize; PILOT_COUNT],
    /// Firing delay of each pilot mass, s (it is held at rest until then).
    pub pilot_delay: [f64; PILOT_COUNT],
    /// Number of sheet nodes (mesh nodes and C); they come first.
    pub sheet_nodes: usize,
    /// Perimeter mesh nodes in counter-clockwise order (for the spread area).
    pub perimeter: Vec<u32>,
    /// Nodes whose mean position is the net's centre of mass: mesh, C and pilots.
    pub net_node_count: usize,
    /// Design area A_d, m^2.
    pub design_area: f64,
    /// The order in which the force pass visits the links.
    pub schedule: LinkSchedule,
    /// The rigid target and its contact law (None: no target).
    pub target: Option<TargetModel>,
    /// The closing mechanism (None: none).
    pub closing: Option<ClosingModel>,
}

/// The rigid target of a model: shape, mass, initial state and contact law.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetModel {
    /// Shape, in body axes.
    pub shape: Shape,
    /// Mass and principal moments of inertia.
    pub mass: MassProperties,
    /// Whether the body is immovable.
    pub fixed: bool,
    /// The initial state.
    pub initial: RigidBody,
    /// The contact law.
    pub law: ContactLaw,
    /// The segments that touch the target: every link but the tether's (which
    /// trails behind the net, and whose stored part sits in the launcher).
    pub segments: Vec<(u32, u32)>,
    /// The end nodes of those segments, each once.
    pub segment_nodes: Vec<u32>,
    /// The nodes with no segment: they touch the target with their own depth.
    pub lone: Vec<u32>,
    /// The environment's force on the target: its weight `M g` on the ground, N.
    pub weight: DVec3,
    /// Steps between two evaluations of the contact, m >= 1 (default 1).
    ///
    /// With m > 1 the contact is evaluated at every m-th state only and its force
    /// acts there m times over, and not at the states between: the impulse
    /// multiple time stepping of Grubmüller et al. (1991) and Tuckerman, Berne
    /// and Martyna (1992), "Verlet-I" or impulse r-RESPA. Velocity Verlet then
    /// kicks the nodes and the target by `m dt/2 F_c` at each end of the m steps
    /// and integrates the threads alone between: symplectic and second order in
    /// `m dt`, and momentum is still conserved. It holds while `m dt` is short
    /// against the contact's period `2 pi sqrt(m_node / k)` and against the
    /// fastest thread mode (no resonance: [`Model::contact_weight`], and the
    /// check of `Simulation::batch`).
    pub interval: u32,
}

impl TargetModel {
    /// A target of `shape` and `mass` (kg) with the inertia of a uniform solid
    /// (or `inertia`, kg m^2, when given), at `initial`.
    pub fn new(
        shape: Shape,
        mass: f64,
        inertia: Option<DVec3>,
        fixed: bool,
        initial: RigidBody,
        law: ContactLaw,
    ) -> Self {
        let inertia = inertia.unwrap_or_else(|| solid_inertia(&shape, mass));
        TargetModel {
            shape,
            mass: MassProperties { mass, inertia },
            fixed,
            initial,
            law,
            segments: Vec::new(),
            segment_nodes: Vec::new(),
            lone: Vec::new(),
            weight: DVec3::ZERO,
            interval: 1,
        }
    }

    /// The target of a scenario (None for `target.shape = "none"`).
    pub fn of(s: &Scenario) -> Option<TargetModel> {
        let t = &s.target;
        let shape = match t.shape {
            TargetShape::None => return None,
            TargetShape::Sphere => Shape::Sphere { radius: t.radius },
            TargetShape::Box => Shape::Box { half_extents: DVec3::from_array(t.half_extents) },
            TargetShape::Cylinder => Shape::Cylinder { radius: t.radius, half_length: 0.5 * t.length },
        };
        let [roll, pitch, yaw] = t.orientation.map(f64::to_radians);
        let orientation = DQuat::from_euler(glam::EulerRot::ZYX, yaw, pitch, roll);
        let inertia = (t.inertia != [0.0; 3]).then(|| DVec3::from_array(t.inertia));
        let mut m = TargetModel::new(
            shape,
            t.mass,
            inertia,
            t.fixed,
            RigidBody {
                position: DVec3::from_array(t.position),
                velocity: DVec3::ZERO,
                orientation,
                momentum_body: DVec3::ZERO,
            },
            ContactLaw {
                stiffness: s.contact.stiffness,
                damping_ratio: s.contact.damping_ratio,
                friction: s.contact.friction,
            },
        );
        m.interval = s.contact.interval;
        if s.environment.kind == crate::scenario::EnvironmentKind::Ground && !t.fixed {
            let g = DVec3::from_array(s.environment.gravity_direction).normalize();
            m.weight = g * (s.environment.gravity * t.mass);
        }
        if !t.fixed {
            m.initial.velocity = DVec3::from_array(t.velocity);
            m.initial.momentum_body = DVec3::from_array(t.angular_velocity.map(f64::to_radians)) * m.mass.inertia;
        }
        Some(m)
    }
}

/// The principal moments of inertia of a uniform solid of `shape` and `mass` (kg),
/// kg m^2: a sphere `2/5 M r^2`; a box `M (b^2 + c^2) / 3` with half extents;
/// a cylinder along z `M r^2 / 2` about its axis, `M (3 r^2 + L^2) / 12` across.
pub fn solid_inertia(shape: &Shape, mass: f64) -> DVec3 {
    match *shape {
        Shape::Sphere { radius } => DVec3::splat(0.4 * mass * radius * radius),
        Shape::Box { half_extents: h } => {
            DVec3::new(h.y * h.y + h.z * h.z, h.x * h.x + h.z * h.z, h.x * h.x + h.y * h.y) * (mass / 3.0)
        }
        Shape::Cylinder { radius, half_length } => {
            let across = mass * (3.0 * radius * radius + 4.0 * half_length * half_length) / 12.0;
            DVec3::new(across, across, 0.5 * mass * radius * radius)
        }
    }
}

/// The drawstring: it shortens the natural length of the edge lines.
#[derive(Clone, Debug, PartialEq)]
pub struct ClosingModel {
    /// What starts it.
    pub trigger: ClosingTrigger,
    /// Delay after the trigger, s.
    pub delay: f64,
    /// Shortening rate of the perimeter's natural length, m/s.
    pub rate: f64,
    /// Shortest perimeter, fraction of its natural length.
    pub min_fraction: f64,
    /// The edge links.
    pub links: Vec<u32>,
    /// Their natural lengths before closing, m.
    pub rest_length: Vec<f64>,
    /// The perimeter's natural length, m.
    pub perimeter: f64,
}

impl ClosingModel {
    /// The natural length of the perimeter, as a fraction of its own, `t` seconds
    /// after the closing started.
    pub fn fraction(&self, t: f64) -> f64 {
        (1.0 - self.rate * t.max(0.0) / self.perimeter).max(self.min_fraction)
    }
}

/// Node blocks of a model with many links (see [`LinkSchedule`]); fixed, so that
/// the order of every sum is the same on any thread count.
pub const NODE_BLOCKS: usize = 16;

/// How the links are laid out for the force pass.
///
/// The node index space is cut into contiguous blocks. The links are stored block
/// by block: first those whose two ends lie in block 0, then block 1, ..., and last
/// the boundary links, whose ends lie in different blocks. The force pass adds the
/// links of each block to that block's nodes, the blocks in parallel (they touch
/// disjoint nodes), then the boundary links in order. So every node sums its links
/// in one fixed order, whatever the number of threads. A model with fewer than
/// [`crate::forces::PARALLEL_MIN`] links has one block and no boundary links.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinkSchedule {
    /// Node range `[start, end)` of each block.
    pub node_ranges: Vec<(u32, u32)>,
    /// Range `[start, end)` of the links interior to each block.
    pub link_ranges: Vec<(u32, u32)>,
    /// Range `[start, end)` of the boundary links (the last ones).
    pub boundary: (u32, u32),
}

impl LinkSchedule {
    /// Whether the model has several node blocks, whose passes run in parallel.
    pub fn is_parallel(&self) -> bool {
        self.node_ranges.len() > 1
    }

    /// Orders `links` into blocks of the `node_count` nodes and returns the schedule
    /// and, for each old link index, its new index.
    fn arrange(node_count: usize, links: &mut LinkSet) -> (LinkSchedule, Vec<u32>) {
        let blocks = if links.len() >= crate::forces::PARALLEL_MIN { NODE_BLOCKS.min(node_count) } else { 1 };
        let size = node_count.div_ceil(blocks);
        let block_of = |i: u32| (i as usize / size).min(blocks - 1);
        let key: Vec<usize> = (0..links.len())
            .map(|l| {
                let (ba, bb) = (block_of(links.a[l]), block_of(links.b[l]));
                if ba == bb {
                    ba
                } else {
                    blocks
                }
            })
            .collect();
        let mut order: Vec<usize> = (0..links.len()).collect();
        order.sort_by_key(|&l| key[l]); // stable: keeps the build order within a block
        let mut new_index = vec![0u32; links.len()];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new as u32;
        }
        let permute = |v: &mut Vec<u32>| *v = order.iter().map(|&l| v[l]).collect();
        permute(&mut links.a);
        permute(&mut links.b);
        for v in [&mut links.rest_length, &mut links.stiffness, &mut links.damping] {
            *v = order.iter().map(|&l| v[l]).collect();
        }
        links.class = order.iter().map(|&l| links.class[l]).collect();
        let mut link_ranges = Vec::with_capacity(blocks);
        let mut start = 0usize;
        for b in 0..=blocks {
            let end = start + key.iter().filter(|&&k| k == b).count();
            if b < blocks {
                link_ranges.push((start as u32, end as u32));
            } else {
                let node_ranges =
                    (0..blocks).map(|k| ((k * size) as u32, ((k + 1) * size).min(node_count) as u32)).collect();
                return (LinkSchedule { node_ranges, link_ranges, boundary: (start as u32, end as u32) }, new_index);
            }
            start = end;
        }
        unreachable!("the loop returns at the boundary block")
    }
}

impl Model {
    /// The nodes and links a step must visit, `[0, nodes)` and `[0, links)`, while no
    /// lane has paid out more than `released` tether nodes.
    ///
    /// The stored tether nodes past `N` (`t_(r+2)` on) rest at the launcher, fixed,
    /// and the segments between them are slack (of length zero): they take no part
    /// in a step until they are paid out, and a pass that leaves them out computes
    /// the same bits. They are the last nodes and, in a model of one node block,
    /// the last links, so leaving them out shortens the ranges. A model of several
    /// blocks (a large net, whose tether is a small part of it) visits everything.
    pub fn active_extent(&self, released: usize) -> (usize, usize) {
        let all = (self.node_count, self.links.len());
        let Some(t) = &self.tether else { return all };
        let first_inert = released + 2;
        if self.schedule.is_parallel() || first_inert >= t.nodes.len() {
            return all;
        }
        let (node, link) = (t.nodes[first_inert] as usize, t.links[released + 1] as usize);
        // Only while they are the last, in order (the chain is built so, one node
        // and one link at a time, and one block keeps the links' build order).
        let (nk, lk) = (t.nodes.len() - first_inert, t.links.len() - released - 1);
        let nodes_last =
            node + nk == self.node_count && *t.nodes.last().expect("a chain") as usize + 1 == self.node_count;
        let links_last =
            link + lk == self.links.len() && *t.links.last().expect("a chain") as usize + 1 == self.links.len();
        if nodes_last && links_last {
            (node, link)
        } else {
            all
        }
    }

    /// Builds the model of a scenario. The scenario must be valid
    /// ([`Scenario::validate`]); this is checked.
    pub fn build(s: &Scenario) -> Result<Model, crate::scenario::ScenarioError> {
        s.validate()?;
        let n = s.net.nodes_per_edge;
        let side = s.net.design_area.sqrt();
        let h = side / (n - 1) as f64;
        let s0 = s.net.fold_factor;
        let mesh = |i: usize, j: usize| j * n + i;
        let mut kinds = Vec::new();
        let mut design = Vec::new();
        let half = (n - 1) as f64 / 2.0;
        for j in 0..n {
            for i in 0..n {
                kinds.push(NodeKind::Mesh { i, j });
                design.push(DVec3::new((i as f64 - half) * h, (j as f64 - half) * h, 0.0));
            }
        }
        let centre = if n.is_multiple_of(2) {
            kinds.push(NodeKind::Centre);
            design.push(DVec3::ZERO);
            n * n
        } else {
            mesh(n / 2, n / 2)
        };
        let corners = [mesh(0, 0), mesh(n - 1, 0), mesh(n - 1, n - 1), mesh(0, n - 1)];
        let mut pilots = [0usize; PILOT_COUNT];
        let mut initial_position: Vec<DVec3> = design.iter().map(|p| *p * s0).collect();
        let mut launch_velocity = Vec::with_capacity(PILOT_COUNT);
        for (k, &c) in corners.iter().enumerate() {
            let corner = initial_position[c];
            // Radial unit vector from the axis to the corner; computed from the corner
            // position so that the four corners are exact images under 90-degree turns.
            let radial = DVec3::new(corner.x, corner.y, 0.0).normalize();
            let tangential = DVec3::Z.cross(radial);
            let (az_s, az_c) = s.pilots.azimuth[k].to_radians().sin_cos();
            let (el_s, el_c) = s.pilots.angle[k].to_radians().sin_cos();
            let horizontal = if s.pilots.azimuth[k] == 0.0 { radial } else { radial * az_c + tangential * az_s };
            let v = (horizontal * el_s + DVec3::Z * el_c) * s.pilots.speed[k];
            pilots[k] = kinds.len();
            kinds.push(NodeKind::Pilot(k));
            initial_position.push(corner + radial * (s0 * s.net.riser_length));
            launch_velocity.push((pilots[k] as u32, v));
        }
        let net_node_count = kinds.len();

        let mut links = LinkSet::default();
        let th = &s.threads;
        // Mesh threads and edge lines: grid neighbours.
        for j in 0..n {
            for i in 0..n {
                if i + 1 < n {
                    let edge = j == 0 || j == n - 1;
                    let (m, c) = if edge { (&th.edge, ThreadClass::Edge) } else { (&th.mesh, ThreadClass::Mesh) };
                    links.push(mesh(i, j), mesh(i + 1, j), h, m, c);
                }
                if j + 1 < n {
                    let edge = i == 0 || i == n - 1;
                    let (m, c) = if edge { (&th.edge, ThreadClass::Edge) } else { (&th.mesh, ThreadClass::Mesh) };
                    links.push(mesh(i, j), mesh(i, j + 1), h, m, c);
                }
            }
        }
        // Diagonal lines, split at C for even N.
        let mut diagonal_segments: Vec<(usize, usize)> = Vec::new();
        for diag in 0..2 {
            let node = |k: usize| {
                if diag == 0 {
                    mesh(k, k)
                } else {
                    mesh(k, n - 1 - k)
                }
            };
            for k in 0..n - 1 {
                if n.is_multiple_of(2) && k == n / 2 - 1 {
                    diagonal_segments.push((node(k), centre));
                    diagonal_segments.push((centre, node(k + 1)));
                } else {
                    diagonal_segments.push((node(k), node(k + 1)));
                }
            }
        }
        for &(a, b) in &diagonal_segments {
            let l0 = (design[b] - design[a]).length();
            links.push(a, b, l0, &th.diagonal, ThreadClass::Diagonal);
        }
        for k in 0..PILOT_COUNT {
            links.push(corners[k], pilots[k], s.net.riser_length, &th.riser, ThreadClass::Riser);
        }
        // Tether chain, stored at the launcher (the origin).
        let tether = if s.tether.enabled {
            let seg = s.tether.segment_length;
            let count = (s.tether.length / seg).round().max(1.0) as usize;
            let mut nodes = vec![centre as u32];
            let mut tlinks = Vec::new();
            for k in 1..=count {
                let idx = kinds.len();
                kinds.push(NodeKind::Tether(k));
                initial_position.push(DVec3::ZERO);
                tlinks.push(links.len() as u32);
                links.push(nodes[k - 1] as usize, idx, seg, &th.tether, ThreadClass::Tether);
                nodes.push(idx as u32);
            }
            Some(TetherChain { nodes, segment_length: seg, linear_density: th.tether.linear_density(), links: tlinks })
        } else {
            None
        };
        let node_count = kinds.len();

        // Lumped masses: half of each link's mass to each end, plus the pilot masses.
        let mut mass = vec![0.0; node_count];
        for l in 0..links.len() {
            let m = match links.class[l] {
                ThreadClass::Mesh => &th.mesh,
                ThreadClass::Edge => &th.edge,
                ThreadClass::Diagonal => &th.diagonal,
                ThreadClass::Riser => &th.riser,
                ThreadClass::Tether => &th.tether,
            };
            let half_mass = 0.5 * m.linear_density() * links.rest_length[l];
            mass[links.a[l] as usize] += half_mass;
            mass[links.b[l] as usize] += half_mass;
        }
        for k in 0..PILOT_COUNT {
            mass[pilots[k]] += s.pilots.mass[k];
        }

        let mut belts = BeltSet::default();
        if s.belts.enabled {
            let half_diagonal = side / std::f64::consts::SQRT_2;
            for &(a, b) in &diagonal_segments {
                let r = (0.5 * (design[a] + design[b])).length() / half_diagonal;
                if r < s.belts.inner_fraction || r > s.belts.outer_fraction {
                    continue;
                }
                let l0 = (design[b] - design[a]).length();
                let folded = (initial_position[b] - initial_position[a]).length();
                let l3 = s.belts.l3_fraction * (l0 - folded);
                belts.a.push(a as u32);
                belts.b.push(b as u32);
                belts.folded_length.push(folded);
                belts.l3.push(l3);
                belts.l2.push(s.belts.l2_fraction * l3);
                belts.l1.push(s.belts.l1_fraction * l3);
            }
        }

        // Perimeter ring, counter-clockwise seen from +z.
        let mut perimeter = Vec::with_capacity(4 * (n - 1));
        for i in 0..n - 1 {
            perimeter.push(mesh(i, 0) as u32);
        }
        for j in 0..n - 1 {
            perimeter.push(mesh(n - 1, j) as u32);
        }
        for i in (1..n).rev() {
            perimeter.push(mesh(i, n - 1) as u32);
        }
        for j in (1..n).rev() {
            perimeter.push(mesh(0, j) as u32);
        }

        let (schedule, new_index) = LinkSchedule::arrange(node_count, &mut links);
        let tether = tether.map(|mut t| {
            t.links = t.links.iter().map(|&l| new_index[l as usize]).collect();
            t
        });
        // The sets were grown by pushing: give back the spare capacity.
        for v in [&mut links.rest_length, &mut links.stiffness, &mut links.damping] {
            v.shrink_to_fit();
        }
        for v in [&mut links.a, &mut links.b] {
            v.shrink_to_fit();
        }
        links.class.shrink_to_fit();
        initial_position.shrink_to_fit();
        Ok(Model {
            nodes_per_edge: n,
            node_count,
            first_tether_node: net_node_count,
            mass,
            initial_position,
            launch_velocity,
            links,
            belts,
            belt_params: BeltParams {
                law: s.belts.law,
                force: s.belts.force,
                fit: match s.belts.law {
                    BeltLaw::Fitted => fit_envelope(s.belts.l1_fraction, s.belts.l2_fraction).power,
                    _ => [0.0; FIT_TERMS],
                },
            },
            brake: BrakeLaw { force: s.brake.force, area_min: s.brake.area_min, area_max: s.brake.area_max },
            tether,
            centre,
            pilots,
            pilot_delay: s.pilots.delay,
            sheet_nodes: pilots[0],
            perimeter,
            net_node_count,
            design_area: s.net.design_area,
            schedule,
            target: None,
            closing: None,
        }
        .with_capture(s))
    }

    /// This model with the target and the closing mechanism of `s`.
    fn with_capture(mut self, s: &Scenario) -> Model {
        if let Some(t) = TargetModel::of(s) {
            self = self.with_target(t);
        }
        if s.closing.mechanism == ClosingMechanism::Drawstring {
            let links: Vec<u32> =
                (0..self.links.len()).filter(|&l| self.links.class[l] == ThreadClass::Edge).map(|l| l as u32).collect();
            let rest_length: Vec<f64> = links.iter().map(|&l| self.links.rest_length[l as usize]).collect();
            self.closing = Some(ClosingModel {
                trigger: s.closing.trigger,
                delay: s.closing.delay,
                rate: s.closing.rate,
                min_fraction: s.closing.min_fraction,
                perimeter: rest_length.iter().sum(),
                links,
                rest_length,
            });
        }
        self
    }

    /// This model with a target: its segments are every link but the tether's, and
    /// the nodes that no link joins touch it alone.
    pub fn with_target(mut self, mut target: TargetModel) -> Model {
        let mut joined = vec![false; self.node_count];
        let mut ends = vec![false; self.node_count];
        target.segments.clear();
        for l in 0..self.links.len() {
            let (a, b) = (self.links.a[l], self.links.b[l]);
            joined[a as usize] = true;
            joined[b as usize] = true;
            if self.links.class[l] != ThreadClass::Tether {
                target.segments.push((a, b));
                ends[a as usize] = true;
                ends[b as usize] = true;
            }
        }
        target.segment_nodes = (0..self.node_count).filter(|&i| ends[i]).map(|i| i as u32).collect();
        target.lone = (0..self.node_count).filter(|&i| !joined[i]).map(|i| i as u32).collect();
        self.target = Some(target);
        self
    }

    /// A free-form lumped-mass system of point masses (kg) joined by `links`: no
    /// net sheet, belts, tether or pilots. For analytic tests and custom structures;
    /// its spread area is zero and every node counts in the centre of mass.
    /// The links keep their order unless there are enough of them to be split into
    /// blocks ([`LinkSchedule`]).
    pub fn from_parts(mass: Vec<f64>, position: Vec<DVec3>, velocity: Vec<DVec3>, mut links: LinkSet) -> Model {
        let node_count = mass.len();
        assert!(position.len() == node_count && velocity.len() == node_count, "one position and velocity per mass");
        let (schedule, _) = LinkSchedule::arrange(node_count, &mut links);
        Model {
            nodes_per_edge: 0,
            node_count,
            first_tether_node: node_count,
            mass,
            initial_position: position,
            launch_velocity: velocity
                .iter()
                .enumerate()
                .filter(|(_, v)| **v != DVec3::ZERO)
                .map(|(i, v)| (i as u32, *v))
                .collect(),
            links,
            belts: BeltSet::default(),
            belt_params: BeltParams { law: BeltLaw::ElasticPlastic, force: 0.0, fit: [0.0; FIT_TERMS] },
            brake: BrakeLaw { force: 0.0, area_min: 0.0, area_max: 0.0 },
            tether: None,
            centre: 0,
            pilots: [0; PILOT_COUNT],
            pilot_delay: [0.0; PILOT_COUNT],
            sheet_nodes: 0,
            perimeter: Vec::new(),
            net_node_count: node_count,
            design_area: 1.0,
            schedule,
            target: None,
            closing: None,
        }
    }

    /// What node `i` is.
    pub fn kind(&self, i: usize) -> NodeKind {
        let n = self.nodes_per_edge;
        if n == 0 {
            NodeKind::Point(i)
        } else if i < n * n {
            NodeKind::Mesh { i: i % n, j: i / n }
        } else if i >= self.first_tether_node {
            NodeKind::Tether(i - self.first_tether_node + 1)
        } else if let Some(k) = self.pilots.iter().position(|&p| p == i) {
            NodeKind::Pilot(k)
        } else {
            NodeKind::Centre
        }
    }

    /// Launch velocity of node `i`, m/s (zero for all but the pilot masses).
    pub fn launch_velocity_of(&self, i: usize) -> DVec3 {
        self.launch_velocity.iter().find(|(n, _)| *n as usize == i).map_or(DVec3::ZERO, |(_, v)| *v)
    }

    /// Length of link `l` at the given positions, m.
    pub fn link_length(&self, l: usize, position: &[DVec3]) -> f64 {
        (position[self.links.b[l] as usize] - position[self.links.a[l] as usize]).length()
    }

    /// Index of mesh node `(i, j)`.
    pub fn mesh_node(&self, i: usize, j: usize) -> usize {
        j * self.nodes_per_edge + i
    }

    /// The largest stable step of velocity Verlet for the linearised, fully taut net,
    /// times `safety`, in seconds.
    ///
    /// Rule: the highest angular frequency of the mass-weighted stiffness
    /// `M^-1/2 K M^-1/2` is bounded by Gershgorin's theorem,
    /// `omega_max^2 <= max_i sum_(links l at i) k_l (1/m_i + 1/sqrt(m_i m_j))`
    /// (exact for a uniform chain: `4 k / m`); the damping rate `gamma` of
    /// `M^-1/2 C M^-1/2` is bounded the same way. A damped oscillator is stable
    /// under Verlet for `dt <= (2 / omega) (sqrt(1 + zeta^2) - zeta)` with
    /// `zeta = gamma / (2 omega)`. Fixed nodes (the launcher end) count as infinite
    /// masses. Belts are far softer than the threads (f / l1 against E A / l0) but
    /// are included with their elastic stiffness. A target's contact bounds it
    /// too ([`Model::contact_step`]), divided by its interval m: its impulses
    /// come every m steps.
    pub fn stable_step(&self, safety: f64) -> f64 {
        let mut dt = self.thread_step();
        if let Some(t) = &self.target {
            dt = dt.min(self.contact_step(t) / t.interval as f64);
        }
        safety * dt
    }

    /// The stable step of [`Model::stable_step`] at safety 1 from the threads and
    /// belts alone, s: `2 / omega_max` of the net's fastest mode, less its damping.
    pub fn thread_step(&self) -> f64 {
        let mut omega2 = vec![0.0f64; self.node_count];
        let mut gamma = vec![0.0f64; self.node_count];
        let mut add = |i: usize, j: usize, k: f64, c: f64, fixed_j: bool| {
            let mi = self.mass[i];
            let cross = if fixed_j { 0.0 } else { 1.0 / (mi * self.mass[j]).sqrt() };
            omega2[i] += k * (1.0 / mi + cross);
            gamma[i] += c * (1.0 / mi + cross);
        };
        let fixed_end = self.tether.as_ref().map(|t| *t.nodes.last().expect("tether has nodes") as usize);
        for l in 0..self.links.len() {
            let (a, b) = (self.links.a[l] as usize, self.links.b[l] as usize);
            let (k, c) = (self.links.stiffness[l], self.links.damping[l]);
            // Any stored tether node may be the fixed node N at some time: treat the
            // neighbour of a tether link as possibly fixed (no cross term) or free,
            // whichever is larger, i.e. keep the cross term.
            add(a, b, k, c, Some(b) == fixed_end);
            add(b, a, k, c, Some(a) == fixed_end);
        }
        for l in 0..self.belts.len() {
            let (a, b) = (self.belts.a[l] as usize, self.belts.b[l] as usize);
            let k = self.belt_params.force / self.belts.l1[l];
            add(a, b, k, 0.0, false);
            add(b, a, k, 0.0, false);
        }
        let mut dt = f64::INFINITY;
        for i in 0..self.node_count {
            if Some(i) == fixed_end || omega2[i] == 0.0 {
                continue;
            }
            let w = omega2[i].sqrt();
            let z = gamma[i] / (2.0 * w);
            dt = dt.min(2.0 / w * ((1.0 + z * z).sqrt() - z));
        }
        dt
    }

    /// The factor the target's contact forces act with at the state after `step`
    /// steps: 1 when the contact is evaluated every step (interval 1, or no
    /// target); with interval m > 1, m at every m-th state (the impulse of the m
    /// steps to the next evaluation, impulse multiple time stepping: see
    /// [`TargetModel::interval`]) and 0 at the states between.
    pub fn contact_weight(&self, step: u64) -> f64 {
        match &self.target {
            Some(t) if t.interval > 1 => {
                if step.is_multiple_of(u64::from(t.interval)) {
                    f64::from(t.interval)
                } else {
                    0.0
                }
            }
            _ => 1.0,
        }
    }

    /// The stable step of the contact with a target at safety 1, s, by the same rule
    /// as [`Model::stable_step`], taken on its own so that a target whose contact
    /// is softer than the threads leaves the step as it was: every segment at a
    /// node may touch with the full stiffness k on that node (a lone node
    /// likewise), with the normal damping `2 zeta sqrt(k m)` and the friction's
    /// stick damping `2 sqrt(k m)`.
    pub fn contact_step(&self, t: &TargetModel) -> f64 {
        let mut degree = vec![0u32; self.node_count];
        for &(a, b) in &t.segments {
            degree[a as usize] += 1;
            degree[b as usize] += 1;
        }
        for &i in &t.lone {
            degree[i as usize] += 1;
        }
        let (k, zeta) = (t.law.stiffness, t.law.damping_ratio);
        let mut dt = f64::INFINITY;
        for (i, &d) in degree.iter().enumerate() {
            if d == 0 {
                continue;
            }
            let w2 = d as f64 * k / self.mass[i];
            let w = w2.sqrt();
            let gamma = d as f64 * 2.0 * (zeta + 1.0) * (k / self.mass[i]).sqrt();
            let z = gamma / (2.0 * w);
            dt = dt.min(2.0 / w * ((1.0 + z * z).sqrt() - z));
        }
        dt
    }

    /// Number of nodes of the net sheet (mesh nodes and the centre node); they come
    /// first in the index space.
    pub fn sheet_node_count(&self) -> usize {
        self.sheet_nodes
    }

    /// Total mass of all nodes, kg.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
}

/// What may differ between the flights of a batch, one value per lane: the node
/// masses (the pilot masses), the launch (velocities and firing delays), the belts'
/// force and lengths, and the brake. Everything else, the topology, the threads and
/// the step, is the [`Model`]'s and shared. A flight alone has one lane.
#[derive(Clone, Debug)]
pub struct LaneParams<R: Real = f64> {
    /// Index of the first pilot mass (they are consecutive).
    pub first_pilot: usize,
    /// The lumped mass of each pilot node, kg (empty for a free-form model, whose
    /// masses are all the model's).
    pub pilot_mass: Vec<R>,
    /// The launched nodes with their launch velocity, m/s (as [`Model::launch_velocity`]).
    pub launch_velocity: Vec<(u32, R::V3)>,
    /// Firing delay of each pilot mass in each lane, s.
    pub pilot_delay: Vec<[f64; PILOT_COUNT]>,
    /// Tearing force f of the belts, N.
    pub belt_force: R,
    /// Each belt's l1, m.
    pub belt_l1: Vec<R>,
    /// Each belt's l2, m.
    pub belt_l2: Vec<R>,
    /// Each belt's l3, m.
    pub belt_l3: Vec<R>,
    /// The fitted law's polynomial ([`BeltParams::fit`]).
    pub belt_fit: [R; FIT_TERMS],
    /// The brake law of each lane.
    pub brake: Vec<BrakeLaw>,
}

impl<R: Real> LaneParams<R> {
    /// The lanes of `models`, one model per lane (`R::LANES` of them), which share
    /// a topology: the same nodes, launched nodes and belts.
    pub fn gather(models: &[&Model]) -> LaneParams<R> {
        assert_eq!(models.len(), R::LANES, "one model per lane");
        let m0 = models[0];
        let per_node = |f: &dyn Fn(&Model, usize) -> f64, n: usize| -> Vec<R> {
            (0..n).map(|i| R::from_fn(|k| f(models[k], i))).collect()
        };
        LaneParams {
            first_pilot: m0.pilots[0],
            pilot_mass: if m0.nodes_per_edge == 0 {
                Vec::new()
            } else {
                m0.pilots.iter().map(|&p| R::from_fn(|k| models[k].mass[p])).collect()
            },
            launch_velocity: m0
                .launch_velocity
                .iter()
                .enumerate()
                .map(|(j, &(i, _))| (i, v3_from_lanes::<R>(|k| models[k].launch_velocity[j].1)))
                .collect(),
            pilot_delay: models.iter().map(|m| m.pilot_delay).collect(),
            belt_force: R::from_fn(|k| models[k].belt_params.force),
            belt_l1: per_node(&|m, b| m.belts.l1[b], m0.belts.len()),
            belt_l2: per_node(&|m, b| m.belts.l2[b], m0.belts.len()),
            belt_l3: per_node(&|m, b| m.belts.l3[b], m0.belts.len()),
            belt_fit: std::array::from_fn(|j| R::from_fn(|k| models[k].belt_params.fit[j])),
            brake: models.iter().map(|m| m.brake).collect(),
        }
    }

    /// The one lane of a flight alone.
    pub fn of(model: &Model) -> LaneParams<R> {
        LaneParams::gather(&[model])
    }

    /// Lumped mass of node `i` of `model`, kg: a pilot's per lane, every other
    /// node's the model's (shared, so a batch keeps one copy of the masses).
    #[inline(always)]
    pub fn mass(&self, model: &Model, i: usize) -> R {
        match self.pilot_mass.get(i.wrapping_sub(self.first_pilot)) {
            Some(&m) => m,
            None => R::splat(model.mass[i]),
        }
    }

    /// Belt `b`'s force and lengths.
    #[inline]
    pub fn belt(&self, b: usize) -> BeltLengths<R> {
        BeltLengths {
            force: self.belt_force,
            l1: self.belt_l1[b],
            l2: self.belt_l2[b],
            l3: self.belt_l3[b],
            fit: self.belt_fit,
        }
    }
}
