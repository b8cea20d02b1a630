//! The lateral plane's parameters (docs/model.md §11): hip, foot and step
//! widths, each link's 3-D inertia, and the lateral hip knots.
//!
//! They are kept apart from [`crate::model::Model`] so that the sagittal
//! model, and every number it gives, stays exactly as it is: a request with
//! a `lateral` object carries a [`Lateral`] beside its model, and only then
//! is the spatial evaluation used.

use crate::model::error::{Error, Result};
use crate::model::{at_most, finite, non_negative, positive, Robot, MAX_INERTIA, MAX_LENGTH};
use serde::Serialize;

/// Principal moments of inertia about a link's centre of mass in its own
/// frame, `diag(I_roll, I_pitch, I_yaw)` (kg·m²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Inertia3 {
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
}

impl Inertia3 {
    /// As the diagonal `[roll, pitch, yaw]`.
    pub fn diagonal(&self) -> [f64; 3] {
        [self.roll, self.pitch, self.yaw]
    }
}

/// Optional `inertia_roll` and `inertia_yaw` of one link, as a request gives
/// them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InertiaOverrides {
    pub roll: Option<f64>,
    pub yaw: Option<f64>,
}

/// The given overrides of the four link kinds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkOverrides {
    pub trunk: InertiaOverrides,
    pub thigh: InertiaOverrides,
    pub shin: InertiaOverrides,
    pub foot: InertiaOverrides,
}

/// The 3-D inertias of every link kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Inertias {
    pub trunk: Inertia3,
    pub thigh: Inertia3,
    pub shin: Inertia3,
    pub foot: Inertia3,
}

/// Default widths (m) (docs/model.md §11).
pub const DEFAULT_HIP_WIDTH: f64 = 0.20;
pub const DEFAULT_FOOT_WIDTH: f64 = 0.10;

/// The lateral plane of docs/model.md §11, validated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Lateral {
    /// `w_h`: distance between the two hip joints (m)
    pub hip_width: f64,
    /// `w_f`: sole width, centred on the ankle (m)
    pub foot_width: f64,
    /// `W`: lateral distance between the two ankles (m)
    pub step_width: f64,
    pub inertias: Inertias,
}

/// The `lateral` object of a request before defaults.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LateralSpec {
    pub hip_width: Option<f64>,
    pub foot_width: Option<f64>,
    pub step_width: Option<f64>,
}

impl Lateral {
    /// Resolves the defaults (`step_width` defaults to the hip width,
    /// `I_roll` to `I_pitch`, `I_yaw` to `I_pitch` for the trunk and feet and
    /// to 0 for the slender thighs and shins) and validates every value.
    pub fn new(robot: &Robot, spec: LateralSpec, overrides: LinkOverrides) -> Result<Lateral> {
        let hip_width = spec.hip_width.unwrap_or(DEFAULT_HIP_WIDTH);
        positive("lateral.hip_width", hip_width)?;
        at_most("lateral.hip_width", hip_width, MAX_LENGTH, "m")?;
        let foot_width = spec.foot_width.unwrap_or(DEFAULT_FOOT_WIDTH);
        positive("lateral.foot_width", foot_width)?;
        at_most("lateral.foot_width", foot_width, MAX_LENGTH, "m")?;
        let step_width = spec.step_width.unwrap_or(hip_width);
        finite("lateral.step_width", step_width)?;
        if step_width < foot_width {
            return Err(Error::field(
                "lateral.step_width",
                format!(
                    "must be at least lateral.foot_width = {foot_width} m so that the feet \
                     cannot overlap, got {step_width}"
                ),
            ));
        }
        at_most("lateral.step_width", step_width, MAX_LENGTH, "m")?;
        Ok(Lateral {
            hip_width,
            foot_width,
            step_width,
            inertias: resolve_inertias(robot, overrides)?,
        })
    }

    /// Default lateral knots `(y_s, y_e) = (−W/8, +W/8)`.
    pub fn default_knots(&self) -> LateralKnots {
        LateralKnots {
            y_s: -self.step_width / 8.0,
            y_e: self.step_width / 8.0,
        }
    }

    /// The lateral search box `[−W/2, W/2]` for both knots.
    pub fn search_box(&self) -> [f64; 2] {
        [-0.5 * self.step_width, 0.5 * self.step_width]
    }
}

/// Checks the overrides of every link (even without `lateral`, so that a
/// negative inertia is refused whatever else the request holds) and applies
/// the defaults.
pub fn resolve_inertias(robot: &Robot, o: LinkOverrides) -> Result<Inertias> {
    let one =
        |name: &str, pitch: f64, slender: bool, given: InertiaOverrides| -> Result<Inertia3> {
            let pick = |key: &str, v: Option<f64>, default: f64| -> Result<f64> {
                match v {
                    None => Ok(default),
                    Some(v) => {
                        let field = format!("robot.{name}.{key}");
                        non_negative(&field, v)?;
                        at_most(&field, v, MAX_INERTIA, "kg m^2")?;
                        Ok(v)
                    }
                }
            };
            Ok(Inertia3 {
                roll: pick("inertia_roll", given.roll, pitch)?,
                pitch,
                yaw: pick("inertia_yaw", given.yaw, if slender { 0.0 } else { pitch })?,
            })
        };
    Ok(Inertias {
        trunk: one("trunk", robot.trunk.inertia, false, o.trunk)?,
        thigh: one("thigh", robot.thigh.inertia, true, o.thigh)?,
        shin: one("shin", robot.shin.inertia, true, o.shin)?,
        foot: one("foot", robot.foot.inertia, false, o.foot)?,
    })
}

/// The lateral hip knots of docs/model.md §11: `y_h(kT_c) = s_k·y_s`,
/// `y_h(kT_c + T_d) = s_k·y_e`, `s_k = −1` for even `k`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LateralKnots {
    /// lateral hip knot at the start of double support (m)
    pub y_s: f64,
    /// lateral hip knot at the end of double support (m)
    pub y_e: f64,
}

impl LateralKnots {
    /// Both finite, else an error naming the knot.
    pub fn validate(&self, names: [&str; 2]) -> Result<()> {
        finite(names[0], self.y_s)?;
        finite(names[1], self.y_e)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(r: Result<Lateral>) -> String {
        match r {
            Err(Error::InvalidField { field, .. }) => field,
            other => panic!("expected an invalid field, got {other:?}"),
        }
    }

    #[test]
    fn defaults_and_rules() {
        let r = Robot::default();
        let l = Lateral::new(&r, LateralSpec::default(), LinkOverrides::default()).unwrap();
        assert_eq!((l.hip_width, l.foot_width, l.step_width), (0.2, 0.1, 0.2));
        assert_eq!(l.inertias.thigh.diagonal(), [0.16, 0.16, 0.0]);
        assert_eq!(l.inertias.trunk.diagonal(), [0.69, 0.69, 0.69]);
        assert_eq!(
            l.default_knots(),
            LateralKnots {
                y_s: -0.025,
                y_e: 0.025
            }
        );
        let bad = |s: LateralSpec| field_of(Lateral::new(&r, s, LinkOverrides::default()));
        let spec = |h: Option<f64>, f: Option<f64>, w: Option<f64>| LateralSpec {
            hip_width: h,
            foot_width: f,
            step_width: w,
        };
        assert_eq!(bad(spec(Some(-0.1), None, None)), "lateral.hip_width");
        assert_eq!(bad(spec(None, Some(0.0), None)), "lateral.foot_width");
        assert_eq!(bad(spec(None, None, Some(0.05))), "lateral.step_width");
        // Checked on the resolved value: a narrow hip defaults a narrow step.
        assert_eq!(bad(spec(Some(0.08), None, None)), "lateral.step_width");
        assert_eq!(bad(spec(None, None, Some(f64::NAN))), "lateral.step_width");
        let o = LinkOverrides {
            shin: InertiaOverrides {
                roll: None,
                yaw: Some(-1.0),
            },
            ..LinkOverrides::default()
        };
        assert_eq!(
            field_of(Lateral::new(&r, LateralSpec::default(), o)),
            "robot.shin.inertia_yaw"
        );
    }
}
