//! Integration tests of `gaitplan serve`: real servers on loopback
//! ephemeral ports, real HTTP and gRPC clients, one module per concern.

mod auth;
mod cancel;
mod common;
mod design;
mod export;
mod faults;
mod grpc;
mod hostile;
mod http;
mod lateral;
mod limits;
mod linger;
mod openapi;
mod optimise;
mod replan;
mod schema;
mod shutdown;
mod stages;
mod strict;
mod terrain;
mod tls;
