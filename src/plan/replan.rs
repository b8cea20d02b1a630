//! Replanning a footstep walk from the robot's measured state
//! (docs/model.md §12, *Replanning*): the continuation's hip from the
//! measured hip to rest, optimised on the continuation's 3-D margin, with
//! the walk's stage, feet and optimised hip kept between calls of one walk.

use crate::model::error::{Error, Result};
use crate::model::footsteps::{wrap, Footsteps};
use crate::motion::foot::{Side, KNOT_TOLERANCE};
use crate::motion::hip::HipTrajectory;
use crate::motion::sway::Sway;
use crate::plan::footsteps::{FootstepWalk, Rejoin};
use crate::plan::optimise::{optimise_continuation, Continuation, Guess, Options, Status};
use crate::plan::search::Stop;
use crate::plan::spatial::{SpatialInstant, SpatialStage};
use crate::plan::walk::{Instant, Piecewise, WalkReport};
use serde::Serialize;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

/// The hip measured at `t` (s) in the walk's world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    pub t: f64,
    /// `(x, ẋ, ẍ)` and `(y, ẏ, ÿ)` (m, m/s, m/s²).
    pub x: [f64; 3],
    pub y: [f64; 3],
    /// m
    pub z: f64,
    /// `(ψ, ψ̇)` (rad, rad/s).
    pub yaw: [f64; 2],
}

/// A continuation's hip `(x_h, y_h)` as its knots' values and slopes: the
/// C² cubic exactly, and the next call's warm start.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ContinuationHip {
    /// s
    pub t: Vec<f64>,
    /// m
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// m/s
    pub dx: Vec<f64>,
    pub dy: Vec<f64>,
    /// The rows of the continuation's last QP that were active there
    /// (opaque keys of an instant and a half-plane or leg): a warm start
    /// that names them lets the next call's first QP start from them.
    pub active: Vec<u64>,
}

impl ContinuationHip {
    fn of([px, py]: &[Piecewise; 2], active: Vec<u64>) -> ContinuationHip {
        let t = px.knots().to_vec();
        let (x, dx) = t.iter().map(|&s| (px.eval(s).v, px.eval(s).d)).unzip();
        let (y, dy) = t.iter().map(|&s| (py.eval(s).v, py.eval(s).d)).unzip();
        ContinuationHip {
            t,
            x,
            y,
            dx,
            dy,
            active,
        }
    }

    /// Checks a warm start (field `from.warm_start`): equal lengths, at
    /// least two knots, increasing finite times, finite values.
    pub fn check(&self) -> Result<()> {
        let field = |reason: String| Err(Error::field("from.warm_start", reason));
        let n = self.t.len();
        if n < 2
            || [&self.x, &self.y, &self.dx, &self.dy]
                .iter()
                .any(|v| v.len() != n)
        {
            return field(format!(
                "must give t, x, y, dx and dy of one length, at least 2 (a previous answer's \
                 hip), got {n} times"
            ));
        }
        let values = [&self.t, &self.x, &self.y, &self.dx, &self.dy];
        if values.iter().any(|v| v.iter().any(|x| !x.is_finite())) {
            return field("must hold finite numbers".into());
        }
        if self.t.windows(2).any(|w| w[1] <= w[0]) {
            return field("t must increase".into());
        }
        Ok(())
    }

    fn pieces(&self) -> [Piecewise; 2] {
        [
            Piecewise::hermite(&self.t, &self.x, &self.dx),
            Piecewise::hermite(&self.t, &self.y, &self.dy),
        ]
    }
}

/// Where and by how much the best continuation leaves the support
/// polygon when no continuation of the family stays inside.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Deficit {
    /// s
    pub time: f64,
    /// m, negative
    pub margin: f64,
}

/// A replan's answer (docs/api.md `replan`).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Replanned {
    /// The continuation's report on `[t, t_e]`.
    pub walk: WalkReport,
    /// Whether the continuation's margin is positive at every instant.
    pub capturable: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deficit: Option<Deficit>,
    pub hip: ContinuationHip,
    pub status: Status,
    /// Whether the walk's stage and optimised hip were kept from an
    /// earlier call of the same walk.
    pub kept: bool,
}

/// What a replan keeps between calls of one walk: the stage, the walk
/// with its optimised hip (the plan the robot follows), and the steady hip
/// and sway it was planned from.
#[derive(Debug, Clone)]
pub struct Reference {
    pub stage: SpatialStage,
    pub walk: FootstepWalk,
    pub steady: (HipTrajectory, Sway),
    /// The walk's instants, which continuations share past their rejoin.
    instants: Vec<(Instant, SpatialInstant)>,
}

impl Reference {
    pub fn new(stage: SpatialStage, walk: FootstepWalk, steady: (HipTrajectory, Sway)) -> Self {
        let instants = walk.spatial_instants();
        // Found here, so that every continuation (a clone) carries them.
        walk.swing_clearances();
        Reference {
            stage,
            walk,
            steady,
            instants,
        }
    }
}

/// The walks kept for replanning, most recent last.
pub struct References {
    kept: Mutex<VecDeque<(String, Arc<Reference>)>>,
    capacity: usize,
    hits: AtomicU64,
    misses: AtomicU64,
}

impl References {
    pub fn new(capacity: usize) -> References {
        References {
            kept: Mutex::new(VecDeque::new()),
            capacity,
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
        }
    }

    /// The walk kept under `key`, or `build`'s, kept from now on; and
    /// whether it was kept. Two calls building one walk at once both build
    /// it (the same answer).
    pub fn get_or_build(
        &self,
        key: String,
        build: impl FnOnce() -> Result<Reference>,
    ) -> Result<(Arc<Reference>, bool)> {
        let found = {
            let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
            let at = kept.iter().position(|(k, _)| *k == key);
            at.and_then(|i| kept.remove(i))
                .inspect(|entry| kept.push_back(entry.clone()))
        };
        if let Some((_, r)) = found {
            self.hits.fetch_add(1, Ordering::Relaxed);
            return Ok((r, true));
        }
        self.misses.fetch_add(1, Ordering::Relaxed);
        let r = Arc::new(build()?);
        let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        if !kept.iter().any(|(k, _)| *k == key) {
            kept.push_back((key, r.clone()));
            while kept.len() > self.capacity {
                kept.pop_front();
            }
        }
        Ok((r, false))
    }

    /// `(hits, misses)` so far.
    pub fn counts(&self) -> (u64, u64) {
        (
            self.hits.load(Ordering::Relaxed),
            self.misses.load(Ordering::Relaxed),
        )
    }
}

/// The walks this process keeps (16 of them).
pub fn references() -> &'static References {
    static KEPT: OnceLock<References> = OnceLock::new();
    KEPT.get_or_init(|| References::new(16))
}

/// The continuation of `reference`'s walk from the measured state `from`
/// (docs/model.md §12, *Replanning*), started from `warm` (a previous
/// answer's hip) when given, else from the walk's optimised hip.
pub fn replan(
    reference: &Reference,
    from: &Measured,
    warm: Option<&ContinuationHip>,
    options: &Options,
    series: bool,
    stop: Stop,
) -> Result<(Replanned, FootstepWalk)> {
    let walk = &reference.walk;
    let model = walk.model();
    let (te, tc) = (walk.duration(), model.gait.step_period);
    let t = from.t;
    let last = te - tc / 8.0;
    if !(0.0..=last).contains(&t) {
        return Err(Error::field(
            "from.t",
            format!("must lie in the walk, from 0 to t_e − T_c/8 = {last:.4} s, got {t}"),
        ));
    }
    let (z, yaw) = (walk.hip_lift(t), walk.trunk_yaw(t));
    let rejoin = Rejoin {
        from: t,
        to: (t + 0.5 * tc).min(te),
        lift: [from.z - model.gait.hip_height - z.v, 0.0, 0.0],
        yaw: [wrap(from.yaw[0] - yaw.v), from.yaw[1] - yaw.d, 0.0],
    };
    let moved = walk.clone().with_rejoin(rejoin);
    // The legs must reach the feet from the measured hip.
    let at = |v: [f64; 3]| Piecewise::hermite(&[t, te], &[v[0], v[0]], &[0.0, 0.0]);
    moved
        .clone()
        .with_hip([at(from.x), at(from.y)])
        .sample(t, Side::Right)
        .map_err(|e| match e {
            Error::InvalidField { reason, .. } => {
                Error::field("from.hip", format!("no leg reaches its foot: {reason}"))
            }
            e => e,
        })?;
    let guess = match warm {
        Some(w) => {
            w.check()?;
            let (a, b) = (w.t[0], w.t[w.t.len() - 1]);
            if a > t + KNOT_TOLERANCE || (b - te).abs() > KNOT_TOLERANCE {
                return Err(Error::field(
                    "from.warm_start",
                    format!(
                        "must cover the continuation from t = {t} to t_e = {te:.4} s, covers \
                         [{a}, {b}]"
                    ),
                ));
            }
            (w.pieces(), &w.active[..])
        }
        None => (walk.hip_pieces().clone(), &[][..]),
    };
    let shared = moved.continuation_instants(t, &reference.instants);
    let instants = shared.all();
    let guess = Guess {
        hip: &guess.0,
        rows: guess.1,
        instants: &instants,
        first_instant: shared.first,
    };
    let Continuation {
        walk: continuation,
        status,
        rows,
        report,
    } = optimise_continuation(
        &reference.stage,
        moved,
        (t, [from.x, from.y]),
        guess,
        options,
        series,
        stop,
    )?;
    let whole = &report.margin.whole;
    let capturable = whole.min > 0.0;
    let deficit = (!capturable).then_some(Deficit {
        time: whole.min_time,
        margin: whole.min,
    });
    let replanned = Replanned {
        hip: ContinuationHip::of(continuation.hip_pieces(), rows),
        walk: report,
        capturable,
        deficit,
        status,
        kept: false,
    };
    Ok((replanned, continuation))
}

/// Footstep changes between the plan a walk follows and a replan's
/// (docs/model.md §12, *Replanning*): every footstep before the one the
/// step at `t` lands on stays, and that one too unless `t` is in the
/// step's double support.
pub fn check_changes(planned: &Footsteps, now: &Footsteps, t: f64) -> Result<()> {
    let l = planned.last();
    let i = (2..=l).find(|&i| t < planned.time(i)).unwrap_or(l);
    let swinging = t >= planned.time(i - 1) + planned.gait(i).double_support;
    let fixed = if swinging { i + 1 } else { i };
    if now.last() + 1 < fixed {
        return Err(Error::field(
            "footsteps",
            format!("must keep the {fixed} footsteps the walk has stood on by t = {t} s"),
        ));
    }
    for j in 0..fixed {
        let same = planned.footsteps()[j] == now.footsteps()[j]
            && (j < 2 || planned.gait(j) == now.gait(j));
        if !same {
            let reason = if j == i {
                format!(
                    "is where the foot in the air at t = {t} s is bound: it may change only in \
                     the step's double support, before {:.4} s",
                    planned.time(i - 1) + planned.gait(i).double_support
                )
            } else {
                format!("was stood on by t = {t} s: it cannot change")
            };
            return Err(Error::field(format!("footsteps[{j}]"), reason));
        }
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::error::Leg;
    use crate::plan::footsteps::tests_support::*;
    use crate::plan::optimise::optimise_footstep_walk;

    /// docs/api.md's footstep example optimised: the plan a robot follows.
    pub(crate) fn planned() -> Reference {
        let (model, lateral, hip, sway) = fig8();
        let stage = SpatialStage::new(&model, &lateral).unwrap();
        let specs = along(
            &[
                (0.3, 0.0, StepGait::default()),
                (0.3, 0.0, StepGait::default()),
                (0.3, 0.3, StepGait::default()),
                (0.3, 0.3, StepGait::default()),
                (0.0, 0.3, StepGait::default()),
            ],
            0.2,
        );
        let walk = walk_of(&model, &lateral, &specs, &hip, &sway);
        let (walk, _) =
            optimise_footstep_walk(&stage, walk, &Options::default(), &|| false).unwrap();
        Reference::new(stage, walk, (hip, sway))
    }

    /// The plan's state at `t`, moved by `dx`, `dv` in x and y.
    pub(crate) fn on_plan(r: &Reference, t: f64, dx: f64, dv: f64) -> Measured {
        let [x, y] = r.walk.hip(t);
        let yaw = r.walk.trunk_yaw(t);
        Measured {
            t,
            x: [x.v + dx, x.d + dv, x.dd],
            y: [y.v + dx, y.d + dv, y.dd],
            z: r.walk.model().gait.hip_height + r.walk.hip_lift(t).v,
            yaw: [yaw.v, yaw.d],
        }
    }

    /// Mid single support of the step landing on footstep 4.
    pub(crate) fn mid_single_support(r: &Reference) -> f64 {
        let p = r.walk.plan();
        let start = p.time(3) + p.gait(4).double_support;
        0.5 * (start + p.time(4))
    }

    /// The linearisation dispatched on this processor (AVX where it has it)
    /// gives the portable build's bits at every instant of a footstep walk.
    #[test]
    fn the_dispatched_linearisation_is_the_portable_ones_bits() {
        let r = planned();
        for (_, inst) in r.walk.spatial_instants() {
            let [x, y] = r.walk.hip(inst.t);
            let fast = r.stage.linearise_at(&inst, x, y).unwrap();
            let portable = r.stage.linearise_at_body(&inst, x, y).unwrap();
            assert_eq!(format!("{fast:?}"), format!("{portable:?}"));
        }
    }

    #[test]
    fn a_continuation_builds_only_the_instants_its_rejoin_moves() {
        let r = planned();
        let tc = r.walk.model().gait.step_period;
        for t in [0.0, mid_single_support(&r)] {
            let moved = r.walk.clone().with_rejoin(Rejoin {
                from: t,
                to: t + 0.5 * tc,
                lift: [0.01, 0.02, 0.1],
                yaw: [0.05, 0.1, 0.0],
            });
            let built = moved.spatial_instants_from(t);
            let shared = moved.continuation_instants(t, &r.instants);
            let (first, shared) = (shared.first, shared.all());
            assert_eq!(format!("{built:?}"), format!("{shared:?}"), "from {t}");
            // The first keeps its walk's index: the last at or before t.
            let before = r.instants.iter().filter(|(i, _)| i.t <= t).count();
            assert_eq!(first, if t > 0.0 { before - 1 } else { 0 });
            // The rejoin does move the instants it spans.
            let unmoved = r.walk.spatial_instants_from(t);
            assert_ne!(format!("{unmoved:?}"), format!("{built:?}"));
        }
    }

    #[test]
    fn a_continuation_joins_the_measured_state_c2_and_keeps_the_plans_margin_on_it() {
        let r = planned();
        let t = mid_single_support(&r);
        let plan = r.walk.evaluate_from(&r.stage, t, false).unwrap();
        let from = on_plan(&r, t, 0.0, 0.0);
        let (out, cont) = replan(&r, &from, None, &Options::default(), false, &|| false).unwrap();
        let [x, y] = cont.hip(t);
        for (j, m) in [(x, from.x), (y, from.y)] {
            assert!((j.v - m[0]).abs() < 1e-9 && (j.d - m[1]).abs() < 1e-9);
            assert!((j.dd - m[2]).abs() < 1e-7, "{} vs {}", j.dd, m[2]);
        }
        for p in cont.hip_pieces() {
            let k = p.knots();
            for (i, &at) in k.iter().enumerate().take(k.len() - 1).skip(1) {
                let (a, b) = (p.eval_segment(i - 1, at), p.eval_segment(i, at));
                for (u, v) in [(a.v, b.v), (a.d, b.d), (a.dd, b.dd)] {
                    assert!((u - v).abs() < 1e-8, "at {at}: {u} vs {v}");
                }
            }
        }
        let (got, want) = (out.walk.margin.whole.min, plan.margin.whole.min);
        assert!((got - want).abs() < 1e-3, "{got} vs the plan's {want}");
        assert!(out.capturable && out.deficit.is_none());
        assert_eq!(out.walk.series, None);
        assert_eq!(out.walk.margin.whole.from, t);
        // The warm start from this answer gives the same continuation.
        let warm = replan(
            &r,
            &from,
            Some(&out.hip),
            &Options::default(),
            false,
            &|| false,
        )
        .unwrap()
        .0;
        assert!((warm.walk.margin.whole.min - got).abs() < 1e-6);
        // The rows of its last QP, the first QP's guess, change only where
        // the QP starts: without them the answer is the same.
        assert!(!out.hip.active.is_empty());
        let mut bare = out.hip.clone();
        bare.active.clear();
        let cold = replan(&r, &from, Some(&bare), &Options::default(), false, &|| {
            false
        })
        .unwrap()
        .0;
        assert_eq!(cold.hip.t, warm.hip.t);
        for (a, b) in [(&cold.hip.x, &warm.hip.x), (&cold.hip.y, &warm.hip.y)] {
            let d = a
                .iter()
                .zip(b)
                .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
            assert!(d < 1e-9, "the guess moved the hip by {d} m");
        }
    }

    #[test]
    fn the_height_and_heading_start_as_measured_and_rejoin_the_walk_within_half_a_step() {
        let r = planned();
        let t = mid_single_support(&r);
        let mut from = on_plan(&r, t, 0.0, 0.0);
        from.z -= 0.01;
        from.yaw[0] += 0.05;
        from.yaw[1] -= 0.1;
        let (_, cont) = replan(&r, &from, None, &Options::default(), true, &|| false).unwrap();
        let z = |t: f64| r.walk.model().gait.hip_height + cont.hip_lift(t).v;
        assert!((z(t) - from.z).abs() < 1e-12);
        let yaw = cont.trunk_yaw(t);
        assert!((yaw.v - from.yaw[0]).abs() < 1e-12 && (yaw.d - from.yaw[1]).abs() < 1e-12);
        let back = t + 0.5 * r.walk.model().gait.step_period;
        for s in [back, back + 0.1] {
            assert!((cont.hip_lift(s).v - r.walk.hip_lift(s).v).abs() < 1e-12);
            let (a, b) = (cont.trunk_yaw(s), r.walk.trunk_yaw(s));
            assert!((a.v - b.v).abs() < 1e-12 && (a.d - b.d).abs() < 1e-12);
        }
        // The offsets are C² at t: the quintic's own rates.
        let h = 1e-6;
        let fd = (cont.trunk_yaw(t + h).v - cont.trunk_yaw(t).v) / h;
        assert!((fd - from.yaw[1]).abs() < 1e-4, "{fd}");
    }

    /// A replan reports its continuation from the SQP's last
    /// linearisations: the same report, bit for bit, as evaluating the
    /// continuation afresh, on the plan and off it, and warm-started from
    /// that answer (which converges where it starts, so its report is the
    /// one made beside the first step).
    #[test]
    fn a_replans_report_is_its_continuations_evaluation() {
        let r = planned();
        let t = mid_single_support(&r);
        for (dx, dv) in [(0.0, 0.0), (0.02, 0.1)] {
            let from = on_plan(&r, t, dx, dv);
            let (first, _) =
                replan(&r, &from, None, &Options::default(), false, &|| false).unwrap();
            for warm in [None, Some(&first.hip)] {
                let (out, cont) =
                    replan(&r, &from, warm, &Options::default(), false, &|| false).unwrap();
                let fresh = cont.evaluate_from(&r.stage, t, false).unwrap();
                assert_eq!(
                    format!("{:?}", out.walk),
                    format!("{fresh:?}"),
                    "{dx} m off, warm {}",
                    warm.is_some()
                );
            }
        }
    }

    #[test]
    fn two_centimetres_and_a_tenth_of_a_metre_per_second_off_the_plan_stay_stable() {
        let r = planned();
        let t = mid_single_support(&r);
        for (dx, dv) in [(0.02, 0.1), (-0.02, -0.1)] {
            let from = on_plan(&r, t, dx, dv);
            let (out, _) = replan(&r, &from, None, &Options::default(), false, &|| false).unwrap();
            let m = out.walk.margin.whole.min;
            assert!(m > 0.0 && out.capturable, "{dx} m, {dv} m/s off: {m}");
        }
    }

    #[test]
    fn bad_states_and_changes_name_the_field() {
        let r = planned();
        let field =
            |from: Measured| match replan(&r, &from, None, &Options::default(), false, &|| false) {
                Err(Error::InvalidField { field, .. }) => field,
                other => panic!("{:?}", other.map(|o| o.0.capturable)),
            };
        let t = mid_single_support(&r);
        let te = r.walk.duration();
        assert_eq!(
            field(Measured {
                t: te,
                ..on_plan(&r, t, 0.0, 0.0)
            }),
            "from.t"
        );
        assert_eq!(
            field(Measured {
                t: -0.1,
                ..on_plan(&r, t, 0.0, 0.0)
            }),
            "from.t"
        );
        let mut high = on_plan(&r, t, 0.0, 0.0);
        high.z += 0.3;
        assert_eq!(field(high), "from.hip");
        // The foot in the air keeps its target; later footsteps may move.
        let plan = r.walk.plan();
        let model = r.walk.model();
        let specs = |f: &dyn Fn(usize, &mut crate::model::footsteps::FootstepSpec)| {
            let list: Vec<_> = plan
                .footsteps()
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let mut spec = crate::model::footsteps::FootstepSpec {
                        side: s.side,
                        x: s.x,
                        y: s.y,
                        z: s.z,
                        yaw: s.yaw,
                        gait: StepGait::default(),
                    };
                    f(i, &mut spec);
                    spec
                })
                .collect();
            Footsteps::new(model, &list).unwrap()
        };
        let moved = |k: usize| {
            specs(&|i, s| {
                if i == k {
                    s.x += 0.02
                }
            })
        };
        let named = |now: &Footsteps, t: f64| match check_changes(plan, now, t) {
            Err(Error::InvalidField { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(named(&moved(4), t), "footsteps[4]");
        assert_eq!(named(&moved(2), t), "footsteps[2]");
        assert!(check_changes(plan, &moved(5), t).is_ok());
        // In the step's double support its target may still change.
        let ds = plan.time(3) + 0.5 * plan.gait(4).double_support;
        assert!(check_changes(plan, &moved(4), ds).is_ok());
        assert_eq!(plan.footsteps()[4].side, Leg::Left);
    }
}

#[cfg(test)]
mod figures {
    use super::tests::*;
    use super::*;

    #[test]
    #[ignore = "prints the replan figures"]
    fn print_replans() {
        let r = planned();
        let t = mid_single_support(&r);
        let plan = r.walk.evaluate_from(&r.stage, t, false).unwrap();
        println!(
            "plan from t = {t:.4}: {:.2} mm",
            1e3 * plan.margin.whole.min
        );
        let o = Options::default();
        let on = on_plan(&r, t, 0.0, 0.0);
        let first = replan(&r, &on, None, &o, false, &|| false).unwrap().0;
        let clock = std::time::Instant::now();
        let n = r.walk.spatial_instants_from(t).len();
        println!("{n} instants from t: {:?}", clock.elapsed());
        let clock = std::time::Instant::now();
        r.walk.evaluate_from(&r.stage, t, false).unwrap();
        println!("evaluate from t: {:?}", clock.elapsed());
        for (label, from, warm) in [
            ("on plan", on, None),
            ("on plan, warm", on, Some(&first.hip)),
            ("+2 cm, +0.1 m/s", on_plan(&r, t, 0.02, 0.1), None),
            ("-2 cm, -0.1 m/s", on_plan(&r, t, -0.02, -0.1), None),
        ] {
            let clock = std::time::Instant::now();
            let (out, _) = replan(&r, &from, warm, &o, false, &|| false).unwrap();
            println!(
                "{label}: {:.2} mm, {:?}, {:?}",
                1e3 * out.walk.margin.whole.min,
                out.status,
                clock.elapsed()
            );
        }
    }
}
