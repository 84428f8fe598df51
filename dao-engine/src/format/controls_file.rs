//! The controls file: a set of controls for every vehicle, step and component.
//!
//! ```json
//! {"controls": [[[0.35, 0.0], [0.34, 0.05], ...], [[0.0, 0.35], ...]]}
//! ```
//!
//! `controls[i][k]` holds the `control_dim` components of vehicle `i`'s control `u^i_k`,
//! `k = 0..K-1`, in the unit of the vehicle model's inputs (acceleration for the point mass).
//! Members other than `controls` are ignored, so a plan written by `dao-host plan` is itself a
//! controls file. [`ControlShape`] checks a file against a scenario and says precisely what does
//! not fit.

use std::path::Path;

use dao_core::Real;
use dao_core::controls::ControlsIn;
use dao_core::dynamics::Control;
use dao_core::problem::ProblemIn;
use dao_core::storage::Layout;
use serde::{Deserialize, Serialize};

use crate::error::{InFile, Result};
use crate::format::invalid::Invalid;
use crate::format::io;

/// Controls (or a gradient) as nested lists: `[vehicle][step][component]`.
pub type ControlTable = Vec<Vec<Vec<f64>>>;

/// The content of a controls file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControlsFile {
    /// `controls[i][k][c]`: component `c` of vehicle `i`'s control at step `k`.
    pub controls: ControlTable,
}

/// The shape a scenario's controls have: `steps` steps and, per vehicle, its number of control
/// components.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ControlShape {
    /// Planned steps `K`.
    pub steps: usize,
    /// `control_dim` of every vehicle.
    pub dims: Vec<usize>,
}

impl ControlShape {
    /// The shape of `problem`'s controls.
    pub fn of<T: Real, F: dao_core::storage::List<dao_core::vehicle::Vehicle<T>>>(
        problem: &ProblemIn<'_, T, F>,
    ) -> Self {
        Self { steps: problem.steps(), dims: problem.fleet().iter().map(|v| v.dynamics.control_dim()).collect() }
    }

    /// Number of control components of all vehicles over all steps.
    pub fn len(&self) -> usize {
        self.dims.iter().map(|d| d * self.steps).sum()
    }

    /// True when there are no components at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks that `table` has this shape; the message names the first entry that does not fit,
    /// for example `controls[1]: expected 300 steps, got 299`.
    pub fn check(&self, table: &ControlTable) -> std::result::Result<(), Invalid> {
        if table.len() != self.dims.len() {
            let rule = format!(
                "expected {} vehicles (one list per vehicle of the scenario), got {}",
                self.dims.len(),
                table.len()
            );
            return Err(Invalid::rule("controls", rule));
        }
        for (i, (steps, dim)) in table.iter().zip(&self.dims).enumerate() {
            if steps.len() != self.steps {
                return Err(Invalid::rule(
                    format!("controls[{i}]"),
                    format!("expected {} steps, got {}", self.steps, steps.len()),
                ));
            }
            for (k, u) in steps.iter().enumerate() {
                if u.len() != *dim {
                    let rule = format!("expected {dim} components, got {}", u.len());
                    return Err(Invalid::rule(format!("controls[{i}][{k}]"), rule));
                }
            }
        }
        Ok(())
    }

    /// `controls` as a table of this shape (in `f64`).
    pub fn table<T: Real, L: Layout>(&self, controls: &ControlsIn<T, L>) -> ControlTable {
        self.dims
            .iter()
            .enumerate()
            .map(|(i, &dim)| {
                // Outside the plan's shape a row reads as zeros (the table is this shape's).
                (0..self.steps)
                    .map(|k| {
                        let u = controls.get(i, k).unwrap_or_default();
                        u.iter().take(dim).map(|x| x.as_f64()).collect()
                    })
                    .collect()
            })
            .collect()
    }

    /// Writes `table` (which must have this shape, see [`Self::check`]) into `out`, rounding to
    /// `T`.
    pub fn fill<T: Real, L: Layout>(&self, table: &ControlTable, out: &mut ControlsIn<T, L>) -> dao_core::Result<()> {
        out.reset(self.dims.len(), self.steps)?;
        for (i, steps) in table.iter().enumerate() {
            for (k, u) in steps.iter().enumerate() {
                let mut c = Control::zeros();
                for (dst, src) in c.iter_mut().zip(u) {
                    *dst = T::of_f64(*src);
                }
                out.set(i, k, c)?;
            }
        }
        Ok(())
    }
}

/// Parses a controls file (errors name the member path and serde_json's line and column).
pub fn from_json(text: &str) -> std::result::Result<ControlsFile, Invalid> {
    serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text))
        .map_err(|e| crate::format::scenario::json_error(text, e))
}

/// Reads the controls file `path` and checks it against `shape`. Errors name the file.
pub fn read(path: &Path, shape: &ControlShape) -> Result<ControlTable> {
    let label = path.display();
    let file = from_json(&io::read_text(path)?).in_file(&label)?;
    shape.check(&file.controls).in_file(&label)?;
    Ok(file.controls)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_errors_name_the_entry() {
        let shape = ControlShape { steps: 2, dims: vec![2, 1] };
        assert_eq!(shape.len(), 6);
        let good: ControlTable = vec![vec![vec![1.0, 2.0], vec![3.0, 4.0]], vec![vec![5.0], vec![6.0]]];
        assert_eq!(shape.check(&good), Ok(()));
        let mut bad = good.clone();
        bad[1][1].push(7.0);
        assert_eq!(shape.check(&bad).unwrap_err().to_string(), "controls[1][1]: expected 1 components, got 2");
        assert!(shape.check(&good[..1].to_vec()).unwrap_err().to_string().starts_with("controls: expected 2 vehicles"));
        let mut c = dao_core::controls::Controls::<f64, 2, 4>::empty();
        shape.fill(&good, &mut c).unwrap();
        assert_eq!(shape.table(&c), good);
        let e = from_json("{\"controls\": [[[1.0, \"x\"]]]}").unwrap_err().to_string();
        assert!(e.starts_with("controls[0][0][1]: invalid type") && e.contains("line 1 column"), "{e}");
    }
}
