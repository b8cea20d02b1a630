//! # gaitplan
//!
//! Walking patterns for biped robots after Huang et al., "A High Stability,
//! Smooth Walking Pattern for a Biped Robot": foot trajectories from clamped
//! cubic splines through heel/toe constraints, a periodic C² hip, a 7-link
//! ZMP model, and the stability margin between the ZMP and the support
//! region. The normative definitions are MODEL.md; section numbers in the
//! docs refer to it.
//!
//! Conventions: sagittal plane, `x` forward, `z` up, ground at `z = 0`;
//! every angle counter-clockwise from `+x` (a positive foot angle lifts the
//! toe); SI units (m, s, rad, kg). Steady-phase times are relative to the
//! step start `kT_c`, x positions to the rear ankle `kD_s`.
//!
//! The library is pure computation: [`model::Model`] is the validated,
//! immutable input; [`evaluate::Stage`] precomputes what does not depend on
//! the hip; [`evaluate::evaluate`] returns a [`report::Report`].
//!
//! `gaitplan serve` puts it on the network ([`server`]: HTTP in [`http`],
//! gRPC in [`grpc`], wire types in [`api`]); `docs/service.md` shows how.

pub mod api;
pub mod auth;
pub mod batch;
pub mod dynamics;
pub mod error;
pub mod evaluate;
pub mod export;
pub mod faults;
pub mod foot;
pub mod grpc;
pub mod hip;
pub mod http;
pub mod jet;
pub mod kinematics;
pub mod metrics;
pub mod model;
pub mod optimise;
pub mod plot;
pub mod probe;
pub mod report;
pub mod search;
pub mod server;
pub mod spline;
pub mod tls;
pub mod urdf_import;
pub mod walk;
pub mod zmp;

pub use error::{Error, Result};
pub use evaluate::{evaluate, Stage};
pub use model::{Gait, HipKnots, Model, Preset, Robot, Sampling};
