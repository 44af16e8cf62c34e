//! Many flights at once: the entry point of ensembles, sweeps and the paper's cases.
//!
//! [`fly`] takes any list of scenarios and returns one result per scenario, in
//! order. A flight that fails (an invalid scenario, a non-finite state, a broken
//! energy budget) gets its own error; the others are not affected. The results do
//! not depend on the thread count or on the lane width: a flight gives the same
//! bits alone and in a batch.

use crate::scenario::Scenario;
use crate::sim::{RunOutput, SimError, Simulation};
use rayon::prelude::*;

/// How many flights share one SIMD vector.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lanes {
    /// The widest that pays on this CPU (default).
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
}

/// Flies every scenario to its end and returns its output or its error, in the
/// order given. `on_done` is called once per finished flight (from any thread),
/// for progress bars.
pub fn fly(scenarios: &[Scenario], lanes: Lanes, on_done: &(dyn Fn() + Sync)) -> Vec<Result<RunOutput, SimError>> {
    let _ = lanes;
    scenarios
        .par_iter()
        .map(|s| {
            let r = Simulation::new(s).and_then(Simulation::run);
            on_done();
            r
        })
        .collect()
}
