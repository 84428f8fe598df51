//! The plan file that `dao-host plan` writes ([`PlanFile`]), as JSON:
//!
//! ```json
//! {"controls": [[[ux, uy] per step] per vehicle], "waypoints": [[[x, y] per step 0..=K] per vehicle],
//!  "cost": J, "trace_term": ..., "effort_term": ..., "status": "converged_gradient",
//!  "iterations": 41, "evaluations": 47, "history": [J_0, J_1, ...], "lanes": 8, "pairs": 20}
//! ```
//!
//! Its `controls` member has the controls-file shape, so `dao-host eval SCENARIO --controls
//! PLAN.json` evaluates the plan again.
//!

use serde::{Deserialize, Serialize};

use crate::format::controls_file::ControlTable;

/// The plan file `dao-host plan` writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanFile {
    /// The best controls found, `controls[i][k][c]` (the controls-file shape).
    pub controls: ControlTable,
    /// Every vehicle's position `(x, y)` at steps `0..=K` under those controls,
    /// `waypoints[i][k]` (length units).
    pub waypoints: Vec<Vec<[f64; 2]>>,
    /// `J` of the plan.
    pub cost: f64,
    /// `trace(T P_F)` of the plan.
    pub trace_term: f64,
    /// Control effort of the plan.
    pub effort_term: f64,
    /// How the run ended: `converged_gradient`, `converged_relative_decrease`,
    /// `iteration_limit`, `evaluation_limit`, `budget` (the time limit ran out) or `line_search_failed`.
    pub status: String,
    /// Iterations (accepted steps).
    pub iterations: usize,
    /// Evaluations of `J` and its gradient, the start point included.
    pub evaluations: usize,
    /// `J` at the start and after every iteration (at most the first
    /// [`PLAN_HISTORY`] values).
    pub history: Vec<f64>,
    /// Sweep lanes `B` the plan was computed with (with the precision and `pairs`, what the
    /// plan's bits depend on besides the scenario; 0 in files written before it was recorded).
    #[serde(default)]
    pub lanes: usize,
    /// L-BFGS pairs kept (0 in files written before it was recorded).
    #[serde(default)]
    pub pairs: usize,
}
