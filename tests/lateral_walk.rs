//! Whole walks with the lateral plane (docs/model.md §11, docs/walk.md): the
//! walk's `y_h` from rest to the steady sway and back, C² everywhere, and
//! the walk's 3-D evaluation and actuators, whose steady steps are the
//! steady period's.

use gaitplan::api::{evaluate_json, optimise_json, plan_answer_json};
use gaitplan::export::Motion;
use gaitplan::model::jet::Jet;
use gaitplan::model::lateral::{Lateral, LateralKnots, LateralSpec, LinkOverrides};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::motion::spatial_dynamics::joint_axes;
use gaitplan::motion::sway::Sway;
use gaitplan::plan::spatial::SpatialStage;
use gaitplan::plan::walk::Walk;
use gaitplan::{HipKnots, Model, Preset, Robot, Sampling};
use serde_json::Value;

const HIP: HipKnots = HipKnots {
    x_sd: 0.17,
    x_ed: 0.325,
};
const SWAY: LateralKnots = LateralKnots {
    y_s: -0.025,
    y_e: 0.03,
};

fn model(preset: Preset) -> Model {
    Model::new(Robot::default(), preset.gait(), Sampling::default()).unwrap()
}

fn lateral(m: &Model) -> Lateral {
    Lateral::new(&m.robot, LateralSpec::default(), LinkOverrides::default()).unwrap()
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
}

/// Two jets equal: values, rates and accelerations.
fn same_jet(l: Jet, r: Jet, what: &str) {
    close(l.v, r.v, 1e-9, &format!("{what} value"));
    close(l.d, r.d, 1e-6, &format!("{what} rate"));
    close(l.dd, r.dd, 1e-4, &format!("{what} acceleration"));
}

#[test]
fn the_walks_sway_rests_at_both_ends_and_is_c2_at_every_join() {
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset);
        let g = &m.gait;
        let (tc, td) = (g.step_period, g.double_support);
        let steady = Sway::two_knot(g, SWAY);
        for steps in [1, 2, 6] {
            let walk = Walk::new(&m, &HipTrajectory::two_knot(g, HIP), steps);
            let sway = walk.sway(&steady);
            let te = walk.duration();
            for t in [0.0, te, -0.1, te + 0.1] {
                // Zero up to the pieces' solve's rounding.
                let y = walk.hip_y(&sway, t);
                for v in [y.v, y.d, y.dd] {
                    close(
                        v,
                        0.0,
                        1e-14,
                        &format!("{preset:?} {steps}: at rest at {t}"),
                    );
                }
            }
            let y0 = walk.hip_y(&sway, 1e-9);
            assert!(y0.v.abs() < 1e-12 && y0.d.abs() < 1e-9 && y0.dd.abs() < 1e-6);
            // The pieces' inner knots and both joins to the steady sway.
            let n = steps as f64;
            let a = (n + 2.0) * tc;
            for k in [tc, tc + td, 2.0 * tc, a, a + td, a + tc] {
                let e = 1e-9;
                same_jet(
                    walk.hip_y(&sway, k - e),
                    walk.hip_y(&sway, k + e),
                    &format!("{k}"),
                );
            }
            // The steady steps are the steady sway with no shift.
            let mut t = 2.0 * tc;
            while t < a {
                same_jet(walk.hip_y(&sway, t), steady.eval(t), &format!("steady {t}"));
                t += 0.0173;
            }
            let end = walk.hip_y(&sway, te - 1e-9);
            assert!(end.v.abs() < 1e-12 && end.d.abs() < 1e-9);
            // The pieces join the steady sway's jets exactly.
            let (start, stop) = sway.transitions();
            let (j, s) = (start.eval(2.0 * tc), steady.eval(2.0 * tc));
            close(j.v, s.v, 1e-12, "start join");
            close(j.d, s.d, 1e-10, "start join rate");
            close(j.dd, s.dd, 1e-8, "start join acceleration");
            let (j, s) = (stop.eval(a), steady.eval(a));
            close(j.v, s.v, 1e-12, "end join");
            close(j.d, s.d, 1e-10, "end join rate");
            close(j.dd, s.dd, 1e-8, "end join acceleration");
        }
    }
}

#[test]
fn the_steady_steps_in_3d_are_the_steady_period() {
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset);
        let stage = SpatialStage::new(&m, &lateral(&m)).unwrap();
        let hip = HipTrajectory::two_knot(&m.gait, HIP);
        let sway = Sway::two_knot(&m.gait, SWAY);
        let core = stage.evaluate(&hip, &sway, true).unwrap();
        let cs = core.series.unwrap();
        let steps = 6;
        let walk = Walk::new(&m, &hip, steps);
        let rep = stage.evaluate_walk(&walk, &walk.sway(&sway), true).unwrap();
        let st = &rep.margin.steady;
        close(st.min, core.margin.min, 1e-12, "steady min");
        close(
            st.sagittal_min.unwrap(),
            core.margin.sagittal_min.unwrap(),
            1e-12,
            "steady sagittal_min",
        );
        close(
            st.lateral_min.unwrap(),
            core.margin.lateral_min.unwrap(),
            1e-12,
            "steady lateral_min",
        );
        let w = &rep.margin.whole;
        for p in [&rep.margin.start, st, &rep.margin.end] {
            assert!(w.min <= p.min && w.lateral_min <= p.lateral_min);
            assert!(p.min <= p.sagittal_min.unwrap().min(p.lateral_min.unwrap()) + 1e-12);
        }
        // The walk has the twelve joints' peaks (their steady steps are
        // checked below).
        let a = rep.actuators.as_ref().unwrap();
        assert!(a.peak_torque.left_hip_roll.unwrap() > 10.0);
        assert!(a.peak_torque.right_ankle_roll.unwrap() > 1.0);
        // Sample by sample: walk step j = i + 2 is the period (mirrored in
        // y for odd j), shifted by jT_c and (i + 1)D_s.
        let ws = rep.series.unwrap();
        let n = m.samples;
        assert_eq!(ws.zmp_y.len(), ws.t.len());
        assert_eq!(ws.hip_y.len(), ws.t.len());
        assert_eq!(ws.region.len(), ws.t.len());
        assert_eq!(ws.joints.left_hip_roll.len(), ws.t.len());
        assert_eq!(ws.joint_accelerations.right_hip_yaw.len(), ws.t.len());
        let (tc, d) = (m.gait.step_period, m.gait.step_length);
        for i in 0..steps {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            let x0 = (i as f64 + 1.0) * d;
            for s in 0..n {
                let k = (i + 2) * n + s;
                close(ws.t[k], cs.t[s] + (i as f64 + 2.0) * tc, 1e-9, "t");
                close(ws.margin[k], cs.margin[s], 1e-9, "margin");
                close(ws.zmp_x[k], cs.zmp_x[s] + x0, 1e-9, "zmp_x");
                close(ws.zmp_y[k], sign * cs.zmp_y[s], 1e-9, "zmp_y");
                close(ws.hip_y[k], sign * cs.hip_y[s], 1e-12, "hip_y");
                let (rear, front) = if i % 2 == 0 {
                    (&ws.joints.left_hip_roll, &ws.joints.right_hip_roll)
                } else {
                    (&ws.joints.right_hip_roll, &ws.joints.left_hip_roll)
                };
                close(
                    rear[k].abs(),
                    cs.joints.left_hip_roll[s].abs(),
                    1e-9,
                    "rear roll",
                );
                close(
                    front[k].abs(),
                    cs.joints.right_hip_roll[s].abs(),
                    1e-9,
                    "front roll",
                );
            }
        }
        // The hip starts and ends above the middle of the feet (the ZMP's
        // y is not 0 there: the swinging foot starts and stops with an
        // acceleration, docs/model.md §4).
        close(ws.hip_y[0], 0.0, 1e-15, "hip_y at rest");
        close(*ws.hip_y.last().unwrap(), 0.0, 1e-15, "hip_y at the end");
    }
}

fn json(v: impl serde::Serialize) -> Value {
    serde_json::to_value(v).unwrap()
}

#[test]
fn every_3d_call_answers_the_walk_around_its_steady_answer() {
    let hip = r#""x_sd": 0.17, "x_ed": 0.325, "y_s": -0.025, "y_e": 0.03"#;
    let r = json(
        evaluate_json(
            format!(r#"{{"preset": "paper-fig8", "lateral": {{}}, "hip": {{{hip}}}, "steps": 3}}"#)
                .as_bytes(),
        )
        .unwrap(),
    );
    let walk = &r["walk"];
    assert_eq!(walk["steps"], 3);
    assert!(walk.get("series").is_none());
    // The twelve joints' peaks, without their series unless asked for.
    let peaks = &walk["actuators"]["peak_torque"];
    assert_eq!(peaks.as_object().unwrap().len(), 12);
    assert!(walk["actuators"].get("series").is_none());
    // The walk's peaks cover its steady steps, which repeat the period.
    for joint in ["left_knee", "right_hip_roll", "left_ankle_roll"] {
        let steady = r["actuators"]["peak_torque"][joint].as_f64().unwrap();
        assert!(peaks[joint].as_f64().unwrap() >= steady - 1e-9, "{joint}");
    }
    for key in ["min", "sagittal_min", "lateral_min"] {
        close(
            walk["margin"]["steady"][key].as_f64().unwrap(),
            r["margin"][key].as_f64().unwrap(),
            1e-12,
            key,
        );
    }

    let p = json(
        plan_answer_json(
            br#"{"preset": "paper-fig7", "lateral": {}, "search": {"resolution": 0.02},
                "steps": 2}"#,
        )
        .unwrap(),
    );
    close(
        p["walk"]["margin"]["steady"]["min"].as_f64().unwrap(),
        p["margin"]["min"].as_f64().unwrap(),
        1e-12,
        "plan",
    );

    let o = json(
        optimise_json(
            br#"{"preset": "paper-fig7", "lateral": {},
                "start": {"x_sd": 0.16, "x_ed": 0.31, "y_s": -0.02, "y_e": 0.02},
                "knots_per_phase": 1, "steps": 2}"#,
        )
        .unwrap(),
    );
    // The walk is built on the optimised x and y knots.
    close(
        o["walk"]["margin"]["steady"]["min"].as_f64().unwrap(),
        o["margin"]["min"].as_f64().unwrap(),
        1e-12,
        "optimise",
    );
    assert!(o["walk"]["margin"]["whole"]["sagittal_min"].is_number());
}

/// The six joints of a leg, in [`SpatialTorques::array`] order.
const LEG: [&str; 6] = ["hip_yaw", "hip_roll", "hip", "knee", "ankle", "ankle_roll"];

/// Each joint's series by name (`left_hip_roll`, …).
fn by_name(s: &gaitplan::motion::kinematics::JointSeries) -> Value {
    json(s)
}

fn values(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("{v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |p, x| p.max(x.abs()))
}

#[test]
fn the_steady_steps_actuators_in_3d_are_the_steady_reports() {
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset);
        let stage = SpatialStage::new(&m, &lateral(&m)).unwrap();
        let hip = HipTrajectory::two_knot(&m.gait, HIP);
        let sway = Sway::two_knot(&m.gait, SWAY);
        let core = stage
            .evaluate(&hip, &sway, true)
            .unwrap()
            .actuators
            .unwrap();
        let steps = 6;
        let walk = Walk::new(&m, &hip, steps);
        let rep = stage.evaluate_walk(&walk, &walk.sway(&sway), true).unwrap();
        let walk = rep.actuators.unwrap();
        let (cs, ws) = (core.series.unwrap(), walk.series.unwrap());
        assert_eq!(ws.t, rep.series.unwrap().t, "at the walk's samples");
        let n = m.samples;
        let (core_peaks, walk_peaks) = (
            [json(core.peak_torque), json(core.peak_velocity)],
            [json(walk.peak_torque), json(walk.peak_velocity)],
        );
        let kinds = [
            (by_name(&cs.torque), by_name(&ws.torque)),
            (by_name(&cs.velocity), by_name(&ws.velocity)),
        ];
        for (kind, (c, w)) in kinds.iter().enumerate() {
            for (side, other) in [("left", "right"), ("right", "left")] {
                for j in LEG {
                    let name = format!("{side}_{j}");
                    let wv = values(&w[&name]);
                    assert_eq!(wv.len(), ws.t.len());
                    // Walk step i + 2 is the period, on odd steps mirrored
                    // in y with the legs' roles swapped: yaw and roll turn
                    // about x and z, so they change sign.
                    let mirrored = if j.contains("yaw") || j.contains("roll") {
                        -1.0
                    } else {
                        1.0
                    };
                    for i in 0..steps {
                        let (from, sign) = if i % 2 == 0 {
                            (name.clone(), 1.0)
                        } else {
                            (format!("{other}_{j}"), mirrored)
                        };
                        let cv = values(&c[&from]);
                        for s in 0..n {
                            close(
                                wv[(i + 2) * n + s],
                                sign * cv[s],
                                1e-9,
                                &format!("{preset:?} {kind} {name} step {} sample {s}", i + 2),
                            );
                        }
                    }
                    // The steady steps' peak is the steady report's, of the
                    // leg in either role.
                    let steady = peak(&wv[2 * n..(steps + 2) * n]);
                    let want = [&name, &format!("{other}_{j}")]
                        .map(|k| core_peaks[kind][k].as_f64().unwrap())
                        .into_iter()
                        .fold(0.0, f64::max);
                    close(
                        steady,
                        want,
                        1e-9,
                        &format!("{preset:?} {kind} peak {name}"),
                    );
                    // The walk's peak is its largest sample.
                    assert_eq!(walk_peaks[kind][&name].as_f64().unwrap(), peak(&wv));
                }
            }
        }
    }
}

type V = [f64; 3];

fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[test]
fn without_sway_the_walks_pitch_torques_are_the_sagittal_walks() {
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let m = model(preset);
        // The default widths put each ankle under its hip.
        let l = lateral(&m);
        assert_eq!(l.step_width, l.hip_width);
        let hip = HipTrajectory::two_knot(&m.gait, HIP);
        let none = Sway::two_knot(&m.gait, LateralKnots { y_s: 0.0, y_e: 0.0 });
        let steps = 3;
        let walk = Walk::new(&m, &hip, steps);
        let spatial = SpatialStage::new(&m, &l)
            .unwrap()
            .evaluate_walk(&walk, &walk.sway(&none), true)
            .unwrap()
            .actuators
            .unwrap();
        let planar = walk.evaluate(true).unwrap().actuators.unwrap();
        let (s, p) = (spatial.series.unwrap(), planar.series.unwrap());
        assert_eq!(s.t, p.t);
        let (st, pt) = (by_name(&s.torque), by_name(&p.torque));
        let (sv, pv) = (by_name(&s.velocity), by_name(&p.velocity));
        for side in ["left", "right"] {
            for j in ["hip", "knee", "ankle"] {
                let name = format!("{side}_{j}");
                for (a, b) in values(&st[&name]).iter().zip(values(&pt[&name])) {
                    close(*a, b, 1e-9, &format!("{preset:?} {name} torque"));
                }
                for (a, b) in values(&sv[&name]).iter().zip(values(&pv[&name])) {
                    close(*a, b, 1e-9, &format!("{preset:?} {name} velocity"));
                }
            }
        }
        // The roll torques are not zero (the ZMP stays near the mid-plane
        // while one foot carries the robot, docs/model.md §11) ...
        let roll = [
            spatial.peak_torque.left_hip_roll.unwrap(),
            spatial.peak_torque.right_ankle_roll.unwrap(),
        ];
        assert!(roll[0] > 10.0 && roll[1] > 10.0, "{roll:?}");
        // ... and are the spatial model's: at the export's samples, which
        // are the report's, every torque is the moment of everything below
        // its joint, summed directly.
        let motion = Motion::spatial_walk(&m, &l, &hip, &none, steps, None).unwrap();
        let samples = &motion.spatial.as_ref().unwrap().samples;
        assert_eq!(samples.len(), s.t.len());
        let g = m.robot.gravity;
        for (i, x) in samples.iter().enumerate() {
            close(x.body.time, s.t[i], 1e-12, "time");
            let links = x.body.links(&m, &l);
            for (k, side) in ["left", "right"].into_iter().enumerate() {
                let leg = &x.body.legs[k];
                let c = &x.contacts[k];
                let below = |point: V, from: usize| {
                    let mut out = sub([0.0; 3], cross(sub(c.at, point), c.force));
                    out[2] -= c.yaw_moment;
                    for link in &links[1 + 3 * k + from..4 + 3 * k] {
                        let a = link.com.acceleration();
                        let f = [link.mass * a[0], link.mass * a[1], link.mass * (a[2] + g)];
                        out = add(
                            out,
                            add(cross(sub(link.com.value(), point), f), link.momentum_rate),
                        );
                    }
                    out
                };
                let (hip_m, knee_m, ankle_m) = (
                    below(leg.hip.value(), 0),
                    below(leg.knee.value(), 1),
                    below(leg.ankle.value(), 2),
                );
                let axes = joint_axes(&x.body, k, &x.joints[k]);
                let want = [
                    dot(axes[0], hip_m),
                    dot(axes[1], hip_m),
                    dot(axes[2], hip_m),
                    dot(axes[3], knee_m),
                    dot(axes[4], ankle_m),
                    dot(axes[5], ankle_m),
                ];
                for ((j, w), t) in LEG.iter().zip(want).zip(x.torques[k].array()) {
                    let what = format!("{preset:?} {} {side}_{j}", x.body.time);
                    close(t, w, 1e-9, &what);
                    close(values(&st[&format!("{side}_{j}")])[i], t, 1e-9, &what);
                }
            }
        }
    }
}

/// `optimise` shapes the 3-D walk's transitions on their margins
/// (docs/walk.md §7): C² from rest to the steady steps and back, the steady
/// steps untouched, each transition at least as good as the unshaped one,
/// and the export the same walk.
#[test]
fn optimise_shapes_the_3d_walks_transitions() {
    use gaitplan::export::{motion, Op};
    use gaitplan::plan::job::spatial_walk;
    use gaitplan::plan::optimise::Options;
    let body = br#"{"preset": "paper-fig8", "lateral": {}, "knots_per_phase": 16, "steps": 6}"#;
    let o = json(optimise_json(body).unwrap());
    let margin = &o["walk"]["margin"];
    let min = |phase: &str| margin[phase]["min"].as_f64().unwrap();
    close(
        min("steady"),
        o["margin"]["min"].as_f64().unwrap(),
        1e-12,
        "steady",
    );
    // Measured: +42.92 mm at the start and +41.59 mm at the end, against
    // −57.1 and −88.0 mm unshaped; the steady steps keep +49.68 mm.
    assert!(min("start") > 0.0425 && min("end") > 0.0412, "{margin}");
    assert!((min("whole") - min("start").min(min("end"))).abs() < 1e-15);

    // The unshaped walk around the same steady answer.
    let m = model(Preset::PaperFig8);
    let l = lateral(&m);
    let hip = o["hip"]["knots"].as_array().unwrap();
    let (t, x): (Vec<f64>, Vec<f64>) = hip
        .iter()
        .map(|k| (k["t"].as_f64().unwrap(), k["x"].as_f64().unwrap()))
        .unzip();
    let y = o["hip"]["y_knots"].as_array().unwrap();
    let (ty, vy): (Vec<f64>, Vec<f64>) = y
        .iter()
        .map(|k| (k["t"].as_f64().unwrap(), -k["y"].as_f64().unwrap()))
        .unzip();
    let steady = HipTrajectory::through(&m.gait, &t, &x);
    let sway = Sway::through(&m.gait, &ty, &vy);
    let (stage, plain, plain_sway) = spatial_walk(&m, &l, &steady, &sway, 6, None).unwrap();
    let unshaped = stage.evaluate_walk(&plain, &plain_sway, false).unwrap();
    for (phase, before) in [
        ("start", &unshaped.margin.start),
        ("end", &unshaped.margin.end),
    ] {
        assert!(
            min(phase) >= before.min,
            "{phase}: {} < {}",
            min(phase),
            before.min
        );
    }
    assert!(unshaped.margin.start.min < -0.05 && unshaped.margin.end.min < -0.08);

    // C² at every knot of both shaped pieces, in x and y, and at rest at
    // both ends.
    let options = Options {
        knots_per_phase: 16,
        ..Options::default()
    };
    let (_, walk, walk_sway) =
        spatial_walk(&m, &l, &steady, &sway, 6, Some((&options, &|| false))).unwrap();
    let (xs, xe) = walk.transitions();
    let (ys, ye) = walk_sway.transitions();
    for p in [xs, xe, ys, ye] {
        let k = p.knots();
        assert!(k.len() >= 37);
        for (i, &t) in k.iter().enumerate().skip(1).take(k.len() - 2) {
            let (a, b) = (p.eval_segment(i - 1, t), p.eval_segment(i, t));
            close(a.v, b.v, 1e-12, "knot value");
            close(a.d, b.d, 1e-10, "knot rate");
            close(a.dd, b.dd, 1e-8, "knot acceleration");
        }
    }
    let te = walk.duration();
    for t in [0.0, te] {
        let (x, y) = (walk.hip(t), walk.hip_y(&walk_sway, t));
        assert!(x.d.abs() < 1e-10 && x.dd.abs() < 1e-8 && y.d.abs() < 1e-10 && y.dd.abs() < 1e-8);
        close(y.v, 0.0, 1e-12, "rest y");
    }
    let tc = m.gait.step_period;
    for t in [2.0 * tc, 8.0 * tc] {
        let h = 1e-7;
        for f in [&(|t: f64| walk.hip(t)) as &dyn Fn(f64) -> Jet, &|t: f64| {
            walk.hip_y(&walk_sway, t)
        }] {
            let (a, b) = (f(t - h), f(t + h));
            close(a.v, b.v, 1e-6, "join value");
            close(a.d, b.d, 1e-5, "join rate");
            close(a.dd, b.dd, 1e-4, "join acceleration");
        }
    }

    // The export is the answer's walk, sample for sample.
    let series = &o["walk"]["series"];
    assert!(series.is_null(), "series only on request");
    let with_series = json(
        optimise_json(
            br#"{"preset": "paper-fig8", "lateral": {}, "knots_per_phase": 16, "steps": 6,
                "output": {"series": true}}"#,
        )
        .unwrap(),
    );
    let s = &with_series["walk"]["series"];
    let exported = motion(Op::Optimise, body).unwrap();
    let samples = &exported.spatial.as_ref().unwrap().samples;
    let (zx, zy) = (values(&s["zmp_x"]), values(&s["zmp_y"]));
    assert_eq!(samples.len(), zx.len());
    // The export's ZMP comes from its own Newton–Euler pass, the report's
    // from the ZMP sums: the same walk to rounding.
    for (i, sample) in samples.iter().enumerate() {
        close(sample.zmp[0], zx[i], 1e-10, "exported zmp_x");
        close(sample.zmp[1], zy[i], 1e-10, "exported zmp_y");
    }
}

/// `plan` shapes its walk's transitions too, with `optimise`'s defaults;
/// `evaluate` at the same knots answers the unshaped walk.
#[test]
fn plan_shapes_the_3d_walk_and_evaluate_does_not() {
    let p =
        json(plan_answer_json(br#"{"preset": "paper-fig8", "lateral": {}, "steps": 6}"#).unwrap());
    let h = &p["hip"];
    let e = json(
        evaluate_json(
            format!(
                r#"{{"preset": "paper-fig8", "lateral": {{}}, "steps": 6,
                    "hip": {{"x_sd": {}, "x_ed": {}, "y_s": {}, "y_e": {}}}}}"#,
                h["x_sd"], h["x_ed"], h["y_s"], h["y_e"]
            )
            .as_bytes(),
        )
        .unwrap(),
    );
    let min = |r: &Value, phase: &str| r["walk"]["margin"][phase]["min"].as_f64().unwrap();
    close(min(&p, "steady"), min(&e, "steady"), 1e-12, "steady");
    // Measured: start −64.03 → +24.18 mm, end −92.15 → +41.15 mm.
    assert!(min(&e, "start") < -0.064 && min(&e, "end") < -0.092);
    assert!(min(&p, "start") > 0.024 && min(&p, "end") > 0.0411);
}
