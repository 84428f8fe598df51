//! The `plan` command (placeholder until the planner's API is settled).

use crate::cli::PlanArgs;
use crate::error::{Error, Result};

/// Runs `plan`.
pub fn command(_args: &PlanArgs) -> Result<()> {
    Err(Error::usage("plan: not available yet"))
}
