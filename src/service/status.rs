//! Failures to statuses, one exhaustive match per transport (docs/api.md
//! *Errors*), below both so that the layers in front of the handlers answer
//! alike.

use crate::api::failure::Failure;
use crate::api::proto::pb;
use crate::api::ErrorBody;
use crate::model::error::Error;
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use tonic::metadata::{MetadataMap, MetadataValue};
use tonic::{Code, Status};

/// Path prefix of the Planner's methods.
pub(crate) const PLANNER_PATH: &str = "/gaitplan.v1.Planner/";

/// The name the Planner service reports health under.
pub(crate) const PLANNER_SERVICE: &str = pb::planner_server::SERVICE_NAME;

/// The HTTP status of a failure: docs/api.md's table, one arm per case.
pub fn http(f: &Failure) -> StatusCode {
    match f {
        Failure::Planner(e) => match e {
            Error::InvalidJson { .. } => StatusCode::BAD_REQUEST,
            Error::InvalidField { .. }
            | Error::Unreachable { .. }
            | Error::Airborne { .. }
            | Error::NoFeasiblePoint { .. } => StatusCode::UNPROCESSABLE_ENTITY,
            Error::Cancelled { .. } => StatusCode::SERVICE_UNAVAILABLE,
        },
        Failure::InvalidProtobuf(_) => StatusCode::BAD_REQUEST,
        Failure::UnsupportedMediaType(_) => StatusCode::UNSUPPORTED_MEDIA_TYPE,
        Failure::NotAcceptable(_) => StatusCode::NOT_ACCEPTABLE,
        Failure::TooLarge { .. } => StatusCode::PAYLOAD_TOO_LARGE,
        Failure::Overloaded { .. } => StatusCode::TOO_MANY_REQUESTS,
        Failure::Unavailable => StatusCode::SERVICE_UNAVAILABLE,
        Failure::DeadlineExceeded { .. } => StatusCode::GATEWAY_TIMEOUT,
        Failure::NotFound { .. } => StatusCode::NOT_FOUND,
        Failure::MethodNotAllowed => StatusCode::METHOD_NOT_ALLOWED,
        Failure::Internal => StatusCode::INTERNAL_SERVER_ERROR,
        Failure::Unauthorized => StatusCode::UNAUTHORIZED,
    }
}

/// Every error answers with docs/api.md's JSON body, whatever was asked for.
impl IntoResponse for Failure {
    fn into_response(self) -> Response {
        let mut response = (http(&self), axum::Json(ErrorBody::from(&self))).into_response();
        if matches!(self, Failure::Overloaded { .. } | Failure::Unavailable) {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
        }
        if matches!(
            self,
            Failure::TooLarge { .. }
                | Failure::Unauthorized
                | Failure::UnsupportedMediaType(_)
                | Failure::NotAcceptable(_)
        ) {
            // Answered before the body was read, so the connection cannot
            // be reused: saying so keeps a client from sending its next
            // request on a connection about to close (HTTP/1.1 only; HTTP/2
            // drops the header and resets just the stream).
            response
                .headers_mut()
                .insert(header::CONNECTION, HeaderValue::from_static("close"));
        }
        response
    }
}

/// The gRPC status of a failure: docs/api.md's table, one arm per case.
pub fn grpc(f: &Failure) -> Status {
    let code = match f {
        Failure::Planner(e) => match e {
            Error::InvalidJson { .. } | Error::InvalidField { .. } => Code::InvalidArgument,
            Error::Unreachable { .. } | Error::Airborne { .. } | Error::NoFeasiblePoint { .. } => {
                Code::FailedPrecondition
            }
            Error::Cancelled { .. } => Code::Cancelled,
        },
        Failure::InvalidProtobuf(_)
        | Failure::UnsupportedMediaType(_)
        | Failure::NotAcceptable(_) => Code::InvalidArgument,
        Failure::TooLarge { .. } | Failure::Overloaded { .. } => Code::ResourceExhausted,
        Failure::Unavailable => Code::Unavailable,
        Failure::DeadlineExceeded { .. } => Code::DeadlineExceeded,
        Failure::NotFound { .. } | Failure::MethodNotAllowed => Code::Unimplemented,
        Failure::Internal => Code::Internal,
        Failure::Unauthorized => Code::Unauthenticated,
    };
    let mut metadata = MetadataMap::new();
    metadata.insert("gaitplan-error-code", MetadataValue::from_static(f.code()));
    // A field path is ASCII unless a client sent a non-ASCII map key; then
    // the message still names it.
    if let Some(v) = f.field().and_then(|s| MetadataValue::try_from(s).ok()) {
        metadata.insert("gaitplan-error-field", v);
    }
    crate::service::grpc_status::with_details(code, f, metadata)
}
