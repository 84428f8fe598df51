//! The codes the C functions return ([`DaoStatus`]) and how a planning run ended
//! ([`DaoPlanStatus`]), with their names as NUL-terminated C strings.
//!
//! Every dao-core [`Error`] maps to one [`DaoStatus`] ([`DaoStatus::of`]); the message naming
//! the field is kept by the context (see [`crate::api::dao_last_error`]).

use core::ffi::CStr;

use dao_core::Error;
use dao_core::optimize::{ConvergenceReason, Status};

/// What a dao function returns: `DAO_STATUS_OK` (0) or the kind of error. The context's last
/// error message says which field and why, except for `NULL_POINTER`, `BAD_BUFFER` and
/// `NOT_INITIALISED` errors about the context itself, which leave no message in it.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DaoStatus {
    /// Success.
    Ok = 0,
    /// A pointer the function needs is NULL.
    NullPointer = 1,
    /// The context buffer is smaller than `dao_context_size()` or not aligned to
    /// `dao_context_align()`.
    BadBuffer = 2,
    /// The context was not initialised by `dao_init` (or was overwritten).
    NotInitialised = 3,
    /// No scenario is loaded (call `dao_load` first; a failed load unloads).
    NoScenario = 4,
    /// No plan exists (call `dao_plan` first; loading a scenario discards the plan).
    NoPlan = 5,
    /// A caller array is shorter than the scenario needs.
    ArrayTooShort = 6,
    /// The scenario bytes are not a well-formed postcard scenario.
    Decode = 7,
    /// The scenario's format version is not the one this build reads.
    Version = 8,
    /// A value is invalid: NaN or infinite, of the wrong sign, out of its range, inconsistent
    /// with another or not representable in `f32`. The message names the field.
    Invalid = 9,
    /// The scenario exceeds a compiled capacity (`DAO_MAX_*`).
    Capacity = 10,
    /// A computed quantity overflowed or became NaN.
    Numerical = 11,
    /// The deadline callback stopped an evaluation part way.
    Interrupted = 12,
    /// Another error of dao-core (see the message).
    Other = 13,
    /// No mission runs (call `dao_mission_start` first; loading a scenario ends the mission).
    NoMission = 14,
}

impl DaoStatus {
    /// The code of a dao-core error.
    pub fn of(e: &Error) -> Self {
        match e {
            Error::NonFinite { .. }
            | Error::NotPositive { .. }
            | Error::Negative { .. }
            | Error::SizeMismatch { .. }
            | Error::Invalid { .. }
            | Error::Precision { .. }
            | Error::OutOfRange { .. }
            | Error::Limit { .. }
            | Error::Measurement { .. } => DaoStatus::Invalid,
            Error::Capacity { .. } => DaoStatus::Capacity,
            Error::Decode { .. } => DaoStatus::Decode,
            Error::Version { .. } => DaoStatus::Version,
            Error::NonFiniteResult { .. } => DaoStatus::Numerical,
            Error::Interrupted { .. } => DaoStatus::Interrupted,
            _ => DaoStatus::Other,
        }
    }

    /// The code's name, for example `"DAO_STATUS_ARRAY_TOO_SHORT"`.
    pub fn name(self) -> &'static CStr {
        match self {
            DaoStatus::Ok => c"DAO_STATUS_OK",
            DaoStatus::NullPointer => c"DAO_STATUS_NULL_POINTER",
            DaoStatus::BadBuffer => c"DAO_STATUS_BAD_BUFFER",
            DaoStatus::NotInitialised => c"DAO_STATUS_NOT_INITIALISED",
            DaoStatus::NoScenario => c"DAO_STATUS_NO_SCENARIO",
            DaoStatus::NoPlan => c"DAO_STATUS_NO_PLAN",
            DaoStatus::ArrayTooShort => c"DAO_STATUS_ARRAY_TOO_SHORT",
            DaoStatus::Decode => c"DAO_STATUS_DECODE",
            DaoStatus::Version => c"DAO_STATUS_VERSION",
            DaoStatus::Invalid => c"DAO_STATUS_INVALID",
            DaoStatus::Capacity => c"DAO_STATUS_CAPACITY",
            DaoStatus::Numerical => c"DAO_STATUS_NUMERICAL",
            DaoStatus::Interrupted => c"DAO_STATUS_INTERRUPTED",
            DaoStatus::Other => c"DAO_STATUS_OTHER",
            DaoStatus::NoMission => c"DAO_STATUS_NO_MISSION",
        }
    }

    /// The status with code `code`, if there is one.
    pub fn from_code(code: i32) -> Option<Self> {
        const ALL: [DaoStatus; 15] = [
            DaoStatus::Ok,
            DaoStatus::NullPointer,
            DaoStatus::BadBuffer,
            DaoStatus::NotInitialised,
            DaoStatus::NoScenario,
            DaoStatus::NoPlan,
            DaoStatus::ArrayTooShort,
            DaoStatus::Decode,
            DaoStatus::Version,
            DaoStatus::Invalid,
            DaoStatus::Capacity,
            DaoStatus::Numerical,
            DaoStatus::Interrupted,
            DaoStatus::Other,
            DaoStatus::NoMission,
        ];
        ALL.iter().copied().find(|s| *s as i32 == code)
    }
}

/// How a planning run ended (dao-core's `Status`). Not converging is not an error: every run
/// that returns `DAO_STATUS_OK` ends in one of these, with the best plan found.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DaoPlanStatus {
    /// The projected-gradient norm met its tolerance.
    ConvergedGradient = 0,
    /// `J` decreased by less than the relative tolerance over the scenario's window.
    ConvergedRelativeDecrease = 1,
    /// The iteration limit was reached.
    IterationLimit = 2,
    /// The next evaluation would have exceeded the evaluation limit.
    EvaluationLimit = 3,
    /// The deadline callback answered `true`.
    Budget = 4,
    /// The line search found no acceptable step (usually: as good as `f32` allows).
    LineSearchFailed = 5,
}

impl DaoPlanStatus {
    /// The code of dao-core's status.
    pub fn of(s: Status) -> Self {
        match s {
            Status::Converged { reason: ConvergenceReason::Gradient } => DaoPlanStatus::ConvergedGradient,
            Status::Converged { reason: ConvergenceReason::RelativeDecrease } => {
                DaoPlanStatus::ConvergedRelativeDecrease
            }
            Status::IterationLimit => DaoPlanStatus::IterationLimit,
            Status::EvaluationLimit => DaoPlanStatus::EvaluationLimit,
            Status::Budget => DaoPlanStatus::Budget,
            Status::LineSearchFailed => DaoPlanStatus::LineSearchFailed,
        }
    }

    /// The snake_case name `dao-host plan` writes in its plan file's `status`, for example
    /// `"iteration_limit"`.
    pub fn name(self) -> &'static CStr {
        match self {
            DaoPlanStatus::ConvergedGradient => c"converged_gradient",
            DaoPlanStatus::ConvergedRelativeDecrease => c"converged_relative_decrease",
            DaoPlanStatus::IterationLimit => c"iteration_limit",
            DaoPlanStatus::EvaluationLimit => c"evaluation_limit",
            DaoPlanStatus::Budget => c"budget",
            DaoPlanStatus::LineSearchFailed => c"line_search_failed",
        }
    }
}
