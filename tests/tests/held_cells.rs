//! A problem that holds only some cells' data (`CellValue::Held`, what one MPI rank keeps):
//! the bands inside the held cells sweep to the same bits as on the whole problem, a band
//! outside them is refused, and the mission filter refuses such a problem.

use dao_core::Error;
use dao_core::field::{CellValue, Field};
use dao_core::filter::Filter;
use dao_core::problem::Problem;
use dao_core::sweep::{BAND_CELLS, Maps, Partial, Sweep};
use dao_core::workspace::Workspace;
use dao_tests::{Case, NK, NV};

/// The little-endian `f64` bytes of `values[range]`.
fn held_bytes(values: &[f64], range: std::ops::Range<usize>) -> Vec<u8> {
    values[range].iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The case's field with every quantity held for the cells `range` only.
fn held_field<'a>(bytes: &'a [Vec<u8>; 4], first: usize) -> Field<'a, f64> {
    let held = |i: usize| CellValue::Held { first, bytes: &bytes[i] };
    Field { a: held(0), w: held(1), p0: held(2), t: held(3) }
}

/// Sweeps band `cells` of `problem` at the case's controls, with the gradient.
fn sweep(
    problem: &Problem<'_, f64, NV>,
    case: &Case,
    cells: std::ops::Range<usize>,
) -> dao_core::Result<Box<Partial<f64, NV, NK>>> {
    let mut ws = Box::new(Workspace::<f64, NV, NK, 4>::new());
    ws.rollout(problem, &case.controls::<f64>()?)?;
    let mut sweep = Box::new(Sweep::<f64, NV, NK, 4>::new());
    let mut out = Box::new(Partial::new());
    sweep.band(problem, ws.positions(), cells, true, &mut Maps::default(), &mut out)?;
    Ok(out)
}

/// With process noise (the variance form) and without (the information form).
#[test]
fn held_bands_sweep_to_the_whole_problem_s_bits_and_others_are_refused() {
    // 40 x 30 = 1200 cells: bands 0..512, 512..1024, 1024..1200.
    let noisy = Case::random(11, 40, 30, 2, 20, 25);
    let mut quiet = noisy.clone();
    quiet.w.iter_mut().for_each(|w| *w = 0.0);
    check_bands(&noisy);
    check_bands(&quiet);
}

/// Every band of `case`, held alone, against the whole problem.
fn check_bands(case: &Case) {
    let arrays = case.arrays::<f64>();
    let whole = case.problem(&arrays).unwrap();
    let cells = whole.grid().cells();
    let values = [&case.a, &case.w, &case.p0, &case.t];
    for b in 0..whole.grid().band_count(BAND_CELLS) {
        let band = whole.grid().band(b, BAND_CELLS);
        let bytes = values.map(|v| held_bytes(v, band.clone()));
        let held = whole.clone().with_field(held_field(&bytes, band.start)).unwrap();
        assert_eq!(held.held(), band);
        let expected = sweep(&whole, case, band.clone()).unwrap();
        let got = sweep(&held, case, band.clone()).unwrap();
        assert_eq!(got.trace.to_bits(), expected.trace.to_bits(), "band {b}: trace");
        assert!(expected.trace > 0.0);
        for (g, e) in got.d.iter().zip(expected.d.iter()).take(2) {
            for (gk, ek) in g.iter().zip(e.iter()).take(case.steps) {
                assert_eq!(gk.map(f64::to_bits), ek.map(f64::to_bits), "band {b}: sensitivities");
            }
        }
        // Any other band reaches cells the problem does not hold.
        for other in [b.wrapping_sub(1), b + 1] {
            if other < whole.grid().band_count(BAND_CELLS) {
                let outside = whole.grid().band(other, BAND_CELLS);
                assert!(matches!(sweep(&held, case, outside), Err(Error::Invalid { .. })), "band {other} from {b}");
            }
        }
        // Reading a value outside the held cells is an error, not a zero.
        let last = band.end - 1;
        let z = held.grid().position(last);
        assert_eq!(held.field().p0.at(last, z), whole.field().p0.at(last, z));
        assert!(held.field().p0.at(band.end, held.grid().position(band.end.min(cells - 1))).is_err());
    }
}

#[test]
fn held_values_are_checked_and_the_filter_refuses_them() {
    let case = Case::random(12, 20, 20, 1, 5, 5);
    let arrays = case.arrays::<f64>();
    let whole = case.problem(&arrays).unwrap();
    // Past the grid's end.
    let bytes = [0u8; 16];
    let past = Field { p0: CellValue::Held { first: 399, bytes: &bytes }, ..whole.field().clone() };
    assert!(matches!(whole.clone().with_field(past), Err(Error::Invalid { .. })));
    // A negative variance is named by its cell's number in the grid.
    let bytes: Vec<u8> = [1.0f64, -2.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    let negative = Field { p0: CellValue::Held { first: 100, bytes: &bytes }, ..whole.field().clone() };
    let e = whole.clone().with_field(negative).unwrap_err();
    assert_eq!(e.to_string(), "field.p0[101]: must be >= 0, got -2");
    // A filter runs over every cell.
    let bytes: Vec<u8> = case.p0[100..200].iter().flat_map(|v| v.to_le_bytes()).collect();
    let field = Field { p0: CellValue::Held { first: 100, bytes: &bytes }, ..whole.field().clone() };
    let held = whole.clone().with_field(field).unwrap();
    assert_eq!(held.held(), 100..200);
    let (mut e, mut p) = (vec![0.0; 400], vec![0.0; 400]);
    assert!(matches!(Filter::prior(&held, &mut e, &mut p), Err(Error::Invalid { .. })));
    assert!(Filter::prior(&whole, &mut e, &mut p).is_ok());
}
