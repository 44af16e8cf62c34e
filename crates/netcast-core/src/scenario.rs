//! The scenario: every input of a run, as plain serde data.
//!
//! [`Scenario::default()`] is the reference scenario of `docs/reference-scenario.md`
//! (the paper's net with both controls on, the paper's "control added"). Every
//! quantity of that reference is a field here, never a constant in the code.
//! Units are SI; angles are in degrees.
//!
//! A scenario is changed by dotted key paths with [`Scenario::set`], which is how
//! scenario files, `--set` overrides and design studies all address a field:
//!
//! ```
//! use netcast_core::Scenario;
//! let mut s = Scenario::default();
//! s.set("net.nodes_per_edge", "12").unwrap();
//! s.set("belts.law", "paper").unwrap();
//! s.set("pilots.speed.2", "21.5").unwrap(); // one pilot mass only
//! assert_eq!(s.net.nodes_per_edge, 12);
//! assert!(s.set("net.no_such_key", "1").is_err());
//! s.validate().unwrap();
//! ```

use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// Number of pilot masses (one per net corner).
pub const PILOT_COUNT: usize = 4;

/// A complete scenario. `Default` is the reference (both controls on).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Simulated flight time, s. Default 5.0; allowed (0, 1e4].
    pub duration: f64,
    /// When the flight ends. Default `"duration"`; allowed `"duration"`,
    /// `"first-spell"` (see [`End`]).
    pub end: End,
    /// Net geometry and folding.
    pub net: NetConfig,
    /// The four pilot masses and their launch.
    pub pilots: PilotConfig,
    /// The launch scatter of an ensemble (see [`Scenario::draw`]); a single flight
    /// ignores it.
    pub dispersion: DispersionConfig,
    /// Materials of the five thread classes.
    pub threads: ThreadsConfig,
    /// Control 1: fixed-force tear belts on the diagonal segments.
    pub belts: BeltConfig,
    /// The connecting tether from the launcher to the net centre.
    pub tether: TetherConfig,
    /// Control 2: the friction brake on the tether.
    pub brake: BrakeConfig,
    /// Surroundings of the net.
    pub environment: EnvironmentConfig,
    /// Thresholds of the reported metrics.
    pub metrics: MetricsConfig,
    /// Time integration.
    pub integrator: IntegratorConfig,
    /// What the run records.
    pub output: OutputConfig,
    /// The rigid target body to catch (none by default).
    pub target: TargetConfig,
    /// The contact of the net with the target.
    pub contact: ContactConfig,
    /// The closing mechanism of the net's mouth.
    pub closing: ClosingConfig,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            duration: 5.0,
            end: End::Duration,
            net: NetConfig::default(),
            pilots: PilotConfig::default(),
            dispersion: DispersionConfig::default(),
            threads: ThreadsConfig::default(),
            belts: BeltConfig::default(),
            tether: TetherConfig::default(),
            brake: BrakeConfig::default(),
            environment: EnvironmentConfig::default(),
            metrics: MetricsConfig::default(),
            integrator: IntegratorConfig::default(),
            output: OutputConfig::default(),
            target: TargetConfig::default(),
            contact: ContactConfig::default(),
            closing: ClosingConfig::default(),
        }
    }
}

/// Net geometry (paper, Table 1 and section 3.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetConfig {
    /// Mesh nodes on each edge line, N (the net has N x N mesh nodes).
    /// Default 10; allowed 2..=1000. Even N adds a centre node where the diagonals cross.
    pub nodes_per_edge: usize,
    /// Design (fully unfolded, flat) area A_d, m^2. Default 200; allowed > 0.
    pub design_area: f64,
    /// Fold factor s0: the folded net is the design net scaled by s0.
    /// Default 0.1; allowed (0, 1).
    pub fold_factor: f64,
    /// Natural length of each pilot riser, m. Default 1.0; allowed > 0.
    pub riser_length: f64,
}

impl Default for NetConfig {
    fn default() -> Self {
        NetConfig { nodes_per_edge: 10, design_area: 200.0, fold_factor: 0.1, riser_length: 1.0 }
    }
}

/// The four pilot masses, one value per corner, in corner order
/// (-x-y, +x-y, +x+y, -x+y), so that studies can disperse each one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PilotConfig {
    /// Mass of each pilot mass, kg. Default 1.0 each; allowed > 0.
    pub mass: [f64; PILOT_COUNT],
    /// Launch speed of each pilot mass, m/s. Default 20 each; allowed >= 0.
    pub speed: [f64; PILOT_COUNT],
    /// Angle between each launch velocity and the launch axis (+z), degrees.
    /// Default 45 each; allowed [0, 90].
    pub angle: [f64; PILOT_COUNT],
    /// Azimuth of each launch velocity, degrees, measured from the radial direction
    /// of its own corner (0 = straight outward), positive counter-clockwise about +z.
    /// Default 0 each; allowed [-180, 180].
    pub azimuth: [f64; PILOT_COUNT],
    /// Firing delay of each pilot mass, s: until it fires, a pilot mass is held at
    /// its folded position, at rest. It fires at the first step at or after its delay.
    /// Default 0 each; allowed [0, 1e4].
    pub delay: [f64; PILOT_COUNT],
}

impl Default for PilotConfig {
    fn default() -> Self {
        PilotConfig {
            mass: [1.0; PILOT_COUNT],
            speed: [20.0; PILOT_COUNT],
            angle: [45.0; PILOT_COUNT],
            azimuth: [0.0; PILOT_COUNT],
            delay: [0.0; PILOT_COUNT],
        }
    }
}

/// The launch scatter: how far each flight of an ensemble departs from the nominal
/// launch of [`PilotConfig`]. Every pilot mass gets its own independent draws:
/// speed, angle, azimuth and mass normal about their nominal values with these
/// standard deviations, and an extra firing delay uniform on `[0, delay_max)`.
/// All zeros gives K identical copies of the nominal flight.
///
/// The default is a choice, not a measurement of a particular launcher: the scatter
/// of a spring or pyrotechnic pilot launcher of the kind the paper assumes, each term
/// of the order that such launchers and their parts are built to
/// (docs/ensembles.md gives the reasoning):
/// - speed sd 0.2 m/s, 1 % of the nominal 20 m/s: the shot-to-shot repeatability
///   of a spring or a pyrotechnic charge of one batch is of order 1 to 2 %;
/// - angle and azimuth sd 0.5 degree each: the pointing of a launch tube fixed to
///   the canister (alignment tolerance of order 0.1 degree) plus the tip-off as the
///   pilot mass leaves the tube with its riser attached;
/// - mass sd 0.01 kg, 1 % of 1 kg: a machined mass with its riser fitting;
/// - delay up to 1 ms: four initiators (or release cutters) fired by one command
///   function within about a millisecond of one another.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DispersionConfig {
    /// Standard deviation of each pilot mass's launch speed, m/s. Default 0.2;
    /// allowed [0, 1e4].
    pub speed_sd: f64,
    /// Standard deviation of each launch angle from the axis, degrees. Default 0.5;
    /// allowed [0, 90].
    pub angle_sd: f64,
    /// Standard deviation of each launch azimuth, degrees. Default 0.5; allowed [0, 180].
    pub azimuth_sd: f64,
    /// Standard deviation of each pilot mass, kg. Default 0.01; allowed [0, 1e4].
    pub mass_sd: f64,
    /// Each pilot's extra firing delay is uniform on [0, delay_max), s. Default 0.001;
    /// allowed [0, 1e4].
    pub delay_max: f64,
}

impl Default for DispersionConfig {
    fn default() -> Self {
        DispersionConfig { speed_sd: 0.2, angle_sd: 0.5, azimuth_sd: 0.5, mass_sd: 0.01, delay_max: 1e-3 }
    }
}

impl DispersionConfig {
    /// No scatter: every draw is the nominal launch.
    pub const NONE: DispersionConfig =
        DispersionConfig { speed_sd: 0.0, angle_sd: 0.0, azimuth_sd: 0.0, mass_sd: 0.0, delay_max: 0.0 };
}

/// Material of one thread class (paper, Table 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Thread diameter, m. Allowed > 0.
    pub diameter: f64,
    /// Density, kg/m^3. Allowed > 0.
    pub density: f64,
    /// Young's modulus E, Pa. Allowed > 0.
    pub youngs_modulus: f64,
    /// Damping ratio zeta of eq. 5, dimensionless. Default 0.1; allowed [0, 10].
    pub damping_ratio: f64,
}

impl Material {
    /// The thick 3 mm rope of edge lines, diagonals, risers and tether.
    pub const THICK: Material = Material { diameter: 3e-3, density: 1288.9, youngs_modulus: 2e10, damping_ratio: 0.1 };
    /// The thin 1 mm mesh thread.
    pub const THIN: Material = Material { diameter: 1e-3, density: 632.3, youngs_modulus: 2e10, damping_ratio: 0.1 };

    /// Cross-section area A = pi d^2 / 4, m^2.
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.diameter * self.diameter / 4.0
    }
    /// Linear density rho A, kg/m.
    pub fn linear_density(&self) -> f64 {
        self.density * self.area()
    }
    /// Axial stiffness E A, N.
    pub fn axial_stiffness(&self) -> f64 {
        self.youngs_modulus * self.area()
    }
}

/// Materials of the five thread classes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThreadsConfig {
    /// Inner mesh threads. Default 1 mm, 632.3 kg/m^3, 2e10 Pa, zeta 0.1.
    pub mesh: Material,
    /// Edge lines (the perimeter). Default 3 mm, 1288.9 kg/m^3, 2e10 Pa, zeta 0.1.
    pub edge: Material,
    /// Diagonal lines. Default as `edge`.
    pub diagonal: Material,
    /// Pilot risers. Default as `edge`.
    pub riser: Material,
    /// Connecting tether. Default as `edge`.
    pub tether: Material,
}

impl Default for ThreadsConfig {
    fn default() -> Self {
        ThreadsConfig {
            mesh: Material::THIN,
            edge: Material::THICK,
            diagonal: Material::THICK,
            riser: Material::THICK,
            tether: Material::THICK,
        }
    }
}

/// When a flight ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum End {
    /// At `duration` (default).
    Duration,
    /// At the down-crossing of the first spell of effective working (the first
    /// step below the threshold after it), or at `duration` if that comes first.
    /// The effective working time and distance are then final, and a design study
    /// flies a fraction of the time; every other metric (the first opening's peak
    /// among them) covers the flight up to its end. A flight that never reaches
    /// the threshold flies its whole duration.
    FirstSpell,
}

/// Force law of the tear belts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BeltLaw {
    /// Elastic-plastic with history (default): elastic to f, tears at f past the
    /// largest earlier elongation, unloads elastically, softens from l2 to l3, breaks.
    ElasticPlastic,
    /// The paper's eq. 10 with its typo corrected (falls from f at l2 to 0 at l3).
    Paper,
    /// The paper's "least square fitting" of eq. 10 (section 2.3): a smooth curve
    /// fitted to the loading envelope over [0, l3], with no history, so it stores
    /// energy and gives it back and absorbs nothing until it breaks at l3.
    Fitted,
}

/// Control 1: a fixed-force tear belt in parallel with every diagonal segment.
/// The belt lengths are fractions so that they follow the geometry: for a belt on a
/// diagonal segment of natural length l0, `l3 = l3_fraction * (1 - s0) * l0`,
/// `l2 = l2_fraction * l3`, `l1 = l1_fraction * l3`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BeltConfig {
    /// Whether belts are fitted. Default true.
    pub enabled: bool,
    /// Force law. Default `"elastic-plastic"`; allowed `"elastic-plastic"`, `"paper"`, `"fitted"`.
    pub law: BeltLaw,
    /// Tearing force f, N. Default 10 (Table 2); allowed > 0.
    pub force: f64,
    /// l3 as a fraction of the segment's unfolding travel (1 - s0) l0. Default 1.0; allowed > 0.
    pub l3_fraction: f64,
    /// l2 / l3. Default 0.9; allowed (l1_fraction, 1].
    pub l2_fraction: f64,
    /// l1 / l3. Default 0.1 (paper); allowed (0, l2_fraction).
    pub l1_fraction: f64,
    /// Placement: a diagonal segment carries a belt when its midpoint lies between
    /// `inner_fraction` and `outer_fraction` of the centre-to-corner distance from the
    /// centre (both ends included). Default 0.0; allowed [0, outer_fraction).
    pub inner_fraction: f64,
    /// Outer end of the placement band, fraction of the centre-to-corner distance.
    /// Default 1.0 (with `inner_fraction = 0`, every diagonal segment); allowed (inner_fraction, 1].
    pub outer_fraction: f64,
}

impl Default for BeltConfig {
    fn default() -> Self {
        BeltConfig {
            enabled: true,
            law: BeltLaw::ElasticPlastic,
            force: 10.0,
            l3_fraction: 1.0,
            l2_fraction: 0.9,
            l1_fraction: 0.1,
            inner_fraction: 0.0,
            outer_fraction: 1.0,
        }
    }
}

/// The connecting tether, stored in the release mechanism as a chain of nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TetherConfig {
    /// Whether the net is tethered to the launcher. Default true.
    pub enabled: bool,
    /// Natural length of each stored segment, m. Default 0.5; allowed > 0.
    pub segment_length: f64,
    /// Total tether length, m; its far end stays fixed to the launcher.
    /// Default 60; allowed >= segment_length (rounded to whole segments).
    pub length: f64,
}

impl Default for TetherConfig {
    fn default() -> Self {
        TetherConfig { enabled: true, segment_length: 0.5, length: 60.0 }
    }
}

/// Control 2: friction brake on the tether node leaving the mechanism (eq. 11).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BrakeConfig {
    /// Brake force f_b, N. Default 2 (Table 2); allowed >= 0 (0 = free payout).
    pub force: f64,
    /// Lower end of the area window, as a fraction of A_d. Default 0.2; allowed [0, area_max).
    pub area_min: f64,
    /// Upper end of the area window, as a fraction of A_d. Default 0.6; allowed (area_min, 10].
    pub area_max: f64,
}

impl Default for BrakeConfig {
    fn default() -> Self {
        BrakeConfig { force: 2.0, area_min: 0.2, area_max: 0.6 }
    }
}

/// Which environment acts on the net.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EnvironmentKind {
    /// Free space: no gravity, no air (default).
    Vacuum,
    /// A ground test: uniform gravity and air drag on the threads and pilot masses.
    Ground,
    /// Orbital relative motion: Clohessy-Wiltshire (Hill) equations about the
    /// launcher on a circular orbit.
    Orbit,
}

/// The local orbital axis along which the launch axis (+z) points, in orbit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LaunchAxis {
    /// Along the orbital velocity (default); netcast +y is then radial (up).
    AlongTrack,
    /// Radially outward, away from the Earth; netcast +x is then along-track.
    Radial,
    /// Along the orbit normal; netcast +x is then radial, +y along-track.
    CrossTrack,
}

/// Surroundings of the net (see `docs/environments.md`). The keys of one kind are
/// unused by the others (the ground keys in vacuum and orbit, the orbit keys in
/// vacuum and on the ground), but every key is range-checked whatever the kind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentConfig {
    /// Environment kind. Default `"vacuum"`; allowed `"vacuum"`, `"ground"`, `"orbit"`.
    pub kind: EnvironmentKind,
    /// Ground: magnitude of gravity, m/s^2. Default 9.81; allowed [0, 1000].
    pub gravity: f64,
    /// Ground: direction of gravity (normalised), in netcast's frame. Default
    /// [0, -1, 0] (the launch axis +z is horizontal); allowed any finite non-zero vector.
    pub gravity_direction: [f64; 3],
    /// Ground: air density rho, kg/m^3. Default 1.225 (sea level, 15 C); allowed
    /// [0, 1000] (0 = no drag).
    pub air_density: f64,
    /// Ground: cross-flow drag coefficient of a thread as a cylinder, on the
    /// projected area d l. Default 1.2; allowed [0, 100].
    pub thread_drag_coefficient: f64,
    /// Ground: tangential (skin-friction) drag coefficient of a thread, on its
    /// wetted area pi d l. Default 0.01 (turbulent skin friction is 0.003-0.01 at
    /// the Reynolds numbers of a thread; the larger value is kept); allowed [0, 100].
    pub tangential_drag_coefficient: f64,
    /// Ground: diameter of each pilot mass as a sphere, m. Default 0.06 (a 1 kg
    /// steel or brass ball); allowed [0, 10] (0 = no pilot drag).
    pub pilot_diameter: f64,
    /// Ground: drag coefficient of a pilot mass as a sphere. Default 0.47; allowed [0, 100].
    pub pilot_drag_coefficient: f64,
    /// Ground: wind velocity in netcast's frame, m/s. Default [0, 0, 0]; allowed
    /// each component in [-1000, 1000].
    pub wind: [f64; 3],
    /// Orbit: altitude h of the circular orbit, m. Default 800e3; allowed [0, 1e9].
    pub altitude: f64,
    /// Orbit: radius R of the Earth, m. Default 6.378137e6 (equatorial, WGS 84);
    /// allowed (0, 1e9].
    pub earth_radius: f64,
    /// Orbit: gravitational parameter mu of the Earth, m^3/s^2. Default
    /// 3.986004418e14; allowed (0, 1e20].
    pub earth_mu: f64,
    /// Orbit: the local axis along which the launch axis (+z) points. Default
    /// `"along-track"`; allowed `"along-track"`, `"radial"`, `"cross-track"`.
    pub launch_axis: LaunchAxis,
}

impl Default for EnvironmentConfig {
    fn default() -> Self {
        EnvironmentConfig {
            kind: EnvironmentKind::Vacuum,
            gravity: 9.81,
            gravity_direction: [0.0, -1.0, 0.0],
            air_density: 1.225,
            thread_drag_coefficient: 1.2,
            tangential_drag_coefficient: 0.01,
            pilot_diameter: 0.06,
            pilot_drag_coefficient: 0.47,
            wind: [0.0; 3],
            altitude: 800e3,
            earth_radius: 6.378137e6,
            earth_mu: 3.986004418e14,
            launch_axis: LaunchAxis::AlongTrack,
        }
    }
}

/// Thresholds of the reported metrics (section 3.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsConfig {
    /// Spread-area fraction of A_d at and above which the net works effectively.
    /// Default 0.8; allowed (0, 1].
    pub effective_fraction: f64,
    /// Spread-area fraction whose first up-crossing opens the "first opening".
    /// Default 0.5; allowed (0, 1].
    pub opening_fraction: f64,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        MetricsConfig { effective_fraction: 0.8, opening_fraction: 0.5 }
    }
}

/// Time-stepping scheme.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// Velocity Verlet, symplectic, second order, one force evaluation a step (default).
    Verlet,
    /// Classical fourth-order Runge-Kutta, four force evaluations a step (cross-check).
    Rk4,
}

/// Time integration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorConfig {
    /// Scheme. Default `"verlet"`; allowed `"verlet"`, `"rk4"`.
    pub kind: IntegratorKind,
    /// Time step, s. Default 0 = automatic (see [`crate::model::Model::stable_step`]);
    /// allowed >= 0.
    pub dt: f64,
    /// Safety factor on the automatic step's stability bound. Default 0.08, chosen by
    /// measurement so that the reference energy budget closes within 1e-3 (see
    /// docs/validation.md); allowed (0, 1].
    pub safety: f64,
    /// Abort when the energy budget's closure error exceeds this fraction of the
    /// initial energy. Default 0.05; allowed > 0.
    pub max_energy_error: f64,
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        IntegratorConfig { kind: IntegratorKind::Verlet, dt: 0.0, safety: 0.08, max_energy_error: 0.05 }
    }
}

/// What the run records.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Interval between time-series rows (and output frames), s. Default 0.01; allowed > 0.
    pub interval: f64,
    /// Number of equal intervals between net snapshots (snapshots = this + 1,
    /// from t = 0 to the end). Default 12; allowed 1..=1000.
    pub snapshots: usize,
}

impl Default for OutputConfig {
    fn default() -> Self {
        OutputConfig { interval: 0.01, snapshots: 12 }
    }
}

/// The target's shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TargetShape {
    /// No target (default): the flight is that of the net alone, bit for bit.
    None,
    /// A solid sphere of `target.radius`.
    Sphere,
    /// A solid box of `target.half_extents`.
    Box,
    /// A solid cylinder of `target.radius` and `target.length`, along body z.
    Cylinder,
}

/// The rigid target body (docs/capture.md). Its keys other than `shape` are unused
/// when `shape = "none"`, but range-checked whatever the shape. A size key of
/// another shape must be left at its default (it would be ignored).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetConfig {
    /// Shape. Default `"none"`; allowed `"none"`, `"sphere"`, `"box"`, `"cylinder"`.
    pub shape: TargetShape,
    /// Mass, kg. Default 500; allowed (0, 1e9].
    pub mass: f64,
    /// Radius of a sphere or cylinder, m. Default 1; allowed (0, 1000], and the
    /// default for a box.
    pub radius: f64,
    /// Half extents of a box along its body axes, m. Default [1, 1, 1]; allowed
    /// each (0, 1000], and the default for a sphere or a cylinder.
    pub half_extents: [f64; 3],
    /// Length of a cylinder along its body z, m. Default 2; allowed (0, 1000], and
    /// the default for a sphere or a box.
    pub length: f64,
    /// Initial position of the centre of mass, m. Default [0, 0, 12]; allowed each
    /// [-1e6, 1e6], with the body clear of the folded net at launch (checked when
    /// the flight is built: [`crate::Simulation::new`]).
    pub position: [f64; 3],
    /// Initial velocity, m/s. Default [0, 0, 0]; allowed each [-1e4, 1e4].
    pub velocity: [f64; 3],
    /// Initial orientation as roll, pitch and yaw (z-y-x: yaw about z, then pitch
    /// about the new y, then roll about the new x), deg. Default [0, 0, 0];
    /// allowed each [-360, 360].
    pub orientation: [f64; 3],
    /// Initial angular velocity in body axes, deg/s. Default [0, 0, 0]; allowed
    /// each [-1e5, 1e5].
    pub angular_velocity: [f64; 3],
    /// Principal moments of inertia on the body axes, kg m^2. Default [0, 0, 0]:
    /// from the shape, as a uniform solid; allowed all zero, or each in (0, 1e12]
    /// with each no larger than the sum of the other two.
    pub inertia: [f64; 3],
    /// Whether the body is immovable (for tests). Default false.
    pub fixed: bool,
}

impl Default for TargetConfig {
    fn default() -> Self {
        TargetConfig {
            shape: TargetShape::None,
            mass: 500.0,
            radius: 1.0,
            half_extents: [1.0; 3],
            length: 2.0,
            position: [0.0, 0.0, 12.0],
            velocity: [0.0; 3],
            orientation: [0.0; 3],
            angular_velocity: [0.0; 3],
            inertia: [0.0; 3],
            fixed: false,
        }
    }
}

/// The penalty contact of the net's segments with the target (docs/capture.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactConfig {
    /// Penalty stiffness k of one contact, N/m. Default 1000; allowed (0, 1e9].
    pub stiffness: f64,
    /// Damping ratio zeta of one contact. Default 0.5; allowed [0, 1).
    pub damping_ratio: f64,
    /// Coulomb friction coefficient mu, static and kinetic. Default 0.3; allowed [0, 10].
    pub friction: f64,
    /// Steps between two evaluations of the contact, m: the contact is evaluated
    /// at every m-th state and acts there as an impulse of m steps (impulse
    /// multiple time stepping, docs/capture.md). Default 1 (every step); allowed
    /// from 1 to the most that keeps `m dt` within `1 / omega_max` of the net's
    /// fastest thread mode (6 for the reference net at its step of 8.32e-6 s).
    /// The automatic step keeps `m dt` within the contact's own stable step, so a
    /// large m shrinks it.
    pub interval: u32,
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig { stiffness: 1000.0, damping_ratio: 0.5, friction: 0.3, interval: 1 }
    }
}

/// The closing mechanism.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClosingMechanism {
    /// No closing (default).
    None,
    /// A drawstring through the edge lines shortens their natural length.
    Drawstring,
}

/// What starts the closing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClosingTrigger {
    /// `closing.delay` after the launch.
    Time,
    /// `closing.delay` after the first contact with the target (default).
    Contact,
}

/// The closing of the net's mouth (docs/capture.md). Its keys other than
/// `mechanism` are unused when `mechanism = "none"`, but range-checked.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClosingConfig {
    /// Mechanism. Default `"none"`; allowed `"none"`, `"drawstring"`.
    pub mechanism: ClosingMechanism,
    /// What starts it. Default `"contact"` (needs a target); allowed `"time"`, `"contact"`.
    pub trigger: ClosingTrigger,
    /// Delay after the trigger, s. Default 0.2; allowed [0, 1e4].
    pub delay: f64,
    /// Rate at which the perimeter's natural length shortens, m/s. Default 10;
    /// allowed (0, 1e4].
    pub rate: f64,
    /// Shortest perimeter, as a fraction of its natural length. Default 0.1;
    /// allowed (0, 1].
    pub min_fraction: f64,
}

impl Default for ClosingConfig {
    fn default() -> Self {
        ClosingConfig {
            mechanism: ClosingMechanism::None,
            trigger: ClosingTrigger::Contact,
            delay: 0.2,
            rate: 10.0,
            min_fraction: 0.1,
        }
    }
}

/// Why a scenario was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// A value lies outside its allowed range.
    #[error("`{key}` = {value}: allowed {allowed}")]
    OutOfRange {
        /// Dotted key path of the field.
        key: String,
        /// The refused value, as written.
        value: String,
        /// The allowed range, in words.
        allowed: String,
    },
    /// A dotted key path names no field.
    #[error("unknown key `{key}`{hint}")]
    UnknownKey {
        /// The dotted key path.
        key: String,
        /// A hint with the keys allowed at that level.
        hint: String,
    },
    /// A value has the wrong type for its field.
    #[error("`{key}`: {message}")]
    WrongType {
        /// Dotted key path of the field.
        key: String,
        /// What was expected.
        message: String,
    },
}

impl ScenarioError {
    /// The dotted key path the error is about.
    pub fn key(&self) -> &str {
        match self {
            ScenarioError::OutOfRange { key, .. }
            | ScenarioError::UnknownKey { key, .. }
            | ScenarioError::WrongType { key, .. } => key,
        }
    }
}

fn range_err(key: &str, value: impl ToString, allowed: &str) -> ScenarioError {
    ScenarioError::OutOfRange { key: key.into(), value: value.to_string(), allowed: allowed.into() }
}

/// A finite number strictly above zero.
fn positive(key: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(range_err(key, v, "a finite number > 0"))
    }
}

/// A finite number in [lo, hi].
fn within(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(range_err(key, v, &format!("a finite number in [{lo}, {hi}]")))
    }
}

impl Scenario {
    /// The paper's "no control added" case: no belts and a free (unbraked) tether.
    pub fn no_control() -> Self {
        let [(_, none), ..] = Scenario::default().paper_cases();
        none
    }

    /// The paper's comparison built on this scenario, in order: `"no-control"` (no
    /// belts, `brake.force = 0`), `"belts"` (`brake.force = 0`), `"brake"` (no belts)
    /// and `"both"` (this scenario, the paper's "control added" when it is the default).
    /// [`Scenario::check_paper_base`] says whether each case is then what its name says.
    pub fn paper_cases(&self) -> [(&'static str, Scenario); 4] {
        let mut none = self.clone();
        none.belts.enabled = false;
        none.brake.force = 0.0;
        let mut belts = self.clone();
        belts.brake.force = 0.0;
        let mut brake = self.clone();
        brake.belts.enabled = false;
        [("no-control", none), ("belts", belts), ("brake", brake), ("both", self.clone())]
    }

    /// Whether this scenario can be the base of [`Scenario::paper_cases`], so that
    /// each case is what its name says: its belts on and a brake force above 0
    /// (the cases take the belts off, and the brake's force to 0, from the base,
    /// and `both` is the base itself). Else the key that is not, as
    /// [`ScenarioError::OutOfRange`].
    ///
    /// ```
    /// use netcast_core::Scenario;
    /// let mut s = Scenario::default();
    /// assert!(s.check_paper_base().is_ok());
    /// s.brake.force = 0.0;
    /// assert_eq!(s.check_paper_base().unwrap_err().key(), "brake.force");
    /// ```
    pub fn check_paper_base(&self) -> Result<(), ScenarioError> {
        let why = "in the base of the paper's four cases (they take the belts off and the brake's force to 0 \
                   from it, and `both` flies it as it is; `run` or `compare` flies other settings)";
        if !self.belts.enabled {
            return Err(ScenarioError::OutOfRange {
                key: "belts.enabled".into(),
                value: "false".into(),
                allowed: format!("true {why}"),
            });
        }
        if self.brake.force <= 0.0 || self.brake.force.is_nan() {
            return Err(ScenarioError::OutOfRange {
                key: "brake.force".into(),
                value: self.brake.force.to_string(),
                allowed: format!("> 0 {why}"),
            });
        }
        Ok(())
    }

    /// Flight `flight` of the ensemble of `seed`: this scenario with its launch
    /// scattered by [`Scenario::dispersion`]. For each pilot mass in corner order it
    /// draws, from the generator [`Rng::stream`]`(seed, flight)`, four standard
    /// normals (speed, angle, azimuth, mass) and one uniform in [0, 1) (delay), and
    /// adds `sd * z` (and `delay_max * u`) to the nominal value. Twenty numbers are
    /// drawn whatever the table holds, so that setting one term to zero leaves the
    /// others' draws as they were.
    ///
    /// The draw depends on (seed, flight) alone: flight k is the same in an ensemble
    /// of any size, on any thread count, and in every case of a comparison built
    /// from scenarios that share the table (common random numbers). A drawn value
    /// can leave its allowed range (a negative mass for a large `mass_sd`); that
    /// flight is then refused by [`Scenario::validate`], never clamped.
    ///
    /// ```
    /// use netcast_core::Scenario;
    /// let s = Scenario::default();
    /// let a = s.draw(42, 3);
    /// assert_eq!(a, s.draw(42, 3));
    /// assert_ne!(a.pilots.speed, s.pilots.speed);
    /// let mut calm = s.clone();
    /// calm.dispersion = netcast_core::scenario::DispersionConfig::NONE;
    /// assert_eq!(calm.draw(42, 3), calm);
    /// ```
    pub fn draw(&self, seed: u64, flight: usize) -> Scenario {
        let mut s = self.clone();
        let d = &self.dispersion;
        let p = &mut s.pilots;
        let mut rng = Rng::stream(seed, flight as u64);
        for i in 0..PILOT_COUNT {
            let z = [rng.normal(), rng.normal(), rng.normal(), rng.normal()];
            let u = rng.uniform();
            p.speed[i] += d.speed_sd * z[0];
            p.angle[i] += d.angle_sd * z[1];
            p.azimuth[i] += d.azimuth_sd * z[2];
            p.mass[i] += d.mass_sd * z[3];
            p.delay[i] += d.delay_max * u;
        }
        s
    }

    /// The launch inputs that [`Scenario::draw`] scatters, as `(dotted key, value)`
    /// in a fixed order: `pilots.speed.0..3`, `pilots.angle.*`, `pilots.azimuth.*`,
    /// `pilots.mass.*`, `pilots.delay.*`. The columns of an ensemble's flights.csv
    /// and of a study's scenario-table Monte Carlo.
    pub fn launch_inputs(&self) -> Vec<(String, f64)> {
        let p = &self.pilots;
        [("speed", &p.speed), ("angle", &p.angle), ("azimuth", &p.azimuth), ("mass", &p.mass), ("delay", &p.delay)]
            .iter()
            .flat_map(|(name, v)| v.iter().enumerate().map(move |(i, x)| (format!("pilots.{name}.{i}"), *x)))
            .collect()
    }

    /// Checks every field against its allowed range; the error names the key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let d = self.duration;
        if !(d.is_finite() && d > 0.0 && d <= 1e4) {
            return Err(range_err("duration", d, "a finite number in (0, 10000]"));
        }
        let n = self.net.nodes_per_edge;
        if !(2..=1000).contains(&n) {
            return Err(range_err("net.nodes_per_edge", n, "an integer in 2..=1000"));
        }
        positive("net.design_area", self.net.design_area)?;
        let s0 = self.net.fold_factor;
        if !(s0.is_finite() && s0 > 0.0 && s0 < 1.0) {
            return Err(range_err("net.fold_factor", s0, "a finite number in (0, 1)"));
        }
        positive("net.riser_length", self.net.riser_length)?;
        for i in 0..PILOT_COUNT {
            positive(&format!("pilots.mass.{i}"), self.pilots.mass[i])?;
            within(&format!("pilots.speed.{i}"), self.pilots.speed[i], 0.0, 1e4)?;
            within(&format!("pilots.angle.{i}"), self.pilots.angle[i], 0.0, 90.0)?;
            within(&format!("pilots.azimuth.{i}"), self.pilots.azimuth[i], -180.0, 180.0)?;
            within(&format!("pilots.delay.{i}"), self.pilots.delay[i], 0.0, 1e4)?;
        }
        let sc = &self.dispersion;
        within("dispersion.speed_sd", sc.speed_sd, 0.0, 1e4)?;
        within("dispersion.angle_sd", sc.angle_sd, 0.0, 90.0)?;
        within("dispersion.azimuth_sd", sc.azimuth_sd, 0.0, 180.0)?;
        within("dispersion.mass_sd", sc.mass_sd, 0.0, 1e4)?;
        within("dispersion.delay_max", sc.delay_max, 0.0, 1e4)?;
        for (class, m) in [
            ("mesh", &self.threads.mesh),
            ("edge", &self.threads.edge),
            ("diagonal", &self.threads.diagonal),
            ("riser", &self.threads.riser),
            ("tether", &self.threads.tether),
        ] {
            positive(&format!("threads.{class}.diameter"), m.diameter)?;
            positive(&format!("threads.{class}.density"), m.density)?;
            positive(&format!("threads.{class}.youngs_modulus"), m.youngs_modulus)?;
            within(&format!("threads.{class}.damping_ratio"), m.damping_ratio, 0.0, 10.0)?;
        }
        let b = &self.belts;
        positive("belts.force", b.force)?;
        positive("belts.l3_fraction", b.l3_fraction)?;
        within("belts.l2_fraction", b.l2_fraction, 0.0, 1.0)?;
        positive("belts.l1_fraction", b.l1_fraction)?;
        if b.l1_fraction >= b.l2_fraction {
            return Err(range_err(
                "belts.l1_fraction",
                b.l1_fraction,
                &format!("below belts.l2_fraction = {} (l1 < l2 <= l3)", b.l2_fraction),
            ));
        }
        within("belts.inner_fraction", b.inner_fraction, 0.0, 1.0)?;
        within("belts.outer_fraction", b.outer_fraction, 0.0, 1.0)?;
        if b.inner_fraction >= b.outer_fraction {
            return Err(range_err(
                "belts.inner_fraction",
                b.inner_fraction,
                &format!("below belts.outer_fraction = {}", b.outer_fraction),
            ));
        }
        positive("tether.segment_length", self.tether.segment_length)?;
        positive("tether.length", self.tether.length)?;
        if self.tether.length < self.tether.segment_length {
            return Err(range_err(
                "tether.length",
                self.tether.length,
                &format!("at least tether.segment_length = {}", self.tether.segment_length),
            ));
        }
        if self.tether.length / self.tether.segment_length > 1e6 {
            return Err(range_err("tether.length", self.tether.length, "at most 1e6 segments"));
        }
        within("brake.force", self.brake.force, 0.0, 1e6)?;
        within("brake.area_min", self.brake.area_min, 0.0, 10.0)?;
        within("brake.area_max", self.brake.area_max, 0.0, 10.0)?;
        if self.brake.area_min >= self.brake.area_max {
            return Err(range_err(
                "brake.area_min",
                self.brake.area_min,
                &format!("below brake.area_max = {}", self.brake.area_max),
            ));
        }
        let e = &self.environment;
        within("environment.gravity", e.gravity, 0.0, 1000.0)?;
        let g = e.gravity_direction;
        if !(g.iter().all(|c| c.is_finite()) && g.iter().any(|&c| c != 0.0)) {
            return Err(range_err("environment.gravity_direction", format!("{g:?}"), "a finite non-zero vector"));
        }
        within("environment.air_density", e.air_density, 0.0, 1000.0)?;
        within("environment.thread_drag_coefficient", e.thread_drag_coefficient, 0.0, 100.0)?;
        within("environment.tangential_drag_coefficient", e.tangential_drag_coefficient, 0.0, 100.0)?;
        within("environment.pilot_diameter", e.pilot_diameter, 0.0, 10.0)?;
        within("environment.pilot_drag_coefficient", e.pilot_drag_coefficient, 0.0, 100.0)?;
        for (k, &w) in e.wind.iter().enumerate() {
            within(&format!("environment.wind.{k}"), w, -1000.0, 1000.0)?;
        }
        within("environment.altitude", e.altitude, 0.0, 1e9)?;
        for (key, v, hi) in
            [("environment.earth_radius", e.earth_radius, 1e9), ("environment.earth_mu", e.earth_mu, 1e20)]
        {
            if !(v.is_finite() && v > 0.0 && v <= hi) {
                return Err(range_err(key, v, &format!("a finite number in (0, {hi:e}]")));
            }
        }
        let m = &self.metrics;
        if !(m.effective_fraction.is_finite() && m.effective_fraction > 0.0 && m.effective_fraction <= 1.0) {
            return Err(range_err("metrics.effective_fraction", m.effective_fraction, "a finite number in (0, 1]"));
        }
        if !(m.opening_fraction.is_finite() && m.opening_fraction > 0.0 && m.opening_fraction <= 1.0) {
            return Err(range_err("metrics.opening_fraction", m.opening_fraction, "a finite number in (0, 1]"));
        }
        let i = &self.integrator;
        within("integrator.dt", i.dt, 0.0, 1.0)?;
        if !(i.safety.is_finite() && i.safety > 0.0 && i.safety <= 1.0) {
            return Err(range_err("integrator.safety", i.safety, "a finite number in (0, 1]"));
        }
        positive("integrator.max_energy_error", i.max_energy_error)?;
        positive("output.interval", self.output.interval)?;
        if !(1..=1000).contains(&self.output.snapshots) {
            return Err(range_err("output.snapshots", self.output.snapshots, "an integer in 1..=1000"));
        }
        self.validate_capture()?;
        Ok(())
    }

    /// The checks of `[target]`, `[contact]` and `[closing]`.
    fn validate_capture(&self) -> Result<(), ScenarioError> {
        let t = &self.target;
        if !(t.mass.is_finite() && t.mass > 0.0 && t.mass <= 1e9) {
            return Err(range_err("target.mass", t.mass, "a finite number in (0, 1e9]"));
        }
        let size = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 && v <= 1000.0 {
                Ok(())
            } else {
                Err(range_err(key, v, "a finite number in (0, 1000]"))
            }
        };
        size("target.radius", t.radius)?;
        size("target.length", t.length)?;
        for k in 0..3 {
            size(&format!("target.half_extents.{k}"), t.half_extents[k])?;
            within(&format!("target.position.{k}"), t.position[k], -1e6, 1e6)?;
            within(&format!("target.velocity.{k}"), t.velocity[k], -1e4, 1e4)?;
            within(&format!("target.orientation.{k}"), t.orientation[k], -360.0, 360.0)?;
            within(&format!("target.angular_velocity.{k}"), t.angular_velocity[k], -1e5, 1e5)?;
        }
        let i = t.inertia;
        if i != [0.0; 3] {
            // Each moment in range first, so that a bad one is named rather than a
            // good one whose triangle inequality it breaks.
            for (k, &v) in i.iter().enumerate() {
                if !(v.is_finite() && v > 0.0 && v <= 1e12) {
                    return Err(range_err(
                        &format!("target.inertia.{k}"),
                        v,
                        "a finite number in (0, 1e12] (or all three 0: from the shape)",
                    ));
                }
            }
            for (k, &v) in i.iter().enumerate() {
                let others = i[(k + 1) % 3] + i[(k + 2) % 3];
                if v > others {
                    return Err(range_err(
                        &format!("target.inertia.{k}"),
                        v,
                        &format!("at most the sum of the other two moments, {others} (the triangle inequality of a rigid body)"),
                    ));
                }
            }
        }
        if t.shape != TargetShape::None {
            if self.environment.kind == EnvironmentKind::Orbit {
                return Err(range_err(
                    "target.shape",
                    format!("{:?}", t.shape).to_lowercase(),
                    "\"none\" with environment.kind = \"orbit\" (a target flies in \"vacuum\" or \"ground\")",
                ));
            }
            if self.integrator.kind != IntegratorKind::Verlet {
                return Err(range_err(
                    "target.shape",
                    format!("{:?}", t.shape).to_lowercase(),
                    "\"none\" with integrator.kind = \"rk4\" (a target needs \"verlet\")",
                ));
            }
            // A size key of another shape would be read and then ignored: it must
            // stay at its default (a run's own scenario.toml, which writes every
            // key, then reads back as it was).
            let d = TargetConfig::default();
            let (shape, takes) = match t.shape {
                TargetShape::Sphere => ("sphere", "target.radius"),
                TargetShape::Box => ("box", "target.half_extents"),
                _ => ("cylinder", "target.radius and target.length"),
            };
            let unused = [
                (t.shape != TargetShape::Box && t.half_extents != d.half_extents)
                    .then(|| ("target.half_extents", format!("{:?}", t.half_extents))),
                (t.shape == TargetShape::Box && t.radius != d.radius).then(|| ("target.radius", t.radius.to_string())),
                (t.shape != TargetShape::Cylinder && t.length != d.length)
                    .then(|| ("target.length", t.length.to_string())),
            ];
            if let Some((key, value)) = unused.into_iter().flatten().next() {
                let allowed =
                    format!("its default (left out) with target.shape = \"{shape}\", which takes {takes} alone");
                return Err(range_err(key, value, &allowed));
            }
        }
        let c = &self.contact;
        if !(c.stiffness.is_finite() && c.stiffness > 0.0 && c.stiffness <= 1e9) {
            return Err(range_err("contact.stiffness", c.stiffness, "a finite number in (0, 1e9]"));
        }
        if !(c.damping_ratio.is_finite() && c.damping_ratio >= 0.0 && c.damping_ratio < 1.0) {
            return Err(range_err("contact.damping_ratio", c.damping_ratio, "a finite number in [0, 1)"));
        }
        within("contact.friction", c.friction, 0.0, 10.0)?;
        if c.interval == 0 {
            return Err(range_err("contact.interval", c.interval, "a whole number of steps, at least 1"));
        }
        let z = &self.closing;
        within("closing.delay", z.delay, 0.0, 1e4)?;
        if !(z.rate.is_finite() && z.rate > 0.0 && z.rate <= 1e4) {
            return Err(range_err("closing.rate", z.rate, "a finite number in (0, 1e4]"));
        }
        if !(z.min_fraction.is_finite() && z.min_fraction > 0.0 && z.min_fraction <= 1.0) {
            return Err(range_err("closing.min_fraction", z.min_fraction, "a finite number in (0, 1]"));
        }
        if z.mechanism != ClosingMechanism::None && z.trigger == ClosingTrigger::Contact && t.shape == TargetShape::None
        {
            return Err(range_err(
                "closing.trigger",
                "\"contact\"",
                "\"time\" when target.shape = \"none\" (there is nothing to touch)",
            ));
        }
        Ok(())
    }

    /// Whether the flight has a target or a closing mechanism: such a flight flies
    /// alone, never as a lane of a batch ([`crate::batch`]).
    pub fn has_capture(&self) -> bool {
        self.target.shape != TargetShape::None || self.closing.mechanism != ClosingMechanism::None
    }

    /// Sets one field by its dotted key path. Array elements are addressed by index
    /// (`pilots.speed.2`), and a final `*` sets every element (`pilots.speed.*`, the
    /// four pilots alike). The value is read as a TOML value (`12`, `0.5`, `true`,
    /// `"paper"`, `[1, 2, 3, 4]`); a bare word that is not TOML is taken as a string,
    /// so `belts.law=paper` works. Ranges are not checked here: call [`Scenario::validate`].
    pub fn set(&mut self, path: &str, value: &str) -> Result<(), ScenarioError> {
        let parsed: toml::Value = parse_value(value);
        let mut root = toml::Value::try_from(&*self).expect("a scenario always serialises");
        // A final `*` sets every element of a list: `pilots.speed.* = 25`.
        let (stem, every) = match path.strip_suffix(".*") {
            Some(stem) if !stem.is_empty() => (stem, true),
            _ => (path, false),
        };
        let slot = slot_of(&mut root, stem)?;
        // Integers are accepted where a float is expected.
        let fit = |slot: &toml::Value, parsed: toml::Value| match (slot, parsed) {
            (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
            (_, p) => p,
        };
        if every {
            let toml::Value::Array(items) = slot else {
                return Err(ScenarioError::UnknownKey {
                    key: path.into(),
                    hint: format!(" (`{stem}` is not a list: `*` stands for every element of a list)"),
                });
            };
            for item in items.iter_mut() {
                *item = fit(item, parsed.clone());
            }
        } else {
            *slot = fit(slot, parsed);
        }
        match root.try_into::<Scenario>() {
            Ok(s) => {
                *self = s;
                Ok(())
            }
            Err(e) => Err(ScenarioError::WrongType { key: path.into(), message: e.message().to_string() }),
        }
    }
}

impl Scenario {
    /// The value of one field by its dotted key path, as [`Scenario::set`] names
    /// it (`belts.force`, `pilots.speed.2`, `pilots.speed` for the whole list); an
    /// unknown key gets the same error as `set`.
    ///
    /// ```
    /// use netcast_core::Scenario;
    /// let s = Scenario::default();
    /// assert_eq!(s.get("belts.force").unwrap().as_float(), Some(s.belts.force));
    /// assert_eq!(s.get("pilots.speed.2").unwrap().as_float(), Some(s.pilots.speed[2]));
    /// let e = s.get("belts.forse").unwrap_err().to_string();
    /// assert!(e.starts_with("unknown key `belts.forse` (keys at `belts`: "), "{e}");
    /// ```
    pub fn get(&self, path: &str) -> Result<toml::Value, ScenarioError> {
        let mut root = toml::Value::try_from(self).expect("a scenario always serialises");
        // `list.*` (every element, see `set`): the first stands for them.
        if let Some(stem) = path.strip_suffix(".*").filter(|s| !s.is_empty()) {
            if let toml::Value::Array(a) = slot_of(&mut root, stem)? {
                if let Some(first) = a.first() {
                    return Ok(first.clone());
                }
            }
        }
        slot_of(&mut root, path).map(|v| v.clone())
    }
}

/// The value at a dotted key path of a serialised scenario, or the error that
/// names the key and what the path's level holds.
fn slot_of<'a>(root: &'a mut toml::Value, path: &str) -> Result<&'a mut toml::Value, ScenarioError> {
    let keys: Vec<&str> = path.split('.').collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(ScenarioError::UnknownKey { key: path.into(), hint: String::new() });
    }
    let mut slot = root;
    for (depth, k) in keys.iter().enumerate() {
        let here = keys[..depth].join(".");
        slot = match slot {
            toml::Value::Table(t) => {
                if !t.contains_key(*k) {
                    let names: Vec<&str> = t.keys().map(|s| s.as_str()).collect();
                    let at = if here.is_empty() { String::from("the top level") } else { format!("`{here}`") };
                    return Err(ScenarioError::UnknownKey {
                        key: path.into(),
                        hint: format!(" (keys at {at}: {})", names.join(", ")),
                    });
                }
                t.get_mut(*k).expect("checked above")
            }
            toml::Value::Array(a) => {
                let len = a.len();
                match k.parse::<usize>() {
                    Ok(ix) if ix < len => &mut a[ix],
                    _ => {
                        return Err(ScenarioError::UnknownKey {
                            key: path.into(),
                            hint: format!(" (`{here}` is a list: index 0..{len})"),
                        })
                    }
                }
            }
            _ => {
                return Err(ScenarioError::UnknownKey {
                    key: path.into(),
                    hint: format!(" (`{here}` is a value, not a table)"),
                })
            }
        };
    }
    Ok(slot)
}

/// Reads a `--set` value as TOML, or as a bare string when it is not TOML.
fn parse_value(value: &str) -> toml::Value {
    let doc = format!("v = {value}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("the key was written above"),
        Err(_) => toml::Value::String(value.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_final_star_sets_every_element_of_a_list() {
        let mut s = Scenario::default();
        s.set("pilots.speed.*", "25").unwrap();
        assert_eq!(s.pilots.speed, [25.0; PILOT_COUNT]);
        s.set("pilots.angle.*", "40.5").unwrap();
        assert_eq!(s.pilots.angle, [40.5; PILOT_COUNT]);
        // Only a list takes it, and it names the key.
        let e = s.set("belts.force.*", "3").unwrap_err().to_string();
        assert!(e.contains("belts.force.*") && e.contains("not a list"), "{e}");
        let e = s.set("pilots.*", "3").unwrap_err().to_string();
        assert!(e.contains("pilots.*"), "{e}");
        // A wrong type is refused with the key named, and nothing changes.
        let before = s.clone();
        assert!(s.set("pilots.speed.*", "\"fast\"").unwrap_err().to_string().contains("pilots.speed.*"));
        assert_eq!(s, before);
    }
}
