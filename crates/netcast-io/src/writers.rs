//! The data files of a run: `timeseries.csv`, `summary.json`, `snapshots.csv` and
//! the ParaView collection (`frames.pvd` with one ASCII `.vtp` per output row).
//! Numbers are written in Rust's shortest round-trip form, so the same run gives
//! the same bytes. Every column is documented in `docs/outputs.md`.

use crate::error::{Error, Result};
use crate::record::{Snapshot, Topology};
use glam::DVec3;
use netcast_core::model::NodeKind;
use netcast_core::scenario::TargetShape;
use netcast_core::sim::Row;
use netcast_core::{Scenario, Summary, ThreadClass, TimeSeries};
use serde::Serialize;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// The columns of `timeseries.csv`, in order.
pub const TIMESERIES_COLUMNS: [&str; 30] = [
    "t_s",
    "spread_area_m2",
    "hull_area_m2",
    "area_fraction",
    "com_x_m",
    "com_y_m",
    "com_z_m",
    "com_vx_m_s",
    "com_vy_m_s",
    "com_vz_m_s",
    "com_speed_m_s",
    "kinetic_j",
    "elastic_threads_j",
    "elastic_belts_j",
    "damping_j",
    "tearing_j",
    "brake_j",
    "environment_work_j",
    "closure_rel",
    "released_length_m",
    "brake_force_n",
    "belts_torn",
    "belts_broken",
    "max_tension_mesh_n",
    "max_tension_edge_n",
    "max_tension_diagonal_n",
    "max_tension_riser_n",
    "max_tension_tether_n",
    "initial_j",
    "launched_j",
];

/// A body's position, velocity and speed as the columns give them: x, y, z (m),
/// vx, vy, vz and |v| (m/s).
fn motion(p: DVec3, v: DVec3) -> [f64; 7] {
    [p.x, p.y, p.z, v.x, v.y, v.z, v.length()]
}

/// The columns `timeseries.csv` adds after [`TIMESERIES_COLUMNS`] when the flight
/// has a target (docs/capture.md).
pub const CAPTURE_COLUMNS: [&str; 10] = [
    "contacts",
    "contact_nodes",
    "contact_force_n",
    "target_x_m",
    "target_y_m",
    "target_z_m",
    "target_vx_m_s",
    "target_vy_m_s",
    "target_vz_m_s",
    "target_speed_m_s",
];

/// The energy budget's terms of a target and a drawstring (docs/capture.md), the
/// last columns of `timeseries.csv` when the flight has either: with them
/// `closure_rel` can be recomputed row by row.
pub const BUDGET_COLUMNS: [&str; 5] = ["target_kinetic_j", "contact_elastic_j", "contact_j", "friction_j", "closing_j"];

/// The columns of `timeseries.csv` for a flight of `scenario`, in order:
/// [`TIMESERIES_COLUMNS`], then [`CAPTURE_COLUMNS`] with a target, then
/// [`BUDGET_COLUMNS`] with a target or a closing mechanism.
pub fn timeseries_columns(scenario: &Scenario) -> Vec<&'static str> {
    let mut columns = TIMESERIES_COLUMNS.to_vec();
    if scenario.target.shape != TargetShape::None {
        columns.extend(CAPTURE_COLUMNS);
    }
    if scenario.has_capture() {
        columns.extend(BUDGET_COLUMNS);
    }
    columns
}

/// The values of one row of `timeseries.csv` for a flight of `scenario`, in the
/// order of [`timeseries_columns`]: what the file holds, before it is formatted
/// (the Python module's `timeseries` reads them from here).
pub fn timeseries_values(scenario: &Scenario, r: &Row) -> Vec<f64> {
    let (e, t) = (&r.energy, &r.max_tension);
    let mut values = vec![r.t_s, r.spread_area_m2, r.hull_area_m2, r.area_fraction];
    values.extend(motion(r.com.position, r.com.velocity));
    values.extend([
        e.kinetic_j,
        e.elastic_threads_j,
        e.elastic_belts_j,
        e.damping_j,
        e.tearing_j,
        e.brake_j,
        e.environment_work_j,
        e.closure_rel,
        r.released_length_m,
        r.brake_force_n,
        r.belts_torn as f64,
        r.belts_broken as f64,
        t.mesh,
        t.edge,
        t.diagonal,
        t.riser,
        t.tether,
        e.initial_j,
        e.launched_j,
    ]);
    debug_assert_eq!(values.len(), TIMESERIES_COLUMNS.len());
    if scenario.target.shape != TargetShape::None {
        let c = r.capture.as_ref().expect("a flight with a target has its capture row");
        values.extend([c.contacts as f64, c.contact_nodes as f64, c.contact_force_n]);
        values.extend(motion(c.target_position, c.target_velocity));
    }
    if scenario.has_capture() {
        values.extend([e.target_kinetic_j, e.contact_elastic_j, e.contact_j, e.friction_j, e.closing_j]);
    }
    values
}

fn csv_err(path: &Path) -> impl Fn(csv::Error) -> Error + '_ {
    move |e| Error::write(path, e)
}

/// Writes `timeseries.csv` of a flight of `scenario`: one row per output interval,
/// the columns of [`timeseries_columns`].
pub fn write_timeseries(path: &Path, scenario: &Scenario, series: &TimeSeries) -> Result<()> {
    let mut w = csv::Writer::from_path(path).map_err(csv_err(path))?;
    w.write_record(timeseries_columns(scenario)).map_err(csv_err(path))?;
    for r in &series.rows {
        w.write_record(timeseries_values(scenario, r).iter().map(f64::to_string)).map_err(csv_err(path))?;
    }
    w.flush().map_err(|e| Error::write(path, e))
}

/// The content of `summary.json`: the core's summary, flattened, with the run's
/// wall time, the netcast version, the case name and the full resolved scenario.
#[derive(Serialize)]
pub struct SummaryFile<'a> {
    /// Case name.
    pub case: &'a str,
    /// netcast version.
    pub version: &'a str,
    /// Wall time of the simulation, s.
    pub wall_s: f64,
    /// The summary metrics.
    #[serde(flatten)]
    pub summary: &'a Summary,
    /// The resolved scenario.
    pub scenario: &'a Scenario,
}

/// The text of `summary.json` (without its final newline): what the file holds,
/// and what the Python module's `summary` is read from.
pub fn summary_json(file: &SummaryFile<'_>) -> String {
    serde_json::to_string_pretty(file).expect("a summary serialises")
}

/// Writes `summary.json`.
pub fn write_summary(path: &Path, file: &SummaryFile<'_>) -> Result<()> {
    let mut text = summary_json(file);
    text.push('\n');
    std::fs::write(path, text).map_err(|e| Error::write(path, e))
}

/// A short stable name of a node kind, as in `snapshots.csv`.
pub fn kind_name(k: &NodeKind) -> String {
    match k {
        NodeKind::Mesh { i, j } => format!("mesh_{i}_{j}"),
        NodeKind::Centre => "centre".into(),
        NodeKind::Pilot(p) => format!("pilot_{p}"),
        NodeKind::Tether(t) => format!("tether_{t}"),
        NodeKind::Point(k) => format!("point_{k}"),
    }
}

/// Writes `snapshots.csv`: every visible node's position at each snapshot time.
pub fn write_snapshots(path: &Path, topo: &Topology, snapshots: &[Snapshot]) -> Result<()> {
    let mut w = csv::Writer::from_path(path).map_err(csv_err(path))?;
    w.write_record(["t_s", "snapshot", "node", "kind", "x_m", "y_m", "z_m"]).map_err(csv_err(path))?;
    for s in snapshots {
        for (i, shown) in topo.visible(s.released).into_iter().enumerate() {
            if shown {
                let p = s.position[i];
                let rec = [
                    s.t_s.to_string(),
                    s.index.to_string(),
                    i.to_string(),
                    kind_name(&topo.kinds[i]),
                    p.x.to_string(),
                    p.y.to_string(),
                    p.z.to_string(),
                ];
                w.write_record(rec).map_err(csv_err(path))?;
            }
        }
    }
    w.flush().map_err(|e| Error::write(path, e))
}

/// Cell group of a line in the `.vtp` files.
pub fn group_of(class: ThreadClass) -> u8 {
    match class {
        ThreadClass::Mesh | ThreadClass::Edge | ThreadClass::Diagonal => 0,
        ThreadClass::Riser => 1,
        ThreadClass::Tether => 2,
    }
}
/// Cell group of the tear belts.
pub const BELT_GROUP: u8 = 3;
/// `class` value of the tear belts (threads use their class index 0..=4).
pub const BELT_CLASS: u8 = 5;

fn node_kind_code(k: &NodeKind) -> u8 {
    match k {
        NodeKind::Mesh { .. } => 0,
        NodeKind::Centre => 1,
        NodeKind::Pilot(_) => 2,
        NodeKind::Tether(_) => 3,
        NodeKind::Point(_) => 4,
    }
}

/// Writes one ParaView frame: the visible nodes as points, every thread segment and
/// belt between them as a line cell with its tension, class and group.
pub fn write_vtp(
    path: &Path,
    topo: &Topology,
    position: &[DVec3],
    tension: &[f64],
    belt_force: &[f64],
    released: usize,
) -> Result<()> {
    let visible = topo.visible(released);
    let mut index = vec![usize::MAX; visible.len()];
    let mut points = Vec::new();
    for (i, &v) in visible.iter().enumerate() {
        if v {
            index[i] = points.len();
            points.push(i);
        }
    }
    // (a, b, tension, class, group)
    let mut cells: Vec<(usize, usize, f64, u8, u8)> = Vec::new();
    for (l, &(a, b, class)) in topo.links.iter().enumerate() {
        if visible[a] && visible[b] {
            cells.push((index[a], index[b], tension[l], class as u8, group_of(class)));
        }
    }
    for (k, &(a, b)) in topo.belts.iter().enumerate() {
        cells.push((index[a], index[b], belt_force[k], BELT_CLASS, BELT_GROUP));
    }
    let mut s = String::with_capacity(64 * (points.len() + cells.len()) + 1024);
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(s, "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">");
    let _ = writeln!(s, "<PolyData>");
    let _ = writeln!(s, "<Piece NumberOfPoints=\"{}\" NumberOfLines=\"{}\">", points.len(), cells.len());
    let _ = writeln!(s, "<PointData Scalars=\"kind\">");
    let _ = writeln!(s, "<DataArray type=\"Int32\" Name=\"kind\" format=\"ascii\">");
    for &i in &points {
        let _ = writeln!(s, "{}", node_kind_code(&topo.kinds[i]));
    }
    let _ = writeln!(s, "</DataArray>\n<DataArray type=\"Int32\" Name=\"node\" format=\"ascii\">");
    for &i in &points {
        let _ = writeln!(s, "{i}");
    }
    let _ = writeln!(s, "</DataArray>\n</PointData>");
    let _ = writeln!(s, "<CellData Scalars=\"tension_n\">");
    let _ = writeln!(s, "<DataArray type=\"Float64\" Name=\"tension_n\" format=\"ascii\">");
    for c in &cells {
        let _ = writeln!(s, "{}", c.2);
    }
    let _ = writeln!(s, "</DataArray>\n<DataArray type=\"Int32\" Name=\"class\" format=\"ascii\">");
    for c in &cells {
        let _ = writeln!(s, "{}", c.3);
    }
    let _ = writeln!(s, "</DataArray>\n<DataArray type=\"Int32\" Name=\"group\" format=\"ascii\">");
    for c in &cells {
        let _ = writeln!(s, "{}", c.4);
    }
    let _ = writeln!(s, "</DataArray>\n</CellData>");
    let _ = writeln!(s, "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">");
    for &i in &points {
        let p = position[i];
        let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
    }
    let _ = writeln!(s, "</DataArray>\n</Points>");
    let _ = writeln!(s, "<Lines>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">");
    for c in &cells {
        let _ = writeln!(s, "{} {}", c.0, c.1);
    }
    let _ = writeln!(s, "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">");
    for k in 0..cells.len() {
        let _ = writeln!(s, "{}", 2 * (k + 1));
    }
    let _ = writeln!(s, "</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>");
    std::fs::write(path, s).map_err(|e| Error::write(path, e))
}

/// Writes one ParaView frame of the target: its outline as polylines (m), a
/// series of its own (`target.pvd`) beside the net's.
pub fn write_outline_vtp(path: &Path, lines: &[Vec<DVec3>]) -> Result<()> {
    let points: usize = lines.iter().map(Vec::len).sum();
    let mut s = String::with_capacity(64 * points + 512);
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(s, "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">");
    let _ = writeln!(s, "<PolyData>");
    let _ = writeln!(s, "<Piece NumberOfPoints=\"{points}\" NumberOfLines=\"{}\">", lines.len());
    let _ = writeln!(s, "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">");
    for p in lines.iter().flatten() {
        let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
    }
    let _ = writeln!(s, "</DataArray>\n</Points>");
    let _ = writeln!(s, "<Lines>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">");
    let mut next = 0;
    for l in lines {
        let ids: Vec<String> = (next..next + l.len()).map(|i| i.to_string()).collect();
        let _ = writeln!(s, "{}", ids.join(" "));
        next += l.len();
    }
    let _ = writeln!(s, "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">");
    let mut end = 0;
    for l in lines {
        end += l.len();
        let _ = writeln!(s, "{end}");
    }
    let _ = writeln!(s, "</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>");
    std::fs::write(path, s).map_err(|e| Error::write(path, e))
}

/// One entry of the ParaView collection.
#[derive(Clone, Debug)]
pub struct PvdEntry {
    /// Time, s.
    pub t_s: f64,
    /// File, relative to the `.pvd`.
    pub file: String,
}

/// Writes the ParaView collection `frames.pvd`.
pub fn write_pvd(path: &Path, entries: &[PvdEntry]) -> Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(|e| Error::write(path, e))?);
    let mut go = || -> std::io::Result<()> {
        writeln!(f, "<?xml version=\"1.0\"?>")?;
        writeln!(f, "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">")?;
        writeln!(f, "<Collection>")?;
        for e in entries {
            writeln!(f, "<DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>", e.t_s, e.file)?;
        }
        writeln!(f, "</Collection>\n</VTKFile>")?;
        f.flush()
    };
    go().map_err(|e| Error::write(path, e))
}
