//! Whole walks on a terrain (docs/walk.md, docs/model.md §10): they start
//! and end standing on the terrain, the hip rises along the footholds' line
//! and is C², the feet are continuous, and the steady steps are the core's
//! terrain evaluation moved by whole footholds.

use gaitplan::model::terrain::Terrain;
use gaitplan::motion::dynamics::Body;
use gaitplan::motion::foot::{FootPhase, Side};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::plan::walk::Walk;
use gaitplan::{Gait, HipKnots, Model, Preset, Robot, Sampling, Stage};

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
}

const HIP: HipKnots = HipKnots {
    x_sd: 0.15,
    x_ed: 0.28,
};

/// Both presets on a slope up and down and on stairs up and down, at a hip
/// height that reaches every instant.
fn cases() -> Vec<(String, Model)> {
    let robot = Robot::default();
    let mut out = Vec::new();
    for preset in [Preset::PaperFig7, Preset::PaperFig8] {
        let gait = Gait {
            hip_height: 0.6,
            ..preset.gait()
        };
        let offset = Terrain::default_riser_offset(&robot.foot, gait.step_length);
        for terrain in [
            Terrain::Slope { angle: 0.1 },
            Terrain::Slope { angle: -0.15 },
            Terrain::Stairs {
                rise: 0.1,
                riser_offset: offset,
            },
            Terrain::Stairs {
                rise: -0.1,
                riser_offset: offset,
            },
        ] {
            let m = Model::on(robot, gait, Sampling::default(), terrain).unwrap();
            out.push((format!("{preset:?} {terrain:?}"), m));
        }
    }
    out
}

fn walk(m: &Model, steps: usize) -> Walk {
    Walk::new(m, &HipTrajectory::two_knot(&m.gait, HIP), steps)
}

/// Heel and toe heights along the ground normal above a foothold.
fn sole_heights(m: &Model, s: &gaitplan::motion::foot::FootState, hold: (f64, f64)) -> [f64; 2] {
    let f = &m.robot.foot;
    [s.heel(f), s.toe(f)].map(|p| m.ground.height((p.x.v, p.z.v), hold))
}

#[test]
fn walks_start_and_end_standing_on_the_terrain() {
    for (name, m) in cases() {
        let steps = 3;
        let w = walk(&m, steps);
        let te = w.duration();
        let g = &m.ground;
        let f = &m.robot.foot;
        // The limits from outside the walk: the robot standing.
        for (t, side, j) in [
            (0.0, Side::Left, 0.0),
            (te, Side::Right, steps as f64 + 2.0),
        ] {
            let (feet, holds, _) = w.feet_on(t, side);
            let p = g.foothold(j);
            for (s, hold) in feet.iter().zip(holds) {
                assert_eq!(hold, p, "{name}: both feet on P_{j}");
                assert!(matches!(
                    s.phase,
                    FootPhase::RestBefore | FootPhase::RestAfter
                ));
                for h in sole_heights(&m, s, hold) {
                    close(h, 0.0, 1e-12, &format!("{name}: sole height at rest"));
                }
                assert_eq!(s.angle.v, g.angle, "{name}: flat on the ground");
                assert_eq!((s.ankle.x.d, s.ankle.z.d, s.angle.d), (0.0, 0.0, 0.0));
                // On stairs heel and toe stand on the foothold's own tread.
                if g.is_stairs() {
                    for q in [s.heel(f), s.toe(f)] {
                        close(g.surface(q.x.v), p.1, 1e-12, &format!("{name}: tread"));
                        close(q.z.v, p.1, 1e-12, &format!("{name}: on the tread"));
                    }
                }
            }
            // The hip stands still, straight above the middle of the soles,
            // at its height above the footholds' line.
            let hip = w.hip(t);
            close(hip.d, 0.0, 1e-12, &format!("{name}: hip velocity at rest"));
            close(hip.dd, 0.0, 1e-9, &format!("{name}: hip acceleration"));
            let mid = p.0 + 0.5 * (f.toe_length - f.heel_length) * g.cos;
            close(hip.v, mid, 1e-12, &format!("{name}: hip above the soles"));
            let body = Body::new(&m, hip, feet, t).unwrap();
            close(
                body.hip.z.v,
                m.gait.hip_height + g.grade * hip.v,
                1e-12,
                &format!("{name}: hip height"),
            );
        }
        // Every foot at rest anywhere in the walk stands on its foothold.
        let dt = m.gait.step_period / m.samples as f64;
        let n = (te / dt) as usize;
        for i in 0..=n {
            let t = i as f64 * dt;
            let (feet, holds, _) = w.feet_on(t, Side::Right);
            for (s, hold) in feet.iter().zip(holds) {
                if matches!(s.phase, FootPhase::RestBefore | FootPhase::RestAfter) {
                    for h in sole_heights(&m, s, hold) {
                        close(h, 0.0, 1e-12, &format!("{name}: resting sole at {t}"));
                    }
                }
            }
        }
    }
}

#[test]
fn hip_rises_along_the_footholds_line_and_is_c2() {
    for (name, m) in cases() {
        let w = walk(&m, 2);
        let tc = m.gait.step_period;
        let te = w.duration();
        let grade = m.ground.grade;
        let hip_z = |t: f64| {
            let (feet, _, _) = w.feet_on(t, Side::Right);
            Body::new(&m, w.hip(t), feet, t).unwrap().hip.z
        };
        // z_h follows x_h exactly, derivatives included.
        for t in [0.3, 1.0, 2.0, 3.3, te - 0.1] {
            let (x, z) = (w.hip(t), hip_z(t));
            close(z.v, m.gait.hip_height + grade * x.v, 1e-12, &name);
            close(z.d, grade * x.d, 1e-12, &name);
            close(z.dd, grade * x.dd, 1e-12, &name);
        }
        // Across the junctions and the transitions' inner knots a step of h
        // changes x, z and their rates by O(h) only.
        let (start, end) = w.transitions();
        let h = 1e-7;
        let mut knots: Vec<f64> = start.knots().iter().chain(end.knots()).copied().collect();
        knots.push(4.0 * tc);
        for t in knots {
            let (a, b) = (w.hip(t - h), w.hip(t + h));
            let (za, zb) = (hip_z(t - h), hip_z(t + h));
            for (p, q, what) in [(a, b, "x"), (za, zb, "z")] {
                close(p.v, q.v, 1e-6, &format!("{name}: {what} across {t}"));
                close(p.d, q.d, 1e-5, &format!("{name}: {what}' across {t}"));
                close(p.dd, q.dd, 1e-4, &format!("{name}: {what}'' across {t}"));
            }
        }
    }
}

#[test]
fn feet_are_continuous_at_every_step_boundary() {
    for (name, m) in cases() {
        let n = 3;
        let w = walk(&m, n);
        let g = &m.gait;
        let tc = g.step_period;
        for j in 0..=n + 3 {
            for t in [j as f64 * tc, j as f64 * tc + g.double_support] {
                let (l, r) = (w.feet(t, Side::Left), w.feet(t, Side::Right));
                for (a, b) in l.iter().zip(&r) {
                    for (x, y) in [
                        (a.ankle.x, b.ankle.x),
                        (a.ankle.z, b.ankle.z),
                        (a.angle, b.angle),
                    ] {
                        close(x.v, y.v, 1e-12, &format!("{name}: position at {t}"));
                        close(x.d, y.d, 1e-9, &format!("{name}: velocity at {t}"));
                    }
                }
            }
        }
    }
}

/// The steady steps of a walk on a terrain are the core's steady period on
/// that terrain, every x, z and `s` moved by the rear foothold.
#[test]
fn steady_steps_equal_the_core_terrain_evaluation_moved_by_footholds() {
    for (name, m) in cases() {
        let steps = 2;
        let hip = HipTrajectory::two_knot(&m.gait, HIP);
        let core = Stage::new(&m).evaluate(&hip, true).unwrap();
        let cs = core.series.unwrap();
        let rep = Walk::new(&m, &hip, steps).evaluate(true).unwrap();
        let ws = rep.series.unwrap();
        let g = &m.ground;
        let n = m.samples;
        let tc = m.gait.step_period;
        for i in 0..steps {
            let (x0, z0) = g.foothold(i as f64 + 1.0);
            // The ZMP and region along the slope from P_0, or x on stairs.
            let s0 = if g.is_tilted() {
                x0 * g.cos + z0 * g.sin
            } else {
                x0
            };
            for s in 0..n {
                let k = (i + 2) * n + s;
                let what = |q: &str| format!("{name}: step {i} sample {s} {q}");
                close(ws.t[k], cs.t[s] + (i as f64 + 2.0) * tc, 1e-9, &what("t"));
                close(ws.zmp_x[k], cs.zmp_x[s] + s0, 1e-9, &what("zmp"));
                close(ws.region_min[k], cs.region_min[s] + s0, 1e-9, &what("min"));
                close(ws.region_max[k], cs.region_max[s] + s0, 1e-9, &what("max"));
                close(ws.margin[k], cs.margin[s], 1e-9, &what("margin"));
                close(ws.hip_x[k], cs.hip_x[s] + x0, 1e-9, &what("hip x"));
                close(ws.hip_z[k], cs.hip_z[s] + z0, 1e-9, &what("hip z"));
                let (rear, front) = if i % 2 == 0 {
                    (&ws.left, &ws.right)
                } else {
                    (&ws.right, &ws.left)
                };
                close(rear.z[k], cs.left.z[s] + z0, 1e-9, &what("rear z"));
                close(front.x[k], cs.right.x[s] + x0, 1e-9, &what("front x"));
            }
        }
        let st = &rep.margin.steady;
        close(
            st.min,
            core.margin.min,
            1e-9,
            &format!("{name}: steady margin"),
        );
        assert_eq!(st.min_kind, core.margin.min_kind, "{name}");
        assert_eq!(st.events.len(), steps * core.margin.events.len(), "{name}");
        assert_eq!(st.swing_clearance, None, "{name}: level ground's only");
        let collides =
            |w: &[gaitplan::plan::report::Warning]| w.iter().any(|w| w.code == "terrain_collision");
        assert_eq!(
            collides(&st.warnings),
            core.margin.terrain_clearance.is_some_and(|c| c < -1e-9),
            "{name}: the steady strides' collisions"
        );
    }
}

/// Stairs down with the paper's level apex clip the nosing in the walk as
/// in the steady gait; an apex over the nosing clears every stride.
#[test]
fn a_walk_down_stairs_flags_the_nosing_and_a_higher_apex_clears_it() {
    let robot = Robot::default();
    let terrain = |gait: &Gait| Terrain::Stairs {
        rise: -0.1,
        riser_offset: Terrain::default_riser_offset(&robot.foot, gait.step_length),
    };
    let low = Gait {
        hip_height: 0.6,
        ..Preset::PaperFig7.gait()
    };
    let over = Gait {
        apex_x: low.step_length + 0.265 - robot.foot.toe_length,
        ..low
    };
    for (gait, clips) in [(low, true), (over, false)] {
        let m = Model::on(robot, gait, Sampling::default(), terrain(&gait)).unwrap();
        let rep = walk(&m, 2).evaluate(false).unwrap();
        let flagged = rep
            .margin
            .whole
            .warnings
            .iter()
            .any(|w| w.code == "terrain_collision");
        assert_eq!(flagged, clips, "apex_x {}", gait.apex_x);
    }
}
