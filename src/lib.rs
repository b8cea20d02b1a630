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
//! the hip (the per-call scratch state); [`plan::evaluate::evaluate`] returns a
//! [`plan::evaluate::Report`].
//!
//! What a library user needs, at the root:
//! - the model: [`Model`], [`Robot`], [`Gait`], [`Sampling`], [`Terrain`],
//!   [`HipKnots`], [`Preset`], and [`Error`];
//! - the planner's entry points, the jobs of [`plan::job`]: [`EvaluateJob`],
//!   [`PlanJob`], [`OptimiseJob`] (and the design `Problem`), run with
//!   [`Job::run`]; [`evaluate`] and [`Stage`] for tight loops;
//! - the wire: [`api`]'s requests decode into those jobs
//!   (`EvaluateRequest::job`), their answers serialise as docs/api.md says;
//! - the service builder: [`service::server::Config`] and
//!   [`service::server::Server`].
//!
//! The domain modules ([`model`], [`motion`], [`plan`]) stay public for
//! users who build on the pieces (splines, feet, the hip, the ZMP sums);
//! [`export`] and [`plot`] write files from results; the service's own
//! machinery is private, and its test-only fault hooks exist only with the
//! `fault-injection` feature. [`cli`] holds the binary's offline modes.
//!
//! `gaitplan serve` puts it on the network ([`service::server`]: HTTP and
//! gRPC over one planner, wire types in [`api`]); `docs/service.md` shows how.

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
pub use plan::{EvaluateJob, Job, OptimiseJob, Output, PlanJob};
