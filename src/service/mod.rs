//! `gaitplan serve`: the planner over HTTP and gRPC.

pub mod auth;
pub mod faults;
pub mod grpc;
pub mod grpc_status;
pub mod http;
pub mod json_schema;
pub mod layers;
pub mod linger;
pub mod metrics;
pub mod server;
pub mod state;
pub mod status;
pub mod tls;
pub mod viewer;
