//! Start-up, system calls and the few symbols a program without libc must provide itself.

use core::arch::{asm, naked_asm};

use crate::check;

/// Entry point: align the stack as the C ABI expects and call [`entry`].
#[unsafe(naked)]
#[unsafe(no_mangle)]
pub unsafe extern "C" fn _start() -> ! {
    naked_asm!("xor ebp, ebp", "and rsp, -16", "call {entry}", "ud2", entry = sym entry)
}

extern "C" fn entry() -> ! {
    let mut mine = [0u8; check::LINE_CAP];
    let Ok(n) = check::line(&mut mine) else { exit(3) };
    write(&mine[..n]);
    write(b"\n");
    let mut theirs = [0u8; check::LINE_CAP + 2];
    let mut got = 0;
    while got < theirs.len() {
        let r = read(&mut theirs[got..]);
        if r <= 0 {
            break;
        }
        got += r as usize;
    }
    let theirs = theirs[..got].trim_ascii();
    exit(if theirs == mine[..n].trim_ascii() { 0 } else { 1 })
}

fn write(bytes: &[u8]) {
    // SAFETY: write(2) on fd 1 with a valid buffer and length.
    unsafe {
        asm!("syscall", inlateout("rax") 1isize => _, in("rdi") 1, in("rsi") bytes.as_ptr(), in("rdx") bytes.len(),
             lateout("rcx") _, lateout("r11") _, options(nostack));
    }
}

fn read(buf: &mut [u8]) -> isize {
    let ret: isize;
    // SAFETY: read(2) on fd 0 into a valid, writable buffer.
    unsafe {
        asm!("syscall", inlateout("rax") 0isize => ret, in("rdi") 0, in("rsi") buf.as_mut_ptr(), in("rdx") buf.len(),
             lateout("rcx") _, lateout("r11") _, options(nostack));
    }
    ret
}

fn exit(status: i32) -> ! {
    // SAFETY: exit_group(2) never returns.
    unsafe { asm!("syscall", in("rax") 231, in("rdi") status, options(noreturn, nostack)) }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    exit(4)
}

// The compiler lowers copies and fills to these; on Linux they normally come from libc.

/// `memcpy` for a program without libc.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn memcpy(dst: *mut u8, src: *const u8, n: usize) -> *mut u8 {
    // SAFETY: the caller guarantees `n` valid, non-overlapping bytes.
    unsafe { memmove(dst, src, n) }
}

/// `memmove` for a program without libc (byte loop; volatile so it is not turned back into a call).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn memmove(dst: *mut u8, src: *const u8, n: usize) -> *mut u8 {
    // SAFETY: the caller guarantees `n` valid bytes at both pointers.
    unsafe {
        if (dst as usize) < (src as usize) {
            for i in 0..n {
                dst.add(i).write_volatile(src.add(i).read_volatile());
            }
        } else {
            for i in (0..n).rev() {
                dst.add(i).write_volatile(src.add(i).read_volatile());
            }
        }
    }
    dst
}

/// `memset` for a program without libc.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn memset(dst: *mut u8, c: i32, n: usize) -> *mut u8 {
    // SAFETY: the caller guarantees `n` writable bytes.
    unsafe {
        for i in 0..n {
            dst.add(i).write_volatile(c as u8);
        }
    }
    dst
}

/// `memcmp` for a program without libc.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn memcmp(a: *const u8, b: *const u8, n: usize) -> i32 {
    // SAFETY: the caller guarantees `n` readable bytes at both pointers.
    unsafe {
        for i in 0..n {
            let (x, y) = (a.add(i).read_volatile(), b.add(i).read_volatile());
            if x != y {
                return i32::from(x) - i32::from(y);
            }
        }
    }
    0
}

/// `bcmp` for a program without libc.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn bcmp(a: *const u8, b: *const u8, n: usize) -> i32 {
    // SAFETY: as for `memcmp`.
    unsafe { memcmp(a, b, n) }
}

/// The precompiled `core` names an unwinding personality routine in its unwind tables; with
/// `panic = "abort"` nothing unwinds, so it is never called.
#[unsafe(no_mangle)]
pub extern "C" fn rust_eh_personality() {}
