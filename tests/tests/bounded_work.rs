//! Bounded work for any input: a linear field's forecast tail past the horizon costs the same
//! for a lead of four billion steps as for one (a geometric series in closed form), an
//! overflowing one is an error rather than a hang, and a growing field's lead is capped.

use dao_core::Error;
use dao_core::field::{CellValue, Growth};
use dao_core::problem::MAX_GROWTH_LEAD;
use dao_tests::{Case, cost_and_gradient};

/// The lead of the hostile scenario that used to spin for hours (`horizon.forecast = 4e9`).
const LEAD: usize = 4_000_000_000;

/// With `q = a^2 < 1` and `n = 4e9`, `q^n` underflows to zero and the tail's noise sums to its
/// limit: `pF_j = w_j / (1 - a_j^2)` whatever the plan (closed form), so the trace term is
/// `sum_j t_j w_j / (1 - a_j^2)` and its gradient vanishes, leaving `dJ/du = qu u` (the effort's).
#[test]
fn a_four_billion_step_lead_is_one_closed_form() {
    let mut case = Case::random(5, 5, 5, 2, 4, 4 + LEAD);
    for (j, a) in case.a.iter_mut().enumerate() {
        *a = 0.9 + 0.003 * j as f64;
    }
    let arrays = case.arrays::<f64>();
    let problem = case.problem(&arrays).unwrap();
    let u = case.controls::<f64>().unwrap();
    let (cost, grad) = cost_and_gradient::<f64, 4>(&problem, &u).unwrap();
    let expected: f64 = case.a.iter().zip(&case.w).zip(&case.t).map(|((a, w), t)| t * w / (1.0 - a * a)).sum();
    assert!((cost.trace - expected).abs() <= 1e-12 * expected, "{} vs {expected}", cost.trace);
    for (i, (g, v)) in grad.iter().zip(&case.vehicles).enumerate() {
        for (k, (gk, uk)) in g.iter().zip(&case.controls[i]).enumerate() {
            for c in 0..2 {
                assert!((gk[c] - v.qu * uk[c]).abs() <= 1e-12, "vehicle {i} step {k}: {} vs {}", gk[c], v.qu * uk[c]);
            }
        }
    }
    // The same in f32: the limit to single-precision rounding.
    let arrays32 = case.arrays::<f32>();
    let problem32 = case.problem(&arrays32).unwrap();
    let (cost32, _) = cost_and_gradient::<f32, 4>(&problem32, &case.controls::<f32>().unwrap()).unwrap();
    assert!((cost32.trace - expected).abs() <= 1e-5 * expected, "{} vs {expected}", cost32.trace);
}

/// A field that grows (`a^2 > 1`) over such a lead overflows: an error naming the stage, at once.
#[test]
fn an_overflowing_lead_is_an_error_not_a_hang() {
    let case = Case::random(6, 5, 5, 2, 4, 4 + LEAD);
    assert!(case.a.iter().any(|a| a * a > 1.0));
    let arrays = case.arrays::<f64>();
    let problem = case.problem(&arrays).unwrap();
    let e = cost_and_gradient::<f64, 4>(&problem, &case.controls::<f64>().unwrap()).unwrap_err();
    assert!(matches!(e, Error::NonFiniteResult { .. }), "{e}");
}

/// A logistically growing field is stepped through its tail, so its lead is capped: one step past
/// the cap is rejected naming `horizon.forecast`, the cap itself is accepted.
#[test]
fn a_growing_field_lead_is_capped() {
    let growth = || Growth { gamma: 0.01, kappa: 10.0, estimate: CellValue::Uniform(1.0) };
    for (lead, ok) in [(MAX_GROWTH_LEAD, true), (MAX_GROWTH_LEAD + 1, false)] {
        let case = Case::random(7, 4, 4, 1, 3, 3 + lead);
        let arrays = case.arrays::<f64>();
        let result = case.problem(&arrays).unwrap().with_growth(growth());
        match result {
            Ok(_) => assert!(ok, "lead {lead} accepted"),
            Err(e) => {
                assert!(!ok, "lead {lead}: {e}");
                assert!(e.to_string().starts_with("horizon.forecast:"), "{e}");
            }
        }
    }
}
