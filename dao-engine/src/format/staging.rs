//! A command's output files made in a hidden staging directory and moved into place only when
//! all of them are complete, so that a failed or interrupted command leaves its output
//! directory as it found it.
//!
//! The staging directory, `OUT/.dao-host-staging-PID`, is removed when the [`Staging`] is
//! dropped uncommitted and, through [`interrupted`], when the process is stopped by SIGINT,
//! SIGTERM or SIGHUP (dao-host's handler calls it). A SIGKILL leaves it, hidden; the next
//! command that stages into the same directory removes it ([`Staging::begin`]), together with
//! the hidden temporary files of [`crate::format::io::write_atomic`].

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, Result};

/// The prefix of every hidden file or directory dao-host leaves only while it runs.
pub const PREFIX: &str = ".dao-host-";

/// What to remove if the process is interrupted: temporary files, staging directories, and
/// (flag set) the output directory a staging directory's command created, when empty.
static PENDING: Mutex<Vec<(PathBuf, bool)>> = Mutex::new(Vec::new());

/// Set (under the `PENDING` lock) once a [`Staging`] has moved all its files into place.
static COMMITTED: AtomicBool = AtomicBool::new(false);

/// Removes every pending staging directory (and output directories this process created, when
/// empty); for a signal handler. Returns whether the process should stop as interrupted:
/// `false` when a command already put all its outputs in place and nothing is pending, so
/// that a signal arriving in the last instant neither undoes a complete result nor reports it
/// as interrupted.
pub fn interrupted() -> bool {
    // The lock is held until everything is removed: a command thread that finishes (or fails)
    // meanwhile blocks on it in `Staging`'s commit or drop, so the process cannot exit halfway
    // through the removal, and a commit is never cut in two.
    let mut guard = match PENDING.lock() {
        Ok(p) => p,
        Err(poisoned) => poisoned.into_inner(),
    };
    if guard.is_empty() && COMMITTED.load(Ordering::SeqCst) {
        return false;
    }
    for (path, created_out) in std::mem::take(&mut *guard) {
        if path.is_dir() {
            // Renamed first, so that a file the command is creating this instant cannot land
            // in a directory being removed (its path no longer exists).
            let trash = path.with_extension("removing");
            let gone = if fs::rename(&path, &trash).is_ok() { trash } else { path.clone() };
            let _ = fs::remove_dir_all(&gone);
        } else {
            let _ = fs::remove_file(&path);
        }
        if created_out && let Some(out) = path.parent() {
            let _ = fs::remove_dir(out);
        }
    }
    true
}

/// Notes the temporary file or directory `path` for [`interrupted`] to remove.
pub(crate) fn hold(path: &Path) {
    pending(|p| p.push((path.to_path_buf(), false)));
}

/// Forgets `path` (it was moved into place or removed).
pub(crate) fn release(path: &Path) {
    pending(|p| p.retain(|(held, _)| held != path));
}

fn pending(update: impl FnOnce(&mut Vec<(PathBuf, bool)>)) {
    match PENDING.lock() {
        Ok(mut p) => update(&mut p),
        Err(poisoned) => update(&mut poisoned.into_inner()),
    }
}

/// Output files being made for the directory `out`.
#[derive(Debug)]
pub struct Staging {
    out: PathBuf,
    stage: PathBuf,
    created_out: bool,
    committed: bool,
}

impl Staging {
    /// Prepares to write `names` into `out`: checks that none of them is a directory there,
    /// removes what killed runs left in `out` (hidden names starting with [`PREFIX`] and
    /// `.*.partial`), creates `out` if needed and the staging directory.
    ///
    /// # Errors
    ///
    /// An input error naming the path that is a directory or cannot be created.
    pub fn begin(out: &Path, names: &[&str]) -> Result<Self> {
        for name in names {
            let path = out.join(name);
            if path.is_dir() {
                return Err(Error::input(path.display(), "cannot write: is a directory"));
            }
        }
        let created_out = !out.exists();
        fs::create_dir_all(out)
            .map_err(|e| Error::input(out.display(), format_args!("cannot create the directory: {e}")))?;
        if let Ok(entries) = fs::read_dir(out) {
            for entry in entries.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                let left = name.starts_with(PREFIX) || (name.starts_with('.') && name.ends_with(".partial"));
                if left {
                    let path = entry.path();
                    let _ = if path.is_dir() { fs::remove_dir_all(&path) } else { fs::remove_file(&path) };
                }
            }
        }
        let stage = out.join(format!("{PREFIX}staging-{}", std::process::id()));
        pending(|p| p.push((stage.clone(), created_out)));
        let staging = Self { out: out.to_path_buf(), stage, created_out, committed: false };
        fs::create_dir(&staging.stage)
            .map_err(|e| Error::input(out.display(), format_args!("cannot create a staging directory: {e}")))?;
        Ok(staging)
    }

    /// The staging directory, where outputs are written until [`Staging::commit`].
    pub fn dir(&self) -> &Path {
        &self.stage
    }

    /// Where to write the output `name` now (inside the staging directory).
    pub fn path(&self, name: &str) -> PathBuf {
        self.stage.join(name)
    }

    /// Where `name` will be once committed.
    pub fn destination(&self, name: &str) -> PathBuf {
        self.out.join(name)
    }

    /// Moves every staged file into the output directory; returns their final paths. An
    /// interrupting signal waits until the move is over (then finds nothing to undo).
    ///
    /// # Errors
    ///
    /// An input error naming the file that could not be moved.
    pub fn commit(mut self) -> Result<Vec<PathBuf>> {
        let mut guard = match PENDING.lock() {
            Ok(p) => p,
            Err(poisoned) => poisoned.into_inner(),
        };
        if !guard.iter().any(|(path, _)| path == &self.stage) {
            // The interrupt handler took the staging directory away: nothing left to move.
            return Err(Error::input(self.out.display(), "interrupted before the outputs were moved into place"));
        }
        let mut moved = Vec::new();
        let entries = fs::read_dir(&self.stage)
            .map_err(|e| Error::input(self.out.display(), format_args!("cannot read the staging directory: {e}")))?;
        let mut names: Vec<_> = entries.flatten().map(|e| e.file_name()).collect();
        names.sort();
        for name in names {
            let to = self.out.join(&name);
            fs::rename(self.stage.join(&name), &to)
                .map_err(|e| Error::input(to.display(), format_args!("cannot write: {e}")))?;
            moved.push(to);
        }
        self.committed = true;
        let _ = fs::remove_dir(&self.stage);
        guard.retain(|(path, _)| path != &self.stage);
        COMMITTED.store(true, Ordering::SeqCst);
        Ok(moved)
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let _ = fs::remove_dir_all(&self.stage);
        if self.created_out {
            let _ = fs::remove_dir(&self.out);
        }
        pending(|p| p.retain(|(path, _)| path != &self.stage));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_command_leaves_nothing_and_a_committed_one_everything() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        {
            let s = Staging::begin(&out, &["a.csv"]).unwrap();
            fs::write(s.path("a.csv"), "x").unwrap();
            // Dropped without commit: the output directory it made is gone again.
        }
        assert!(!out.exists());
        fs::create_dir(&out).unwrap();
        fs::write(out.join(".dao-host-staging-1"), "killed").unwrap();
        fs::write(out.join(".run.gif.partial"), "killed").unwrap();
        let s = Staging::begin(&out, &["a.csv", "b.json"]).unwrap();
        fs::write(s.path("a.csv"), "x").unwrap();
        fs::write(s.path("b.json"), "{}").unwrap();
        let moved = s.commit().unwrap();
        assert_eq!(moved, vec![out.join("a.csv"), out.join("b.json")]);
        let mut left: Vec<_> = fs::read_dir(&out).unwrap().flatten().map(|e| e.file_name()).collect();
        left.sort();
        assert_eq!(left, vec!["a.csv", "b.json"]);
        fs::create_dir(out.join("c.json")).unwrap();
        let e = Staging::begin(&out, &["c.json"]).unwrap_err().to_string();
        assert!(e.ends_with("c.json: cannot write: is a directory"), "{e}");
    }
}
