//! A footstep plan (docs/model.md §12): where each foot stands, with each
//! step's own gait and timing, checked once when the request is resolved.

use crate::model::error::{Error, Leg, Result};
use crate::model::terrain::MAX_RISE;
use crate::model::{FootModel, Gait, Model};
use std::f64::consts::PI;

/// Most footsteps a walk may have (docs/api.md `footsteps`).
pub const MAX_FOOTSTEPS: usize = 1000;

/// Most footsteps `optimise` and `replan` take (docs/api.md `footsteps`):
/// the whole walk's SQP grows faster than the walk (a 65-footstep walk
/// optimises in about 18 s on two cores), and its deadline would end a
/// longer one unanswered.
pub const MAX_OPTIMISED_FOOTSTEPS: usize = 64;

/// The fewest: the two feet at rest and one step.
pub const MIN_FOOTSTEPS: usize = 3;

/// The highest raised patch a footstep may stand on (m, docs/model.md §12).
pub const MAX_PATCH: f64 = 1.0;

/// The per-step gait fields a footstep may set (docs/api.md `footsteps`);
/// `None` keeps the request's (`apex_time` and `apex_x` scaled).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepGait {
    pub step_period: Option<f64>,
    pub double_support: Option<f64>,
    pub apex_time: Option<f64>,
    pub apex_x: Option<f64>,
    pub apex_lift: Option<f64>,
    pub toe_off_angle: Option<f64>,
    pub heel_strike_angle: Option<f64>,
    pub heel_off_delay: Option<f64>,
}

/// One footstep as a request gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootstepSpec {
    pub side: Leg,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub yaw: f64,
    pub gait: StepGait,
}

/// One checked footstep: its heading unwrapped along its foot's sequence,
/// `z` the height of the patch it stands on (0: the ground).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footstep {
    pub side: Leg,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub yaw: f64,
}

impl Footstep {
    pub fn point(&self) -> [f64; 2] {
        [self.x, self.y]
    }
}

/// A checked footstep plan: the footsteps, each step's gait (`gaits[i]`
/// for the step landing on footstep `i ≥ 2`, with `step_length = ℓ_i/2`)
/// and the landing times `t_i` (`times[0] = times[1] = 0`).
#[derive(Debug, Clone, PartialEq)]
pub struct Footsteps {
    steps: Vec<Footstep>,
    gaits: Vec<Gait>,
    times: Vec<f64>,
}

/// `a` wrapped into `(−π, π]`.
pub fn wrap(a: f64) -> f64 {
    let w = a - 2.0 * PI * ((a + PI) / (2.0 * PI)).floor();
    if w <= -PI {
        w + 2.0 * PI
    } else {
        w
    }
}

/// The request's gait field `name` of footstep `i`'s error.
fn rename(i: usize, e: Error) -> Error {
    match e {
        Error::InvalidField { field, reason } => match field.strip_prefix("gait.") {
            Some(rest) => Error::field(format!("footsteps[{i}].gait.{rest}"), reason),
            None => Error::InvalidField { field, reason },
        },
        e => e,
    }
}

impl Footsteps {
    /// Checks the plan against the model (docs/api.md *Validation*):
    /// count, sides, finite values, patch heights and rises, and each
    /// step's gait.
    pub fn new(model: &Model, specs: &[FootstepSpec]) -> Result<Footsteps> {
        // A footstep walk carries its own ground: the floor and each
        // footstep's raised patch (docs/model.md §12).
        if !model.ground.is_level() {
            return Err(Error::field(
                "terrain",
                format!(
                    "a footstep walk stands on the floor and its footsteps' raised patches \
                     (footsteps[i].z), not on a {} terrain: give stairs as patches",
                    model.terrain.kind()
                ),
            ));
        }
        if specs.len() < MIN_FOOTSTEPS || specs.len() > MAX_FOOTSTEPS {
            return Err(Error::field(
                "footsteps",
                format!(
                    "must hold {MIN_FOOTSTEPS} to {MAX_FOOTSTEPS} footsteps (the two feet at \
                     rest and at least one step), got {}",
                    specs.len()
                ),
            ));
        }
        let mut steps: Vec<Footstep> = Vec::with_capacity(specs.len());
        for (i, s) in specs.iter().enumerate() {
            for (name, v) in [("x", s.x), ("y", s.y), ("z", s.z), ("yaw", s.yaw)] {
                if !v.is_finite() {
                    return Err(Error::field(
                        format!("footsteps[{i}].{name}"),
                        format!("must be a finite number, got {v}"),
                    ));
                }
            }
            if s.x.abs() > 1e4 || s.y.abs() > 1e4 {
                return Err(Error::field(
                    format!("footsteps[{i}].x"),
                    "must lie within 10 km of the origin",
                ));
            }
            if !(0.0..=MAX_PATCH).contains(&s.z) {
                return Err(Error::field(
                    format!("footsteps[{i}].z"),
                    format!(
                        "must be a patch height from 0 (the ground) to {MAX_PATCH} m, got {}",
                        s.z
                    ),
                ));
            }
            if i >= 2 && (s.z - specs[i - 2].z).abs() > MAX_RISE {
                return Err(Error::field(
                    format!("footsteps[{i}].z"),
                    format!(
                        "rises {:.3} m from footsteps[{}]: a stride climbs or descends at most \
                         {MAX_RISE} m",
                        s.z - specs[i - 2].z,
                        i - 2
                    ),
                ));
            }
            if i >= 1 && s.side == specs[i - 1].side {
                return Err(Error::field(
                    format!("footsteps[{i}].side"),
                    format!(
                        "must alternate: footsteps[{}] is also {}",
                        i - 1,
                        specs[i - 1].side
                    ),
                ));
            }
            if i < 2 && s.gait != StepGait::default() {
                return Err(Error::field(
                    format!("footsteps[{i}].gait"),
                    "is for the step that lands on a footstep; the first two are where the \
                     feet stand at rest",
                ));
            }
            let yaw = match i {
                0 | 1 => s.yaw,
                _ => steps[i - 2].yaw + wrap(s.yaw - steps[i - 2].yaw),
            };
            steps.push(Footstep {
                side: s.side,
                x: s.x,
                y: s.y,
                z: s.z,
                yaw,
            });
        }
        let mut gaits = vec![model.gait; 2];
        let mut times = vec![0.0; 2];
        let base = model.gait;
        for (i, s) in specs.iter().enumerate().skip(2) {
            let [a, b] = [steps[i - 2].point(), steps[i].point()];
            let stride = (b[0] - a[0]).hypot(b[1] - a[1]);
            if stride <= 0.0 {
                return Err(Error::field(
                    format!("footsteps[{i}]"),
                    format!(
                        "must move its foot: footsteps[{}] is the same point (a turn in place \
                         is not a stride in this version)",
                        i - 2
                    ),
                ));
            }
            let o = s.gait;
            let period = o.step_period.unwrap_or(base.step_period);
            let g = Gait {
                step_length: 0.5 * stride,
                step_period: period,
                double_support: o.double_support.unwrap_or(base.double_support),
                apex_time: o
                    .apex_time
                    .unwrap_or(base.apex_time * period / base.step_period),
                apex_x: o
                    .apex_x
                    .unwrap_or(base.apex_x * stride / (2.0 * base.step_length)),
                apex_lift: o.apex_lift.unwrap_or(base.apex_lift),
                toe_off_angle: o.toe_off_angle.unwrap_or(base.toe_off_angle),
                heel_strike_angle: o.heel_strike_angle.unwrap_or(base.heel_strike_angle),
                heel_off_delay: o.heel_off_delay.unwrap_or(base.heel_off_delay),
                foot_model: FootModel::Rolling,
                ..base
            };
            model.with_gait(g).map_err(|e| rename(i, e))?;
            times.push(times[i - 1] + period);
            gaits.push(g);
        }
        // A landing foot rolls flat before the next step ends, so before
        // its own next stride begins.
        for i in 2..specs.len() - 1 {
            let (roll, next) = (gaits[i].double_support, gaits[i + 1].step_period);
            if roll >= next {
                return Err(Error::field(
                    format!("footsteps[{i}].gait.double_support"),
                    format!(
                        "must be shorter than the next step's period ({next} s): the foot \
                         landing here must be flat before its next stride, got {roll}"
                    ),
                ));
            }
        }
        Ok(Footsteps {
            steps,
            gaits,
            times,
        })
    }

    /// The footstep list `steps: N` implies (docs/model.md §12): both feet
    /// at 0, then `D_s, 2D_s, …, (N+2)D_s` and `(N+2)D_s` again, the left
    /// foot first, at `y = ±W/2`.
    pub fn of_steps(steps: usize, step_length: f64, step_width: f64) -> Vec<FootstepSpec> {
        let last = steps + 4;
        (0..=last)
            .map(|i| {
                let side = if i.is_multiple_of(2) {
                    Leg::Left
                } else {
                    Leg::Right
                };
                let k = match i {
                    0 => 0,
                    i if i == last => i - 2,
                    i => i - 1,
                };
                FootstepSpec {
                    side,
                    x: k as f64 * step_length,
                    y: match side {
                        Leg::Left => 0.5 * step_width,
                        Leg::Right => -0.5 * step_width,
                    },
                    z: 0.0,
                    yaw: 0.0,
                    gait: StepGait::default(),
                }
            })
            .collect()
    }

    pub fn footsteps(&self) -> &[Footstep] {
        &self.steps
    }

    /// Whether any footstep stands on a raised patch.
    pub fn has_patches(&self) -> bool {
        self.steps.iter().any(|s| s.z != 0.0)
    }

    /// `L`: the last footstep's index.
    pub fn last(&self) -> usize {
        self.steps.len() - 1
    }

    /// The gait of the step landing on footstep `i ≥ 2`.
    pub fn gait(&self, i: usize) -> &Gait {
        &self.gaits[i]
    }

    /// `t_i`, the landing time of footstep `i` (0 for the first two).
    pub fn time(&self, i: usize) -> f64 {
        self.times[i]
    }

    /// The landings that end the walk's start and begin its end phase
    /// (docs/model.md §12): `t_a`, `a = min(3, L)`, and `t_b`,
    /// `b = max(L − 1, a)`; on walks of fewer than four steps the steady
    /// part is the one instant `t_a`.
    pub fn phases(&self) -> (f64, f64) {
        let l = self.last();
        let a = l.min(3);
        (self.times[a], self.times[(l - 1).max(a)])
    }

    /// `t_e = t_L + T_{d,L}`.
    pub fn duration(&self) -> f64 {
        let l = self.last();
        self.times[l] + self.gaits[l].double_support
    }

    /// The heading between footsteps `a` and `b`, the later unwrapped to
    /// within half a turn of the earlier.
    pub fn mean_yaw(&self, a: usize, b: usize) -> f64 {
        let (ya, yb) = (self.steps[a].yaw, self.steps[b].yaw);
        0.5 * (ya + (ya + wrap(yb - ya)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Robot, Sampling};

    fn model() -> Model {
        Model::new(Robot::default(), Gait::default(), Sampling::default()).unwrap()
    }

    #[test]
    fn the_steps_list_lands_one_period_apart_and_ends_a_double_support_late() {
        let m = model();
        let specs = Footsteps::of_steps(3, 0.5, 0.2);
        assert_eq!(specs.len(), 8);
        let f = Footsteps::new(&m, &specs).unwrap();
        assert_eq!(f.last(), 7);
        let tc = m.gait.step_period;
        for i in 2..=7 {
            assert!((f.time(i) - (i - 1) as f64 * tc).abs() < 1e-12);
        }
        assert!((f.duration() - (6.0 * tc + m.gait.double_support)).abs() < 1e-12);
        assert_eq!(specs[6].x, 2.5);
        assert_eq!(specs[7].x, 2.5);
        assert!((f.gait(3).step_length - 0.5).abs() < 1e-15);
        assert!((f.gait(2).step_length - 0.25).abs() < 1e-15);
        assert!((f.gait(2).apex_x - 0.5 * m.gait.apex_x).abs() < 1e-15);
    }

    #[test]
    fn bad_plans_name_the_footstep() {
        let m = model();
        let base = Footsteps::of_steps(1, 0.5, 0.2);
        let field = |specs: &[FootstepSpec]| match Footsteps::new(&m, specs) {
            Err(Error::InvalidField { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(field(&base[..2]), "footsteps");
        assert!(Footsteps::new(&m, &base[..3]).is_ok());
        let mut s = base.clone();
        s[3].side = Leg::Left;
        assert_eq!(field(&s), "footsteps[3].side");
        let mut s = base.clone();
        s[4].yaw = f64::NAN;
        assert_eq!(field(&s), "footsteps[4].yaw");
        let mut s = base.clone();
        s[2].z = -0.05;
        assert_eq!(field(&s), "footsteps[2].z");
        let mut s = base.clone();
        s[4].z = 0.35;
        assert_eq!(field(&s), "footsteps[4].z");
        s[2].z = 0.2;
        assert!(Footsteps::new(&m, &s).is_ok());
        let mut s = base.clone();
        s[3].gait.double_support = Some(2.0);
        assert_eq!(field(&s), "footsteps[3].gait.double_support");
        let mut s = base.clone();
        s[1].gait.apex_lift = Some(0.1);
        assert_eq!(field(&s), "footsteps[1].gait");
    }

    #[test]
    fn headings_unwrap_along_each_foot() {
        assert!((wrap(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap(-PI) - PI).abs() < 1e-12);
        let m = model();
        let mut s = Footsteps::of_steps(1, 0.5, 0.2);
        s[2].yaw = 3.0;
        s[4].yaw = -3.0;
        let f = Footsteps::new(&m, &s).unwrap();
        assert!((f.footsteps()[4].yaw - (2.0 * PI - 3.0)).abs() < 1e-12);
    }
}
