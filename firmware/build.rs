//! Puts the board's memory map (the real STM32F405 map, or the 64 KiB profile's) where
//! cortex-m-rt's `link.x` finds it, links with `link.x`, and
//! tells the code whether the core has a DWT cycle counter (not on ARMv6-M).

use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    // Named stm32f405*.x in the crate, not memory.x: a memory.x in the directory the linker runs
    // from would be found before this one. The 64 KiB profile has a map of its own.
    let map = if env::var_os("CARGO_FEATURE_PROFILE_64K").is_some() { "stm32f405-64k.x" } else { "stm32f405.x" };
    fs::copy(map, out.join("memory.x")).expect("copy the memory map to OUT_DIR/memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=stm32f405.x");
    println!("cargo:rerun-if-changed=stm32f405-64k.x");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rustc-check-cfg=cfg(has_dwt)");
    let target = env::var("TARGET").unwrap_or_default();
    if target.starts_with("thumbv7") || target.starts_with("thumbv8m.main") {
        println!("cargo:rustc-cfg=has_dwt");
    }
    if target.starts_with("thumb") {
        println!("cargo:rustc-link-arg-bins=-Tlink.x");
    }
}
