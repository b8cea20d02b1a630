//! Robot and gait parameters (docs/model.md §2–3), their defaults (the paper's
//! Table 1), the presets of docs/api.md and validation.
//!
//! These are the immutable model: a validated `Model` is shared by every
//! evaluation of a search; per-call state lives elsewhere.

pub mod error;
pub mod footsteps;
pub mod jet;
pub mod lateral;
pub mod spline;
pub mod terrain;
pub mod urdf;

use crate::model::error::{Error, Result, Shown};
use crate::model::terrain::{Ground, Terrain, MAX_RISE, MAX_SLOPE};
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI};

/// Largest number of samples per period (`step_period / dt`), docs/model.md §7.
pub const MAX_SAMPLES: usize = 100_000;

// Bounds on the magnitudes of the inputs, far beyond any walking robot.
// Within them every quantity of an evaluation (mass × length × acceleration
// in the ZMP sums, joint torques) stays finite; without them a finite but
// huge input, such as `robot.gravity` 1.7e308, made the margin NaN or -inf.

/// Largest length (m): link and foot lengths, `step_length`, `hip_height`,
/// `apex_lift` and `|apex_x|`.
pub const MAX_LENGTH: f64 = 1e3;
/// Largest mass (kg).
pub const MAX_MASS: f64 = 1e6;
/// Largest moment of inertia (kg·m²).
pub const MAX_INERTIA: f64 = 1e6;
/// Largest gravity (m/s²).
pub const MAX_GRAVITY: f64 = 1e3;
/// Shortest step period (s): the feet's and hip's accelerations grow as
/// `1/T_c²`.
pub const MIN_STEP_PERIOD: f64 = 1e-3;
/// Longest step period (s) (the slowest static walkers took some 45 s a
/// step). Contact switches and swing minima are bracketed on a fixed 0.1 ms
/// grid (docs/model.md §7), so a stride's cost grows with `T_c`: a 950 s period
/// with a long, steep foot took over a second to stage, 10⁶ s about 18 s.
pub const MAX_STEP_PERIOD: f64 = 60.0;

/// A rigid link of the leg or the trunk.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Link {
    /// m
    pub length: f64,
    /// kg
    pub mass: f64,
    /// kg·m², about the centre of mass, normal to the sagittal plane
    pub inertia: f64,
    /// centre of mass from the proximal joint (hip for trunk and thigh,
    /// knee for shin), as a fraction of `length`
    pub com_ratio: f64,
}

/// The rigid foot of docs/model.md §2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Foot {
    pub mass: f64,
    pub inertia: f64,
    /// `l_an`: ankle above the sole (m)
    pub ankle_height: f64,
    /// `l_ab`: ankle to heel along the sole (m)
    pub heel_length: f64,
    /// `l_af`: ankle to toe along the sole (m)
    pub toe_length: f64,
    /// `c_fu`: fraction of the way from heel to toe
    pub com_along: f64,
    /// `c_fn`: fraction of `ankle_height` below the ankle
    pub com_below: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Robot {
    pub trunk: Link,
    pub thigh: Link,
    pub shin: Link,
    pub foot: Foot,
    /// m/s²
    pub gravity: f64,
}

impl Default for Robot {
    /// The paper's Table 1.
    fn default() -> Self {
        Robot {
            trunk: Link {
                length: 0.60,
                mass: 36.0,
                inertia: 0.69,
                com_ratio: 0.5,
            },
            thigh: Link {
                length: 0.40,
                mass: 7.0,
                inertia: 0.16,
                com_ratio: 0.5,
            },
            shin: Link {
                length: 0.40,
                mass: 3.7,
                inertia: 0.08,
                com_ratio: 0.5,
            },
            foot: Foot {
                mass: 1.3,
                inertia: 0.01,
                ankle_height: 0.10,
                heel_length: 0.10,
                toe_length: 0.13,
                com_along: 0.5,
                com_below: 0.5,
            },
            gravity: 9.81,
        }
    }
}

impl Robot {
    /// The open interval of hip–ankle distances a leg can reach (docs/model.md §6).
    pub fn reach(&self) -> (f64, f64) {
        let (a, b) = (self.thigh.length, self.shin.length);
        ((a - b).abs(), a + b)
    }

    pub fn total_mass(&self) -> f64 {
        self.trunk.mass + 2.0 * (self.thigh.mass + self.shin.mass + self.foot.mass)
    }
}

/// How the foot moves during its toe-off and heel-strike rolls.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum FootModel {
    /// The paper's: `x_a`, `z_a`, `θ_a` splined independently (docs/model.md §4);
    /// the pivot sinks and slides a little between knots.
    #[default]
    Spline,
    /// Rigid-foot rolls: the ankle follows `θ_a` about a pivot fixed on the
    /// ground; only the swing is splined (docs/feet.md).
    Rolling,
}

/// How each stride starts and ends.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum StrideEnds {
    /// The paper's clamped splines: zero velocity, non-zero acceleration.
    #[default]
    Clamped,
    /// Zero velocity and zero acceleration: C² with the resting foot.
    Rest,
}

/// Gait parameters of docs/model.md §3 (symbols in the comments).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gait {
    /// `D_s` (m)
    pub step_length: f64,
    /// `T_c` (s)
    pub step_period: f64,
    /// `T_d` (s)
    pub double_support: f64,
    /// `T_o` (s), from the step start
    pub apex_time: f64,
    /// `L_ao` (m), from the swing foot's start
    pub apex_x: f64,
    /// `H_ao` (m), ankle lift above `l_an`
    pub apex_lift: f64,
    /// `q_b` (rad)
    pub toe_off_angle: f64,
    /// `q_f` (rad)
    pub heel_strike_angle: f64,
    /// `z_h` (m)
    pub hip_height: f64,
    /// `θ_h` (rad)
    pub trunk_angle: f64,
    /// `T_h` (s)
    pub heel_off_delay: f64,
    pub foot_model: FootModel,
    pub stride_ends: StrideEnds,
}

impl Default for Gait {
    /// docs/model.md §3, the paper's Fig. 7 case.
    fn default() -> Self {
        Gait {
            step_length: 0.5,
            step_period: 0.9,
            double_support: 0.18,
            apex_time: 0.54,
            apex_x: 0.25,
            apex_lift: 0.16,
            toe_off_angle: -0.4,
            heel_strike_angle: 0.2,
            hip_height: 0.75,
            trunk_angle: FRAC_PI_2,
            heel_off_delay: 0.0,
            foot_model: FootModel::Spline,
            stride_ends: StrideEnds::Clamped,
        }
    }
}

/// How a steady period is sampled and how contact is decided (docs/model.md §7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sampling {
    /// s; must divide `step_period`
    pub dt: f64,
    /// `ε` (m): a heel or toe this close to the ground counts as contact
    pub contact_tolerance: f64,
}

impl Default for Sampling {
    fn default() -> Self {
        Sampling {
            dt: 0.005,
            contact_tolerance: 0.001,
        }
    }
}

/// The paper's two worked cases (docs/api.md `preset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// Fig. 7: heel-up toe-off −0.4 rad, toe-up heel strike 0.2 rad, lift 0.16 m.
    PaperFig7,
    /// Fig. 8: flat feet, lift 0.02 m.
    PaperFig8,
}

impl Preset {
    pub fn parse(name: &str) -> Option<Preset> {
        match name {
            "paper-fig7" => Some(Preset::PaperFig7),
            "paper-fig8" => Some(Preset::PaperFig8),
            _ => None,
        }
    }

    pub fn gait(self) -> Gait {
        let base = Gait::default();
        match self {
            Preset::PaperFig7 => base,
            Preset::PaperFig8 => Gait {
                toe_off_angle: 0.0,
                heel_strike_angle: 0.0,
                apex_x: 0.25,
                apex_lift: 0.02,
                ..base
            },
        }
    }
}

/// The hip knots of the paper's two-knot family (docs/model.md §5), both measured
/// forward from the rear ankle `kD_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct HipKnots {
    /// hip x at the start of double support (m)
    pub x_sd: f64,
    /// hip x at the end of double support (m)
    pub x_ed: f64,
}

/// A validated robot, gait and sampling: the immutable model every
/// evaluation reads.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Model {
    pub robot: Robot,
    pub gait: Gait,
    pub sampling: Sampling,
    /// samples per period, `step_period / dt`
    pub samples: usize,
    /// The ground walked on (docs/model.md §10).
    pub terrain: Terrain,
    /// Its geometry for this step length.
    pub ground: Ground,
}

impl Model {
    /// Validates every parameter (docs/api.md *Validation*) and fixes `N`.
    pub fn new(robot: Robot, gait: Gait, sampling: Sampling) -> Result<Model> {
        Model::on(robot, gait, sampling, Terrain::Level)
    }

    /// [`Model::new`] on a terrain (docs/model.md §10), validated after the
    /// gait (stairs check the step length, then the riser offset).
    pub fn on(robot: Robot, gait: Gait, sampling: Sampling, terrain: Terrain) -> Result<Model> {
        validate_robot(&robot)?;
        validate_gait(&gait, &robot)?;
        terrain.validate(&robot.foot, &gait)?;
        let samples = validate_sampling(&sampling, gait.step_period)?;
        Ok(Model {
            robot,
            gait,
            sampling,
            samples,
            terrain,
            ground: terrain.ground(gait.step_length),
        })
    }

    /// The same robot and sampling with another gait, on the same terrain.
    pub fn with_gait(&self, gait: Gait) -> Result<Model> {
        Model::on(self.robot, gait, self.sampling, self.terrain)
    }

    /// The paper's search box of eq. 16 for this step length.
    pub fn search_box(&self) -> ([f64; 2], [f64; 2]) {
        let d = self.gait.step_length;
        ([0.0, 0.5 * d], [0.5 * d, d])
    }
}

fn finite(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::field(
            field,
            format!("must be a finite number, got {}", Shown(v)),
        ))
    }
}

fn positive(field: &str, v: f64) -> Result<()> {
    if finite(field, v)? > 0.0 {
        Ok(())
    } else {
        Err(Error::field(field, format!("must be > 0, got {v}")))
    }
}

fn non_negative(field: &str, v: f64) -> Result<()> {
    if finite(field, v)? >= 0.0 {
        Ok(())
    } else {
        Err(Error::field(field, format!("must be >= 0, got {v}")))
    }
}

/// `|v| <= max`, for a `v` already checked finite.
fn at_most(field: &str, v: f64, max: f64, unit: &str) -> Result<()> {
    if v.abs() <= max {
        Ok(())
    } else {
        Err(Error::field(
            field,
            format!("must be at most {max:e} {unit} in magnitude, got {v:e}"),
        ))
    }
}

fn unit(field: &str, v: f64) -> Result<()> {
    if (0.0..=1.0).contains(&finite(field, v)?) {
        Ok(())
    } else {
        Err(Error::field(field, format!("must be in [0, 1], got {v}")))
    }
}

fn validate_link(name: &str, l: &Link, length_may_be_zero: bool) -> Result<()> {
    let f = |k: &str| format!("robot.{name}.{k}");
    if length_may_be_zero {
        non_negative(&f("length"), l.length)?;
    } else {
        positive(&f("length"), l.length)?;
    }
    at_most(&f("length"), l.length, MAX_LENGTH, "m")?;
    positive(&f("mass"), l.mass)?;
    at_most(&f("mass"), l.mass, MAX_MASS, "kg")?;
    non_negative(&f("inertia"), l.inertia)?;
    at_most(&f("inertia"), l.inertia, MAX_INERTIA, "kg m^2")?;
    unit(&f("com_ratio"), l.com_ratio)
}

fn validate_robot(r: &Robot) -> Result<()> {
    validate_link("trunk", &r.trunk, true)?;
    validate_link("thigh", &r.thigh, false)?;
    validate_link("shin", &r.shin, false)?;
    let f = &r.foot;
    positive("robot.foot.mass", f.mass)?;
    at_most("robot.foot.mass", f.mass, MAX_MASS, "kg")?;
    non_negative("robot.foot.inertia", f.inertia)?;
    at_most("robot.foot.inertia", f.inertia, MAX_INERTIA, "kg m^2")?;
    for (field, v) in [
        ("robot.foot.ankle_height", f.ankle_height),
        ("robot.foot.heel_length", f.heel_length),
        ("robot.foot.toe_length", f.toe_length),
    ] {
        positive(field, v)?;
        at_most(field, v, MAX_LENGTH, "m")?;
    }
    unit("robot.foot.com_along", f.com_along)?;
    unit("robot.foot.com_below", f.com_below)?;
    positive("robot.gravity", r.gravity)?;
    at_most("robot.gravity", r.gravity, MAX_GRAVITY, "m/s^2")
}

fn validate_gait(g: &Gait, r: &Robot) -> Result<()> {
    positive("gait.step_length", g.step_length)?;
    at_most("gait.step_length", g.step_length, MAX_LENGTH, "m")?;
    positive("gait.step_period", g.step_period)?;
    if !(MIN_STEP_PERIOD..=MAX_STEP_PERIOD).contains(&g.step_period) {
        return Err(Error::field(
            "gait.step_period",
            format!(
                "must be in [{MIN_STEP_PERIOD}, {MAX_STEP_PERIOD}] s, got {}",
                g.step_period
            ),
        ));
    }
    positive("gait.double_support", g.double_support)?;
    if g.double_support >= g.step_period {
        return Err(Error::field(
            "gait.double_support",
            format!(
                "must be < gait.step_period ({}), got {}",
                g.step_period, g.double_support
            ),
        ));
    }
    let t = finite("gait.apex_time", g.apex_time)?;
    if !(t > g.double_support && t < g.step_period) {
        return Err(Error::field(
            "gait.apex_time",
            format!(
                "must lie strictly inside the swing ({}, {}) s, got {t}",
                g.double_support, g.step_period
            ),
        ));
    }
    at_most(
        "gait.apex_x",
        finite("gait.apex_x", g.apex_x)?,
        MAX_LENGTH,
        "m",
    )?;
    non_negative("gait.apex_lift", g.apex_lift)?;
    at_most("gait.apex_lift", g.apex_lift, MAX_LENGTH, "m")?;
    let q = finite("gait.toe_off_angle", g.toe_off_angle)?;
    if !(q > -FRAC_PI_2 && q <= 0.0) {
        return Err(Error::field(
            "gait.toe_off_angle",
            format!("must be in (-pi/2, 0] rad, got {q}"),
        ));
    }
    let q = finite("gait.heel_strike_angle", g.heel_strike_angle)?;
    if !(0.0..FRAC_PI_2).contains(&q) {
        return Err(Error::field(
            "gait.heel_strike_angle",
            format!("must be in [0, pi/2) rad, got {q}"),
        ));
    }
    positive("gait.hip_height", g.hip_height)?;
    at_most("gait.hip_height", g.hip_height, MAX_LENGTH, "m")?;
    let q = finite("gait.trunk_angle", g.trunk_angle)?;
    if !(q > 0.0 && q < PI) {
        return Err(Error::field(
            "gait.trunk_angle",
            format!("must be in (0, pi) rad, got {q}"),
        ));
    }
    let th = finite("gait.heel_off_delay", g.heel_off_delay)?;
    if !(th >= 0.0 && th < g.double_support) {
        return Err(Error::field(
            "gait.heel_off_delay",
            format!(
                "must be in [0, gait.double_support = {}) s, got {th}",
                g.double_support
            ),
        ));
    }
    // A flat foot puts the ankle at l_an: the hip must be within reach of it
    // vertically, or no hip x can make the standing pose reachable.
    let (_, max) = r.reach();
    let lift = (g.hip_height - r.foot.ankle_height).abs();
    if lift >= max {
        return Err(Error::field(
            "gait.hip_height",
            format!(
                "unreachable: the hip is {lift} m from the standing ankle height {} m, \
                 but the legs reach at most {max} m",
                r.foot.ankle_height
            ),
        ));
    }
    Ok(())
}

fn validate_sampling(s: &Sampling, period: f64) -> Result<usize> {
    positive("sampling.dt", s.dt)?;
    positive("sampling.contact_tolerance", s.contact_tolerance)?;
    let ratio = period / s.dt;
    if ratio > MAX_SAMPLES as f64 + 0.5 {
        return Err(Error::field(
            "sampling.dt",
            format!("gives {ratio:.0} samples per step period; at most {MAX_SAMPLES} are allowed"),
        ));
    }
    let n = ratio.round();
    if (ratio - n).abs() > 1e-6 {
        return Err(Error::field(
            "sampling.dt",
            format!(
                "must divide gait.step_period = {period} s into a whole number of samples, \
                 got {} s ({ratio} samples)",
                s.dt
            ),
        ));
    }
    if n < 2.0 {
        return Err(Error::field(
            "sampling.dt",
            format!("gives {n} samples per step period; at least 2 are needed"),
        ));
    }
    Ok(n as usize)
}

/// The terrain's rules that need the robot and the gait (docs/api.md
/// "Terrain"); here rather than in `terrain.rs`, which knows no robot.
impl Terrain {
    /// The default riser offset `(l_af + D_s − l_ab)/2`: the foot's middle
    /// on its tread.
    pub fn default_riser_offset(foot: &Foot, step_length: f64) -> f64 {
        0.5 * (foot.toe_length + step_length - foot.heel_length)
    }

    /// The rules of docs/api.md "Terrain" that need the robot and gait.
    pub fn validate(&self, foot: &Foot, gait: &Gait) -> Result<()> {
        match *self {
            Terrain::Level => Ok(()),
            Terrain::Slope { angle } => {
                if angle.is_finite() && angle.abs() <= MAX_SLOPE {
                    Ok(())
                } else {
                    Err(Error::field(
                        "terrain.angle",
                        format!(
                            "must be a finite angle with |angle| <= {MAX_SLOPE} rad, got {angle}"
                        ),
                    ))
                }
            }
            Terrain::Stairs { rise, riser_offset } => {
                if !(rise.is_finite() && rise.abs() <= MAX_RISE) {
                    return Err(Error::field(
                        "terrain.rise",
                        format!("must be a finite height with |rise| <= {MAX_RISE} m, got {rise}"),
                    ));
                }
                let (toe, heel, d) = (foot.toe_length, foot.heel_length, gait.step_length);
                if d <= toe + heel {
                    return Err(Error::field(
                        "gait.step_length",
                        format!(
                            "on stairs every tread must hold a foot: the step length {d} m must \
                             exceed the foot's length {} m",
                            toe + heel
                        ),
                    ));
                }
                if !(riser_offset.is_finite() && riser_offset > toe && riser_offset < d - heel) {
                    return Err(Error::field(
                        "terrain.riser_offset",
                        format!(
                            "must lie strictly inside ({toe}, {}) m so that the foot fits on its \
                             tread, got {riser_offset}",
                            d - heel
                        ),
                    ));
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_of(r: Result<Model>) -> String {
        match r {
            Err(Error::InvalidField { field, .. }) => field,
            other => panic!("expected an invalid field, got {other:?}"),
        }
    }

    #[test]
    fn defaults_are_valid() {
        let m = Model::new(Robot::default(), Gait::default(), Sampling::default()).unwrap();
        assert_eq!(m.samples, 180);
    }

    #[test]
    fn each_rule_names_its_field() {
        let r = Robot::default();
        let g = Gait::default();
        let s = Sampling::default();
        let bad_robot = |f: fn(&mut Robot)| {
            let mut x = r;
            f(&mut x);
            field_of(Model::new(x, g, s))
        };
        let bad_gait = |f: fn(&mut Gait)| {
            let mut x = g;
            f(&mut x);
            field_of(Model::new(r, x, s))
        };
        assert_eq!(bad_robot(|r| r.thigh.mass = 0.0), "robot.thigh.mass");
        assert_eq!(bad_robot(|r| r.shin.length = f64::NAN), "robot.shin.length");
        assert_eq!(bad_robot(|r| r.trunk.inertia = -1.0), "robot.trunk.inertia");
        assert_eq!(
            bad_robot(|r| r.foot.com_along = 1.5),
            "robot.foot.com_along"
        );
        assert_eq!(bad_robot(|r| r.gravity = 0.0), "robot.gravity");
        assert_eq!(bad_gait(|g| g.double_support = 0.9), "gait.double_support");
        assert_eq!(bad_gait(|g| g.apex_time = 0.1), "gait.apex_time");
        assert_eq!(bad_gait(|g| g.apex_time = 0.9), "gait.apex_time");
        assert_eq!(bad_gait(|g| g.toe_off_angle = 0.1), "gait.toe_off_angle");
        assert_eq!(
            bad_gait(|g| g.heel_strike_angle = -0.1),
            "gait.heel_strike_angle"
        );
        assert_eq!(bad_gait(|g| g.trunk_angle = 0.0), "gait.trunk_angle");
        assert_eq!(bad_gait(|g| g.heel_off_delay = 0.18), "gait.heel_off_delay");
        assert_eq!(bad_gait(|g| g.hip_height = 1.0), "gait.hip_height");
        assert_eq!(
            bad_gait(|g| g.step_period = f64::INFINITY),
            "gait.step_period"
        );
        // Magnitude bounds (finite but huge inputs made margins NaN).
        assert_eq!(bad_robot(|r| r.gravity = 1.7e308), "robot.gravity");
        assert_eq!(bad_robot(|r| r.trunk.length = 2e221), "robot.trunk.length");
        assert_eq!(bad_robot(|r| r.thigh.mass = 1e7), "robot.thigh.mass");
        assert_eq!(bad_robot(|r| r.shin.inertia = 1e7), "robot.shin.inertia");
        assert_eq!(bad_robot(|r| r.foot.inertia = 1e308), "robot.foot.inertia");
        assert_eq!(
            bad_robot(|r| r.foot.toe_length = 1e4),
            "robot.foot.toe_length"
        );
        assert_eq!(bad_gait(|g| g.step_length = 1e4), "gait.step_length");
        assert_eq!(bad_gait(|g| g.apex_x = -1e4), "gait.apex_x");
        assert_eq!(bad_gait(|g| g.apex_lift = 1e4), "gait.apex_lift");
        let tiny = Gait {
            step_period: 1e-4,
            double_support: 2e-5,
            apex_time: 6e-5,
            ..g
        };
        let s = Sampling { dt: 1e-5, ..s };
        assert_eq!(field_of(Model::new(r, tiny, s)), "gait.step_period");
        let long = Gait {
            step_period: 100.0,
            double_support: 20.0,
            apex_time: 60.0,
            ..g
        };
        let s = Sampling { dt: 0.5, ..s };
        assert_eq!(field_of(Model::new(r, long, s)), "gait.step_period");
        let bad_dt = |dt: f64| {
            field_of(Model::new(
                r,
                g,
                Sampling {
                    dt,
                    ..Sampling::default()
                },
            ))
        };
        assert_eq!(bad_dt(0.0), "sampling.dt");
        assert_eq!(bad_dt(0.007), "sampling.dt");
        assert_eq!(bad_dt(1e-12), "sampling.dt");
        assert_eq!(bad_dt(0.9), "sampling.dt");
    }
}
