//! `gaitplan serve`: the planner over HTTP and gRPC.
//!
//! The public face is [`server`] (its `Config`, `Server::bind`, `run`); the
//! rest is the service's own machinery. [`linger`] and [`json_schema`] are
//! public for their constants and the document's bodies, [`panics`] for the
//! binary's panic hook.

pub(crate) mod auth;
#[cfg(feature = "fault-injection")]
pub(crate) mod faults;
pub(crate) mod grpc;
pub(crate) mod grpc_status;
#[cfg(feature = "fault-injection")]
pub(crate) mod hold;
pub(crate) mod http;
pub mod json_schema;
pub(crate) mod layers;
pub mod linger;
pub(crate) mod metrics;
pub mod panics;
pub mod server;
pub(crate) mod state;
pub(crate) mod status;
pub(crate) mod tls;
pub(crate) mod viewer;
