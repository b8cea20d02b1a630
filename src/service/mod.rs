//! `gaitplan serve`: the planner over HTTP and gRPC.

pub mod auth;
pub mod faults;
pub mod grpc;
pub mod http;
pub mod layers;
pub mod metrics;
pub mod server;
pub mod state;
pub mod status;
pub mod tls;
pub mod viewer;
