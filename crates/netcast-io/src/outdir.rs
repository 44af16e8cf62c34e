//! The atomic output folder: a run writes into a temporary folder beside its
//! destination and renames it into place at the end, so an interrupted or failed
//! run never leaves half a result where a good one was.
//!
//! Two runs into the same folder at once do not mix: the first takes a lock file
//! `.NAME.lock` beside the folder (created exclusively, holding its process id,
//! removed when it ends), and the second refuses, naming the folder. A lock or a
//! staging folder `.NAME.partial-PID` left by a process that is gone (killed with
//! SIGKILL, or a crash) is removed by the next run into the same parent folder;
//! those of live processes are left alone.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// A temporary folder that becomes `dest` on [`Staging::commit`] and is removed
/// if dropped before.
#[derive(Debug)]
pub struct Staging {
    dest: PathBuf,
    temp: PathBuf,
    lock: PathBuf,
    committed: bool,
}

/// Whether process `pid` is alive, as far as this machine can tell: on Linux from
/// `/proc`; elsewhere (no `/proc`) every process counts as alive, so nothing of
/// another process is ever removed.
fn alive(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists()
}

/// A staging folder's name `.NAME.partial-PID` or `.NAME.old-PID`: `NAME`, whether
/// it is an `old` one, and the process id.
fn staging_name(name: &str) -> Option<(&str, bool, u32)> {
    let rest = name.strip_prefix('.')?;
    let (head, pid) = rest.rsplit_once('-')?;
    let (name, old) = match head.strip_suffix(".partial") {
        Some(n) => (n, false),
        None => (head.strip_suffix(".old")?, true),
    };
    if name.is_empty() {
        return None;
    }
    if pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((name, old, pid.parse().ok()?))
}

/// The process id in a lock file, if it holds one.
fn lock_holder(lock: &Path) -> Option<u32> {
    std::fs::read_to_string(lock).ok().and_then(|t| t.trim().parse::<u32>().ok())
}

/// Removes the staging folders and locks in `parent` whose process is gone;
/// returns them. An earlier result that such a process had moved aside to
/// `.NAME.old-PID` and not yet replaced (killed between the two renames of
/// [`Staging::commit`]) is put back as `NAME` when `NAME` is missing and no live
/// process but this one holds its lock, rather than removed.
pub fn remove_stale(parent: &Path) -> Vec<PathBuf> {
    let mut removed = Vec::new();
    let Ok(entries) = std::fs::read_dir(parent) else { return removed };
    let entries: Vec<_> = entries.flatten().collect();
    // The locks first, so that an earlier result is put back only where no live
    // process writes.
    for entry in &entries {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.ends_with(".lock") && entry.file_type().is_ok_and(|t| t.is_file()) {
            let holder = lock_holder(&entry.path());
            if holder.is_some_and(|pid| !alive(pid)) && std::fs::remove_file(entry.path()).is_ok() {
                removed.push(entry.path());
            }
        }
    }
    // The partial folders before the old ones (both of a gone process).
    let mut staged: Vec<_> = entries
        .iter()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let (dest, old, pid) = staging_name(&name)?;
            let dir = e.file_type().is_ok_and(|t| t.is_dir());
            (dir && !alive(pid)).then(|| (old, e.path(), parent.join(dest)))
        })
        .collect();
    staged.sort();
    for (old, path, dest) in staged {
        if old && !dest.exists() {
            // An earlier result with nothing in its place: put back, or left to the
            // live process that holds the lock of its destination.
            let name = dest.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let free = match lock_holder(&parent.join(format!(".{name}.lock"))) {
                None => true,
                Some(pid) => pid == std::process::id(),
            };
            if free {
                let _ = std::fs::rename(&path, &dest);
            }
            continue;
        }
        if std::fs::remove_dir_all(&path).is_ok() {
            removed.push(path);
        }
    }
    removed
}

/// Takes the lock of `dest`: `.NAME.lock` beside it, created exclusively. A lock of
/// a process that is gone is taken over; one of a live process refuses.
fn take_lock(dest: &Path) -> Result<PathBuf> {
    let name = dest.file_name().map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let lock = dest.with_file_name(format!(".{name}.lock"));
    for _ in 0..2 {
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&lock) {
            Ok(mut f) => {
                use std::io::Write;
                f.write_all(format!("{}\n", std::process::id()).as_bytes()).map_err(|e| Error::write(&lock, e))?;
                return Ok(lock);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let holder = lock_holder(&lock);
                match holder {
                    Some(pid) if !alive(pid) => {
                        let _ = std::fs::remove_file(&lock);
                    }
                    _ => {
                        let who = holder.map_or_else(String::new, |p| format!(" (process {p})"));
                        return Err(Error::write(
                            dest,
                            format!(
                                "another netcast run{who} is writing into this folder; wait for it to end or choose another --out (its lock is {})",
                                lock.display()
                            ),
                        ));
                    }
                }
            }
            Err(e) => return Err(Error::write(dest, format!("cannot create the lock {}: {e}", lock.display()))),
        }
    }
    Err(Error::write(dest, format!("cannot take the lock {}", lock.display())))
}

/// The lock of an output folder written in place (a study's folder), held until
/// dropped: a second study (or run) into the same folder meanwhile refuses.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
}

impl Lock {
    /// Takes the lock of `dest` (`.NAME.lock` beside it), creating its parent; a
    /// lock of a process that is gone is taken over, one of a live process refuses.
    pub fn take(dest: &Path) -> Result<Lock> {
        if dest.as_os_str().is_empty() || dest.file_name().is_none() {
            return Err(Error::write(dest, "the output path must name a folder, e.g. out/study"));
        }
        if let Some(parent) = dest.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| Error::write(parent, e))?;
        }
        take_lock(dest).map(|path| Lock { path })
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Writes `bytes` to the file `path` atomically: a temporary file `.tmp-PID-NAME`
/// in the same folder, synced, then renamed over `path`, and the folder synced. A
/// failed write (a full disk, a file-size limit, a signal) leaves `path` as it
/// was and no temporary file; the error names `path`.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    write_through_temporary(path, bytes, true)
}

/// Writes `bytes` to the file `path` as [`write_file`] does, but syncs neither
/// the file nor the folder. A killed process leaves `path` whole or as it was,
/// as with [`write_file`]; a crash of the machine (a power loss) may lose the
/// file or leave it empty. For files whose reader checks each one and makes
/// again those it finds bad: a study's run records. Two syncs cost from 1 ms to
/// seconds on a busy disk, and a signal waits for them.
pub fn write_file_unsynced(path: &Path, bytes: &[u8]) -> Result<()> {
    write_through_temporary(path, bytes, false)
}

fn write_through_temporary(path: &Path, bytes: &[u8], sync: bool) -> Result<()> {
    use std::io::Write;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let tmp = temporary_file(path);
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        if sync {
            f.sync_all()?;
        }
        Ok(())
    });
    if let Err(e) = written.and_then(|()| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::write(path, e));
    }
    if sync {
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// The temporary file through which this process writes the file `path` whole:
/// `.tmp-PID-NAME` in the same folder (so a rename puts it in place), where a
/// study's next start removes it if the process was killed.
pub fn temporary_file(path: &Path) -> PathBuf {
    let name = path.file_name().map_or_else(|| "file".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".tmp-{}-{name}", std::process::id()))
}

/// The staging folder of `dest` for this process: `.NAME.partial-PID` beside it.
pub fn staging_path(dest: &Path) -> PathBuf {
    sibling(dest, "partial")
}

/// `error` with a path inside the staging folder of `dest` named as the path it
/// would have had in `dest` (the staging folder is gone once the command fails).
pub fn in_place(error: Error, dest: &Path) -> Error {
    match error {
        Error::Write { path, message } => {
            let path = match path.strip_prefix(staging_path(dest)) {
                Ok(rest) => dest.join(rest),
                Err(_) => path,
            };
            Error::Write { path, message }
        }
        e => e,
    }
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
        let lock = take_lock(dest)?;
        let parent = dest.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        remove_stale(parent);
        let temp = sibling(dest, "partial");
        let made = (|| {
            if temp.exists() {
                std::fs::remove_dir_all(&temp).map_err(|e| Error::write(&temp, e))?;
            }
            std::fs::create_dir(&temp)
                .map_err(|e| Error::write(dest, format!("cannot create the temporary folder {}: {e}", temp.display())))
        })();
        if let Err(e) = made {
            let _ = std::fs::remove_file(&lock);
            return Err(e);
        }
        Ok(Staging { dest: dest.to_path_buf(), temp, lock, committed: false })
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
        // An interrupted command never puts its (possibly partial) result in place.
        crate::interrupt::check()?;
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
        let _ = std::fs::remove_file(&self.lock);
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

    /// A second run into the same folder while the first is writing refuses,
    /// naming the folder; once the first has ended, a run goes ahead.
    #[test]
    fn a_second_run_into_the_same_folder_refuses() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out");
        let first = Staging::new(&dest).unwrap();
        let err = Staging::new(&dest).unwrap_err().to_string();
        assert!(err.contains(&dest.display().to_string()) && err.contains("another netcast run"), "{err}");
        assert!(first.path().is_dir(), "the refusal leaves the first run alone");
        std::fs::write(first.path().join("a"), "1").unwrap();
        first.commit().unwrap();
        let again = Staging::new(&dest).unwrap();
        drop(again);
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out")], "no lock or staging folder left");
    }

    /// Staging folders and locks of processes that are gone are removed by the next
    /// run into the same parent; those of live processes stay.
    #[test]
    fn stale_staging_folders_of_dead_processes_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        // A process that has ended: its id is free (until reused, which /proc shows).
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        assert!(!alive(dead));
        let stale = dir.path().join(format!(".other.partial-{dead}"));
        let stale_old = dir.path().join(format!(".out.old-{dead}"));
        let live = dir.path().join(format!(".other.partial-{}", std::process::id()));
        let mine = dir.path().join(".not-ours.partial-x");
        for d in [&stale, &stale_old, &live, &mine] {
            std::fs::create_dir(d).unwrap();
        }
        std::fs::write(dir.path().join(".out.lock"), format!("{dead}\n")).unwrap();
        std::fs::write(stale_old.join("a"), "earlier").unwrap();
        let s = Staging::new(&dir.path().join("out")).unwrap();
        assert!(!stale.exists() && !stale_old.exists(), "stale staging folders removed");
        assert!(live.exists() && mine.exists(), "only those of gone processes");
        drop(s);
        assert!(!dir.path().join(".out.lock").exists());
        // `out` was missing: its earlier result, moved aside, is put back.
        assert_eq!(std::fs::read_to_string(dir.path().join("out/a")).unwrap(), "earlier");
    }

    /// A process killed between the two renames of a commit (the earlier result
    /// moved aside to `.NAME.old-PID`, the new one still `.NAME.partial-PID`) left
    /// no `NAME`; the next run's clean-up removed both, and a failing run then left
    /// nothing at all. The earlier result is now put back, and a failed run keeps
    /// it; where `NAME` exists the moved-aside copy is removed, and where a live
    /// process holds the lock of `NAME` it is left alone.
    #[test]
    fn a_result_moved_aside_by_a_killed_commit_is_put_back() {
        let dir = tempfile::tempdir().unwrap();
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let (old, partial) =
            (dir.path().join(format!(".good.old-{dead}")), dir.path().join(format!(".good.partial-{dead}")));
        for (d, text) in [(&old, "earlier"), (&partial, "newer")] {
            std::fs::create_dir(d).unwrap();
            std::fs::write(d.join("a"), text).unwrap();
        }
        std::fs::write(dir.path().join(".good.lock"), format!("{dead}\n")).unwrap();
        let dest = dir.path().join("good");
        let s = Staging::new(&dest).unwrap();
        drop(s); // the run fails
        assert_eq!(std::fs::read_to_string(dest.join("a")).unwrap(), "earlier");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(names, vec![std::ffi::OsString::from("good")], "nothing else left");
        // With `good` in place, a moved-aside copy is stale.
        std::fs::create_dir(&old).unwrap();
        remove_stale(dir.path());
        assert!(!old.exists() && dest.join("a").exists());
        // Another live process writing `other`: its moved-aside copy stays.
        let other_old = dir.path().join(format!(".other.old-{dead}"));
        std::fs::create_dir(&other_old).unwrap();
        let live = std::process::Command::new("sleep").arg("5").spawn().unwrap();
        std::fs::write(dir.path().join(".other.lock"), format!("{}\n", live.id())).unwrap();
        remove_stale(dir.path());
        let mut live = live;
        live.kill().unwrap();
        live.wait().unwrap();
        assert!(other_old.exists() && !dir.path().join("other").exists(), "left to the live writer");
    }

    #[test]
    fn a_file_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("f");
        std::fs::write(&f, "").unwrap();
        assert!(Staging::new(&f).unwrap_err().to_string().contains("not a folder"));
    }
}
