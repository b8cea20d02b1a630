//! `gaitplan serve`: the planner over HTTP and gRPC.

pub mod auth;
pub mod faults;
pub mod grpc;
pub mod http;
pub mod metrics;
pub mod server;
pub mod tls;
