//! The atomic output folder: a run writes into a temporary folder beside its
//! destination and renames it into place at the end, so an interrupted or failed
//! run never leaves half a result where a good one was.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// A temporary folder that becomes `dest` on [`Staging::commit`] and is removed
/// if dropped before.
#[derive(Debug)]
pub struct Staging {
    dest: PathBuf,
    temp: PathBuf,
    committed: bool,
}

fn sibling(dest: &Path, tag: &str) -> PathBuf {
    let name = dest.file_name().map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    dest.with_file_name(format!(".{name}.{tag}-{}", std::process::id()))
}

impl Staging {
    /// Checks `dest` (it may be an existing folder, never a file) and creates the
    /// temporary folder beside it.
    pub fn new(dest: &Path) -> Result<Staging> {
        if dest.as_os_str().is_empty() || dest.file_name().is_none() {
            return Err(Error::write(dest, "the output path must name a folder, e.g. out/run"));
        }
        if dest.exists() && !dest.is_dir() {
            return Err(Error::write(dest, "the output path exists and is not a folder"));
        }
        if let Some(parent) = dest.parent().filter(|p| !p.as_os_str().is_empty()) {
            if parent.exists() && !parent.is_dir() {
                return Err(Error::write(dest, format!("{} is not a folder", parent.display())));
            }
            std::fs::create_dir_all(parent).map_err(|e| Error::write(parent, e))?;
        }
        let temp = sibling(dest, "partial");
        if temp.exists() {
            std::fs::remove_dir_all(&temp).map_err(|e| Error::write(&temp, e))?;
        }
        std::fs::create_dir(&temp).map_err(|e| Error::write(&temp, e))?;
        Ok(Staging { dest: dest.to_path_buf(), temp, committed: false })
    }

    /// The folder to write into.
    pub fn path(&self) -> &Path {
        &self.temp
    }

    /// The final destination.
    pub fn destination(&self) -> &Path {
        &self.dest
    }

    /// Moves the finished folder into place, replacing an earlier result.
    pub fn commit(mut self) -> Result<PathBuf> {
        let old = sibling(&self.dest, "old");
        if self.dest.exists() {
            std::fs::rename(&self.dest, &old).map_err(|e| Error::write(&self.dest, e))?;
        }
        if let Err(e) = std::fs::rename(&self.temp, &self.dest) {
            // Put the earlier result back.
            let _ = std::fs::rename(&old, &self.dest);
            return Err(Error::write(&self.dest, e));
        }
        self.committed = true;
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(|e| Error::write(&old, e))?;
        }
        Ok(self.dest.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_run_keeps_the_old_result() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out");
        let s = Staging::new(&dest).unwrap();
        std::fs::write(s.path().join("a"), "1").unwrap();
        s.commit().unwrap();
        let s = Staging::new(&dest).unwrap();
        std::fs::write(s.path().join("a"), "half").unwrap();
        drop(s);
        assert_eq!(std::fs::read_to_string(dest.join("a")).unwrap(), "1");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let s = Staging::new(&dest).unwrap();
        std::fs::write(s.path().join("b"), "2").unwrap();
        s.commit().unwrap();
        assert!(!dest.join("a").exists() && dest.join("b").exists());
    }

    #[test]
    fn a_file_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("f");
        std::fs::write(&f, "").unwrap();
        assert!(Staging::new(&f).unwrap_err().to_string().contains("not a folder"));
    }
}
