//! The fleet preset: it validates, its gradient passes `gradcheck`, `plan` lowers `J`, and
//! `plan --picture` draws it.

use std::fs;

use crate::common::ok;

#[test]
fn the_fleet_preset_validates_checks_and_plans() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(&["preset", "fleet", "--grid", "11", "--steps", "12", "-o", "f.json"], d);
    ok(&["preset", "fleet", "--grid", "11", "--steps", "12", "-o", "f.dao"], d);
    // The JSON encodes to the same validated bytes as the direct postcard output.
    ok(&["encode", "f.json", "-o", "again.dao"], d);
    assert_eq!(fs::read(d.join("again.dao")).unwrap(), fs::read(d.join("f.dao")).unwrap());
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.join("f.json")).unwrap()).unwrap();
    assert_eq!(v["vehicles"].as_array().unwrap().len(), 3);
    assert_eq!(v["fixed_sensors"].as_array().unwrap().len(), 4);
    assert!(v["vehicles"][2]["dynamics"]["unicycle"].is_object());
    // The default is the full-size scenario.
    let full: serde_json::Value = serde_json::from_str(&ok(&["preset", "fleet"], d)).unwrap();
    assert_eq!((full["grid"]["nx"].as_u64(), full["horizon"]["steps"].as_u64()), (Some(61), Some(150)));

    ok(&["gradcheck", "f.json", "--precision", "f64", "--samples", "24"], d);

    ok(&["plan", "f.dao", "--precision", "f64", "--max-iters", "30", "-o", "plan.json", "--picture", "pic.png"], d);
    let plan: serde_json::Value = serde_json::from_str(&fs::read_to_string(d.join("plan.json")).unwrap()).unwrap();
    let history: Vec<f64> = serde_json::from_value(plan["history"].clone()).unwrap();
    let cost = plan["cost"].as_f64().unwrap();
    assert!(cost < history[0], "plan did not lower J: {} -> {cost}", history[0]);
    assert_eq!(plan["waypoints"].as_array().unwrap().len(), 3);
    for f in ["pic.png", "pic.svg"] {
        assert!(fs::metadata(d.join(f)).unwrap().len() > 1000, "{f}");
    }
}
