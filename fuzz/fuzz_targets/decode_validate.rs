//! Fuzz target: arbitrary bytes through the device's scenario decoder and validator.
//!
//! `dao_core::scenario::load` must return `Ok` or `Err` for every input, never panic, loop or
//! overrun its fixed capacities. The capacities are a small device's: 4 vehicles, 4096 cells,
//! 512 steps, in `f32`.

#![no_main]

use dao_core::controls::Controls;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut controls = Box::new(Controls::<f32, 4, 512>::empty());
    let _ = dao_core::scenario::load::<f32, 4, 512>(data, &mut controls);
});
