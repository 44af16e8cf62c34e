//! # netcast-study
//!
//! Design studies of netcast: sweeps over lists, ranges, Latin-hypercube and Sobol
//! samples of the scenario's keys; Monte Carlo dispersions of the launch; NSGA-II
//! multi-objective optimisation of the controls. Runs go in parallel (rayon), each
//! stored the moment it ends, so that a killed study resumes with the same
//! command; a sweep splits into `--shard K/N` slices that [`merge`] joins.
//!
//! ```no_run
//! use netcast_study::{LoadedPlan, Options, run_sweep};
//! let plan = LoadedPlan::read("studies/belt-brake-grid.toml".as_ref()).unwrap();
//! let done = run_sweep(&plan, "out/grid".as_ref(), &Options::default()).unwrap();
//! println!("{} runs, {} ok", done.total_runs, done.ok);
//! ```
//!
//! - [`plan`]: the plan file and the run list it makes.
//! - [`runner`]: sweeps, resume, shards, merge, results.csv and statistics.
//! - [`shard`]: `--shard K/N`, and `--shard auto` from a SLURM or Kubernetes job array.
//! - [`optimize`]: NSGA-II over the scenario, the Pareto set, the best scenarios.
//! - [`nsga2`]: the algorithm itself, on plain functions.
//! - [`record`]: one run's stored result, written atomically.
//! - [`metrics`]: metric names and values.
//! - [`sobol`], [`rng`]: the quasi-random and seeded random numbers (`rng` is
//!   `netcast_core::rng`, the one generator of netcast).
//! - [`figures`]: the study figures.
//! - [`cli`]: the `sweep`, `sweep merge` and `optimize` commands, as arguments.
#![warn(missing_docs)]

pub mod cli;
pub mod error;
pub mod figures;
pub mod metrics;
pub mod nsga2;
pub mod optimize;
pub mod plan;
pub mod record;
/// The seeded random numbers, shared with the core (`netcast_core::rng`).
pub use netcast_core::rng;
pub mod runner;
pub mod sensitivity;
pub mod shard;
pub mod sobol;

pub use error::{Error, Result};

/// `n` and the noun, plural but for one, for messages: `1 run`, `2 runs`.
pub(crate) fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}
pub use optimize::{run_optimize, OptimizeOutcome};
pub use plan::{LoadedPlan, Plan};
pub use runner::{merge, run_sweep, Options, Shard, SweepOutcome};
pub use shard::ShardArg;
