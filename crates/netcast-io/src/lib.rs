//! # netcast-io
//!
//! Everything between the core library and the user: scenario files and `--set`
//! overrides with located errors, the key-docs table, the output writers (CSV,
//! JSON, ParaView), the figures, the report and the atomic output folder.
//!
//! - [`scenario_file`]: load a scenario, apply overrides, validate, point at keys.
//! - [`keys`]: the documentation of every key; commented TOML and Markdown from it.
//! - [`case`]: run one case and write all its files; the paper's four cases.
//! - [`ensemble`]: K dispersed flights of a case, their statistics and files.
//! - [`record`]: the run's observer (ParaView frames, snapshots, animation).
//! - [`writers`]: `timeseries.csv`, `summary.json`, `snapshots.csv`, `.vtp`/`.pvd`.
//! - [`figures`]: PNG and SVG figures and the animated GIF (plotters).
//! - [`report`]: the comparison table and `report.md`.
//! - [`replay`]: `replay.html`, the 3D replay page (three.js, embedded).
//! - [`interrupt`]: SIGINT and SIGTERM ask the runs to stop.
//! - [`outdir`]: the temporary folder renamed into place at the end.

pub mod case;
pub mod ensemble;
pub mod error;
pub mod figures;
pub mod interrupt;
pub mod keys;
pub mod outdir;
pub mod record;
pub mod replay;
pub mod report;
pub mod scenario_file;
pub mod writers;

pub use case::{run_case, CaseResult};
pub use error::{Error, Result};
pub use outdir::Staging;
