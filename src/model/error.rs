//! The one error type of gaitplan. Every failure names what is at fault:
//! `field` is the request path of the offending value (`gait.double_support`,
//! `robot.thigh.mass`, `hip`, …) so clients can point at it.

use std::fmt;

/// Which leg failed a reachability check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Leg {
    Left,
    Right,
}

impl fmt::Display for Leg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Leg::Left => "left",
            Leg::Right => "right",
        })
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// The request body is not valid JSON (or holds a number no double can).
    InvalidJson { message: String },
    /// A field is missing, of the wrong type, unknown, or out of its range.
    InvalidField { field: String, reason: String },
    /// A leg cannot reach its ankle at some evaluation instant.
    Unreachable {
        leg: Leg,
        time: f64,
        distance: f64,
        min: f64,
        max: f64,
        /// On a terrain: a hip height that keeps the paper's gait reachable
        /// (docs/model.md §10), for the message.
        lower_hip: Option<f64>,
    },
    /// The vertical ground reaction is not positive: the robot would lift off.
    Airborne { time: f64, vertical_force: f64 },
    /// A search found no point that is reachable and on the ground.
    NoFeasiblePoint {
        evaluated: usize,
        infeasible: usize,
        /// As for `Unreachable`.
        lower_hip: Option<f64>,
    },
    /// Nobody waits for the answer any more (its client went away or its
    /// deadline passed), so the work stopped after `evaluated` grid points.
    /// The service never sends it: the client was answered or is gone.
    Cancelled { evaluated: usize },
}

impl Error {
    pub fn field(field: impl Into<String>, reason: impl Into<String>) -> Error {
        Error::InvalidField {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// The docs/api.md error code.
    pub fn code(&self) -> &'static str {
        match self {
            Error::InvalidJson { .. } => "invalid_json",
            Error::InvalidField { .. } => "invalid_field",
            Error::Unreachable { .. } => "unreachable",
            Error::Airborne { .. } => "airborne",
            Error::NoFeasiblePoint { .. } => "no_feasible_point",
            Error::Cancelled { .. } => "cancelled",
        }
    }

    /// The request field at fault, if a single one is.
    pub fn field_name(&self) -> Option<&str> {
        match self {
            Error::InvalidJson { .. } | Error::NoFeasiblePoint { .. } | Error::Cancelled { .. } => {
                None
            }
            Error::InvalidField { field, .. } => Some(field),
            Error::Unreachable { .. } | Error::Airborne { .. } => Some("hip"),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidJson { message } => write!(f, "request is not valid JSON: {message}"),
            Error::InvalidField { field, reason } => write!(f, "{field}: {reason}"),
            Error::Unreachable {
                leg,
                time,
                distance,
                min,
                max,
                lower_hip,
            } => {
                write!(
                    f,
                    "{leg} leg cannot reach its ankle at t = {time:.6} s: hip-ankle distance \
                     {:.6} m is outside ({min:.6}, {max:.6}) m",
                    Shown(*distance)
                )?;
                lower_hint(f, *lower_hip)
            }
            Error::Airborne {
                time,
                vertical_force,
            } => write!(
                f,
                "the feet would leave the ground at t = {time:.6} s: vertical ground \
                 reaction {:.3} N is not positive",
                Shown(*vertical_force)
            ),
            Error::NoFeasiblePoint {
                evaluated,
                infeasible,
                lower_hip,
            } => {
                write!(
                    f,
                    "no feasible hip trajectory in the search box: all {infeasible} of \
                     {evaluated} grid points are unreachable or airborne"
                )?;
                lower_hint(f, *lower_hip)
            }
            Error::Cancelled { evaluated } => write!(
                f,
                "cancelled after {evaluated} grid points: nobody waits for the answer"
            ),
        }
    }
}

/// The advice of docs/model.md §10 when a terrain is out of reach.
fn lower_hint(f: &mut fmt::Formatter<'_>, lower_hip: Option<f64>) -> fmt::Result {
    match lower_hip {
        Some(h) => write!(
            f,
            "; this terrain needs a lower gait.hip_height (with the default robot, \
             {h:.3} m or less keeps the whole search box reachable; docs/terrain.md)"
        ),
        None => Ok(()),
    }
}

impl Error {
    /// Adds the terrain's hip-height advice to `unreachable` and
    /// `no_feasible_point`; other errors pass unchanged.
    pub fn with_lower_hip(mut self, hip: f64) -> Error {
        if let Error::Unreachable { lower_hip, .. } | Error::NoFeasiblePoint { lower_hip, .. } =
            &mut self
        {
            *lower_hip = Some(hip);
        }
        self
    }
}

impl std::error::Error for Error {}

/// A number as messages show it: finite ones as `{}` would (precision
/// included), `NaN` and infinities in words, as no client parses them.
#[derive(Debug, Clone, Copy)]
pub struct Shown(pub f64);

impl fmt::Display for Shown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            v if v.is_finite() => fmt::Display::fmt(&v, f),
            v if v.is_nan() => f.write_str("not a number"),
            v if v > 0.0 => f.write_str("beyond the largest double"),
            _ => f.write_str("beyond the most negative double"),
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;
