//! One run's result on disk: `runs/r000012.json`, written atomically (a temporary
//! file, then a rename) the moment the run ends, so that a killed study loses no
//! finished run and never leaves half a record. A record is not synced to the
//! disk: a crash of the machine may lose it or leave it empty, and then it does
//! not parse and the next start runs it again, as it does any record it cannot
//! read. Syncing each record made a stop wait for the disk: 1.4 s in CI, and 4 s
//! here with another process writing to the disk.

use crate::error::{Error, Result};
use crate::plan::{toml_text, Assignment, RunSpec};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// It ran to its end.
    Ok,
    /// Its inputs were refused (an unknown key, a wrong type, a value out of range).
    Invalid,
    /// The simulation stopped early (a blow-up, a broken energy budget) or panicked.
    Failed,
}

impl Status {
    /// The word written in results.csv.
    pub fn word(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Invalid => "invalid",
            Status::Failed => "failed",
        }
    }
}

/// The stored result of one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The run's number in the study.
    pub index: usize,
    /// Fingerprint of everything that determines the run (base scenario and inputs).
    pub fingerprint: String,
    /// The inputs, as `[column, TOML text]`, in column order: each named by its
    /// key, but a draw of a key that a parameter or variable also sets by
    /// [`DRAWN`] after it (see [`column_names`]).
    pub inputs: Vec<(String, String)>,
    /// How it ended.
    pub status: Status,
    /// The error, when it did not end well.
    pub error: Option<String>,
    /// The run's summary (`netcast_core::Summary` as JSON), when it ended well.
    pub summary: Option<serde_json::Value>,
    /// Wall time of the run, s (not part of results.csv, which must not vary).
    pub wall_s: f64,
}

/// FNV-1a, 64 bits: a stable fingerprint (not a cryptographic one).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// What the column of a Monte Carlo draw is named after its key when a
/// `[[parameter]]` sweeps (a `[[variable]]` varies) that key too: the parameter's
/// column, named by the key, holds the swept value, and `KEY (drawn)` the value
/// drawn about it, the one flown.
pub const DRAWN: &str = " (drawn)";

/// The column names of inputs set in this order (case, parameters or variables,
/// then draws): each its key, but a key that an earlier input sets too, under
/// any spelling of its index (`pilots.speed.00` is `pilots.speed.0`), is
/// `KEY (drawn)`: a draw scattered about a swept value. Every name is then unique
/// even where its index is read. (A draw of `pilots.speed.0` beside a
/// `pilots.speed.*` or `pilots.speed` column keeps its key, which is already its
/// own.)
pub fn column_names<'a>(keys: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let keys: Vec<&str> = keys.into_iter().collect();
    let canonical: Vec<String> = keys.iter().map(|k| crate::plan::canonical(k)).collect();
    let drawn = |i: usize| canonical[..i].contains(&canonical[i]);
    (0..keys.len()).map(|i| if drawn(i) { format!("{}{DRAWN}", keys[i]) } else { keys[i].to_string() }).collect()
}

/// The inputs of a run as `[column, TOML text]` ([`column_names`]).
pub fn inputs(assignments: &[Assignment]) -> Vec<(String, String)> {
    let names = column_names(assignments.iter().map(|a| a.key.as_str()));
    names.into_iter().zip(assignments).map(|(n, a)| (n, toml_text(&a.value))).collect()
}

/// The fingerprint of a run: its base scenario (as JSON) and all its inputs.
pub fn fingerprint(base_json: &str, spec: &RunSpec) -> String {
    let mut text = String::from(base_json);
    for a in spec.overrides.iter().chain(&spec.assignments) {
        text.push('\n');
        text.push_str(&a.key);
        text.push('=');
        text.push_str(&toml_text(&a.value));
    }
    format!("{:016x}", fnv1a(text.as_bytes()))
}

/// The file of run `index` in a runs folder.
pub fn path_of(runs: &Path, index: usize) -> PathBuf {
    runs.join(format!("r{index:06}.json"))
}

/// Writes bytes to `path` atomically ([`netcast_io::outdir::write_file`]: a
/// temporary `.tmp-PID-NAME` in the same folder, fsync, rename, fsync of the
/// folder); a failed write leaves no half file and names `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    netcast_io::outdir::write_file(path, bytes).map_err(|e| study_write_error(path, e))
}

fn study_write_error(path: &Path, e: netcast_io::Error) -> Error {
    match e {
        netcast_io::Error::Write { path, message } => Error::Write { path, message },
        e => Error::write(path, e),
    }
}

impl RunRecord {
    /// Stores the record in a runs folder, atomically but not synced to the disk
    /// ([`netcast_io::outdir::write_file_unsynced`]; the module documentation says
    /// why).
    pub fn store(&self, runs: &Path) -> Result<()> {
        let path = path_of(runs, self.index);
        let json = serde_json::to_vec_pretty(self).map_err(|e| Error::write(&path, e))?;
        netcast_io::outdir::write_file_unsynced(&path, &json).map_err(|e| study_write_error(&path, e))
    }

    /// Reads run `index` from a runs folder: `None` when absent or unreadable (an
    /// unreadable record is run again).
    pub fn load(runs: &Path, index: usize) -> Option<RunRecord> {
        let text = std::fs::read(path_of(runs, index)).ok()?;
        let mut record = serde_json::from_slice(&text).ok().filter(|r: &RunRecord| r.index == index)?;
        // A record written before the draws of a swept key had a name of their
        // own holds the key twice: named as it is written now.
        let names = column_names(record.inputs.iter().map(|(k, _)| k.as_str()));
        for ((k, _), n) in record.inputs.iter_mut().zip(names) {
            *k = n;
        }
        Some(record)
    }

    /// Every record in a runs folder, by index.
    pub fn load_all(runs: &Path) -> Result<std::collections::BTreeMap<usize, RunRecord>> {
        let mut out = std::collections::BTreeMap::new();
        let Ok(entries) = std::fs::read_dir(runs) else { return Ok(out) };
        for e in entries {
            let e = e.map_err(|e| Error::read(runs, e))?;
            let name = e.file_name().to_string_lossy().to_string();
            let Some(ix) = name.strip_prefix('r').and_then(|n| n.strip_suffix(".json")).and_then(|n| n.parse().ok())
            else {
                continue;
            };
            if let Some(r) = RunRecord::load(runs, ix) {
                out.insert(ix, r);
            }
        }
        Ok(out)
    }

    /// A metric of this run, when it ended well and the metric is a number.
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.summary.as_ref().and_then(|s| crate::metrics::value(s, name))
    }
}

/// Removes temporary files that a killed process left in a folder.
pub fn clean_temporaries(dir: &Path) {
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(".tmp-") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_draw_of_a_swept_value_is_named_drawn_under_any_spelling_of_its_key() {
        let names = |keys: &[&str]| column_names(keys.iter().copied());
        assert_eq!(names(&["pilots.speed.0", "pilots.speed.0"]), ["pilots.speed.0", "pilots.speed.0 (drawn)"]);
        // The same value by another spelling of its index: `pilots.speed.00` had
        // no `(drawn)` beside a `pilots.speed.0` parameter.
        assert_eq!(names(&["pilots.speed.0", "pilots.speed.00"]), ["pilots.speed.0", "pilots.speed.00 (drawn)"]);
        assert_eq!(names(&["pilots.speed.+1", "pilots.speed.1"]), ["pilots.speed.+1", "pilots.speed.1 (drawn)"]);
        // A name of its own already: a draw beside its list or `*`.
        assert_eq!(names(&["pilots.speed", "pilots.speed.2"]), ["pilots.speed", "pilots.speed.2"]);
        assert_eq!(names(&["pilots.speed.*", "pilots.speed.3"]), ["pilots.speed.*", "pilots.speed.3"]);
        // Other values keep their keys.
        assert_eq!(
            names(&["pilots.speed.0", "pilots.speed.1", "belts.force"]),
            ["pilots.speed.0", "pilots.speed.1", "belts.force"]
        );
        assert_eq!(names(&["pilots.speed.1", "pilots.speed.10"]), ["pilots.speed.1", "pilots.speed.10"]);
    }
}
