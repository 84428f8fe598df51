//! Running work on a thread with a large stack.
//!
//! The host's core structs (see [`crate::capacity`]) are megabytes in size, and in unoptimised
//! builds `Box::new(value)` builds the value on the stack before moving it to the heap. The
//! default main-thread (8 MiB) and test-thread (2 MiB) stacks are too small for that, so the
//! command line and the tests run such work through [`on_large_stack`].

use std::thread;

/// Stack size of the worker thread: address space reserved, touched only as used.
pub const STACK_BYTES: usize = 512 << 20;

/// Why [`on_large_stack`] returned no result.
#[derive(Debug)]
pub enum Failure {
    /// The thread could not be started.
    Spawn(std::io::Error),
    /// The work panicked (the panic hook has reported it).
    Panicked,
}

/// Runs `work` on a scoped thread with a [`STACK_BYTES`] stack and returns its result.
pub fn on_large_stack<R: Send>(work: impl FnOnce() -> R + Send) -> Result<R, Failure> {
    thread::scope(|scope| {
        let handle = thread::Builder::new()
            .name("dao-host".into())
            .stack_size(STACK_BYTES)
            .spawn_scoped(scope, work)
            .map_err(Failure::Spawn)?;
        handle.join().map_err(|_| Failure::Panicked)
    })
}
