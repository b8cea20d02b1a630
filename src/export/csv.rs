//! Every joint's angle, velocity, acceleration and torque against time, one
//! sample a row (angles as `docs/model.md §6`, torques as
//! [`crate::motion::dynamics`]: the power delivered is `τ·q̇`; with the
//! lateral plane the twelve joints of `docs/model.md §11` and the torques of
//! [`crate::motion::spatial_dynamics`]).

use super::{num, Motion};
use std::fmt::Write;

/// The CSV with its header row.
pub fn joints(motion: &Motion) -> String {
    let mut out = String::from("time");
    for j in motion.joint_names() {
        let _ = write!(out, ",{j}_angle,{j}_velocity,{j}_acceleration,{j}_torque");
    }
    out.push('\n');
    for s in motion.rows() {
        out.push_str(&num(s.time));
        for (q, &tau) in s.joints.iter().zip(&s.efforts) {
            for v in [q[0], q[1], q[2], tau] {
                out.push(',');
                out.push_str(&num(v));
            }
        }
        out.push('\n');
    }
    out
}
