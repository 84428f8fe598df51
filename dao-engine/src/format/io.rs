//! Files: reading inputs, choosing JSON or postcard, and writing outputs atomically.
//!
//! Outputs are written to a temporary file in the destination's directory and renamed over the
//! destination only once complete, so a failed command never leaves a half-written file, and a
//! command whose input is bad never creates its output at all (every command builds its whole
//! output in memory before calling [`write_atomic`]).

use std::fs;
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, InFile, Result};
use crate::format::staging;

/// The two file formats of scenarios.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// The JSON form (any file name not ending in `.dao`).
    Json,
    /// The postcard wire form (file names ending in `.dao`).
    Postcard,
}

impl Format {
    /// The format a file name implies: postcard for `*.dao`, JSON otherwise.
    pub fn of_path(path: &Path) -> Self {
        match path.extension() {
            Some(ext) if ext.eq_ignore_ascii_case("dao") => Format::Postcard,
            _ => Format::Json,
        }
    }
}

/// Where a command's output goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Destination {
    /// Standard output.
    Stdout,
    /// A file, written atomically.
    File(PathBuf),
}

impl Destination {
    /// A file if `path` is given, standard output otherwise.
    pub fn of(path: Option<&Path>) -> Self {
        path.map_or(Destination::Stdout, |p| Destination::File(p.to_path_buf()))
    }

    /// Writes `bytes` to the destination.
    pub fn write(&self, bytes: &[u8]) -> Result<()> {
        match self {
            Destination::Stdout => write_stdout(bytes),
            Destination::File(path) => write_atomic(path, bytes),
        }
    }
}

/// The whole content of the file `path`.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    fs::read(path).map_err(|e| Error::input(path.display(), format_args!("cannot read: {}", describe(&e))))
}

/// The whole content of the text file `path`.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = read_bytes(path)?;
    String::from_utf8(bytes).map_err(|e| {
        Error::input(
            path.display(),
            format_args!("not UTF-8 text (invalid byte at offset {})", e.utf8_error().valid_up_to()),
        )
    })
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename, so the
/// file is either complete or untouched. A new file gets the usual permissions (`0666` less the
/// umask on Unix).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let label = path.display();
    let mut builder = tempfile::Builder::new();
    builder.prefix(staging::PREFIX).suffix(".tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(|e| cannot_write(&label, &e))?;
    let held = tmp.path().to_path_buf();
    staging::hold(&held);
    let written = (|| {
        tmp.write_all(bytes).map_err(|e| cannot_write(&label, &e))?;
        tmp.as_file().sync_all().map_err(|e| cannot_write(&label, &e))?;
        tmp.persist(path).map_err(|e| cannot_write(&label, &e.error))?;
        Ok(())
    })();
    staging::release(&held);
    written
}

/// Writes `bytes` to standard output. A closed pipe (`dao-host decode x.dao | head`) is not an
/// error.
pub fn write_stdout(bytes: &[u8]) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(bytes).and_then(|()| out.flush()) {
        Err(e) if e.kind() != ErrorKind::BrokenPipe => Err(e).in_file("stdout"),
        _ => Ok(()),
    }
}

fn cannot_write(label: &impl std::fmt::Display, e: &std::io::Error) -> Error {
    Error::input(label, format_args!("cannot write: {}", describe(e)))
}

/// An I/O error as a person reads it.
fn describe(e: &std::io::Error) -> String {
    match e.kind() {
        ErrorKind::NotFound => "no such file or directory".into(),
        ErrorKind::PermissionDenied => "permission denied".into(),
        ErrorKind::IsADirectory => "is a directory".into(),
        _ => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_follow_the_extension() {
        assert_eq!(Format::of_path(Path::new("a/b.dao")), Format::Postcard);
        assert_eq!(Format::of_path(Path::new("b.DAO")), Format::Postcard);
        assert_eq!(Format::of_path(Path::new("b.json")), Format::Json);
        assert_eq!(Format::of_path(Path::new("dao")), Format::Json);
    }

    #[test]
    fn atomic_writes_replace_whole_files() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.json");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"second");
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "no temporary file is left behind: {names:?}");
        let missing = dir.path().join("no/such/dir/out.json");
        let e = write_atomic(&missing, b"x").unwrap_err();
        assert!(e.to_string().contains("cannot write"), "{e}");
        assert!(read_bytes(&missing).unwrap_err().to_string().ends_with("cannot read: no such file or directory"));
    }
}
