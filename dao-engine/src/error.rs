//! The host's error type, its one-line message and its exit code.
//!
//! Every command of `dao-host` ends in one of three ways:
//!
//! | exit code | meaning |
//! |---|---|
//! | 0 | success |
//! | 1 | a check failed (`gradcheck` found an error above its tolerance) |
//! | 2 | bad input or usage: a file that cannot be read or parsed, a value that breaks a rule, a scenario beyond the compiled capacities, an output that cannot be written |
//!
//! On failure the binary prints exactly one line on stderr, `dao-host: <file>: <what is wrong>`,
//! for example `dao-host: scenario.json: vehicles[1].sensor.beta: must be > 0, got -0.1`.
//! (An internal error, which would be a bug, prints one line too and exits with 101, the code of
//! a Rust panic. A run its watch stopped, [`Error::Stopped`], exits with 130, a shell's code for
//! an interrupt.)

use std::fmt;

/// Exit code of a failed check.
pub const EXIT_CHECK: u8 = 1;
/// Exit code of bad input or usage.
pub const EXIT_INPUT: u8 = 2;
/// Exit code of an internal error (a bug).
pub const EXIT_INTERNAL: u8 = 101;
/// Exit code of a run stopped by its watch (128 + SIGINT's number, as a shell reports it).
pub const EXIT_STOPPED: u8 = 130;

/// Why a command failed.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// Bad input or usage (exit code 2).
    Input {
        /// The file (as named on the command line) or option the problem is in, if any.
        source: Option<String>,
        /// What is wrong, on one line.
        message: String,
    },
    /// A check failed (exit code 1).
    Check {
        /// What failed, on one line.
        message: String,
    },
    /// Something that cannot happen did (exit code 101).
    Internal {
        /// What happened.
        message: String,
    },
    /// The run's watch asked it to stop ([`crate::watch::Watch::stopped`]; exit code 130):
    /// what it computed so far is dropped.
    Stopped,
}

impl Error {
    /// Bad input in `source` (a file name or an option such as `--controls`).
    pub fn input(source: impl fmt::Display, message: impl fmt::Display) -> Self {
        Error::Input { source: Some(source.to_string()), message: one_line(message) }
    }

    /// Bad input not tied to one file.
    pub fn usage(message: impl fmt::Display) -> Self {
        Error::Input { source: None, message: one_line(message) }
    }

    /// A failed check.
    pub fn check(message: impl fmt::Display) -> Self {
        Error::Check { message: one_line(message) }
    }

    /// An internal error.
    pub fn internal(message: impl fmt::Display) -> Self {
        Error::Internal { message: one_line(message) }
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input { .. } => EXIT_INPUT,
            Error::Check { .. } => EXIT_CHECK,
            Error::Internal { .. } => EXIT_INTERNAL,
            Error::Stopped => EXIT_STOPPED,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Input { source: Some(s), message } => write!(f, "{s}: {message}"),
            Error::Input { source: None, message } | Error::Check { message } => f.write_str(message),
            Error::Internal { message } => write!(f, "internal error (a bug): {message}"),
            Error::Stopped => f.write_str("stopped before the end (interrupted)"),
        }
    }
}

impl std::error::Error for Error {}

/// The host's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// Attaches the file a failure is about.
pub trait InFile<T> {
    /// Turns the error into an input error about `source`.
    fn in_file(self, source: impl fmt::Display) -> Result<T>;
}

impl<T, E: fmt::Display> InFile<T> for std::result::Result<T, E> {
    fn in_file(self, source: impl fmt::Display) -> Result<T> {
        self.map_err(|e| Error::input(source, e))
    }
}

/// `message` with line breaks replaced by spaces, so that the error stays one line.
fn one_line(message: impl fmt::Display) -> String {
    let s = message.to_string();
    if s.contains('\n') { s.split_whitespace().collect::<Vec<_>>().join(" ") } else { s }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_file_and_stay_on_one_line() {
        let e = Error::input("scenario.json", "vehicles[1].sensor.beta: must be > 0, got -0.1");
        assert_eq!(e.to_string(), "scenario.json: vehicles[1].sensor.beta: must be > 0, got -0.1");
        assert_eq!(e.exit_code(), EXIT_INPUT);
        assert_eq!(Error::check("a\nb").to_string(), "a b");
        assert_eq!(Error::check("x").exit_code(), EXIT_CHECK);
    }
}
