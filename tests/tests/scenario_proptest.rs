//! Property tests of the scenario format: random valid scenarios (small grids, every kind of
//! per-cell value including explicit arrays, logistic growth, one to three vehicles of every
//! dynamics kind, random sensors, schedules, penalties, limits and controls, fixed sensors) survive JSON -> postcard -> JSON unchanged and load on
//! the device side; random and mutated bytes never make `decode` or `load` panic.

use dao_core::controls::Controls;
use dao_core::scenario::{
    self as wire, BumpSpec, CellSpec, DynamicsSpec, FORMAT_VERSION, FieldSpec, FixedSensorSpec, GridSpec, GrowthSpec,
    HorizonSpec, MethodSpec, OptimizerSpec, PenaltiesSpec, RunningSpec, ScheduleSpec, SensorSpec, TerminalSpec,
    VehicleSpec,
};
use dao_engine::format::float_vec::FloatVec;
use dao_engine::format::scenario::{self, HostScenario};
use proptest::prelude::*;

/// Any finite `f64`: mostly moderate values, sometimes extreme ones (subnormal, huge).
fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![4 => -1e3..1e3f64, 1 => any::<f64>().prop_filter("finite", |x| x.is_finite())]
}

/// A coordinate-like value (a position, a state, a grid's origin): any finite `f64` within the
/// core's coordinate limit (`dao_core::error::length_limit`, 2^491 in f64).
fn coordinate() -> impl Strategy<Value = f64> {
    let max = dao_core::error::length_limit::<f64>();
    prop_oneof![4 => -1e3..1e3f64, 1 => any::<f64>().prop_filter("a coordinate", move |x| x.abs() <= max)]
}

/// A time step within the core's `TIME_STEPS` (1e-6..=1e6), edges included.
fn time_step() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 1e-3..1e3f64, 1 => 1e-6..=1e6f64, 1 => Just(1e-6), 1 => Just(1e6)]
}

/// A sensor's noise parameter whose pairs stay above the core's noise floor (1.6e-148 in f64):
/// extreme but not so small that the information at the sensor overflows.
fn noise() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 1e-3..1e3f64, 1 => 1e-60..1e60f64]
}

/// A grid spacing whose far corner (at most 6 cells here) stays a coordinate.
fn spacing() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 1e-3..1e3f64, 1 => 1e-300..1e140f64]
}

fn positive() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 1e-3..1e3f64, 1 => any::<f64>().prop_filter("positive", |x| x.is_finite() && *x > 0.0)]
}

fn non_negative() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 6 => positive()]
}

/// A per-cell value for `cells` cells; `signed` allows negative values.
fn cell_spec(cells: usize, signed: bool) -> BoxedStrategy<CellSpec<FloatVec>> {
    let value = if signed { finite().boxed() } else { non_negative().boxed() };
    let bump = (value.clone(), coordinate(), coordinate(), positive())
        .prop_map(|(amplitude, cx, cy, width)| BumpSpec { amplitude, center: [cx, cy], width });
    prop_oneof![
        value.clone().prop_map(CellSpec::Uniform),
        (value.clone(), proptest::collection::vec(bump, 0..=3))
            .prop_map(|(base, bumps)| CellSpec::Bumps { base, bumps: heapless::Vec::from_slice(&bumps).unwrap() }),
        proptest::collection::vec(value, cells).prop_map(|v| CellSpec::Explicit(FloatVec(v))),
    ]
    .boxed()
}

/// `(dynamics, state_dim, control_dim)`.
fn dynamics() -> impl Strategy<Value = (DynamicsSpec, usize, usize)> {
    let linear = (1usize..=4, 1usize..=2).prop_flat_map(|(nq, nu)| {
        (proptest::collection::vec(finite(), nq * nq), proptest::collection::vec(finite(), nq * nu), 0..nq, 0..nq)
            .prop_map(move |(f, g, px, py)| {
                let d = DynamicsSpec::Linear {
                    state_dim: nq as u8,
                    control_dim: nu as u8,
                    f: heapless::Vec::from_slice(&f).unwrap(),
                    g: heapless::Vec::from_slice(&g).unwrap(),
                    position: [px as u8, py as u8],
                };
                (d, nq, nu)
            })
    });
    prop_oneof![
        time_step().prop_map(|dt| (DynamicsSpec::PointMass { dt }, 4, 2)),
        time_step().prop_map(|dt| (DynamicsSpec::Unicycle { dt }, 4, 2)),
        linear
    ]
}

fn sensor() -> impl Strategy<Value = SensorSpec> {
    prop_oneof![
        (noise(), noise()).prop_map(|(beta, eps)| SensorSpec::Camera { beta, eps }),
        (noise(), noise()).prop_map(|(r0, sigma)| SensorSpec::Probe { r0, sigma }),
    ]
}

fn schedule() -> impl Strategy<Value = ScheduleSpec> {
    prop_oneof![
        (1u16..5, any::<u16>()).prop_map(|(period, offset)| ScheduleSpec::Every { period, offset }),
        proptest::collection::vec(any::<u16>(), 0..5)
            .prop_map(|s| ScheduleSpec::Steps(heapless::Vec::from_slice(&s).unwrap())),
    ]
}

fn penalties(nq: usize) -> impl Strategy<Value = PenaltiesSpec> {
    let quadratic = (proptest::collection::vec(non_negative(), nq), proptest::collection::vec(coordinate(), nq))
        .prop_map(|(w, r)| RunningSpec::Quadratic {
            weights: heapless::Vec::from_slice(&w).unwrap(),
            reference: heapless::Vec::from_slice(&r).unwrap(),
        });
    let keep_in = (coordinate(), coordinate(), 0.0..100.0f64, 0.0..100.0f64, non_negative())
        .prop_map(|(x, y, w, h, weight)| RunningSpec::KeepIn { min: [x, y], max: [x + w, y + h], weight });
    let running = proptest::collection::vec(prop_oneof![quadratic, keep_in], 0..=2);
    let terminal = proptest::collection::vec(
        (coordinate(), coordinate(), non_negative())
            .prop_map(|(x, y, weight)| TerminalSpec::ReturnTo { point: [x, y], weight }),
        0..=1,
    );
    (running, terminal).prop_map(|(r, t)| PenaltiesSpec {
        running: heapless::Vec::from_slice(&r).unwrap(),
        terminal: heapless::Vec::from_slice(&t).unwrap(),
    })
}

fn fixed_sensor() -> impl Strategy<Value = FixedSensorSpec> {
    (coordinate(), coordinate(), sensor(), schedule()).prop_map(|(x, y, sensor, schedule)| FixedSensorSpec {
        position: [x, y],
        sensor,
        schedule,
    })
}

fn vehicle(steps: usize) -> impl Strategy<Value = VehicleSpec<FloatVec>> {
    (dynamics(), sensor(), schedule()).prop_flat_map(move |((dynamics, nq, nu), sensor, schedule)| {
        let weight = (proptest::collection::vec(0.1..10.0f64, nu), -0.9..0.9f64).prop_map(move |(d, r)| {
            if nu == 1 {
                vec![d[0]]
            } else {
                let off = r * (d[0] * d[1]).sqrt();
                vec![d[0], off, off, d[1]]
            }
        });
        let limits = proptest::option::of(proptest::collection::vec(0.5..5.0f64, nu));
        let controls = prop_oneof![Just(Vec::new()), proptest::collection::vec(-0.5..0.5f64, steps * nu)];
        (proptest::collection::vec(coordinate(), nq), weight, limits, controls, penalties(nq)).prop_map(
            move |(initial, weight, limits, controls, penalties)| VehicleSpec {
                dynamics: dynamics.clone(),
                sensor,
                schedule: schedule.clone(),
                penalties,
                initial: heapless::Vec::from_slice(&initial).unwrap(),
                control_weight: heapless::Vec::from_slice(&weight).unwrap(),
                control_limits: limits.map(|l| heapless::Vec::from_slice(&l).unwrap()),
                controls: FloatVec(controls),
            },
        )
    })
}

fn optimizer() -> impl Strategy<Value = OptimizerSpec> {
    let method =
        prop_oneof![Just(MethodSpec::Lbfgs), Just(MethodSpec::ConjugateGradient), Just(MethodSpec::SteepestDescent)];
    (method, 1u32..1000, 1u32..2000, non_negative(), non_negative(), non_negative()).prop_map(
        |(method, it, ev, a, r, d)| OptimizerSpec {
            method,
            max_iterations: it,
            max_evaluations: ev,
            gradient_tolerance: a,
            relative_gradient_tolerance: r,
            relative_decrease: d,
        },
    )
}

fn valid_scenario() -> impl Strategy<Value = HostScenario> {
    (1u32..=6, 1u32..=6, 1u32..=5, 0u32..=3).prop_flat_map(|(nx, ny, steps, extra)| {
        let cells = (nx * ny) as usize;
        let growth = proptest::option::of(
            (finite(), positive(), cell_spec(cells, true)).prop_map(|(gamma, kappa, estimate)| GrowthSpec {
                gamma,
                kappa,
                estimate,
            }),
        );
        let field =
            (cell_spec(cells, true), cell_spec(cells, false), cell_spec(cells, false), cell_spec(cells, false), growth)
                .prop_map(|(a, w, p0, t, growth)| FieldSpec { a, w, p0, t, growth });
        (
            (coordinate(), coordinate(), spacing(), spacing()),
            field,
            proptest::collection::vec(vehicle(steps as usize), 1..=3),
            proptest::collection::vec(fixed_sensor(), 0..=2),
            optimizer(),
        )
            .prop_map(move |((ox, oy, hx, hy), field, vehicles, fixed, optimizer)| HostScenario {
                version: FORMAT_VERSION,
                grid: GridSpec { nx, ny, origin: [ox, oy], spacing: [hx, hy] },
                field,
                horizon: HorizonSpec { steps, forecast: steps + extra },
                vehicles: vehicles.to_vec(),
                fixed_sensors: heapless::Vec::from_slice(&fixed).unwrap(),
                optimizer,
            })
    })
}

/// Decoding and loading must return, never panic. And the streaming [`wire::load`] must agree
/// with decoding the whole scenario and building it: one succeeds exactly when the other does,
/// with the same problem, limits, settings and controls (when the bytes are both invalid and
/// malformed, the two may name different first faults).
fn decode_and_load(bytes: &[u8]) {
    let decoded = wire::decode::<{ wire::WIRE_VEHICLES }>(bytes);
    agree::<f32>(bytes, decoded.as_ref().ok());
    agree::<f64>(bytes, decoded.as_ref().ok());
}

fn agree<T: dao_core::Real>(bytes: &[u8], decoded: Option<&wire::Scenario<wire::Floats<'_>>>) {
    let mut streamed = Box::new(Controls::<T, 4, 512>::empty());
    let mut built = Box::new(Controls::<T, 4, 512>::empty());
    let a = wire::load::<T, dao_core::storage::Fixed<4, 512>>(bytes, &mut streamed);
    let b = decoded.map(|s| s.build::<T, dao_core::storage::Fixed<4, 512>>(&mut built));
    match (a, b) {
        (Ok(a), Some(Ok(b))) => {
            assert_eq!(a.problem, b.problem);
            assert_eq!(a.limits, b.limits);
            assert_eq!(a.optimizer, b.optimizer);
            assert_eq!(*streamed, *built);
        }
        (Ok(_), _) => panic!("the streaming load accepted what decode + build rejects"),
        (Err(_), Some(Ok(_))) => panic!("the streaming load rejected what decode + build accepts"),
        (Err(_), _) => {}
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn valid_scenarios_round_trip_exactly(s in valid_scenario()) {
        let text = scenario::to_json(&s).unwrap();
        let parsed = scenario::from_json(&text).unwrap();
        prop_assert_eq!(&parsed, &s);
        let bytes = scenario::to_postcard(&parsed).unwrap();
        // The device reads them (in f64, where every finite input is valid).
        let mut controls = Box::new(Controls::<f64, 4, 8>::empty());
        let loaded = wire::load::<f64, dao_core::storage::Fixed<4, 8>>(&bytes, &mut controls);
        prop_assert!(loaded.is_ok(), "{:?}", loaded.err());
        decode_and_load(&bytes);
        let back: HostScenario = postcard::from_bytes(&bytes).unwrap();
        prop_assert_eq!(&back, &s);
        prop_assert_eq!(scenario::to_json(&back).unwrap(), text);
        prop_assert_eq!(scenario::to_postcard(&back).unwrap(), bytes);
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        decode_and_load(&bytes);
        // With the right version in front, decoding gets further.
        let mut versioned = vec![FORMAT_VERSION as u8];
        versioned.extend_from_slice(&bytes);
        decode_and_load(&versioned);
    }

    #[test]
    fn mutated_scenarios_never_panic(
        s in valid_scenario(),
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
        cut in any::<prop::sample::Index>(),
    ) {
        let mut bytes = scenario::to_postcard(&s).unwrap();
        for (at, value) in edits {
            let i = at.index(bytes.len());
            bytes[i] = value;
        }
        decode_and_load(&bytes);
        let keep = cut.index(bytes.len());
        decode_and_load(&bytes[..keep]);
    }
}
