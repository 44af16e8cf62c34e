//! The key-docs table: every scenario key with its unit, allowed range and meaning,
//! and the writers built on it (the commented TOML of `netcast scenario` and the
//! Markdown reference in `docs/scenarios.md`).
//!
//! The units and ranges are those of the doc comments in `netcast_core::scenario`;
//! a test checks that every key of the serialised default scenario has an entry
//! here and that every entry names a key, so the table cannot drift.

use netcast_core::Scenario;
use std::fmt::Write;

/// Documentation of one scenario key.
#[derive(Clone, Copy, Debug)]
pub struct KeyDoc {
    /// Dotted key path (an array key covers its four elements, `pilots.mass.0` ...).
    pub key: &'static str,
    /// SI unit, or `-` when dimensionless.
    pub unit: &'static str,
    /// Allowed values, in words.
    pub allowed: &'static str,
    /// What the key means.
    pub doc: &'static str,
}

/// Every key of a scenario, in file order.
pub const KEYS: &[KeyDoc] = &[
    KeyDoc {
        key: "duration",
        unit: "s",
        allowed: "(0, 10000]",
        doc: "Simulated flight time: the flight takes whole steps, the fewest that reach it (at least one), so it ends at or just past it.",
    },
    KeyDoc { key: "end", unit: "-", allowed: "\"duration\", \"first-spell\"", doc: "When the flight ends: at `duration`, or (`first-spell`) at the first step below the effective threshold after the first spell of effective working (or at `duration` if sooner). The effective working time and distance are then final and a design study flies a fraction of the time; every other metric (the first opening's peak among them) covers the flight up to its end." },
    KeyDoc { key: "net.nodes_per_edge", unit: "-", allowed: "integer 2..=1000", doc: "Mesh nodes on each edge line, N (N x N mesh nodes); even N adds a centre node where the diagonals cross." },
    KeyDoc { key: "net.design_area", unit: "m^2", allowed: "> 0", doc: "Design (fully unfolded, flat) area A_d." },
    KeyDoc { key: "net.fold_factor", unit: "-", allowed: "(0, 1)", doc: "Fold factor s0: the folded net is the design net scaled by s0." },
    KeyDoc { key: "net.riser_length", unit: "m", allowed: "> 0", doc: "Natural length of each pilot riser." },
    KeyDoc { key: "pilots.mass", unit: "kg", allowed: "> 0 each", doc: "Mass of each pilot mass, in corner order (-x-y, +x-y, +x+y, -x+y)." },
    KeyDoc { key: "pilots.speed", unit: "m/s", allowed: "[0, 10000] each", doc: "Launch speed of each pilot mass." },
    KeyDoc { key: "pilots.angle", unit: "deg", allowed: "[0, 90] each", doc: "Angle between each launch velocity and the launch axis (+z)." },
    KeyDoc { key: "pilots.azimuth", unit: "deg", allowed: "[-180, 180] each", doc: "Azimuth of each launch velocity from its corner's radial direction, counter-clockwise about +z." },
    KeyDoc { key: "pilots.delay", unit: "s", allowed: "[0, 10000] each", doc: "Firing delay of each pilot mass; until it fires it is held at rest in its folded position (it fires at the first step at or after its delay)." },
    KeyDoc { key: "dispersion.speed_sd", unit: "m/s", allowed: "[0, 10000]", doc: "Launch scatter of an ensemble (`netcast run --ensemble K`, `netcast paper`; a single flight ignores it; docs/ensembles.md): standard deviation of each pilot mass's launch speed, drawn independently per pilot (normal). Default 1 % of 20 m/s, a spring or pyrotechnic launcher's repeatability: a choice, not a measurement." },
    KeyDoc { key: "dispersion.angle_sd", unit: "deg", allowed: "[0, 90]", doc: "Launch scatter: standard deviation of each launch angle from the axis (normal, per pilot); default: launch-tube pointing plus tip-off." },
    KeyDoc { key: "dispersion.azimuth_sd", unit: "deg", allowed: "[0, 180]", doc: "Launch scatter: standard deviation of each launch azimuth (normal, per pilot)." },
    KeyDoc { key: "dispersion.mass_sd", unit: "kg", allowed: "[0, 10000]", doc: "Launch scatter: standard deviation of each pilot mass (normal, per pilot); default 1 % of 1 kg." },
    KeyDoc { key: "dispersion.delay_max", unit: "s", allowed: "[0, 10000]", doc: "Launch scatter: each pilot's extra firing delay is uniform on [0, delay_max) (per pilot); default: initiators fired by one command within about 1 ms. All five zero: identical flights." },
    KeyDoc { key: "threads.mesh.diameter", unit: "m", allowed: "> 0", doc: "Inner mesh threads (thin). Thread diameter." },
    KeyDoc { key: "threads.mesh.density", unit: "kg/m^3", allowed: "> 0", doc: "Inner mesh threads (thin). Material density." },
    KeyDoc { key: "threads.mesh.youngs_modulus", unit: "Pa", allowed: "> 0", doc: "Inner mesh threads (thin). Young's modulus E." },
    KeyDoc { key: "threads.mesh.damping_ratio", unit: "-", allowed: "[0, 10]", doc: "Inner mesh threads (thin). Damping ratio zeta of eq. 5." },
    KeyDoc { key: "threads.edge.diameter", unit: "m", allowed: "> 0", doc: "Edge lines (the perimeter). Thread diameter." },
    KeyDoc { key: "threads.edge.density", unit: "kg/m^3", allowed: "> 0", doc: "Edge lines (the perimeter). Material density." },
    KeyDoc { key: "threads.edge.youngs_modulus", unit: "Pa", allowed: "> 0", doc: "Edge lines (the perimeter). Young's modulus E." },
    KeyDoc { key: "threads.edge.damping_ratio", unit: "-", allowed: "[0, 10]", doc: "Edge lines (the perimeter). Damping ratio zeta of eq. 5." },
    KeyDoc { key: "threads.diagonal.diameter", unit: "m", allowed: "> 0", doc: "Diagonal lines. Thread diameter." },
    KeyDoc { key: "threads.diagonal.density", unit: "kg/m^3", allowed: "> 0", doc: "Diagonal lines. Material density." },
    KeyDoc { key: "threads.diagonal.youngs_modulus", unit: "Pa", allowed: "> 0", doc: "Diagonal lines. Young's modulus E." },
    KeyDoc { key: "threads.diagonal.damping_ratio", unit: "-", allowed: "[0, 10]", doc: "Diagonal lines. Damping ratio zeta of eq. 5." },
    KeyDoc { key: "threads.riser.diameter", unit: "m", allowed: "> 0", doc: "Pilot risers. Thread diameter." },
    KeyDoc { key: "threads.riser.density", unit: "kg/m^3", allowed: "> 0", doc: "Pilot risers. Material density." },
    KeyDoc { key: "threads.riser.youngs_modulus", unit: "Pa", allowed: "> 0", doc: "Pilot risers. Young's modulus E." },
    KeyDoc { key: "threads.riser.damping_ratio", unit: "-", allowed: "[0, 10]", doc: "Pilot risers. Damping ratio zeta of eq. 5." },
    KeyDoc { key: "threads.tether.diameter", unit: "m", allowed: "> 0", doc: "Connecting tether. Thread diameter." },
    KeyDoc { key: "threads.tether.density", unit: "kg/m^3", allowed: "> 0", doc: "Connecting tether. Material density." },
    KeyDoc { key: "threads.tether.youngs_modulus", unit: "Pa", allowed: "> 0", doc: "Connecting tether. Young's modulus E." },
    KeyDoc { key: "threads.tether.damping_ratio", unit: "-", allowed: "[0, 10]", doc: "Connecting tether. Damping ratio zeta of eq. 5." },
    KeyDoc { key: "belts.enabled", unit: "-", allowed: "true, false", doc: "Whether tear belts are fitted on the diagonal segments (control 1)." },
    KeyDoc { key: "belts.law", unit: "-", allowed: "\"elastic-plastic\", \"paper\", \"fitted\"", doc: "Tear-belt force law: elastic-plastic with history, the paper's eq. 10 (typo corrected), or the paper's least-squares fit of eq. 10 (a smooth degree-8 polynomial in e / l3 with no history: it stores energy and gives it back, and absorbs only what it holds when it breaks at l3; docs/paper-claim.md)." },
    KeyDoc { key: "belts.force", unit: "N", allowed: "> 0", doc: "Tearing force f." },
    KeyDoc { key: "belts.l3_fraction", unit: "-", allowed: "> 0", doc: "l3 as a fraction of the segment's unfolding travel (1 - s0) l0." },
    KeyDoc { key: "belts.l2_fraction", unit: "-", allowed: "(l1_fraction, 1]", doc: "l2 / l3: where the force starts to fall." },
    KeyDoc { key: "belts.l1_fraction", unit: "-", allowed: "(0, l2_fraction)", doc: "l1 / l3: end of the elastic branch." },
    KeyDoc { key: "belts.inner_fraction", unit: "-", allowed: "[0, outer_fraction)", doc: "Placement: a diagonal segment carries a belt when its midpoint lies between inner_fraction and outer_fraction of the centre-to-corner distance from the centre." },
    KeyDoc { key: "belts.outer_fraction", unit: "-", allowed: "(inner_fraction, 1]", doc: "Outer end of the belt placement band (1 with inner_fraction 0: every diagonal segment)." },
    KeyDoc { key: "tether.enabled", unit: "-", allowed: "true, false", doc: "Whether the net is tethered to the launcher." },
    KeyDoc { key: "tether.segment_length", unit: "m", allowed: "> 0", doc: "Natural length of each stored tether segment." },
    KeyDoc { key: "tether.length", unit: "m", allowed: ">= segment_length, at most 1e6 segments", doc: "Total tether length (rounded to whole segments); its far end stays fixed to the launcher." },
    KeyDoc { key: "brake.force", unit: "N", allowed: "[0, 1e6]", doc: "Brake force f_b on the tether node leaving the mechanism (control 2); 0 = free payout." },
    KeyDoc { key: "brake.area_min", unit: "-", allowed: "[0, area_max)", doc: "Lower end of the brake's area window, as a fraction of A_d." },
    KeyDoc { key: "brake.area_max", unit: "-", allowed: "(area_min, 10]", doc: "Upper end of the brake's area window, as a fraction of A_d." },
    KeyDoc { key: "environment.kind", unit: "-", allowed: "\"vacuum\", \"ground\", \"orbit\"", doc: "Environment acting on the net: free space, a ground test (gravity and air drag), or orbital relative motion (Clohessy-Wiltshire)." },
    KeyDoc { key: "environment.gravity", unit: "m/s^2", allowed: "[0, 1000]", doc: "Ground: magnitude of gravity." },
    KeyDoc { key: "environment.gravity_direction", unit: "-", allowed: "any finite non-zero vector", doc: "Ground: direction of gravity in netcast's frame (normalised); the launch axis +z is horizontal by default." },
    KeyDoc { key: "environment.air_density", unit: "kg/m^3", allowed: "[0, 1000] (0 = no drag)", doc: "Ground: air density rho." },
    KeyDoc { key: "environment.thread_drag_coefficient", unit: "-", allowed: "[0, 100]", doc: "Ground: cross-flow drag coefficient of a thread as a cylinder, on its projected area d l." },
    KeyDoc { key: "environment.tangential_drag_coefficient", unit: "-", allowed: "[0, 100]", doc: "Ground: tangential (skin-friction) drag coefficient of a thread, on its wetted area pi d l." },
    KeyDoc { key: "environment.pilot_diameter", unit: "m", allowed: "[0, 10] (0 = no pilot drag)", doc: "Ground: diameter of each pilot mass as a sphere." },
    KeyDoc { key: "environment.pilot_drag_coefficient", unit: "-", allowed: "[0, 100]", doc: "Ground: drag coefficient of a pilot mass as a sphere." },
    KeyDoc { key: "environment.wind", unit: "m/s", allowed: "[-1000, 1000] each component", doc: "Ground: wind velocity in netcast's frame." },
    KeyDoc { key: "environment.altitude", unit: "m", allowed: "[0, 1e9]", doc: "Orbit: altitude h of the circular orbit." },
    KeyDoc { key: "environment.earth_radius", unit: "m", allowed: "(0, 1e9]", doc: "Orbit: radius R of the Earth." },
    KeyDoc { key: "environment.earth_mu", unit: "m^3/s^2", allowed: "(0, 1e20]", doc: "Orbit: gravitational parameter mu of the Earth." },
    KeyDoc { key: "environment.launch_axis", unit: "-", allowed: "\"along-track\", \"radial\", \"cross-track\"", doc: "Orbit: the local orbital axis along which the launch axis (+z) points." },
    KeyDoc { key: "metrics.effective_fraction", unit: "-", allowed: "(0, 1]", doc: "Spread-area fraction of A_d at and above which the net works effectively." },
    KeyDoc { key: "metrics.opening_fraction", unit: "-", allowed: "(0, 1]", doc: "Spread-area fraction whose first up-crossing opens the first opening." },
    KeyDoc { key: "integrator.kind", unit: "-", allowed: "\"verlet\", \"rk4\"", doc: "Time-stepping scheme: velocity Verlet or classical RK4 (cross-check)." },
    KeyDoc { key: "integrator.dt", unit: "s", allowed: "[0, 1]", doc: "Time step; 0 = automatic (stability bound times safety, shrunk to divide output.interval)." },
    KeyDoc { key: "integrator.safety", unit: "-", allowed: "(0, 1]", doc: "Safety factor on the automatic step's stability bound." },
    KeyDoc { key: "integrator.max_energy_error", unit: "-", allowed: "> 0", doc: "Abort when the energy budget's closure error exceeds this fraction of the initial energy." },
    KeyDoc { key: "output.interval", unit: "s", allowed: "> 0", doc: "Interval between time-series rows and output frames." },
    KeyDoc { key: "output.snapshots", unit: "-", allowed: "integer 1..=1000", doc: "Number of equal intervals between net snapshots (snapshots = this + 1)." },
    KeyDoc { key: "target.shape", unit: "-", allowed: "\"none\", \"sphere\", \"box\", \"cylinder\" (not \"none\" with environment.kind = \"orbit\" or integrator.kind = \"rk4\")", doc: "The rigid target to catch (docs/capture.md): none (today's flight, bit for bit), a solid sphere, box or cylinder (its axis on body z). The other target keys are range-checked whatever the shape; a size key of another shape (radius for a box, half_extents for a sphere or a cylinder, length for a sphere or a box) must be left at its default, as it would be ignored. A flight with a target flies alone, not as a lane of a batch." },
    KeyDoc { key: "target.mass", unit: "kg", allowed: "(0, 1e9]", doc: "Target mass." },
    KeyDoc { key: "target.radius", unit: "m", allowed: "(0, 1000]; the default with shape = \"box\"", doc: "Radius of a sphere or a cylinder." },
    KeyDoc { key: "target.half_extents", unit: "m", allowed: "(0, 1000] each; the default with shape = \"sphere\" or \"cylinder\"", doc: "Half extents of a box along its body axes x, y, z." },
    KeyDoc { key: "target.length", unit: "m", allowed: "(0, 1000]; the default with shape = \"sphere\" or \"box\"", doc: "Length of a cylinder along its body z." },
    KeyDoc { key: "target.position", unit: "m", allowed: "[-1e6, 1e6] each; the body must clear the folded net at launch", doc: "Initial position of the target's centre of mass (the launcher is at the origin, the launch axis +z)." },
    KeyDoc { key: "target.velocity", unit: "m/s", allowed: "[-1e4, 1e4] each", doc: "Initial velocity of the target's centre of mass (ignored when fixed)." },
    KeyDoc { key: "target.orientation", unit: "deg", allowed: "[-360, 360] each", doc: "Initial orientation as roll, pitch, yaw: yaw about z, then pitch about the new y, then roll about the new x." },
    KeyDoc { key: "target.angular_velocity", unit: "deg/s", allowed: "[-1e5, 1e5] each", doc: "Initial angular velocity in body axes (the tumble; ignored when fixed)." },
    KeyDoc { key: "target.inertia", unit: "kg m^2", allowed: "all 0, or each (0, 1e12] and at most the sum of the other two", doc: "Principal moments of inertia on the body axes; [0, 0, 0] takes those of the uniform solid of the shape." },
    KeyDoc { key: "target.fixed", unit: "-", allowed: "true, false", doc: "An immovable target (for tests): infinite mass, at rest." },
    KeyDoc { key: "contact.stiffness", unit: "N/m", allowed: "(0, 1e9]", doc: "Penalty stiffness k of one contact (a segment or a lone node against the target); the automatic step also respects it." },
    KeyDoc { key: "contact.damping_ratio", unit: "-", allowed: "[0, 1)", doc: "Damping ratio zeta of one contact: restitution exp(-pi zeta / sqrt(1 - zeta^2))." },
    KeyDoc { key: "contact.friction", unit: "-", allowed: "[0, 10]", doc: "Coulomb friction coefficient mu between the net and the target, static and kinetic." },
    KeyDoc { key: "contact.interval", unit: "steps", allowed: "1 or more, with m dt <= 1 / omega_max of the fastest thread mode (6 for the reference net at its step)", doc: "Steps m between two evaluations of the contact: it is evaluated at every m-th state and acts there as an impulse of m steps (impulse multiple time stepping, docs/capture.md); 1 evaluates it every step. The automatic step keeps m dt within the contact's own stable step." },
    KeyDoc { key: "closing.mechanism", unit: "-", allowed: "\"none\", \"drawstring\"", doc: "Closing of the net's mouth: none, or a drawstring that shortens the natural length of the edge lines (the perimeter). A flight with a closing mechanism flies alone." },
    KeyDoc { key: "closing.trigger", unit: "-", allowed: "\"time\", \"contact\" (\"contact\" needs a target)", doc: "What starts the closing: the launch or the first contact with the target, plus closing.delay." },
    KeyDoc { key: "closing.delay", unit: "s", allowed: "[0, 1e4]", doc: "Delay from the trigger to the start of the closing." },
    KeyDoc { key: "closing.rate", unit: "m/s", allowed: "(0, 1e4]", doc: "Rate at which the drawstring shortens the perimeter's natural length." },
    KeyDoc { key: "closing.min_fraction", unit: "-", allowed: "(0, 1]", doc: "Shortest perimeter, as a fraction of its natural length: the drawstring stops there." },
];

/// The documentation of a key (an array element `pilots.mass.2` finds `pilots.mass`).
pub fn doc_of(key: &str) -> Option<&'static KeyDoc> {
    KEYS.iter().find(|d| d.key == key).or_else(|| {
        let (parent, last) = key.rsplit_once('.')?;
        last.parse::<usize>().ok()?;
        KEYS.iter().find(|d| d.key == parent)
    })
}

/// The value at a dotted path of a serialised scenario.
pub fn lookup<'a>(root: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(root, |v, k| match v {
        toml::Value::Table(t) => t.get(k),
        toml::Value::Array(a) => a.get(k.parse::<usize>().ok()?),
        _ => None,
    })
}

/// A scenario as a TOML value tree.
pub fn to_value(scenario: &Scenario) -> toml::Value {
    toml::Value::try_from(scenario).expect("a scenario always serialises")
}

/// Every leaf key of a serialised scenario, dotted (arrays are leaves).
pub fn leaf_keys(value: &toml::Value) -> Vec<String> {
    fn walk(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    walk(&path, v, out);
                }
            }
            _ => out.push(prefix.to_string()),
        }
    }
    let mut out = Vec::new();
    walk("", value, &mut out);
    out
}

fn parent(key: &str) -> &str {
    key.rsplit_once('.').map_or("", |(p, _)| p)
}

/// `scenario` as commented TOML: each key with its meaning, unit, default and
/// allowed range. Reading it back gives `scenario` again.
pub fn commented_toml(scenario: &Scenario) -> String {
    let value = to_value(scenario);
    let defaults = to_value(&Scenario::default());
    let mut out = String::new();
    let _ = writeln!(out, "# netcast scenario (netcast {}).", netcast_core::VERSION);
    let _ = writeln!(out, "# Units are SI, angles in degrees. A key left out takes its default.");
    let _ = writeln!(out, "# Any key can be overridden on the command line: --set net.nodes_per_edge=20");
    let mut section = "";
    for d in KEYS {
        let p = parent(d.key);
        if p != section {
            let _ = writeln!(out, "\n[{p}]");
            section = p;
        }
        let name = &d.key[p.len() + usize::from(!p.is_empty())..];
        let v = lookup(&value, d.key).expect("every documented key exists");
        let def = lookup(&defaults, d.key).expect("every documented key exists");
        let _ = writeln!(out, "\n# {}", d.doc);
        let _ = writeln!(out, "# unit: {}; default: {def}; allowed: {}", d.unit, d.allowed);
        let _ = writeln!(out, "{name} = {v}");
    }
    out
}

/// The scenario reference of `docs/scenarios.md`, in Markdown.
pub fn markdown_reference() -> String {
    let defaults = to_value(&Scenario::default());
    let mut out = String::from(
        "# Scenario reference\n\n\
         <!-- Generated from netcast-io's key table (crates/netcast-io/src/keys.rs); \
         run `NETCAST_BLESS=1 cargo test -p netcast-io` to refresh. -->\n\n\
         A scenario is a TOML file; every key is optional and takes the reference default \
         below when left out. `netcast scenario` writes this same list as a commented file to \
         start from, and `--set key=value` overrides any key on the command line (array \
         elements by index: `--set pilots.speed.2=21.5`). Unknown keys, wrong types, \
         non-finite numbers and values outside the allowed range are errors that name the \
         file, line, column and key; so is a file that holds nothing, not even a comment \
         (a file cut short or the wrong file: one that means the reference says so in a \
         comment).\n\n\
         The shipped examples in `scenarios/` include `paper.toml` (the reference, both \
         controls on), `net-30x30.toml` (a finer 30 x 30 mesh) and `strong-brake.toml` \
         (a 5 N brake over a wider window), and `capture-sphere.toml` and \
         `capture-tumbling-box.toml` (a target caught and closed, docs/capture.md).\n\n\
         | key | unit | default | allowed | meaning |\n| --- | --- | --- | --- | --- |\n",
    );
    for d in KEYS {
        let def = lookup(&defaults, d.key).expect("every documented key exists");
        let allowed = d.allowed.replace('|', "\\|");
        let _ = writeln!(out, "| `{}` | {} | `{def}` | {allowed} | {} |", d.key, d.unit, d.doc);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_is_documented_and_every_entry_is_a_key() {
        let keys = leaf_keys(&to_value(&Scenario::default()));
        for k in &keys {
            assert!(KEYS.iter().any(|d| d.key == k), "key `{k}` has no entry in KEYS");
        }
        for d in KEYS {
            assert!(keys.iter().any(|k| k == d.key), "KEYS entry `{}` is not a scenario key", d.key);
        }
        assert_eq!(keys.len(), KEYS.len());
    }

    #[test]
    fn commented_toml_reads_back() {
        let mut s = Scenario::default();
        s.set("net.nodes_per_edge", "13").unwrap();
        s.set("belts.law", "paper").unwrap();
        let text = commented_toml(&s);
        let back: Scenario = toml::from_str(&text).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn docs_scenarios_md_is_current() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scenarios.md");
        let want = markdown_reference();
        if std::env::var_os("NETCAST_BLESS").is_some() {
            std::fs::write(path, &want).unwrap();
        }
        let have = std::fs::read_to_string(path).unwrap_or_default();
        assert!(have == want, "docs/scenarios.md is stale: run NETCAST_BLESS=1 cargo test -p netcast-io");
    }
}
