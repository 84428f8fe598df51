//! Running work on a thread with a large stack.
//!
//! The host's core structs (see [`crate::capacity`]) are megabytes in size, and in unoptimised
//! builds `Box::new(value)` builds the value on the stack before moving it to the heap. The
//! default main-thread (8 MiB) and test-thread (2 MiB) stacks are too small for that, so the
//! command line and the tests run such work through [`on_large_stack`].

use std::thread;

/// Stack size of the worker thread: address space reserved, touched only as used.
pub const STACK_BYTES: usize = 512 << 20;

/// Runs `work` on a scoped thread with a [`STACK_BYTES`] stack and returns its result.
///
/// Returns `None` if the thread cannot be started or `work` panicked (the panic message has
/// then already been printed by the panic hook).
pub fn on_large_stack<R: Send>(work: impl FnOnce() -> R + Send) -> Option<R> {
    thread::scope(|scope| {
        let handle = thread::Builder::new().name("dao-host".into()).stack_size(STACK_BYTES).spawn_scoped(scope, work);
        handle.ok()?.join().ok()
    })
}
