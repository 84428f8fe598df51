//! The scenario's JSON and postcard forms: JSON -> postcard -> JSON is exact, the postcard bytes
//! a host writes are what a device decodes, and the JSON reader's strictness (version first,
//! unknown members, positions in errors).

use dao_core::scenario::{self as wire, CellSpec, FORMAT_VERSION};
use dao_engine::format::float_vec::FloatVec;
use dao_engine::format::scenario::{self, HostScenario};
use dao_engine::preset::{self, PaperOptions};

fn small(grid: u32, steps: u32) -> HostScenario {
    preset::paper(&PaperOptions { grid, steps, ..Default::default() }).unwrap()
}

#[test]
fn json_to_postcard_to_json_is_exact() {
    {
        let mut s = small(6, 7);
        // Awkward numbers: shortest round-trip forms, subnormals, huge and negative zero.
        let values: Vec<f64> = (0..36)
            .map(|j| match j % 6 {
                0 => 0.1 * j as f64,
                1 => 1.0 / 3.0,
                2 => 5e-324,
                3 => 1.7976931348623157e308,
                4 => -0.0,
                _ => std::f64::consts::PI * 1e-17,
            })
            .collect();
        s.field.a = CellSpec::Explicit(FloatVec(values));
        let text = scenario::to_json(&s).unwrap();
        let parsed = scenario::from_json(&text).unwrap();
        assert_eq!(parsed, s);
        let bytes = scenario::to_postcard(&parsed).unwrap();
        let back = scenario::from_postcard(&bytes).unwrap();
        assert_eq!(back, s);
        let text2 = scenario::to_json(&back).unwrap();
        assert_eq!(text2, text, "JSON -> postcard -> JSON changed the text");
        // Bits, not just ==: -0.0 stays -0.0.
        if let (CellSpec::Explicit(a), CellSpec::Explicit(b)) = (&s.field.a, &back.field.a) {
            assert!(a.0.iter().zip(&b.0).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
        assert_eq!(scenario::to_postcard(&back).unwrap(), bytes);
    }
}

#[test]
fn host_bytes_are_what_the_device_decodes() {
    let s = small(5, 4);
    let bytes = scenario::to_postcard(&s).unwrap();
    assert_eq!(bytes[0], FORMAT_VERSION as u8, "the version leads the bytes");
    let device = wire::decode::<{ wire::WIRE_VEHICLES }>(&bytes).unwrap();
    assert_eq!(device.grid, s.grid);
    assert_eq!(device.horizon, s.horizon);
    assert_eq!(device.vehicles.len(), 2);
    for (d, h) in device.vehicles.iter().zip(&s.vehicles) {
        assert_eq!(d.controls.len(), h.controls.len());
        for (i, v) in h.controls.0.iter().enumerate() {
            assert_eq!(d.controls.get(i).to_bits(), v.to_bits());
        }
    }
    // A device-side scenario encodes to the same bytes.
    assert_eq!(postcard::to_stdvec(&device).unwrap(), bytes);
    let mut controls = Box::new(dao_core::controls::Controls::<f32, 4, 64>::empty());
    let loaded = wire::load::<f32, dao_core::storage::Fixed<4, 64>>(&bytes, &mut controls).unwrap();
    assert_eq!(loaded.problem.steps(), 4);
    assert_eq!(controls.get(1, 0).unwrap()[1], 0.35);
}

#[test]
fn the_json_reader_is_strict_and_precise() {
    let text = scenario::to_json(&small(5, 4)).unwrap();
    let v2 = text.replacen("\"version\": 1", "\"version\": 2", 1);
    assert_eq!(
        scenario::from_json(&v2).unwrap_err().to_string(),
        "version: scenario format version 2 is not supported (this build reads version 1)"
    );
    let typo = text.replacen("\"beta\"", "\"betta\"", 1);
    let e = scenario::from_json(&typo).unwrap_err().to_string();
    assert!(e.contains("vehicles[0].sensor") && e.contains("missing field `beta`"), "{e}");
    let extra = text.replacen("\"nx\": 5", "\"nx\": 5, \"nz\": 3", 1);
    assert_eq!(
        scenario::from_json(&extra).unwrap_err().to_string(),
        "grid.nz: unknown member (not part of scenario format version 1)"
    );
    let nan = text.replacen("\"dt\": 1.0", "\"dt\": NaN", 1);
    let e = scenario::from_json(&nan).unwrap_err().to_string();
    assert!(e.contains("line ") && e.contains("column ") && e.contains("NaN"), "{e}");
    let huge = text.replacen("\"dt\": 1.0", "\"dt\": 1e999", 1);
    let e = scenario::from_json(&huge).unwrap_err().to_string();
    assert!(e.starts_with("vehicles[0].dynamics.point_mass.dt: number out of range at line"), "{e}");
    let e = scenario::from_json("{\"version\": 1} trailing").unwrap_err().to_string();
    assert!(e.contains("line 1"), "{e}");
    let negative = text.replacen("\"nx\": 5", "\"nx\": -5", 1);
    let e = scenario::from_json(&negative).unwrap_err().to_string();
    assert!(e.starts_with("grid.nx: invalid value: integer `-5`, expected u32 at line"), "{e}");
}

#[test]
fn validation_errors_name_the_member() {
    {
        let mut s = small(5, 4);
        s.vehicles[1].sensor = wire::SensorSpec::Camera { beta: -0.1, eps: 0.001 };
        let bytes = scenario::to_postcard(&s).unwrap();
        assert_eq!(
            scenario::validate(&bytes).unwrap_err().to_string(),
            "vehicles[1].sensor.beta: must be > 0, got -0.1"
        );
        let mut s = small(5, 4);
        s.field.p0 = CellSpec::Uniform(-1.0);
        let bytes = scenario::to_postcard(&s).unwrap();
        assert_eq!(scenario::validate(&bytes).unwrap_err().to_string(), "field.p0: must be >= 0, got -1");
        let mut s = small(5, 4);
        s.grid.nx = 40_000;
        s.grid.ny = 40_000;
        let bytes = scenario::to_postcard(&s).unwrap();
        assert_eq!(
            scenario::validate(&bytes).unwrap_err().to_string(),
            "grid cells: 1600000000 exceeds the compiled capacity of 1073741824"
        );
        let mut s = small(5, 4);
        s.vehicles[0].controls.0.pop();
        let bytes = scenario::to_postcard(&s).unwrap();
        assert_eq!(
            scenario::validate(&bytes).unwrap_err().to_string(),
            "vehicles[0].controls: expected length 8, got 7"
        );
    }
}

#[test]
fn the_example_in_docs_scenario_md_is_what_the_tool_writes() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/scenario.md");
    let doc = std::fs::read_to_string(path).unwrap();
    let start = doc.find("```json\n").unwrap() + "```json\n".len();
    let end = start + doc[start..].find("```").unwrap();
    let example = &doc[start..end];
    let written = scenario::to_json(&small(5, 4)).unwrap();
    assert_eq!(
        example, written,
        "docs/scenario.md's example is stale: regenerate it with `dao-host preset paper --grid 5 --steps 4`"
    );
    assert!(scenario::from_json(example).is_ok());
}
