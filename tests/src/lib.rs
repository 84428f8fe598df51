//! Shared helpers of dao's whole-scenario tests (the tests live in `tests/tests/`).
