//! Whole walks: continuity at every junction, rest at both ends, and the
//! steady steps being the core's steady period, shifted.

use gaitplan::motion::foot::{FootPhase, FootTrajectory, Side};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::plan::walk::Walk;
use gaitplan::{Gait, HipKnots, Model, Preset, Robot, Sampling, Stage};

fn model(preset: Preset) -> Model {
    Model::new(Robot::default(), preset.gait(), Sampling::default()).unwrap()
}

const HIP: HipKnots = HipKnots {
    x_sd: 0.17,
    x_ed: 0.30,
};

fn walk(m: &Model, steps: usize) -> Walk {
    Walk::new(m, &HipTrajectory::two_knot(&m.gait, HIP), steps)
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
}

#[test]
fn hip_is_c2_across_every_junction_and_knot() {
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset);
        let w = walk(&m, 3);
        let steady = HipTrajectory::two_knot(&m.gait, HIP);
        let tc = m.gait.step_period;
        let (start, end) = w.transitions();
        // Junctions: the transition's own limit equals the steady hip's
        // state there (walk time t is core time t − T_c).
        let s = start.eval_segment(2, start.knots()[3]);
        let c = steady.eval(start.knots()[3] - tc);
        let e = end.eval_segment(0, end.knots()[0]);
        let ce = steady.eval(end.knots()[0] - tc);
        for (a, b) in [(s, c), (e, ce)] {
            close(a.v, b.v, 1e-12, "junction x");
            close(a.d, b.d, 1e-10, "junction velocity");
            close(a.dd, b.dd, 1e-9, "junction acceleration");
        }
        // Inner knots of both transitions.
        for p in [start, end] {
            let k = p.knots();
            for (i, &t) in k.iter().enumerate().take(3).skip(1) {
                let (l, r) = (p.eval_segment(i - 1, t), p.eval_segment(i, t));
                close(l.v, r.v, 1e-12, "knot x");
                close(l.d, r.d, 1e-10, "knot velocity");
                close(l.dd, r.dd, 1e-9, "knot acceleration");
            }
        }
        // Through `Walk::hip` itself: a step of h across each junction
        // changes x, ẋ, ẍ by O(h) only.
        let h = 1e-7;
        for t in [0.0, 2.0 * tc, 5.0 * tc] {
            let (a, b) = (w.hip(t - h), w.hip(t + h));
            close(a.v, b.v, 1e-6, "x across");
            close(a.d, b.d, 1e-5, "velocity across");
            close(a.dd, b.dd, 1e-4, "acceleration across");
        }
    }
}

#[test]
fn walk_starts_and_ends_at_rest_with_feet_flat_side_by_side() {
    let m = model(Preset::PaperFig7);
    let w = walk(&m, 2);
    let te = w.duration();
    close(te, 5.0 * 0.9 + 0.18, 1e-12, "duration");
    for (t, side, x_feet) in [(0.0, Side::Right, 0.0), (te, Side::Left, 4.0 * 0.5)] {
        let hip = w.hip(t);
        assert_eq!(hip.d, 0.0, "hip velocity at rest");
        close(hip.dd, 0.0, 1e-9, "hip acceleration at rest");
        let f = &m.robot.foot;
        close(
            hip.v,
            x_feet + 0.5 * (f.toe_length - f.heel_length),
            1e-12,
            "hip above the soles",
        );
        for foot in w.feet(t, side) {
            close(foot.ankle.x.v, x_feet, 1e-12, "foot x");
            close(foot.ankle.z.v, f.ankle_height, 1e-12, "foot z");
            close(foot.angle.v, 0.0, 1e-12, "foot flat");
            for v in [foot.ankle.x.d, foot.ankle.z.d, foot.angle.d] {
                close(v, 0.0, 1e-12, "foot at rest");
            }
        }
    }
    // Just outside the walk the robot stands still.
    for t in [-0.5, te + 0.5] {
        let hip = w.hip(t);
        assert_eq!((hip.d, hip.dd), (0.0, 0.0));
        close(hip.v, w.hip(t.clamp(0.0, te)).v, 1e-12, "hip stays put");
    }
    for foot in w.feet(te + 0.5, Side::Right) {
        assert!(matches!(
            foot.phase,
            FootPhase::RestBefore | FootPhase::RestAfter
        ));
        assert_eq!(foot.ankle.x.v, 2.0);
    }
}

#[test]
fn feet_are_continuous_at_every_step_boundary_and_steady_at_the_junctions() {
    let m = model(Preset::PaperFig7);
    let n = 3;
    let w = walk(&m, n);
    let g = &m.gait;
    let tc = g.step_period;
    for j in 0..=n + 3 {
        for t in [j as f64 * tc, j as f64 * tc + g.double_support] {
            let (l, r) = (w.feet(t, Side::Left), w.feet(t, Side::Right));
            for k in 0..2 {
                let (a, b) = (l[k], r[k]);
                for (x, y) in [
                    (a.ankle.x, b.ankle.x),
                    (a.ankle.z, b.ankle.z),
                    (a.angle, b.angle),
                ] {
                    close(x.v, y.v, 1e-12, "foot position across a boundary");
                    close(x.d, y.d, 1e-9, "foot velocity across a boundary");
                }
            }
        }
    }
    // At both junctions the limit from the steady side is the steady gait's
    // (core step 0, whose first foot is the rear one); walk step j has its
    // rear foot (left for even j) at (j − 1)·D_s. From the other side a half
    // stride starts or ends, and only its accelerations differ (docs/model.md §4:
    // every stride starts and stops with an acceleration jump).
    let ft = FootTrajectory::new(&m.robot, g);
    for (j, side) in [(2usize, Side::Right), (n + 1, Side::Left)] {
        let tau = if side == Side::Right { 0.0 } else { tc };
        let t = j as f64 * tc + tau;
        let walk_feet = w.feet(t, side);
        let core = gaitplan::motion::dynamics::steady_feet(&m, &ft, tau, side);
        let (rear, front) = if j % 2 == 0 { (0, 1) } else { (1, 0) };
        for (a, b) in [(walk_feet[rear], core[0]), (walk_feet[front], core[1])] {
            let x0 = (j as f64 - 1.0) * g.step_length;
            close(a.ankle.x.v, b.ankle.x.v + x0, 1e-12, "x");
            for (x, y) in [
                (a.ankle.x, b.ankle.x),
                (a.ankle.z, b.ankle.z),
                (a.angle, b.angle),
            ] {
                close(x.d, y.d, 1e-12, "velocity");
                close(x.dd, y.dd, 1e-12, "acceleration");
            }
            close(a.ankle.z.v, b.ankle.z.v, 1e-12, "z");
            close(a.angle.v, b.angle.v, 1e-12, "angle");
            assert_eq!(a.phase, b.phase);
        }
    }
}

#[test]
fn steady_steps_equal_the_core_evaluation_shifted() {
    for (preset, th) in [
        (Preset::PaperFig7, 0.0),
        (Preset::PaperFig8, 0.0),
        (Preset::PaperFig7, 0.05),
    ] {
        let gait = Gait {
            heel_off_delay: th,
            ..preset.gait()
        };
        let m = Model::new(Robot::default(), gait, Sampling::default()).unwrap();
        let steps = 3;
        let hip = HipTrajectory::two_knot(&m.gait, HIP);
        let core = Stage::new(&m).evaluate(&hip, true).unwrap();
        let cs = core.series.unwrap();
        let rep = Walk::new(&m, &hip, steps).evaluate(true).unwrap();
        let ws = rep.series.unwrap();
        let n = m.samples;
        let (tc, d) = (m.gait.step_period, m.gait.step_length);
        for i in 0..steps {
            let t0 = (i as f64 + 2.0) * tc;
            let x0 = (i as f64 + 1.0) * d;
            // The core's last sample is T_c from the left; the walk's sample
            // there is the next step's right limit, so compare 0..N.
            for s in 0..n {
                let k = (i + 2) * n + s;
                let c = |v: &Vec<f64>| v[s];
                let wv = |v: &Vec<f64>| v[k];
                close(wv(&ws.t), c(&cs.t) + t0, 1e-9, "t");
                close(wv(&ws.zmp_x), c(&cs.zmp_x) + x0, 1e-9, "zmp");
                close(wv(&ws.region_min), c(&cs.region_min) + x0, 1e-9, "x_min");
                close(wv(&ws.region_max), c(&cs.region_max) + x0, 1e-9, "x_max");
                close(wv(&ws.margin), c(&cs.margin), 1e-9, "margin");
                close(wv(&ws.hip_x), c(&cs.hip_x) + x0, 1e-9, "hip");
                let (rear, front) = if i % 2 == 0 {
                    (&ws.left, &ws.right)
                } else {
                    (&ws.right, &ws.left)
                };
                close(rear.x[k], cs.left.x[s] + x0, 1e-9, "rear x");
                close(front.x[k], cs.right.x[s] + x0, 1e-9, "front x");
                close(rear.angle[k], cs.left.angle[s], 1e-9, "rear angle");
                close(front.z[k], cs.right.z[s], 1e-9, "front z");
                let (jr, jf) = if i % 2 == 0 {
                    (&ws.joints.left_knee, &ws.joints.right_knee)
                } else {
                    (&ws.joints.right_knee, &ws.joints.left_knee)
                };
                close(jr[k], cs.joints.left_knee[s], 1e-9, "rear knee");
                close(jf[k], cs.joints.right_knee[s], 1e-9, "front knee");
            }
        }
        let st = &rep.margin.steady;
        close(st.min, core.margin.min, 1e-12, "steady margin");
        close(
            st.min_time,
            core.margin.min_time + 2.0 * tc,
            1e-9,
            "min time",
        );
        assert_eq!(st.min_kind, core.margin.min_kind);
        assert_eq!(st.events.len(), steps * core.margin.events.len());
        for (a, b) in st.events.iter().zip(&core.margin.events) {
            close(*a, b + 2.0 * tc, 1e-9, "event");
        }
        let w = &rep.margin;
        let phases = [w.start.min, w.steady.min, w.end.min];
        close(
            w.whole.min,
            phases.iter().copied().fold(f64::INFINITY, f64::min),
            0.0,
            "whole",
        );
        close(w.whole.to, rep.duration, 0.0, "whole covers the walk");
    }
}

#[test]
fn steps_are_validated_and_reported() {
    let body = |steps: &str| {
        format!(
            r#"{{"preset": "paper-fig8", "hip": {{"x_sd": 0.2, "x_ed": 0.3}}, "steps": {steps}}}"#
        )
    };
    for bad in ["0", "1001", "-3", "2.5"] {
        let e = gaitplan::api::evaluate_json(body(bad).as_bytes()).unwrap_err();
        assert_eq!(e.code(), "invalid_field", "steps {bad}");
        assert_eq!(e.field_name(), Some("steps"), "steps {bad}");
    }
    let r = gaitplan::api::evaluate_json(body("1").as_bytes()).unwrap();
    let w = r.walk.expect("walk requested");
    assert_eq!(w.steps, 1);
    assert!(w.series.is_none());
    let none = gaitplan::api::evaluate_json(body("null").as_bytes()).unwrap();
    assert!(none.walk.is_none());
    // The steady numbers are those of the plain evaluation.
    close(w.margin.steady.min, r.margin.min, 1e-12, "steady");
}

#[test]
fn walk_margins_do_not_depend_on_dt() {
    // As for the steady period (docs/model.md §7), contact switches and one-sided
    // phase limits carry the minimum, so a coarse dt that does not even
    // divide T_d (t_e is then appended as the last sample) finds the same
    // margins; only the means, which are over samples, change.
    let margins = |dt: f64| {
        let m = Model::new(
            Robot::default(),
            Preset::PaperFig7.gait(),
            Sampling {
                dt,
                ..Sampling::default()
            },
        )
        .unwrap();
        let r = walk(&m, 2).evaluate(false).unwrap().margin;
        [r.start, r.steady, r.end, r.whole]
    };
    for (fine, coarse) in margins(0.005).iter().zip(margins(0.3)) {
        close(fine.min, coarse.min, 1e-12, "margin");
        close(fine.min_time, coarse.min_time, 1e-12, "time");
        assert_eq!(fine.min_kind, coarse.min_kind);
        assert_eq!(fine.events, coarse.events);
    }
}
