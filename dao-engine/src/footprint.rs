//! What a command will hold and do, estimated from the validated scenario and flags before
//! anything large is allocated, and the host's limits it is held to.
//!
//! Every limit here is in `docs/scenario.md` (section "Allowance"). The counts (cells, forecast,
//! members, sub-steps, threads) are fixed; the memory and work limits have workstation
//! defaults that the environment raises:
//!
//! - `DAO_MEMORY_LIMIT`: the bytes a command may plan to hold (default 4 GiB); a number with an
//!   optional binary suffix, `K`, `M`, `G` or `T` (`16G`).
//! - `DAO_WORK_LIMIT`: the cell updates of one evaluation (cells x steps x sensors) and of the
//!   ensemble's forecast before the first evaluation, neither of which shows progress (default
//!   `10^10`, about a minute).
//!
//! A refusal states the estimate, its factors and the limit, and names the input that drives
//! it, for example `ensemble.builtin.members: 3,000 members exceed the limit of 1,024`.

use std::fmt;

use crate::error::{Error, Result};

/// Most cells of a grid the host takes, `2^20` (the core's own ceiling is `2^30`).
pub const MAX_CELLS: usize = 1 << 20;

/// Most steps of `horizon.forecast` the host takes.
pub const MAX_FORECAST: u32 = 1_000_000;

/// Most members of a built-in ensemble.
pub const MAX_MEMBERS: usize = 1024;

/// Most advection-diffusion sub-steps of a built-in ensemble's forecast in all (sub-steps per
/// step times `horizon.forecast`).
pub const MAX_SUBSTEPS: f64 = 1e7;

/// Most threads any command runs.
pub const MAX_THREADS: usize = 256;

/// The default of `DAO_MEMORY_LIMIT`, bytes.
pub const DEFAULT_MEMORY: u64 = 4 << 30;

/// The default of `DAO_WORK_LIMIT`, cell updates.
pub const DEFAULT_WORK: u64 = 10_000_000_000;

/// The memory and work limits in force (from the environment, else the defaults).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Allowance {
    /// Bytes a command may plan to hold.
    pub memory: u64,
    /// Cell updates an unobserved computation may take.
    pub work: u64,
}

impl Allowance {
    /// The limits of the environment (`DAO_MEMORY_LIMIT`, `DAO_WORK_LIMIT`), each defaulting.
    ///
    /// # Errors
    ///
    /// An input error naming the variable when it is set but is not a number of bytes (or
    /// cell updates) with an optional `K`/`M`/`G`/`T` suffix.
    pub fn from_env() -> Result<Self> {
        let read = |name: &str, default: u64| match std::env::var(name) {
            Ok(text) => parse_amount(&text).ok_or_else(|| {
                Error::input(name, format_args!("expected a whole number with an optional K, M, G or T, got `{text}`"))
            }),
            Err(_) => Ok(default),
        };
        Ok(Self { memory: read("DAO_MEMORY_LIMIT", DEFAULT_MEMORY)?, work: read("DAO_WORK_LIMIT", DEFAULT_WORK)? })
    }

    /// Refuses `bytes` (what `at` will hold, `factors` saying how the estimate is made) when it
    /// exceeds the memory limit.
    ///
    /// # Errors
    ///
    /// An input error naming `at`, with the estimate, its factors and the limit.
    pub fn memory(&self, at: &str, bytes: u64, factors: fmt::Arguments<'_>) -> Result<()> {
        if bytes <= self.memory {
            return Ok(());
        }
        Err(Error::input(
            at,
            format_args!(
                "{factors} needs about {} of memory, beyond the limit of {} (DAO_MEMORY_LIMIT raises it)",
                Bytes(bytes),
                Bytes(self.memory)
            ),
        ))
    }

    /// Refuses `updates` cell updates of `at` (`factors` saying how) beyond the work limit.
    ///
    /// # Errors
    ///
    /// An input error naming `at`, with the estimate, its factors and the limit.
    pub fn work(&self, at: &str, updates: u64, factors: fmt::Arguments<'_>) -> Result<()> {
        if updates <= self.work {
            return Ok(());
        }
        Err(Error::input(
            at,
            format_args!(
                "{factors} = {} cell updates, beyond the limit of {} (DAO_WORK_LIMIT raises it)",
                Count(updates),
                Count(self.work)
            ),
        ))
    }
}

/// The memory limit of the environment, read once (`DAO_MEMORY_LIMIT`; the default when unset
/// or unreadable, which [`Allowance::from_env`] reports as an error where it is called). The
/// host's storage ([`crate::grown`]) refuses any one table larger than this.
pub fn memory_allowance() -> u64 {
    static MEMORY: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *MEMORY.get_or_init(|| Allowance::from_env().map_or(DEFAULT_MEMORY, |a| a.memory))
}

/// The work limit of the environment, read once (`DAO_WORK_LIMIT`, as [`memory_allowance`]):
/// the cell updates of one evaluation of a scenario.
pub fn work_allowance() -> u64 {
    static WORK: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *WORK.get_or_init(|| Allowance::from_env().map_or(DEFAULT_WORK, |a| a.work))
}

/// Refuses a count beyond its fixed limit, naming `at`.
///
/// # Errors
///
/// An input error `at: N what exceed the limit of M`.
pub fn count(at: &str, what: &str, n: u64, max: u64) -> Result<()> {
    if n <= max {
        return Ok(());
    }
    Err(Error::input(at, format_args!("{} {what} exceed the limit of {}", Count(n), Count(max))))
}

/// `text` as an amount: digits and an optional binary suffix.
fn parse_amount(text: &str) -> Option<u64> {
    let t = text.trim();
    let (digits, shift) = match t.as_bytes().last()? {
        b'K' | b'k' => (&t[..t.len() - 1], 10),
        b'M' | b'm' => (&t[..t.len() - 1], 20),
        b'G' | b'g' => (&t[..t.len() - 1], 30),
        b'T' | b't' => (&t[..t.len() - 1], 40),
        _ => (t, 0),
    };
    digits.parse::<u64>().ok()?.checked_mul(1u64 << shift)
}

/// A whole number with thousands separators: `1,048,576`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Count(pub u64);

impl fmt::Display for Count {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let digits = self.0.to_string();
        let mut out = String::with_capacity(digits.len() + digits.len() / 3);
        for (i, c) in digits.chars().enumerate() {
            if i > 0 && (digits.len() - i).is_multiple_of(3) {
                out.push(',');
            }
            out.push(c);
        }
        f.write_str(&out)
    }
}

/// A byte count in binary units: `512 B`, `1.5 MiB`, `102.4 GiB`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bytes(pub u64);

impl fmt::Display for Bytes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
        let mut v = self.0 as f64;
        let mut unit = 0;
        while v >= 1024.0 && unit + 1 < units.len() {
            v /= 1024.0;
            unit += 1;
        }
        if unit == 0 { write!(f, "{} B", self.0) } else { write!(f, "{v:.1} {}", units[unit]) }
    }
}

/// `a * b * ...` saturating at `u64::MAX` (estimates of absurd inputs stay comparable).
pub fn product(factors: &[u64]) -> u64 {
    factors.iter().fold(1u64, |p, f| p.saturating_mul(*f))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn amounts_read_with_binary_suffixes() {
        assert_eq!(parse_amount("4096"), Some(4096));
        assert_eq!(parse_amount("16G"), Some(16 << 30));
        assert_eq!(parse_amount(" 2k "), Some(2048));
        for bad in ["", "G", "1.5G", "-1", "99999999999T", "4 GB"] {
            assert_eq!(parse_amount(bad), None, "{bad}");
        }
    }

    #[test]
    fn estimates_print_with_their_units() {
        assert_eq!(Count(1_048_576).to_string(), "1,048,576");
        assert_eq!(Count(999).to_string(), "999");
        assert_eq!(Bytes(512).to_string(), "512 B");
        assert_eq!(Bytes(3 << 29).to_string(), "1.5 GiB");
        assert_eq!(product(&[u64::MAX, 2]), u64::MAX);
    }

    #[test]
    fn refusals_state_the_estimate_and_the_limit() {
        let limits = Allowance { memory: 1 << 30, work: 1000 };
        assert!(limits.memory("ensemble", 1 << 30, format_args!("x")).is_ok());
        let e = limits.memory("ensemble", 3 << 30, format_args!("the factor")).unwrap_err().to_string();
        assert_eq!(
            e,
            "ensemble: the factor needs about 3.0 GiB of memory, beyond the limit of 1.0 GiB (DAO_MEMORY_LIMIT raises it)"
        );
        let e = limits.work("horizon.forecast", 5000, format_args!("5 x 1000")).unwrap_err().to_string();
        assert!(e.contains("5,000 cell updates, beyond the limit of 1,000"), "{e}");
        let e = count("ensemble.builtin.members", "members", 3000, 1024).unwrap_err().to_string();
        assert_eq!(e, "ensemble.builtin.members: 3,000 members exceed the limit of 1,024");
    }
}
