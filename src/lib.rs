//! # gaitplan
//!
//! Walking patterns for biped robots after Huang et al., "A High Stability,
//! Smooth Walking Pattern for a Biped Robot": foot trajectories from clamped
//! cubic splines through heel/toe constraints, a periodic C² hip, a 7-link
//! ZMP model, and the stability margin between the ZMP and the support
//! region. The normative definitions are docs/model.md; section numbers in the
//! docs refer to it.
//!
//! Conventions: sagittal plane, `x` forward, `z` up, ground at `z = 0`;
//! every angle counter-clockwise from `+x` (a positive foot angle lifts the
//! toe); SI units (m, s, rad, kg). Steady-phase times are relative to the
//! step start `kT_c`, x positions to the rear ankle `kD_s`.
//!
//! The library is pure computation: [`model::Model`] is the validated,
//! immutable input; [`plan::evaluate::Stage`] precomputes what does not depend on
//! the hip; [`plan::evaluate::evaluate`] returns a [`plan::evaluate::Report`].
//!
//! `gaitplan serve` puts it on the network ([`service::server`]: HTTP in [`service::http`],
//! gRPC in [`service::grpc`], wire types in [`api`]); `docs/service.md` shows how.

pub mod api;
pub mod cli;
pub mod export;
pub mod model;
pub mod motion;
pub mod plan;
pub mod plot;
pub mod service;

pub use model::error::{Error, Result};
pub use model::terrain::Terrain;
pub use model::{Gait, HipKnots, Model, Preset, Robot, Sampling};
pub use plan::evaluate::{evaluate, Stage};
