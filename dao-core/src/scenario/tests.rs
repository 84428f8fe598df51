//! Round trips, version and decoding errors, and validation of the wire format.

use heapless::Vec;

use super::*;
use crate::controls::Controls;
use crate::dynamics::Control;
use crate::error::{Error, Location};

fn floats_bytes<const N: usize, const M: usize>(values: [f64; N]) -> [u8; M] {
    let mut out = [0u8; M];
    for (chunk, v) in out.chunks_exact_mut(8).zip(values) {
        chunk.copy_from_slice(&v.to_le_bytes());
    }
    out
}

fn sample<'a>(p0: &'a [u8], controls: &'a [u8]) -> Scenario<Floats<'a>> {
    let mut bumps = Vec::new();
    bumps.push(BumpSpec { amplitude: 2.0, center: [1.0, 1.0], width: 0.7 }).unwrap();
    let mut vehicles = Vec::new();
    vehicles
        .push(VehicleSpec {
            dynamics: DynamicsSpec::PointMass { dt: 1.0 },
            sensor: SensorSpec::Camera { beta: 0.1, eps: 0.001 },
            initial: Vec::from_slice(&[0.5, 0.0, 0.5, 0.0]).unwrap(),
            control_weight: Vec::from_slice(&[1.0, 0.0, 0.0, 1.0]).unwrap(),
            control_limits: Some(Vec::from_slice(&[1.0, 1.0]).unwrap()),
            controls: Floats::new(controls).unwrap(),
            schedule: ScheduleSpec::default(),
            penalties: PenaltiesSpec::default(),
        })
        .unwrap();
    Scenario {
        version: FORMAT_VERSION,
        grid: GridSpec { nx: 3, ny: 2, origin: [0.0, 0.0], spacing: [1.0, 1.0] },
        field: FieldSpec {
            a: CellSpec::Uniform(1.005),
            w: CellSpec::Bumps { base: 0.01, bumps },
            p0: CellSpec::Explicit(Floats::new(p0).unwrap()),
            t: CellSpec::Uniform(1.0),
            growth: None,
        },
        horizon: HorizonSpec { steps: 2, forecast: 3 },
        vehicles,
        fixed_sensors: Vec::new(),
        optimizer: OptimizerSpec::default(),
    }
}

#[test]
fn postcard_round_trip_borrows_the_arrays() {
    let p0: [u8; 48] = floats_bytes([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let u: [u8; 32] = floats_bytes([0.1, 0.2, -0.3, 0.4]);
    let s = sample(&p0, &u);
    let mut buf = [0u8; 512];
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    let back = decode(bytes).unwrap();
    assert_eq!(back, s);
    let mut controls = Controls::<f64, 2, 8>::empty();
    let loaded = load::<f64, crate::storage::Fixed<2, 8>>(bytes, &mut controls).unwrap();
    assert_eq!(controls.get(0, 1), Ok(Control::new(-0.3, 0.4)));
    assert_eq!(loaded.limits[0], Some([1.0, 1.0]));
    assert_eq!(loaded.problem.field().p0.at(4, [0.0, 0.0]), Ok(5.0));
}

#[test]
fn errors_name_the_field() {
    let p0: [u8; 48] = floats_bytes([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let u: [u8; 32] = floats_bytes([0.1, 0.2, -0.3, 0.4]);
    let mut buf = [0u8; 512];
    let mut controls = Controls::<f32, 2, 8>::empty();

    let mut s = sample(&p0, &u);
    s.vehicles[0].sensor = SensorSpec::Camera { beta: -0.1, eps: 0.001 };
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    let e = load::<f32, crate::storage::Fixed<2, 8>>(bytes, &mut controls).unwrap_err();
    assert_eq!(e, Error::NotPositive { at: Location::vehicle(0, "sensor.beta"), value: -0.1 });

    // No vehicle: refused by the streamed loader and by the builder alike.
    let mut s = sample(&p0, &u);
    s.vehicles.clear();
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    let e = load::<f32, crate::storage::Fixed<2, 8>>(bytes, &mut controls).unwrap_err();
    assert!(matches!(e, Error::Invalid { at, .. } if at == Location::field("vehicles")), "{e}");
    let e = s.build::<f32, crate::storage::Fixed<2, 8>>(&mut controls).unwrap_err();
    assert!(matches!(e, Error::Invalid { at, .. } if at == Location::field("vehicles")), "{e}");

    let mut s = sample(&p0, &u);
    s.version = FORMAT_VERSION + 1;
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    assert_eq!(
        decode::<WIRE_VEHICLES>(bytes),
        Err(Error::Version { got: FORMAT_VERSION + 1, supported: FORMAT_VERSION })
    );

    let s = sample(&p0, &u);
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    let n = bytes.len();
    assert!(matches!(decode::<WIRE_VEHICLES>(&buf[..n - 3]), Err(Error::Decode { .. })));

    // JSON text (its `{` would read as version 123) is named as such, by both decoders.
    for json in [&b"{\"version\": 1}"[..], b"\n  {}"] {
        let e = decode::<WIRE_VEHICLES>(json).unwrap_err();
        assert!(matches!(e, Error::Decode { reason } if reason.contains("JSON")), "{e}");
        let e = load::<f32, crate::storage::Fixed<2, 8>>(json, &mut controls).unwrap_err();
        assert!(matches!(e, Error::Decode { reason } if reason.contains("JSON")), "{e}");
    }

    let mut s = sample(&p0, &u);
    s.horizon = HorizonSpec { steps: 3, forecast: 2 };
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    assert!(matches!(load::<f32, crate::storage::Fixed<2, 8>>(bytes, &mut controls), Err(Error::Invalid { .. })));

    let mut s = sample(&p0, &u);
    s.field.p0 = CellSpec::Explicit(Floats::new(&p0[..40]).unwrap());
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    let e = load::<f32, crate::storage::Fixed<2, 8>>(bytes, &mut controls).unwrap_err();
    assert_eq!(e, Error::SizeMismatch { at: Location::field("field.p0"), expected: 6, got: 5 });

    let s = sample(&p0, &u);
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    let loaded = load::<f32, crate::storage::Fixed<2, 8>>(bytes, &mut controls).unwrap();
    assert_eq!(loaded.problem.grid().within(4), Err(Error::Capacity { what: "grid cells", got: 6, max: 4 }));

    let bad: [u8; 48] = floats_bytes([1.0, 2.0, f64::NAN, 4.0, 5.0, 6.0]);
    let s = sample(&bad, &u);
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    let e = load::<f32, crate::storage::Fixed<2, 8>>(bytes, &mut controls).unwrap_err();
    assert!(matches!(e, Error::NonFinite { at, .. } if at == Location::field("field.p0").at(2)));

    let big: [u8; 32] = floats_bytes([0.1, 2.0, -0.3, 0.4]);
    let s = sample(&p0, &big);
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    assert!(matches!(load::<f32, crate::storage::Fixed<2, 8>>(bytes, &mut controls), Err(Error::Invalid { .. })));
}

#[test]
fn load_into_fills_lent_storage_and_empties_it_on_error() {
    let p0: [u8; 48] = floats_bytes([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let u: [u8; 32] = floats_bytes([0.1, 0.2, -0.3, 0.4]);
    let mut buf = [0u8; 512];
    let mut controls = Controls::<f64, 2, 8>::empty();
    let s = sample(&p0, &u);
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    let whole = s.build::<f64, crate::storage::Fixed<2, 8>>(&mut controls).unwrap();
    let mut out = Loaded::<f64, 2>::empty();
    let mut streamed = Controls::<f64, 2, 8>::empty();
    load_into(bytes, &mut streamed, &mut out).unwrap();
    assert_eq!(out.problem, whole.problem);
    assert_eq!(out.limits, whole.limits);
    assert_eq!(out.optimizer, whole.optimizer);
    assert_eq!(streamed, controls);

    // A bad vehicle: an error naming it, and the storage is empty again (not half filled).
    let mut bad = sample(&p0, &u);
    bad.vehicles[0].sensor = SensorSpec::Camera { beta: -0.1, eps: 0.001 };
    let mut buf2 = [0u8; 512];
    let bytes = postcard::to_slice(&bad, &mut buf2).unwrap();
    let e = load_into(bytes, &mut streamed, &mut out).unwrap_err();
    assert_eq!(e, Error::NotPositive { at: Location::vehicle(0, "sensor.beta"), value: -0.1 });
    assert_eq!(out.problem, crate::problem::Problem::empty());
    assert!(out.limits.is_empty());
}

#[test]
fn limits_are_checked_in_the_precision_they_are_used_in() {
    let p0: [u8; 48] = floats_bytes([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let u: [u8; 0] = [];
    let mut buf = [0u8; 512];
    let mut s = sample(&p0, &u);
    // 1e-50 is a fine f64 limit but rounds to 0 in f32, which would freeze the vehicle.
    s.vehicles[0].control_limits = Some(Vec::from_slice(&[1e-50, 1.0]).unwrap());
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    let mut c64 = Controls::<f64, 2, 8>::empty();
    assert!(load::<f64, crate::storage::Fixed<2, 8>>(bytes, &mut c64).is_ok());
    let mut c32 = Controls::<f32, 2, 8>::empty();
    let e = load::<f32, crate::storage::Fixed<2, 8>>(bytes, &mut c32).unwrap_err();
    assert!(
        matches!(e, Error::Precision { at, precision: "f32", .. } if at == Location::vehicle(0, "control_limits").at(0)),
        "{e}"
    );
}

#[test]
fn blank_copies_of_a_vehicle_start_apart_the_same_way_when_streamed() {
    let p0: [u8; 48] = floats_bytes([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let u: [u8; 0] = [];
    let mut s = sample(&p0, &u);
    let first = s.vehicles[0].clone();
    s.vehicles.push(first.clone()).unwrap();
    let mut other = first;
    other.sensor = SensorSpec::Camera { beta: 1.0, eps: 0.001 };
    s.vehicles.push(other).unwrap();
    let mut controls = Controls::<f64, 3, 8>::empty();
    s.build::<f64, crate::storage::Fixed<3, 8>>(&mut controls).unwrap();
    let a = crate::start::NUDGE;
    assert_eq!(controls.vehicle(0), &[[0.0, 0.0]; 2], "the first of its kind starts from zero");
    assert_eq!(controls.vehicle(1), &[[a, a], [-a, -a]], "its copy is nudged away");
    assert_eq!(controls.vehicle(2), &[[0.0, 0.0]; 2], "another sensor: not a copy");
    let mut buf = [0u8; 1024];
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    let mut streamed = Controls::<f64, 3, 8>::empty();
    load::<f64, crate::storage::Fixed<3, 8>>(bytes, &mut streamed).unwrap();
    assert_eq!(streamed, controls);
}

#[test]
fn optimizer_sections_round_trip_settings_they_can_carry() {
    use crate::optimize::{Method, Settings};
    for method in [Method::Lbfgs, Method::ConjugateGradient, Method::SteepestDescent] {
        let mut s = Settings::<f64>::with_method(method);
        s.stopping.max_iterations = 77;
        s.stopping.gradient_abs = 0.0;
        assert_eq!(OptimizerSpec::of_settings(&s).settings::<f64>(), s, "{method:?}");
    }
    // The core's defaults, which a scenario's defaults are not.
    let d = Settings::<f64>::default();
    assert_eq!(OptimizerSpec::of_settings(&d).settings::<f64>(), d);
    assert_ne!(OptimizerSpec::DEFAULT.settings::<f64>(), d);
    let mut huge = d;
    huge.stopping.max_iterations = usize::MAX;
    assert_eq!(OptimizerSpec::of_settings(&huge).max_iterations, u32::MAX);
}
