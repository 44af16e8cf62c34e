//! Many flights at once: the entry point of ensembles, sweeps and the paper's cases.
//!
//! [`fly`] takes any list of scenarios and returns one result per scenario, in
//! order. A planner groups the flights that share a topology and a step
//! ([`batch_key`]) into batches of `L` lanes, one flight per lane of an
//! [`F64x<L>`], and flies each batch with the one generic [`Simulation`]; what is
//! left of a group goes in narrower batches, and a flight that fits no batch flies
//! alone (`f64`). The batches run in parallel on rayon's pool.
//!
//! A flight that fails (an invalid scenario, a non-finite state, a broken energy
//! budget) gets its own error; the other lanes of its batch go on. The results do
//! not depend on the thread count or on the lane width: every lane operation is
//! the `f64` operation of the flight alone (see [`crate::lane`]), so a flight gives
//! the same bits alone and in a batch.
//!
//! A flight with a target or a closing mechanism (`target.shape`,
//! `closing.mechanism`) flies alone.
//!
//! # What may differ within a batch
//! The lanes carry their own pilot masses, launch speeds, angles, azimuths and
//! firing delays, belt force and belt lengths, brake force and window, metric
//! thresholds and energy bound ([`crate::model::LaneParams`]). Everything else,
//! the net, the threads' materials, the tether, the belt placement and law, the
//! environment, the integrator, the step, the duration and the output cadence, is
//! the batch key: flights that differ there fly in different batches.
//!
//! ```
//! use netcast_core::batch::{fly, Lanes};
//! use netcast_core::Scenario;
//! let mut s = Scenario::default();
//! s.duration = 0.05;
//! let mut t = s.clone();
//! t.pilots.speed[2] = 20.5;
//! let alone = fly(&[s.clone(), t.clone()], Lanes::Fixed(1), &|| ());
//! let paired = fly(&[s, t], Lanes::Fixed(2), &|| ());
//! let (a, b) = (alone[1].as_ref().unwrap(), paired[1].as_ref().unwrap());
//! assert_eq!(a.summary, b.summary); // the same bits, alone or as a lane
//! ```

use crate::lane::{F64x, Real};
use crate::model::Model;
use crate::scenario::Scenario;
use crate::sim::{Cadence, RunOutput, SimError, Simulation};
use crate::stop::Token;
use rayon::prelude::*;

/// How many flights share one SIMD vector.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lanes {
    /// The width that measured fastest on this machine's kind of CPU (default;
    /// see [`Lanes::width`]).
    #[default]
    Auto,
    /// Exactly this many lanes: 1, 2, 4 or 8 (1 flies every flight alone).
    Fixed(usize),
}

impl Lanes {
    /// The widths that [`Lanes::Fixed`] allows.
    pub const ALLOWED: [usize; 4] = [1, 2, 4, 8];

    /// Parses `auto` or one of [`Lanes::ALLOWED`].
    pub fn parse(s: &str) -> Result<Lanes, String> {
        if s == "auto" {
            return Ok(Lanes::Auto);
        }
        match s.parse::<usize>() {
            Ok(n) if Lanes::ALLOWED.contains(&n) => Ok(Lanes::Fixed(n)),
            _ => Err(format!("lanes must be auto, 1, 2, 4 or 8, not `{s}`")),
        }
    }

    /// The lane width: `Fixed(n)` is `n`; `Auto` is 4, the fastest width measured
    /// on this project's machines (docs/performance.md).
    pub fn width(self) -> usize {
        match self {
            Lanes::Auto => 4,
            Lanes::Fixed(n) => n,
        }
    }
}

/// The batch key of a scenario: everything that a batch's lanes must share (the
/// topology, materials, environment, integrator, step and output cadence), as
/// text. Two flights with the same key can fly as lanes of one batch. `None` for
/// an invalid scenario (it fails alone).
pub fn batch_key(s: &Scenario) -> Option<String> {
    let model = Model::build(s).ok()?;
    let cadence = Cadence::of(s, &model);
    let mut shared = s.clone();
    // What the lanes carry (LaneParams and the per-lane run settings).
    shared.pilots = Default::default();
    shared.dispersion = Default::default(); // already drawn into the pilots
    shared.belts.force = 0.0;
    shared.belts.l1_fraction = 0.0;
    shared.belts.l2_fraction = 0.0;
    shared.belts.l3_fraction = 0.0;
    shared.brake = Default::default();
    shared.metrics = Default::default();
    shared.integrator.max_energy_error = 0.0;
    // The step as flown (the automatic step depends on the masses).
    shared.integrator.dt = cadence.dt;
    shared.integrator.safety = 0.0;
    Some(format!("{shared:?} {cadence:?}"))
}

/// Flies every scenario to its end and returns its output or its error, in the
/// order given. `on_done` is called once per finished flight (from any thread),
/// for progress bars.
pub fn fly(scenarios: &[Scenario], lanes: Lanes, on_done: &(dyn Fn() + Sync)) -> Vec<Result<RunOutput, SimError>> {
    fly_with(scenarios, lanes, on_done, &Token::default())
}

/// [`fly`], stopped by `stop` as well as by the process-wide request: the flights
/// not finished then end with [`SimError::Interrupted`].
pub fn fly_with(
    scenarios: &[Scenario],
    lanes: Lanes,
    on_done: &(dyn Fn() + Sync),
    stop: &Token,
) -> Vec<Result<RunOutput, SimError>> {
    let width = lanes.width();
    // Group the flights by key, in order of first appearance; cut each group into
    // full batches; the rest fly alone.
    let keys: Vec<Option<String>> = scenarios.par_iter().map(batch_key).collect();
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    let mut jobs: Vec<Vec<usize>> = Vec::new();
    for (i, key) in keys.into_iter().enumerate() {
        match key {
            // A flight with a target or a closing mechanism flies alone: its contact
            // and its closing act lane by lane and change its model as it flies.
            Some(_) if scenarios[i].has_capture() => jobs.push(vec![i]),
            Some(key) if width > 1 => match groups.iter_mut().find(|(k, _)| *k == key) {
                Some((_, g)) => g.push(i),
                None => groups.push((key, vec![i])),
            },
            _ => jobs.push(vec![i]),
        }
    }
    // Each group in batches of the width, its remainder in the narrower widths.
    for (_, g) in groups {
        let mut rest = &g[..];
        for w in Lanes::ALLOWED.iter().rev().filter(|&&w| w <= width) {
            let mut chunks = rest.chunks_exact(*w);
            jobs.extend(chunks.by_ref().map(<[usize]>::to_vec));
            rest = chunks.remainder();
        }
    }
    let flown: Vec<Vec<(usize, Result<RunOutput, SimError>)>> = jobs
        .par_iter()
        .map(|job| {
            let batch: Vec<Scenario> = job.iter().map(|&i| scenarios[i].clone()).collect();
            let results = match job.len() {
                1 => vec![Simulation::new(&batch[0]).and_then(|s| s.with_stop(stop.clone()).run())],
                2 => fly_lanes::<F64x<2>>(&batch, stop),
                4 => fly_lanes::<F64x<4>>(&batch, stop),
                8 => fly_lanes::<F64x<8>>(&batch, stop),
                n => unreachable!("a batch of {n} lanes"),
            };
            for _ in job {
                on_done();
            }
            job.iter().copied().zip(results).collect()
        })
        .collect();
    let mut out: Vec<Option<Result<RunOutput, SimError>>> = (0..scenarios.len()).map(|_| None).collect();
    for (i, r) in flown.into_iter().flatten() {
        out[i] = Some(r);
    }
    out.into_iter().map(|r| r.expect("every flight is flown once")).collect()
}

/// Flies one full batch.
fn fly_lanes<R: Real>(batch: &[Scenario], stop: &Token) -> Vec<Result<RunOutput, SimError>> {
    match Simulation::<R>::batch(batch) {
        Ok(sim) => sim.with_stop(stop.clone()).run_lanes(),
        Err(e) => batch.iter().map(|_| Err(e.clone())).collect(),
    }
}
