//! What is wrong with a document in one of the host's formats (a JSON scenario, its ensemble
//! member, a controls file), and where: the error every parser of [`crate::format`] returns.
//!
//! Its message is one line that starts with the member path, for example
//! `ensemble.builtin.members: an ensemble needs at least 2 members, got 1`; callers add the
//! file's name ([`crate::error::InFile`]).

use std::fmt;

use dao_core::scenario::FORMAT_VERSION;

/// What is wrong with a document, and where.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Invalid {
    /// JSON that does not parse or does not fit the format's types: serde_json's message with
    /// the member path (when known), the line and the column, and a hint for the usual mistakes.
    Syntax(String),
    /// The `version` member names a scenario format version this build does not read.
    Version {
        /// The version the document names.
        found: u64,
    },
    /// A member the format does not have.
    Unknown {
        /// Its path, for example `vehicles[0].sensor.camera.betta`.
        member: String,
    },
    /// A host-only member (`ensemble`, `geography`) where only the ordinary scenario is read.
    HostOnly {
        /// Its path (`ensemble` or `geography`).
        member: String,
        /// What reads it instead, and why the vehicle's form does not.
        readers: &'static str,
    },
    /// A member whose value breaks a rule of the format.
    Rule {
        /// Its path, for example `controls[1]` or `field.w`.
        member: String,
        /// The rule and the value found.
        rule: String,
    },
}

impl Invalid {
    /// A broken rule at `member`.
    pub fn rule(member: impl Into<String>, rule: impl fmt::Display) -> Self {
        Invalid::Rule { member: member.into(), rule: rule.to_string() }
    }
}

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Invalid::Syntax(message) => f.write_str(message),
            Invalid::Version { found } => write!(
                f,
                "version: scenario format version {found} is not supported (this build reads version {FORMAT_VERSION})"
            ),
            Invalid::Unknown { member } => {
                write!(f, "{member}: unknown member (not part of scenario format version {FORMAT_VERSION})")
            }
            Invalid::HostOnly { member, readers } => {
                write!(f, "{member}: the {member} section is host only: {readers}")
            }
            Invalid::Rule { member, rule } => write!(f, "{member}: {rule}"),
        }
    }
}

impl std::error::Error for Invalid {}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every kind's message starts with the member path it names.
    #[test]
    fn messages_start_with_the_member() {
        assert_eq!(
            Invalid::rule("controls[1]", "expected 3 steps, got 2").to_string(),
            "controls[1]: expected 3 steps, got 2"
        );
        assert!(Invalid::Version { found: 9 }.to_string().starts_with("version: scenario format version 9 "));
        assert!(Invalid::Unknown { member: "grid.nz".into() }.to_string().starts_with("grid.nz: unknown member"));
        assert!(
            Invalid::HostOnly { member: "ensemble".into(), readers: "dao-host plan reads it" }
                .to_string()
                .starts_with("ensemble: the ensemble section is host only: dao-host plan")
        );
        assert_eq!(Invalid::Syntax("x at line 1 column 2".into()).to_string(), "x at line 1 column 2");
    }
}
