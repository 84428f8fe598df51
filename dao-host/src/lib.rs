//! dao-host as a library: the pieces the `dao-host` binary and the integration tests share.

pub mod reference;
