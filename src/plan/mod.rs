//! The planner's operations: evaluate one hip, search the grid, optimise,
//! plan a whole walk, sweep the terrains.

pub mod design;
pub mod evaluate;
pub mod footsteps;
pub mod job;
pub mod optimise;
pub mod replan;
pub mod report;
pub mod search;
pub mod spatial;
pub mod stages;
pub mod sweep;
pub mod walk;

pub use job::{
    EvaluateJob, Job, LateralPlanJob, OptimiseJob, Output, PlanAnswer, PlanCallJob, PlanJob,
};
