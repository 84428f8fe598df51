//! The extern functions called as C calls them: buffers, errors naming fields, the gradient
//! against dao-core's `Workspace` bit for bit, the deadline callback.

use std::alloc::{Layout, alloc_zeroed, dealloc};
use std::boxed::Box;
use std::ffi::CStr;
use std::string::String;
use std::vec;
use std::vec::Vec;

use core::ffi::c_void;
use core::ptr::{null, null_mut};

use dao_core::controls::Controls;
use dao_core::scenario::{Floats, Scenario, SensorSpec, WIRE_VEHICLES};
use dao_core::sweep::Maps;

use crate::api::*;
use crate::capacity::{DAO_MAX_STEPS, DAO_MAX_VEHICLES, FfiControls, FfiWorkspace};
use crate::context::{Context, DaoCost, DaoPlanOptions, DaoResult};
use crate::status::{DaoPlanStatus, DaoStatus};

/// The paper scenario with a 150-step horizon (`dao-host preset paper --steps 150`).
static PAPER: &[u8] = include_bytes!("../../firmware/paper/paper-150.dao");

/// A context in a zeroed heap buffer of the size and alignment the library asks for.
struct Buffer {
    ptr: *mut u8,
    layout: Layout,
}

impl Buffer {
    fn new(size: usize, align: usize) -> Self {
        let layout = Layout::from_size_align(size, align).unwrap();
        // SAFETY: a non-zero size.
        let ptr = unsafe { alloc_zeroed(layout) };
        assert!(!ptr.is_null());
        Self { ptr, layout }
    }

    fn context() -> Self {
        let b = Self::new(dao_context_size(), dao_context_align());
        // SAFETY: the buffer has the size and alignment asked for.
        assert_eq!(unsafe { dao_init(b.ptr.cast(), b.layout.size()) }, DaoStatus::Ok);
        b
    }

    fn ctx(&self) -> *mut Context {
        self.ptr.cast()
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: allocated with this layout.
        unsafe { dealloc(self.ptr, self.layout) }
    }
}

fn last_error(ctx: *const Context) -> String {
    let mut buf = [0u8; 300];
    // SAFETY: a buffer of that length.
    let n = unsafe { dao_last_error(ctx, buf.as_mut_ptr().cast(), buf.len()) };
    let s = CStr::from_bytes_until_nul(&buf).unwrap().to_str().unwrap();
    assert_eq!(s.len(), n.min(buf.len() - 1));
    s.into()
}

fn load(b: &Buffer, bytes: &'static [u8]) -> DaoStatus {
    // SAFETY: a context and static bytes.
    unsafe { dao_load(b.ctx(), bytes.as_ptr(), bytes.len()) }
}

fn shape(b: &Buffer) -> (usize, usize) {
    let (mut v, mut k) = (0, 0);
    // SAFETY: a context and two writable counts.
    assert_eq!(unsafe { dao_shape(b.ctx(), &mut v, &mut k) }, DaoStatus::Ok);
    (v, k)
}

/// A result for the library to overwrite.
fn blank_result() -> DaoResult {
    DaoResult {
        j_initial: 0.0,
        j_final: 0.0,
        trace: 0.0,
        effort: 0.0,
        iterations: 0,
        evaluations: 0,
        status: DaoPlanStatus::Budget,
    }
}

/// The paper scenario re-encoded after `change`, leaked so that it outlives the context.
fn paper_with(change: impl FnOnce(&mut Scenario<Floats<'static>, WIRE_VEHICLES>)) -> &'static [u8] {
    let mut s = dao_core::scenario::decode::<WIRE_VEHICLES>(PAPER).unwrap();
    change(&mut s);
    let mut buf = vec![0u8; 8 * PAPER.len()];
    let n = postcard::to_slice(&s, &mut buf).unwrap().len();
    buf.truncate(n);
    Vec::leak(buf)
}

/// The context's size, printed for the README (`cargo test -- --nocapture context_size`).
#[test]
fn context_size_is_reported() {
    std::println!("dao_context_size() = {} bytes, align {}", dao_context_size(), dao_context_align());
    assert_eq!(dao_context_size() % dao_context_align(), 0);
}

/// The last error is that of the last call: a call that succeeds leaves none, a failed one
/// its own, whatever came before.
#[test]
fn a_call_that_succeeds_clears_the_last_error() {
    let b = Buffer::context();
    assert_eq!(load(&b, b"{}"), DaoStatus::Decode);
    assert!(last_error(b.ctx()).contains("JSON"), "{}", last_error(b.ctx()));
    let (mut v, mut k) = (0, 0);
    // SAFETY: a context and two writable counts.
    assert_eq!(unsafe { dao_shape(b.ctx(), &mut v, &mut k) }, DaoStatus::NoScenario);
    assert!(last_error(b.ctx()).starts_with("dao_shape: no scenario"), "{}", last_error(b.ctx()));
    assert_eq!(load(&b, PAPER), DaoStatus::Ok);
    assert_eq!(last_error(b.ctx()), "");
    let mut r = blank_result();
    // SAFETY: a context and a writable result.
    assert_eq!(unsafe { dao_plan_result(b.ctx(), &mut r) }, DaoStatus::NoPlan);
    assert!(!last_error(b.ctx()).is_empty());
    assert_eq!(shape(&b), (2, 150));
    assert_eq!(last_error(b.ctx()), "");
}

#[test]
fn a_small_or_misaligned_buffer_or_a_null_is_an_error() {
    let size = dao_context_size();
    let align = dao_context_align();
    assert!(size > 100_000 && align >= 8, "size {size}, align {align}");
    let b = Buffer::new(size + align, align);
    // SAFETY: the buffer holds `size + align` bytes.
    unsafe {
        assert_eq!(dao_init(b.ptr.cast(), size - 1), DaoStatus::BadBuffer);
        assert_eq!(dao_init(b.ptr.add(1).cast(), size), DaoStatus::BadBuffer);
        assert_eq!(dao_init(null_mut(), size), DaoStatus::NullPointer);
        // Never initialised (zeroed): every call refuses it.
        assert_eq!(dao_load(b.ctx(), PAPER.as_ptr(), PAPER.len()), DaoStatus::NotInitialised);
        assert_eq!(last_error(b.ctx()), "dao_last_error: ctx was not initialised by dao_init");
        assert_eq!(dao_load(null_mut(), PAPER.as_ptr(), PAPER.len()), DaoStatus::NullPointer);
        assert_eq!(last_error(null()), "dao_last_error: ctx is NULL");
        assert_eq!(dao_init(b.ptr.cast(), size), DaoStatus::Ok);
        assert_eq!(dao_load(b.ctx(), null(), 10), DaoStatus::NullPointer);
        assert_eq!(last_error(b.ctx()), "dao_load: bytes is NULL");
    }
    let name = |code| {
        // SAFETY: the function returns a static C string.
        unsafe { CStr::from_ptr(dao_status_name(code)) }.to_str().unwrap()
    };
    assert_eq!(name(DaoStatus::BadBuffer as i32), "DAO_STATUS_BAD_BUFFER");
    assert_eq!(name(99), "DAO_STATUS_UNKNOWN");
}

#[test]
fn load_errors_name_the_field() {
    let b = Buffer::context();
    let bytes = paper_with(|s| s.vehicles[1].sensor = SensorSpec::Camera { beta: -0.1, eps: 1e-3 });
    assert_eq!(load(&b, bytes), DaoStatus::Invalid);
    assert_eq!(last_error(b.ctx()), "dao_load: vehicles[1].sensor.beta: must be > 0, got -0.1");
    // Nothing is loaded after a failed load.
    let (mut v, mut k) = (7, 7);
    // SAFETY: a context and two writable counts.
    assert_eq!(unsafe { dao_shape(b.ctx(), &mut v, &mut k) }, DaoStatus::NoScenario);
    assert_eq!((v, k), (7, 7));

    let bytes = paper_with(|s| {
        while s.vehicles.len() <= DAO_MAX_VEHICLES {
            let v = s.vehicles[0].clone();
            s.vehicles.push(v).unwrap();
        }
    });
    assert_eq!(load(&b, bytes), DaoStatus::Capacity);
    assert_eq!(last_error(b.ctx()), "dao_load: vehicles: 5 exceeds the compiled capacity of 4");

    assert_eq!(load(&b, &PAPER[..PAPER.len() - 3]), DaoStatus::Decode);
    assert!(last_error(b.ctx()).starts_with("dao_load: scenario bytes: "), "{}", last_error(b.ctx()));

    assert_eq!(load(&b, PAPER), DaoStatus::Ok);
    assert_eq!(last_error(b.ctx()), "");
    assert_eq!(shape(&b), (2, 150));
}

#[test]
fn short_arrays_are_errors_naming_the_array() {
    let b = Buffer::context();
    assert_eq!(load(&b, PAPER), DaoStatus::Ok);
    let mut u = vec![0.0f32; 2 * 150 * 2];
    // SAFETY: arrays of the lengths given.
    unsafe {
        assert_eq!(dao_initial_controls(b.ctx(), u.as_mut_ptr(), u.len() - 1), DaoStatus::ArrayTooShort);
        assert_eq!(
            last_error(b.ctx()),
            "dao_initial_controls: out: length 599 is shorter than 600 (vehicles x steps x DAO_CONTROL_COMPONENTS)"
        );
        assert_eq!(dao_initial_controls(b.ctx(), u.as_mut_ptr(), u.len()), DaoStatus::Ok);
        let mut g = vec![0.0f32; 10];
        let s = dao_evaluate(b.ctx(), u.as_ptr(), u.len(), g.as_mut_ptr(), g.len(), null_mut());
        assert_eq!(s, DaoStatus::ArrayTooShort);
        assert!(last_error(b.ctx()).starts_with("dao_evaluate: grad: length 10 is shorter than 600"));
        let mut r = blank_result();
        assert_eq!(dao_plan_result(b.ctx(), &mut r), DaoStatus::NoPlan);
        assert_eq!(dao_plan_controls(b.ctx(), u.as_mut_ptr(), u.len()), DaoStatus::NoPlan);
    }
}

/// `dao_evaluate` gives dao-core's `Workspace::gradient` bits, with the library's capacities.
#[test]
fn the_gradient_is_the_workspace_s_bit_for_bit() {
    let b = Buffer::context();
    assert_eq!(load(&b, PAPER), DaoStatus::Ok);
    let (v, k) = shape(&b);
    let mut u = vec![0.0f32; v * k * 2];
    // SAFETY: an array of that length.
    assert_eq!(unsafe { dao_initial_controls(b.ctx(), u.as_mut_ptr(), u.len()) }, DaoStatus::Ok);
    // Away from the initial controls, so that the point is not special.
    for (i, x) in u.iter_mut().enumerate() {
        *x += 0.01 * ((i % 7) as f32 - 3.0);
    }
    let mut g = vec![f32::NAN; u.len()];
    let mut cost = DaoCost { total: 0.0, trace: 0.0, effort: 0.0 };
    // SAFETY: arrays of the lengths given, a writable cost.
    let s = unsafe { dao_evaluate(b.ctx(), u.as_ptr(), u.len(), g.as_mut_ptr(), g.len(), &mut cost) };
    assert_eq!(s, DaoStatus::Ok, "{}", last_error(b.ctx()));

    let mut initial = Box::new(FfiControls::empty());
    let loaded =
        dao_core::scenario::load::<f32, dao_core::storage::Fixed<DAO_MAX_VEHICLES, DAO_MAX_STEPS>>(PAPER, &mut initial)
            .unwrap();
    let mut controls = Box::new(Controls::zeros(v, k).unwrap());
    for (i, e) in (0..v).flat_map(|i| (0..k).map(move |s| (i, s))).enumerate() {
        let c = dao_core::dynamics::Control::new(u[2 * i], u[2 * i + 1]);
        controls.set(e.0, e.1, c).unwrap();
    }
    let mut ws = Box::new(FfiWorkspace::new());
    let mut grad = Box::new(FfiControls::empty());
    let want = ws.gradient(&loaded.problem, &controls, &mut grad, Maps::default()).unwrap();
    assert_eq!(cost.total.to_bits(), want.total.to_bits());
    assert_eq!(cost.trace.to_bits(), want.trace.to_bits());
    assert_eq!(cost.effort.to_bits(), want.effort.to_bits());
    let flat: Vec<u32> = (0..v).flat_map(|i| grad.vehicle(i).iter().flatten().map(|x| x.to_bits())).collect();
    let got: Vec<u32> = g.iter().map(|x| x.to_bits()).collect();
    assert_eq!(got, flat);

    // J alone, without a gradient, is the same J.
    let mut j = DaoCost { total: 0.0, trace: 0.0, effort: 0.0 };
    // SAFETY: as above, no gradient.
    let s = unsafe { dao_evaluate(b.ctx(), u.as_ptr(), u.len(), null_mut(), 0, &mut j) };
    assert_eq!(s, DaoStatus::Ok);
    assert_eq!(j.total.to_bits(), want.total.to_bits());
}

/// Counts the polls and asks to stop at the `n`-th.
extern "C" fn stop_after(user: *mut c_void) -> bool {
    // SAFETY: the tests pass a pointer to two `u32`s, polls and limit.
    let counts = unsafe { &mut *user.cast::<[u32; 2]>() };
    counts[0] += 1;
    counts[0] >= counts[1]
}

#[test]
fn the_deadline_stops_planning_and_the_plan_can_be_read() {
    let b = Buffer::context();
    assert_eq!(load(&b, PAPER), DaoStatus::Ok);
    let (v, k) = shape(&b);
    let mut r = DaoResult { status: DaoPlanStatus::ConvergedGradient, ..blank_result() };
    let mut counts = [0u32, 40];
    let user = (&raw mut counts).cast::<c_void>();
    // SAFETY: a context, a writable result, a callback given its own counts.
    let s = unsafe { dao_plan(b.ctx(), null(), 0, null(), Some(stop_after), user, &mut r) };
    assert_eq!(s, DaoStatus::Ok, "{}", last_error(b.ctx()));
    assert_eq!(r.status, DaoPlanStatus::Budget);
    assert_eq!(counts[0], 40);
    assert!(r.iterations >= 1 && r.iterations < 40, "{r:?}");
    assert!(r.j_final < r.j_initial, "{r:?}");

    // Without a callback, an iteration limit ends the run.
    let three = DaoPlanOptions { max_iterations: 3, lbfgs_pairs: 0 };
    // SAFETY: as above, no callback.
    let s = unsafe { dao_plan(b.ctx(), null(), 0, &three, None, null_mut(), &mut r) };
    assert_eq!(s, DaoStatus::Ok);
    assert_eq!((r.status, r.iterations), (DaoPlanStatus::IterationLimit, 3));
    let mut u = vec![0.0f32; v * k * 2];
    let mut w = vec![f32::NAN; v * (k + 1) * 2];
    let mut again = r;
    // SAFETY: arrays of the lengths given.
    unsafe {
        assert_eq!(dao_plan_controls(b.ctx(), u.as_mut_ptr(), u.len()), DaoStatus::Ok);
        assert_eq!(dao_plan_waypoints(b.ctx(), w.as_mut_ptr(), w.len()), DaoStatus::Ok);
        assert_eq!(dao_plan_result(b.ctx(), &mut again), DaoStatus::Ok);
    }
    assert_eq!(again, r);
    assert!(w.iter().all(|x| x.is_finite()));
    // The plan evaluates to the result's J.
    let mut cost = DaoCost { total: 0.0, trace: 0.0, effort: 0.0 };
    // SAFETY: an array of that length, a writable cost.
    assert_eq!(unsafe { dao_evaluate(b.ctx(), u.as_ptr(), u.len(), null_mut(), 0, &mut cost) }, DaoStatus::Ok);
    assert_eq!(cost.total.to_bits(), r.j_final.to_bits());
    // More L-BFGS pairs than the capacity is an error naming them; fewer is a different run.
    let too_many = DaoPlanOptions { max_iterations: 3, lbfgs_pairs: 21 };
    // SAFETY: as above.
    let s = unsafe { dao_plan(b.ctx(), null(), 0, &too_many, None, null_mut(), &mut again) };
    assert_eq!(s, DaoStatus::Capacity);
    assert!(last_error(b.ctx()).contains("21 exceeds the compiled capacity of 20"), "{}", last_error(b.ctx()));
    let two = DaoPlanOptions { max_iterations: 3, lbfgs_pairs: 2 };
    // SAFETY: as above.
    let s = unsafe { dao_plan(b.ctx(), null(), 0, &two, None, null_mut(), &mut again) };
    assert_eq!(s, DaoStatus::Ok);
    assert_eq!(again.iterations, 3);
    // Loading again discards the plan.
    assert_eq!(load(&b, PAPER), DaoStatus::Ok);
    // SAFETY: a writable result.
    assert_eq!(unsafe { dao_plan_result(b.ctx(), &mut again) }, DaoStatus::NoPlan);
}

#[test]
fn messages_are_cut_to_the_caller_s_buffer() {
    let b = Buffer::context();
    let bytes = paper_with(|s| s.vehicles[1].sensor = SensorSpec::Camera { beta: -0.1, eps: 1e-3 });
    assert_eq!(load(&b, bytes), DaoStatus::Invalid);
    let mut small = [0xffu8; 9];
    // SAFETY: a buffer of that length.
    let n = unsafe { dao_last_error(b.ctx(), small.as_mut_ptr().cast(), small.len()) };
    assert_eq!(n, "dao_load: vehicles[1].sensor.beta: must be > 0, got -0.1".len());
    assert_eq!(&small, b"dao_load\0");
}

/// `lbfgs_pairs = 3` gives the bits of a dao-core planner with room for exactly 3 pairs (and
/// the library's lanes), and a warm start from the plan starts at the plan's `J`.
#[test]
fn fewer_pairs_are_a_smaller_planner_s_bits_and_a_warm_start_starts_there() {
    let b = Buffer::context();
    assert_eq!(load(&b, PAPER), DaoStatus::Ok);
    let (v, k) = shape(&b);
    let options = DaoPlanOptions { max_iterations: 6, lbfgs_pairs: 3 };
    let mut r = blank_result();
    // SAFETY: a context, readable options, a writable result.
    assert_eq!(unsafe { dao_plan(b.ctx(), null(), 0, &options, None, null_mut(), &mut r) }, DaoStatus::Ok);
    let mut u = vec![0.0f32; v * k * 2];
    // SAFETY: an array of that length.
    assert_eq!(unsafe { dao_plan_controls(b.ctx(), u.as_mut_ptr(), u.len()) }, DaoStatus::Ok);

    let mut initial = Box::new(FfiControls::empty());
    let loaded =
        dao_core::scenario::load::<f32, dao_core::storage::Fixed<DAO_MAX_VEHICLES, DAO_MAX_STEPS>>(PAPER, &mut initial)
            .unwrap();
    let mut planner =
        Box::new(
            dao_core::plan::Planner::<f32, DAO_MAX_VEHICLES, DAO_MAX_STEPS, { crate::capacity::DAO_LANES }, 3>::new(),
        );
    let mut settings = loaded.optimizer.settings::<f32>();
    settings.stopping.max_iterations = 6;
    let out: dao_core::plan::Outcome<f32, 1> = planner
        .plan_with(
            &loaded.problem,
            &initial,
            &loaded.limits,
            &settings,
            &mut dao_core::optimize::Unlimited,
            &mut dao_core::optimize::Silent,
        )
        .unwrap();
    assert_eq!(r.j_final.to_bits(), out.cost.total.to_bits());
    assert_eq!(r.evaluations as usize, out.report.evaluations);
    let want: Vec<u32> = (0..v).flat_map(|i| planner.best().vehicle(i).iter().flatten().map(|x| x.to_bits())).collect();
    let got: Vec<u32> = u.iter().map(|x| x.to_bits()).collect();
    assert_eq!(got, want);

    // From the plan: the run starts at the plan's J.
    let mut warm = r;
    let one = DaoPlanOptions { max_iterations: 1, lbfgs_pairs: 0 };
    // SAFETY: a controls array of that length, readable options, a writable result.
    let s = unsafe { dao_plan(b.ctx(), u.as_ptr(), u.len(), &one, None, null_mut(), &mut warm) };
    assert_eq!(s, DaoStatus::Ok);
    assert_eq!(warm.j_initial.to_bits(), r.j_final.to_bits());
    assert!(warm.j_final <= warm.j_initial);
}

/// The mission scenario: the paper's field, fleet and 150-step horizon (a short mission's plans
/// are `min(K, T - s)` steps), and a camera on a mast at the grid's centre, measuring every step.
fn mission_scenario() -> &'static [u8] {
    paper_with(|s| {
        let mast = dao_core::scenario::FixedSensorSpec {
            position: [50.0, 50.0],
            sensor: SensorSpec::Camera { beta: 0.1, eps: 1.0 },
            schedule: dao_core::scenario::ScheduleSpec::Every { period: 1, offset: 0 },
        };
        s.fixed_sensors.push(mast).unwrap();
    })
}

/// A made-up measurement of cell `j` by sensor `sensor` at mission step `step` (field units).
fn reading_value(step: usize, sensor: usize, j: usize) -> f32 {
    ((j % 101) as f32 * 0.07 + step as f32 * 0.3 + sensor as f32).sin()
}

/// The fix of vehicle 0 after mission step 2: 0.5 east and 0.25 south of its planned position.
const FIX_STEP: usize = 2;
const FIX_OFFSET: [f32; 2] = [0.5, -0.25];

/// A mission driven through `dao_mission_*` (replans every 3 steps, 3 iterations each, readings
/// from both vehicles and the mast, one fix) has, at every step, the controls, the weighted
/// variance and, at the end, the filter's maps of the same mission driven directly through
/// dao-core's `Mission`, `Filter` and `Planner`, bit for bit: the C surface adds no arithmetic
/// of its own.
#[test]
fn a_live_mission_is_dao_core_s_mission_bit_for_bit() {
    use dao_core::filter::{Filter, Measurement, Source};
    use dao_core::mission::{Mission, MissionSettings, Verification};

    use crate::mission::{
        DAO_SENSOR_FIXED, DAO_SENSOR_VEHICLE, DaoFix, DaoMissionOptions, DaoMissionState, DaoReading,
    };

    const T: usize = 6;
    let bytes = mission_scenario();
    let b = Buffer::context();
    assert_eq!(load(&b, bytes), DaoStatus::Ok, "{}", last_error(b.ctx()));
    let (v, _) = shape(&b);
    let mut grid = crate::context::DaoGrid::default();
    // SAFETY: a context, a writable grid.
    assert_eq!(unsafe { dao_grid(b.ctx(), &mut grid) }, DaoStatus::Ok);
    // The paper grid: 101 x 101 unit cells from the origin.
    assert_eq!((grid.nx, grid.ny, grid.origin_x, grid.spacing_y), (101, 101, 0.0, 1.0));
    let cells = grid.nx * grid.ny;
    let (mut est, mut var) = (vec![0.0f32; cells], vec![0.0f32; cells]);
    let options = DaoMissionOptions { steps: T as u32, replan_every: 3, verification: 0 };
    // SAFETY: a context, readable options, two arrays of `cells` floats that outlive the mission.
    let s = unsafe { dao_mission_start(b.ctx(), &options, est.as_mut_ptr(), var.as_mut_ptr(), cells) };
    assert_eq!(s, DaoStatus::Ok, "{}", last_error(b.ctx()));

    let mut initial = Box::new(FfiControls::empty());
    let loaded =
        dao_core::scenario::load::<f32, dao_core::storage::Fixed<DAO_MAX_VEHICLES, DAO_MAX_STEPS>>(bytes, &mut initial)
            .unwrap();
    let base = &loaded.problem;
    let mut planner = Box::new(dao_core::plan::Planner::<
        f32,
        DAO_MAX_VEHICLES,
        DAO_MAX_STEPS,
        { crate::capacity::DAO_LANES },
        { crate::capacity::DAO_LBFGS_PAIRS },
    >::new());
    let mut mission = Box::new(Mission::<f32, DAO_MAX_VEHICLES, DAO_MAX_STEPS>::new());
    let settings = MissionSettings { steps: T, replan_every: 3, verification: Verification::Rolling };
    mission.start(base, settings, &initial).unwrap();
    let (mut e2, mut v2) = (vec![0.0f32; cells], vec![0.0f32; cells]);
    let mut filter = Filter::prior(base, &mut e2, &mut v2).unwrap();
    let mut states: Vec<_> = base.fleet().iter().map(|x| x.initial).collect();
    let mut opt = loaded.optimizer.settings::<f32>();
    opt.stopping.max_iterations = 3;
    let plan_options = DaoPlanOptions { max_iterations: 3, lbfgs_pairs: 0 };

    let values: Vec<Vec<f32>> =
        (0..T * 3).map(|i| (0..cells).map(|j| reading_value(i / 3, i % 3, j)).collect()).collect();
    for step in 0..T {
        let mut state = DaoMissionState::default();
        // SAFETY: a context, a writable state.
        assert_eq!(unsafe { dao_mission_state(b.ctx(), &mut state) }, DaoStatus::Ok);
        assert_eq!((state.step as usize, state.over), (step, false));
        assert_eq!(state.replan_due, step == 0 || mission.replan_due(), "step {step}");
        if state.replan_due {
            let mut r = blank_result();
            // SAFETY: a context, readable options, a writable result.
            let s = unsafe { dao_mission_replan(b.ctx(), &plan_options, None, null_mut(), &mut r) };
            assert_eq!(s, DaoStatus::Ok, "{}", last_error(b.ctx()));
            let problem = mission.problem(base, &filter, &states).unwrap();
            let out: dao_core::plan::Outcome<f32, 1> = mission
                .replan(
                    &mut planner,
                    &problem,
                    &loaded.limits,
                    &opt,
                    &mut dao_core::optimize::Unlimited,
                    &mut dao_core::optimize::Silent,
                )
                .unwrap();
            assert_eq!(r.j_final.to_bits(), out.cost.total.to_bits(), "step {step}");
        }
        let mut u = vec![0.0f32; v * 2];
        // SAFETY: an array of that length.
        assert_eq!(unsafe { dao_mission_controls(b.ctx(), u.as_mut_ptr(), u.len()) }, DaoStatus::Ok);
        for (i, q) in states.iter_mut().enumerate() {
            let want = mission.control(i, step).unwrap();
            assert_eq!([u[2 * i].to_bits(), u[2 * i + 1].to_bits()], [want[0].to_bits(), want[1].to_bits()]);
            let dynamics = &base.fleet()[i].dynamics;
            *q = dynamics.step(q, &want);
            if i == 0 && step == FIX_STEP {
                let p = dynamics.position(q);
                let fix = [p[0] + FIX_OFFSET[0], p[1] + FIX_OFFSET[1]];
                *q = *q - dynamics.position_to_state(p) + dynamics.position_to_state(fix);
            }
        }
        // The direct run: predict, then the two vehicles' readings and the mast's.
        let batch = &values[3 * step..3 * step + 3];
        let sources: Vec<Source<f32>> = (0..v)
            .map(|i| Source::Carried {
                sensor: base.fleet()[i].sensor,
                position: base.fleet()[i].dynamics.position(&states[i]),
            })
            .chain([Source::Fixed(0)])
            .collect();
        let measurements: Vec<_> =
            sources.iter().zip(batch).map(|(s, y)| Measurement { source: *s, values: y }).collect();
        filter.predict(base).unwrap();
        filter.assimilate(base, &measurements).unwrap();
        mission.advance(1).unwrap();
        // The same through the C surface.
        let fixes: Vec<DaoFix> = if step == FIX_STEP {
            let p = base.fleet()[0].dynamics.position(&states[0]);
            vec![DaoFix { vehicle: 0, x: p[0], y: p[1] }]
        } else {
            vec![]
        };
        let readings: Vec<DaoReading> = (0..3)
            .map(|i| DaoReading {
                kind: if i < v { DAO_SENSOR_VEHICLE } else { DAO_SENSOR_FIXED },
                index: if i < v { i as u32 } else { 0 },
                values: batch[i].as_ptr(),
                len: cells,
            })
            .collect();
        // SAFETY: arrays of the lengths given, each reading's values `cells` floats.
        let s = unsafe {
            dao_mission_assimilate(b.ctx(), step as u32 + 1, fixes.as_ptr(), fixes.len(), readings.as_ptr(), 3)
        };
        assert_eq!(s, DaoStatus::Ok, "{}", last_error(b.ctx()));
        let mut w = 0.0f32;
        // SAFETY: a context, a writable float.
        assert_eq!(unsafe { dao_mission_weighted_variance(b.ctx(), &mut w) }, DaoStatus::Ok);
        assert_eq!(w.to_bits(), filter.weighted_variance(base).unwrap().to_bits(), "step {step}");
    }
    let mut state = DaoMissionState::default();
    // SAFETY: a context, a writable state.
    assert_eq!(unsafe { dao_mission_state(b.ctx(), &mut state) }, DaoStatus::Ok);
    assert!(state.over);
    let (mut got_e, mut got_v) = (vec![f32::NAN; cells], vec![f32::NAN; cells]);
    // SAFETY: arrays of `cells` floats.
    unsafe {
        assert_eq!(dao_mission_estimate(b.ctx(), got_e.as_mut_ptr(), cells), DaoStatus::Ok);
        assert_eq!(dao_mission_variance(b.ctx(), got_v.as_mut_ptr(), cells), DaoStatus::Ok);
    }
    let bits = |x: &[f32]| x.iter().map(|y| y.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&got_e), bits(filter.estimate()));
    assert_eq!(bits(&got_v), bits(filter.variance()));
    // Over: no control is left, and the arrays are the caller's again after the end.
    let mut u = vec![0.0f32; v * 2];
    // SAFETY: an array of that length.
    assert_eq!(unsafe { dao_mission_controls(b.ctx(), u.as_mut_ptr(), u.len()) }, DaoStatus::Invalid);
    assert!(last_error(b.ctx()).contains("the mission is over"), "{}", last_error(b.ctx()));
    // SAFETY: a context.
    assert_eq!(unsafe { dao_mission_end(b.ctx()) }, DaoStatus::Ok);
    drop(est);
    drop(var);
}

/// Bad fixes and readings are errors naming the argument and field, and change nothing: the
/// step, then the same step assimilated correctly, is what a clean run gives.
#[test]
fn a_bad_step_names_its_field_and_changes_nothing() {
    use crate::mission::{
        DAO_SENSOR_FIXED, DAO_SENSOR_VEHICLE, DaoFix, DaoMissionOptions, DaoMissionState, DaoReading,
    };

    let bytes = mission_scenario();
    let b = Buffer::context();
    assert_eq!(load(&b, bytes), DaoStatus::Ok);
    let cells = 101 * 101;
    let (mut est, mut var) = (vec![0.0f32; cells], vec![0.0f32; cells]);
    // No mission yet; then a start with a zero field, with arrays of the wrong size, with the
    // same array twice.
    let mut w = 0.0f32;
    // SAFETY: a context, a writable float.
    assert_eq!(unsafe { dao_mission_weighted_variance(b.ctx(), &mut w) }, DaoStatus::NoMission);
    let starts: [(DaoMissionOptions, usize, bool, &str); 4] = [
        (DaoMissionOptions { steps: 0, replan_every: 1, verification: 0 }, cells, false, "mission.steps: must be >= 1"),
        (DaoMissionOptions { steps: 4, replan_every: 1, verification: 2 }, cells, false, "options.verification"),
        (
            DaoMissionOptions { steps: 4, replan_every: 1, verification: 0 },
            100,
            false,
            "cells: must be the grid's 10201 cells, got 100",
        ),
        (DaoMissionOptions { steps: 4, replan_every: 1, verification: 0 }, cells, true, "variance: overlaps estimate"),
    ];
    for (options, n, same, want) in starts {
        let other = if same { est.as_mut_ptr() } else { var.as_mut_ptr() };
        // SAFETY: a context, readable options, arrays of at least `n` floats.
        let s = unsafe { dao_mission_start(b.ctx(), &options, est.as_mut_ptr(), other, n) };
        assert_ne!(s, DaoStatus::Ok);
        let e = last_error(b.ctx());
        assert!(e.starts_with("dao_mission_start: ") && e.contains(want), "{e}");
        // SAFETY: a context, a writable float.
        assert_eq!(unsafe { dao_mission_weighted_variance(b.ctx(), &mut w) }, DaoStatus::NoMission);
    }
    let options = DaoMissionOptions { steps: 4, replan_every: 2, verification: 0 };
    // SAFETY: as above, distinct arrays of `cells` floats.
    let s = unsafe { dao_mission_start(b.ctx(), &options, est.as_mut_ptr(), var.as_mut_ptr(), cells) };
    assert_eq!(s, DaoStatus::Ok, "{}", last_error(b.ctx()));
    let mut before = 0.0f32;
    // SAFETY: a context, a writable float.
    assert_eq!(unsafe { dao_mission_weighted_variance(b.ctx(), &mut before) }, DaoStatus::Ok);

    let mut nan = vec![1.0f32; cells];
    nan[17] = f32::NAN;
    let good = vec![0.5f32; cells];
    let short = vec![0.5f32; 10];
    let reading = |kind, index, y: &Vec<f32>| DaoReading { kind, index, values: y.as_ptr(), len: y.len() };
    let cases: Vec<(u32, Vec<DaoFix>, Vec<DaoReading>, &str)> = vec![
        (0, vec![], vec![], "at: must be the step after the present one, 1, got 0"),
        (2, vec![], vec![], "at: must be the step after the present one, 1, got 2"),
        (1, vec![DaoFix { vehicle: 5, x: 1.0, y: 1.0 }], vec![], "fixes[0].vehicle: is not a flying vehicle"),
        (1, vec![DaoFix { vehicle: 0, x: f32::NAN, y: 1.0 }], vec![], "fixes[0].x: must be finite"),
        (1, vec![DaoFix { vehicle: 1, x: 1.0, y: 1e6 }], vec![], "fixes[0].y: must be finite and within"),
        (
            1,
            vec![DaoFix { vehicle: 0, x: 1.0, y: 1.0 }, DaoFix { vehicle: 0, x: 2.0, y: 1.0 }],
            vec![],
            "fixes[1].vehicle: has a second fix",
        ),
        (1, vec![], vec![reading(DAO_SENSOR_VEHICLE, 0, &nan)], "readings[0].values[17]: must be finite, got NaN"),
        (1, vec![], vec![reading(DAO_SENSOR_VEHICLE, 0, &short)], "readings[0].len: must be the grid's 10201 cells"),
        (1, vec![], vec![reading(DAO_SENSOR_VEHICLE, 3, &good)], "readings[0].index: is not a flying vehicle"),
        (1, vec![], vec![reading(DAO_SENSOR_FIXED, 1, &good)], "readings[0].index: is not a fixed sensor"),
        (1, vec![], vec![reading(7, 0, &good)], "readings[0].kind: must be DAO_SENSOR_VEHICLE or DAO_SENSOR_FIXED"),
        (
            1,
            vec![],
            vec![reading(DAO_SENSOR_FIXED, 0, &good), reading(DAO_SENSOR_VEHICLE, 1, &good)],
            "readings[1].index: is not after the previous reading's sensor",
        ),
        (
            1,
            vec![],
            vec![reading(DAO_SENSOR_VEHICLE, 1, &good), reading(DAO_SENSOR_VEHICLE, 1, &good)],
            "readings[1].index: is not after",
        ),
    ];
    for (at, fixes, readings, want) in &cases {
        // SAFETY: arrays of the lengths given, each reading's values of its `len`.
        let s = unsafe {
            dao_mission_assimilate(b.ctx(), *at, fixes.as_ptr(), fixes.len(), readings.as_ptr(), readings.len())
        };
        assert_eq!(s, DaoStatus::Invalid, "{want}");
        let e = last_error(b.ctx());
        assert!(e.starts_with("dao_mission_assimilate: ") && e.contains(want), "{e} (wanted {want})");
        let mut state = DaoMissionState::default();
        // SAFETY: a context, a writable state.
        assert_eq!(unsafe { dao_mission_state(b.ctx(), &mut state) }, DaoStatus::Ok);
        assert_eq!(state.step, 0, "{want}");
        // SAFETY: a context, a writable float.
        assert_eq!(unsafe { dao_mission_weighted_variance(b.ctx(), &mut w) }, DaoStatus::Ok);
        assert_eq!(w.to_bits(), before.to_bits(), "{want}");
    }
    // A good step goes through; losing a vehicle leaves its control NaN, twice is an error.
    let ok = [reading(DAO_SENSOR_VEHICLE, 0, &good), reading(DAO_SENSOR_FIXED, 0, &good)];
    // SAFETY: as above.
    assert_eq!(unsafe { dao_mission_assimilate(b.ctx(), 1, null(), 0, ok.as_ptr(), 2) }, DaoStatus::Ok);
    // SAFETY: a context.
    assert_eq!(unsafe { dao_mission_lose(b.ctx(), 1) }, DaoStatus::Ok);
    // SAFETY: a context.
    assert_eq!(unsafe { dao_mission_lose(b.ctx(), 1) }, DaoStatus::Invalid);
    assert!(last_error(b.ctx()).contains("vehicles[1].mission: is not flying"), "{}", last_error(b.ctx()));
    let mut u = [0.0f32; 4];
    // SAFETY: an array of that length.
    assert_eq!(unsafe { dao_mission_controls(b.ctx(), u.as_mut_ptr(), 4) }, DaoStatus::Ok);
    assert!(u[0].is_finite() && u[2].is_nan() && u[3].is_nan(), "{u:?}");
    let mut points = 0usize;
    let mut wp = vec![0.0f32; 2 * 151 * 2];
    // SAFETY: an array of that length, a writable count.
    let s = unsafe { dao_mission_waypoints(b.ctx(), wp.as_mut_ptr(), wp.len(), &mut points) };
    assert_eq!(s, DaoStatus::Ok, "{}", last_error(b.ctx()));
    // The initial plan (the scenario's 150 steps, from step 0) has 149 left after one: 150 points.
    assert_eq!(points, 150);
    assert!(wp[..2 * points].iter().all(|x| x.is_finite()) && wp[2 * points..4 * points].iter().all(|x| x.is_nan()));
    // A too-short waypoints array names its layout.
    // SAFETY: an array of at least that length.
    let s = unsafe { dao_mission_waypoints(b.ctx(), wp.as_mut_ptr(), 10, null_mut()) };
    assert_eq!(s, DaoStatus::ArrayTooShort);
    assert!(last_error(b.ctx()).contains("out: length 10 is shorter than 600"), "{}", last_error(b.ctx()));
    // Loading a scenario ends the mission.
    assert_eq!(load(&b, bytes), DaoStatus::Ok);
    // SAFETY: a context, a writable float.
    assert_eq!(unsafe { dao_mission_weighted_variance(b.ctx(), &mut w) }, DaoStatus::NoMission);
    drop(est);
    drop(var);
}
