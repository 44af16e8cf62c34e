//! # netcast-core
//!
//! The lumped-mass model of a space tether net deployed by four pilot masses, with
//! the two controls of the paper in `docs/paper` (fixed-force tear belts on the
//! diagonals and a friction brake on the connecting tether). The library does no
//! I/O: scenario files, writers, figures and the command line sit on top of it.
//!
//! - [`scenario`]: every input, as plain serde data; `Default` is the reference.
//! - [`model`]: topology, lumped masses and element constants, built once.
//! - [`state`]: positions, velocities, belt history and payout (structure-of-arrays).
//! - [`forces`]: one module per force law, and the one evaluation path.
//! - [`integrate`]: the time schemes (velocity Verlet, RK4) and the step rule.
//! - [`metrics`]: spread area, effective working, energy budget.
//! - [`sim`]: the run loop, its outputs and its errors.
//! - [`parallel`]: deterministic parallel loops over node blocks.
//! - [`rng`]: the seeded random numbers (xoshiro256**) of ensembles and studies.
//!
//! ```
//! use netcast_core::{Scenario, Simulation};
//! let mut s = Scenario::no_control();
//! s.duration = 0.2;
//! let out = Simulation::new(&s).unwrap().run().unwrap();
//! // The pilot masses pull the folded net open.
//! assert!(out.series.rows.last().unwrap().spread_area_m2 > out.series.rows[0].spread_area_m2);
//! ```
#![warn(missing_docs)]

pub mod batch;
pub mod estimate;
pub mod forces;
pub mod integrate;
pub mod lane;
pub mod metrics;
pub mod model;
pub mod parallel;
pub mod rigid;
pub mod rng;
pub mod scenario;
pub mod sim;
pub mod state;
pub mod stop;

pub use model::{Model, ThreadClass};
pub use scenario::Scenario;
pub use sim::{Observer, RunOutput, SimError, Simulation, Summary, TimeSeries};
pub use state::State;

/// The version of netcast, for outputs.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
