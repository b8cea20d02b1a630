//! How the robot moves: foot and hip trajectories, leg kinematics, the ZMP
//! and the joint torques, for given parameters and times.

pub mod contact;
pub mod dynamics;
pub mod foot;
pub mod hip;
pub mod kinematics;
pub mod polygon;
pub mod spatial;
pub mod spatial_dynamics;
pub mod sway;
pub mod zmp;
