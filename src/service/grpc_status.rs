//! gRPC's richer error model on every error the service sends: the status
//! carries `google.rpc.Status` details that gRPC clients in every language
//! decode (`tonic-types`, `grpcio-status`, …) besides the `gaitplan-error-*`
//! metadata kept for older clients.
//!
//! - `google.rpc.ErrorInfo{reason: <docs/api.md error code>, domain:
//!   "gaitplan"}` on every error;
//! - `google.rpc.BadRequest{field_violations: [{field, description}]}` when
//!   a request field is at fault.

use crate::api::failure::Failure;
use std::collections::HashMap;
use tonic::metadata::MetadataMap;
use tonic::{Code, Status};
use tonic_types::{ErrorDetails, StatusExt};

/// `ErrorInfo.domain` of every error gaitplan sends.
pub const DOMAIN: &str = "gaitplan";

/// The status of `failure` with `code`, its message, the details above and
/// `metadata`.
pub fn with_details(code: Code, failure: &Failure, metadata: MetadataMap) -> Status {
    let mut details = ErrorDetails::with_error_info(failure.code(), DOMAIN, HashMap::new());
    if let Some(field) = failure.field() {
        details.add_bad_request_violation(field, failure.to_string());
    }
    Status::with_error_details_and_metadata(code, failure.to_string(), details, metadata)
}
