//! Why a service call failed: a planner [`Error`] or one of the service's
//! own refusals (limits, encodings, shutdown). Both transports map these to
//! their status codes in one exhaustive match each (`http.rs`, `grpc.rs`);
//! the docs/api.md error body is built here so that the code, message and field
//! are the same over HTTP, NDJSON and gRPC.

use super::{ErrorBody, ErrorDetail};
use crate::model::error::Error;
use std::fmt;
use std::time::Duration;

#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// Bad input found while decoding or planning (docs/api.md *Validation*).
    Planner(Error),
    /// The protobuf body does not decode.
    InvalidProtobuf(String),
    /// The `Content-Type` header names an encoding we do not read.
    UnsupportedMediaType(String),
    /// The `Accept` header names no encoding we write.
    NotAcceptable(String),
    /// The request body exceeds the configured limit (bytes).
    TooLarge { limit: usize },
    /// Every planner slot is busy: the call was shed, not queued.
    Overloaded { limit: usize },
    /// The server is shutting down.
    Unavailable,
    /// The call did not finish within its deadline.
    DeadlineExceeded { deadline: Duration },
    /// No such route (HTTP only).
    NotFound { path: String },
    /// The route exists but not for this method (HTTP only).
    MethodNotAllowed,
    /// A broken invariant in the server; the detail is logged, not sent.
    Internal,
    /// Authentication is on and the call carries no valid bearer token.
    Unauthorized,
}

impl Failure {
    /// The docs/api.md error code.
    pub fn code(&self) -> &'static str {
        match self {
            Failure::Planner(e) => e.code(),
            Failure::InvalidProtobuf(_) => "invalid_protobuf",
            Failure::UnsupportedMediaType(_) => "unsupported_media_type",
            Failure::NotAcceptable(_) => "not_acceptable",
            Failure::TooLarge { .. } => "too_large",
            Failure::Overloaded { .. } => "overloaded",
            Failure::Unavailable => "unavailable",
            Failure::DeadlineExceeded { .. } => "deadline_exceeded",
            Failure::NotFound { .. } => "not_found",
            Failure::MethodNotAllowed => "method_not_allowed",
            Failure::Internal => "internal",
            Failure::Unauthorized => "unauthorized",
        }
    }

    /// The request field at fault, if a single one is.
    pub fn field(&self) -> Option<&str> {
        match self {
            Failure::Planner(e) => e.field_name().filter(|f| !f.is_empty()),
            _ => None,
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Planner(e) => e.fmt(f),
            Failure::InvalidProtobuf(m) => {
                write!(f, "request is not a valid protobuf message: {m}")
            }
            Failure::UnsupportedMediaType(m) | Failure::NotAcceptable(m) => f.write_str(m),
            Failure::TooLarge { limit } => {
                write!(f, "request body is larger than the limit of {limit} bytes")
            }
            Failure::Overloaded { limit } => {
                write!(f, "all {limit} planner slots are busy; retry later")
            }
            Failure::Unavailable => f.write_str("the server is shutting down"),
            Failure::DeadlineExceeded { deadline } => write!(
                f,
                "the call did not finish within its deadline of {}",
                humantime::format_duration(*deadline)
            ),
            Failure::NotFound { path } => write!(f, "no route {path}"),
            Failure::MethodNotAllowed => f.write_str("method not allowed on this route"),
            Failure::Internal => f.write_str("internal error"),
            Failure::Unauthorized => {
                f.write_str("a valid bearer token is required (Authorization: Bearer <token>)")
            }
        }
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::Planner(e)
    }
}

impl From<&Failure> for ErrorBody {
    fn from(f: &Failure) -> Self {
        ErrorBody {
            error: ErrorDetail {
                code: f.code().to_string(),
                message: f.to_string(),
                field: f.field().map(str::to_string),
            },
        }
    }
}
