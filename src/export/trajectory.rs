//! A ROS 2 `trajectory_msgs/JointTrajectory` as JSON: the six joints'
//! positions, velocities, accelerations and efforts (the inverse dynamics of
//! [`crate::motion::dynamics`]) at every sample, angles as `docs/model.md §6`;
//! with the lateral plane the twelve joints of `docs/model.md §11`, efforts
//! from [`crate::motion::spatial_dynamics`].

use super::Motion;
use serde::Serialize;

/// `builtin_interfaces/Duration` or `Time`: whole seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

/// `t` ≥ 0 seconds in whole nanoseconds, as every stamp of the exports
/// counts it (the ROS 2 recording's log times too).
pub(crate) fn nanoseconds(t: f64) -> i64 {
    (t * 1e9).round() as i64
}

impl Time {
    /// `builtin_interfaces/Duration` of `t` ≥ 0 seconds, to the nanosecond.
    pub fn of(t: f64) -> Time {
        let ns = nanoseconds(t);
        Time {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

#[derive(Debug, Serialize)]
struct Header {
    stamp: Time,
    frame_id: String,
}

#[derive(Debug, Serialize)]
struct Point {
    positions: Vec<f64>,
    velocities: Vec<f64>,
    accelerations: Vec<f64>,
    effort: Vec<f64>,
    time_from_start: Time,
}

#[derive(Debug, Serialize)]
struct JointTrajectory {
    header: Header,
    joint_names: Vec<&'static str>,
    points: Vec<Point>,
}

/// The message as pretty JSON.
pub fn json(motion: &Motion) -> String {
    let points = motion
        .rows()
        .into_iter()
        .map(|s| {
            let q = &s.joints;
            Point {
                positions: q.iter().map(|j| j[0]).collect(),
                velocities: q.iter().map(|j| j[1]).collect(),
                accelerations: q.iter().map(|j| j[2]).collect(),
                effort: s.efforts,
                time_from_start: Time::of(s.time),
            }
        })
        .collect();
    let msg = JointTrajectory {
        header: Header {
            stamp: Time { sec: 0, nanosec: 0 },
            frame_id: String::new(),
        },
        joint_names: motion.joint_names().to_vec(),
        points,
    };
    serde_json::to_string_pretty(&msg).expect("finite numbers serialise")
}

#[cfg(test)]
mod tests {
    use super::Time;

    #[test]
    fn durations_carry_whole_seconds() {
        let t = Time::of(2.9999999999);
        assert_eq!((t.sec, t.nanosec), (3, 0));
        let t = Time::of(1.005);
        assert_eq!((t.sec, t.nanosec), (1, 5_000_000));
    }
}
