//! A freestanding x86_64 Linux binary that links dao-core without `std`, libc or an allocator.
//!
//! It evaluates `J` and the gradient of a reduced paper problem ([`check::line`]) in `f64` and
//! `f32`, prints the result as one line of hex bit patterns, reads the line the host computed
//! for the same problem on standard input, and exits through `exit_group` with status 0 when
//! the two lines are identical and 1 when they differ.
//!
//! The freestanding build is gated by `--cfg dao_freestanding`, which `.ci/run` passes with
//! `cargo rustc --profile freestanding` together with the link arguments
//! `-nostartfiles -nostdlib -static -no-pie`; without it this is an ordinary program that prints
//! the host's line, so `cargo test --workspace` and `clippy --all-targets` keep working and the
//! host side of the comparison is this same crate's [`check::line`].

#![cfg_attr(dao_freestanding, no_std, no_main)]

mod check;

#[cfg(dao_freestanding)]
mod freestanding;

#[cfg(not(dao_freestanding))]
fn main() {
    let mut out = [0u8; check::LINE_CAP];
    match check::line(&mut out) {
        Ok(n) => println!("{}", String::from_utf8_lossy(&out[..n])),
        Err(e) => {
            eprintln!("dao-freestanding: {e}");
            std::process::exit(2);
        }
    }
}
