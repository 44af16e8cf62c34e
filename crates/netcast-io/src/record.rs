//! The observer of a run: it writes one ParaView frame per output row as the run
//! goes, keeps the net snapshots, the animation frames and (when asked) the replay
//! frames in memory, and reports progress.

use crate::error::{Error, Result};
use crate::replay::{stride_for, ReplayFrames};
use crate::writers::{write_outline_vtp, write_vtp, PvdEntry};
use glam::{DQuat, DVec3};
use netcast_core::forces::contact::Shape;
use netcast_core::model::NodeKind;
use netcast_core::sim::Frame;
use netcast_core::{Model, Observer, ThreadClass};
use std::path::{Path, PathBuf};

/// Animation frames kept at most: every k-th output row from the first, and the
/// last row, for the smallest k that fits.
pub const MAX_ANIMATION_FRAMES: usize = 100;

/// The k of the animation's frames for a flight of `rows` output rows: rows 0, k,
/// 2k, ... up to row `rows - 1`, and that last row, make at most
/// [`MAX_ANIMATION_FRAMES`] frames.
pub fn animation_stride(rows: usize) -> usize {
    rows.saturating_sub(1).div_ceil(MAX_ANIMATION_FRAMES - 1).max(1)
}

/// The fixed topology of a model, enough to draw and write the net.
#[derive(Clone, Debug, Default)]
pub struct Topology {
    /// Links as (first node, second node, class).
    pub links: Vec<(usize, usize, ThreadClass)>,
    /// Tear belts as (first node, second node).
    pub belts: Vec<(usize, usize)>,
    /// What each node is.
    pub kinds: Vec<NodeKind>,
    /// Nodes of the net and the pilot masses: indices below this are always out.
    pub net_and_pilots: usize,
    /// Tether chain t_0 = C, t_1, ..., t_K.
    pub tether: Vec<usize>,
    /// Design area, m^2.
    pub design_area: f64,
    /// The target's shape (None without a target).
    pub target: Option<Shape>,
}

impl Topology {
    /// The topology of a model.
    pub fn of(model: &Model) -> Topology {
        let l = &model.links;
        Topology {
            links: (0..l.len()).map(|i| (l.a[i] as usize, l.b[i] as usize, l.class[i])).collect(),
            belts: (0..model.belts.len()).map(|k| (model.belts.a[k] as usize, model.belts.b[k] as usize)).collect(),
            kinds: (0..model.node_count).map(|i| model.kind(i)).collect(),
            net_and_pilots: model.pilots[3] + 1,
            tether: model.tether.as_ref().map_or_else(Vec::new, |t| t.nodes.iter().map(|&n| n as usize).collect()),
            design_area: model.design_area,
            target: model.target.as_ref().map(|t| t.shape),
        }
    }

    /// For each node, whether it is out of the mechanism when `released` tether
    /// nodes are out: net, pilots, t_1..t_r and the node N at the exit (t_(r+1)).
    /// Stored nodes further in are left out.
    pub fn visible(&self, released: usize) -> Vec<bool> {
        let mut v = vec![false; self.kinds.len()];
        v[..self.net_and_pilots].iter_mut().for_each(|b| *b = true);
        for &n in self.tether.iter().skip(1).take(released + 1) {
            v[n] = true;
        }
        v
    }
}

/// Node positions at one time.
#[derive(Clone, Debug)]
pub struct Snapshot {
    /// Time, s.
    pub t_s: f64,
    /// Snapshot index (0 = launch).
    pub index: usize,
    /// Tether nodes released.
    pub released: usize,
    /// Every node's position, m.
    pub position: Vec<DVec3>,
    /// The target's pose: centre (m) and orientation (None without a target).
    pub target: Option<(DVec3, DQuat)>,
}

impl Snapshot {
    /// The target's outline in the world frame, as polylines (m); empty without a target.
    pub fn target_outline(&self, topo: &Topology) -> Vec<Vec<DVec3>> {
        target_outline(topo, self.target)
    }
}

/// The target's outline at pose `(centre, orientation)` in the world frame, as
/// polylines (m); empty without a target.
fn target_outline(topo: &Topology, pose: Option<(DVec3, DQuat)>) -> Vec<Vec<DVec3>> {
    match (&topo.target, pose) {
        (Some(shape), Some((x, q))) => {
            shape.wireframe().into_iter().map(|l| l.into_iter().map(|p| x + q * p).collect()).collect()
        }
        _ => Vec::new(),
    }
}

impl Snapshot {
    /// The snapshot of a frame, numbered `index`.
    pub fn of(f: &Frame<'_>, index: usize) -> Snapshot {
        Snapshot {
            t_s: f.state.time,
            index,
            released: f.state.payout[0].released,
            position: f.state.position.clone(),
            target: f.state.target.first().map(|t| (t.body.position, t.body.orientation)),
        }
    }
}

/// Watches a run in memory, writing nothing: the topology and the net snapshots
/// that `snapshots.csv` is written from, and progress. The Python module's
/// observer.
pub struct Snapshots<'a> {
    progress: &'a (dyn Fn(f64) + Sync),
    /// The model's topology (set at the first frame).
    pub topology: Topology,
    /// Snapshots, in time order.
    pub snapshots: Vec<Snapshot>,
}

impl<'a> Snapshots<'a> {
    /// An observer that tells `progress` the fraction done, 0..=1, as the run goes.
    pub fn new(progress: &'a (dyn Fn(f64) + Sync)) -> Snapshots<'a> {
        Snapshots { progress, topology: Topology::default(), snapshots: Vec::new() }
    }
}

impl Observer for Snapshots<'_> {
    fn frame(&mut self, f: &Frame<'_>) {
        if self.topology.kinds.is_empty() {
            self.topology = Topology::of(f.model);
        }
        if let Some(k) = f.snapshot {
            self.snapshots.push(Snapshot::of(f, k));
        }
        (self.progress)(f.progress);
    }
}

/// Watches a run: ParaView frames, snapshots, animation frames and progress.
pub struct Recorder<'a> {
    dir: PathBuf,
    every: usize,
    rows: usize,
    row: usize,
    progress: &'a (dyn Fn(f64) + Sync),
    /// The model's topology (set at the first frame).
    pub topology: Topology,
    /// Snapshots, in time order.
    pub snapshots: Vec<Snapshot>,
    /// Animation frames, in time order: every `every`-th output row and the last
    /// ([`animation_stride`]).
    pub animation: Vec<Snapshot>,
    /// The latest output row when it was not on the stride (it becomes the
    /// animation's last frame).
    animation_last: Option<Snapshot>,
    /// Collection entries of the ParaView frames written.
    pub pvd: Vec<PvdEntry>,
    /// The frames of `replay.html`, when recorded ([`Recorder::with_replay`]).
    pub replay: Option<ReplayFrames>,
    /// Collection entries of the target's ParaView frames (`target.pvd`).
    pub target_pvd: Vec<PvdEntry>,
    error: Option<Error>,
}

impl<'a> Recorder<'a> {
    /// A recorder writing ParaView frames under `dir/vtk`, for a run of `rows` output rows.
    pub fn new(dir: &Path, rows: usize, progress: &'a (dyn Fn(f64) + Sync)) -> Result<Recorder<'a>> {
        let vtk = dir.join("vtk");
        std::fs::create_dir_all(&vtk).map_err(|e| Error::write(&vtk, e))?;
        Ok(Recorder {
            dir: dir.to_path_buf(),
            every: animation_stride(rows),
            rows,
            row: 0,
            progress,
            topology: Topology::default(),
            snapshots: Vec::new(),
            animation: Vec::new(),
            animation_last: None,
            pvd: Vec::new(),
            replay: None,
            target_pvd: Vec::new(),
            error: None,
        })
    }

    /// Also records the frames of `replay.html`: every output row, or every k-th
    /// and the last where all of them would pass
    /// [`FRAME_BYTES_PER_CASE`](crate::replay::FRAME_BYTES_PER_CASE).
    pub fn with_replay(mut self) -> Recorder<'a> {
        self.replay = Some(ReplayFrames::new(0));
        self
    }

    /// Ends the recording (the last output row becomes the animation's and the
    /// replay's last frame); the first write error met during the run, if any.
    pub fn finish(mut self) -> Result<Recorder<'a>> {
        self.animation.extend(self.animation_last.take());
        if let Some(r) = &mut self.replay {
            r.finish();
        }
        match self.error {
            Some(e) => Err(e),
            None => Ok(self),
        }
    }
}

impl Observer for Recorder<'_> {
    fn frame(&mut self, f: &Frame<'_>) {
        if self.topology.kinds.is_empty() {
            self.topology = Topology::of(f.model);
            if let Some(r) = &mut self.replay {
                *r = ReplayFrames::new(stride_for(self.rows, self.topology.kinds.len(), self.topology.links.len()));
            }
        }
        if let Some(k) = f.snapshot {
            self.snapshots.push(Snapshot::of(f, k));
        }
        if f.row.is_some() {
            if self.row.is_multiple_of(self.every) {
                self.animation.push(Snapshot::of(f, self.row));
                self.animation_last = None;
            } else {
                self.animation_last = Some(Snapshot::of(f, self.row));
            }
            let file = format!("vtk/frame_{:05}.vtp", self.row);
            if self.error.is_none() {
                let path = self.dir.join(&file);
                let tensions: Vec<f64> = f.evaluation.tension.clone();
                let pose = f.state.target.first().map(|t| (t.body.position, t.body.orientation));
                let outline = target_outline(&self.topology, pose);
                if !outline.is_empty() {
                    let file = format!("vtk/target_{:05}.vtp", self.row);
                    if let Err(e) = write_outline_vtp(&self.dir.join(&file), &outline) {
                        self.error = Some(e);
                    }
                    self.target_pvd.push(PvdEntry { t_s: f.state.time, file });
                }
                if let Err(e) = write_vtp(
                    &path,
                    &self.topology,
                    &f.state.position,
                    &tensions,
                    &f.evaluation.belt_force,
                    f.state.payout[0].released,
                ) {
                    self.error = Some(e);
                }
            }
            if let Some(r) = &mut self.replay {
                let released = f.state.payout[0].released;
                let pose = f.state.target.first().map(|t| (t.body.position, t.body.orientation));
                r.offer(self.row, f.state.time, released, &f.state.position, &f.evaluation.tension, pose);
            }
            self.pvd.push(PvdEntry { t_s: f.state.time, file });
            self.row += 1;
        }
        (self.progress)(f.progress);
    }
}
