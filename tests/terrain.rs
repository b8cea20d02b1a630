//! Terrain (docs/model.md §10): the independent check values on a slope and
//! on stairs, level numbers unchanged bit for bit by a slope of angle 0 or
//! stairs of rise 0, and the section's identities computed two ways.

use gaitplan::api;
use gaitplan::model::jet::{Jet, Jet2};
use gaitplan::model::terrain::Terrain;
use gaitplan::motion::dynamics::{steady_feet, Body};
use gaitplan::motion::foot::{FootPhase, FootTrajectory, Side};
use gaitplan::motion::hip::HipTrajectory;
use gaitplan::motion::zmp::ZmpSums;
use gaitplan::plan::evaluate::Report;
use gaitplan::plan::report::InstantKind;
use gaitplan::{Gait, HipKnots, Model, Preset, Robot, Sampling};

fn close(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got:.12}, want {want:.12}"
    );
}

fn evaluate(body: &str) -> Report {
    api::evaluate_json(body.as_bytes()).unwrap()
}

/// Check (f): paper-fig7 on a slope of 0.1 rad at (0.17, 0.30).
#[test]
fn check_f_slope() {
    let r = evaluate(
        r#"{"preset": "paper-fig7", "terrain": {"kind": "slope", "angle": 0.1},
            "hip": {"x_sd": 0.17, "x_ed": 0.30}}"#,
    );
    let m = &r.margin;
    close("min", m.min, -0.001516572, 1e-6);
    close("min_time", m.min_time, 0.9, 1e-6);
    assert_eq!(m.min_kind, InstantKind::PhaseBoundaryLeft);
    close("mean", m.mean, 0.066203752, 1e-6);
    close("friction_required", m.friction_required, 0.208654110, 1e-6);
    assert_eq!(m.terrain_clearance, None);
    assert_eq!(m.swing_clearance, None);
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
}

/// Check (g): paper-fig7 at hip height 0.595 up stairs of 0.1 m at
/// (0.145, 0.28), default riser offset 0.265.
#[test]
fn check_g_stairs() {
    let r = evaluate(
        r#"{"preset": "paper-fig7", "gait": {"hip_height": 0.595},
            "terrain": {"kind": "stairs", "rise": 0.1},
            "hip": {"x_sd": 0.145, "x_ed": 0.28}}"#,
    );
    let m = &r.margin;
    close("min", m.min, 0.005594033, 1e-6);
    close("min_time", m.min_time, 0.016788962, 1e-6);
    assert_eq!(m.min_kind, InstantKind::ContactSwitch);
    close("mean", m.mean, 0.071630944, 1e-6);
    close("friction_required", m.friction_required, 0.174274338, 1e-6);
    close(
        "terrain_clearance",
        m.terrain_clearance.expect("a clearance"),
        0.101395665,
        1e-6,
    );
    assert_eq!(m.swing_clearance, None);
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
}

/// Level ground, a slope of angle 0 and stairs of rise 0 give the same
/// report, every number bit for bit (compared as JSON, so even the sign of
/// a zero counts), for both presets, both foot models, both stride ends and
/// a heel-off delay; plans and optimisations too.
#[test]
fn zero_slope_and_zero_rise_are_level_bit_for_bit() {
    let terrains = [
        r#""terrain": {"kind": "slope", "angle": 0.0}"#,
        r#""terrain": {"kind": "stairs", "rise": 0.0}"#,
        r#""terrain": {"kind": "stairs", "rise": -0.0, "riser_offset": 0.2}"#,
    ];
    let gaits = [
        r#""preset": "paper-fig7""#,
        r#""preset": "paper-fig8""#,
        r#""preset": "paper-fig7", "gait": {"foot_model": "rolling", "stride_ends": "rest"}"#,
        r#""preset": "paper-fig7", "gait": {"heel_off_delay": 0.05}"#,
    ];
    for g in gaits {
        let level = format!(
            r#"{{{g}, "hip": {{"x_sd": 0.15, "x_ed": 0.3}}, "output": {{"series": true}}}}"#
        );
        let want = serde_json::to_string(&evaluate(&level)).unwrap();
        let plan = format!(r#"{{{g}, "search": {{"resolution": 0.02, "map": true}}}}"#);
        let want_plan = serde_json::to_string(&api::plan_json(plan.as_bytes()).unwrap()).unwrap();
        for t in terrains {
            let body = format!(
                r#"{{{g}, {t}, "hip": {{"x_sd": 0.15, "x_ed": 0.3}}, "output": {{"series": true}}}}"#
            );
            assert_eq!(
                serde_json::to_string(&evaluate(&body)).unwrap(),
                want,
                "{t}"
            );
            let body = format!(r#"{{{g}, {t}, "search": {{"resolution": 0.02, "map": true}}}}"#);
            let got = serde_json::to_string(&api::plan_json(body.as_bytes()).unwrap()).unwrap();
            assert_eq!(got, want_plan, "{t}");
        }
    }
    let opt = |t: &str| {
        let body = format!(r#"{{"preset": "paper-fig7"{t}, "max_iterations": 3}}"#);
        serde_json::to_string(&api::optimise_json(body.as_bytes()).unwrap()).unwrap()
    };
    let want = opt("");
    for t in terrains {
        assert_eq!(opt(&format!(", {t}")), want, "{t}");
    }
}

fn model(preset: Preset, hip_height: f64, terrain: Terrain) -> Model {
    let gait = Gait {
        hip_height,
        ..preset.gait()
    };
    Model::on(Robot::default(), gait, Sampling::default(), terrain).unwrap()
}

fn stairs(rise: f64) -> Terrain {
    Terrain::Stairs {
        rise,
        riser_offset: 0.265,
    }
}

/// Every link's force `m(a + g ẑ)` and the moment of all of them about the
/// origin, `Σ r × f + Σ I φ̈` (world frame, no rotation).
fn wrench(model: &Model, body: &Body) -> ((f64, f64), f64) {
    let g = model.robot.gravity;
    let (mut f, mut moment) = ((0.0, 0.0), 0.0);
    for (m, i, c, phi_dd) in body.links(model) {
        let fi = (m * c.x.dd, m * (c.z.dd + g));
        f = (f.0 + fi.0, f.1 + fi.1);
        moment += c.x.v * fi.1 - c.z.v * fi.0 + i * phi_dd;
    }
    (f, moment)
}

/// The slope's ZMP (slope coordinates, tilted gravity) equals the point
/// `s·u(α)` of the inclined plane about which the world-frame moment of the
/// ground reaction vanishes: `Σ (r − s u) × f + Σ Iφ̈ = 0`.
#[test]
fn slope_zmp_is_the_zero_moment_point_on_the_inclined_plane() {
    for angle in [-0.2, 0.1, 0.3] {
        let m = model(Preset::PaperFig7, 0.7, Terrain::Slope { angle });
        let hip = HipTrajectory::two_knot(
            &m.gait,
            HipKnots {
                x_sd: 0.15,
                x_ed: 0.3,
            },
        );
        let ft = FootTrajectory::on(&m.robot, &m.gait, &m.ground);
        for i in 0..=18 {
            let t = i as f64 * 0.05;
            let side = if i == 18 { Side::Left } else { Side::Right };
            let body = Body::new(&m, hip.eval(t), steady_feet(&m, &ft, t, side), t).unwrap();
            let tilted = body.zmp(&m).unwrap();
            let ((fx, fz), moment) = wrench(&m, &body);
            let (s, c) = angle.sin_cos();
            let world = moment / (c * fz - s * fx);
            close(&format!("s_zmp at {t}, α = {angle}"), tilted, world, 1e-12);
        }
    }
}

/// Standing still on a slope, the ZMP is under the centre of mass along
/// gravity: `s = x_c / cos α`.
#[test]
fn static_pose_on_a_slope_puts_the_zmp_under_the_centre_of_mass() {
    for angle in [-0.3, 0.05, 0.2] {
        let ground = Terrain::Slope { angle }.ground(0.5);
        let masses = [(3.0, 0.1, 0.9), (1.5, -0.2, 0.4), (0.7, 0.35, 0.1)];
        let mut sums = ZmpSums::default();
        let (mut mx, mut mm) = (0.0, 0.0);
        for (m, x, z) in masses {
            let com = Jet2::new(Jet::constant(x), Jet::constant(z));
            sums.add_tilted(m, 0.2, &ground.to_slope(&com), 0.0, ground.gravity(9.81));
            mx += m * x;
            mm += m;
        }
        close("s_zmp", sums.x(), mx / mm / angle.cos(), 1e-14);
        close("friction", sums.friction(), angle.tan().abs(), 1e-14);
    }
}

/// On stairs, every sample of single support has all contacts on the
/// stance tread `z = H`: the margin is the level formula on that tread's
/// plane (`z − H`) against the stance foot's heel and toe.
#[test]
fn stairs_single_support_is_the_level_formula_on_the_tread() {
    for rise in [-0.12, 0.1] {
        let m = model(Preset::PaperFig7, 0.58, stairs(rise));
        let knots = HipKnots {
            x_sd: 0.145,
            x_ed: 0.28,
        };
        let hip = HipTrajectory::two_knot(&m.gait, knots);
        let report = gaitplan::evaluate(&m, knots, true).unwrap();
        let series = report.series.unwrap();
        let ft = FootTrajectory::on(&m.robot, &m.gait, &m.ground);
        let f = &m.robot.foot;
        let mut checked = 0;
        for (i, &t) in series.t.iter().enumerate() {
            let side = if i + 1 == series.t.len() {
                Side::Left
            } else {
                Side::Right
            };
            let feet = steady_feet(&m, &ft, t, side);
            if feet[0].phase != FootPhase::Swing {
                continue;
            }
            let body = Body::new(&m, hip.eval(t), feet, t).unwrap();
            let mut sums = ZmpSums::default();
            for (mass, inertia, c, phi_dd) in body.links(&m) {
                let shifted = Jet2::new(c.x, c.z - Jet::constant(rise));
                sums.add(mass, inertia, &shifted, phi_dd, m.robot.gravity);
            }
            let zmp = sums.x();
            let (heel, toe) = (feet[1].heel(f).x.v, feet[1].toe(f).x.v);
            let d = (zmp - heel).min(toe - zmp);
            close(&format!("margin at {t}"), series.margin[i], d, 1e-12);
            checked += 1;
        }
        assert!(checked > 100, "{checked} samples of single support");
    }
}

/// A foot at rest on its foothold has heel and toe at height 0 along the
/// foothold's normal, on every terrain, before and after its stride, and so
/// does the front foot moved by one step.
#[test]
fn resting_feet_touch_their_footholds() {
    for terrain in [
        Terrain::Level,
        Terrain::Slope { angle: 0.25 },
        Terrain::Slope { angle: -0.1 },
        stairs(0.15),
        stairs(-0.2),
    ] {
        for preset in [Preset::PaperFig7, Preset::PaperFig8] {
            let m = model(preset, 0.5, terrain);
            let ft = FootTrajectory::on(&m.robot, &m.gait, &m.ground);
            let f = &m.robot.foot;
            let end = m.gait.step_period + m.gait.double_support;
            for (tau, side) in [(0.0, Side::Left), (end, Side::Right)] {
                let s = ft.state(tau, side);
                assert!(matches!(
                    s.phase,
                    FootPhase::RestBefore | FootPhase::RestAfter
                ));
                for along in [-f.heel_length, f.toe_length] {
                    let h = ft.sole_height(&s, along);
                    assert!(h.abs() < 1e-15, "{terrain:?} {tau}: {h}");
                }
            }
            // The right foot of step 0 stands flat on P_1 at the end of its
            // heel strike.
            let feet = steady_feet(&m, &ft, m.gait.double_support, Side::Right);
            let p1 = m.ground.foothold(1.0);
            for p in [feet[1].heel(f), feet[1].toe(f)] {
                let h = m.ground.height((p.x.v, p.z.v), p1);
                assert!(h.abs() < 1e-15, "{terrain:?}: {h}");
            }
        }
    }
}

/// A low swing up stairs clips a nosing: `terrain_collision`; a higher
/// apex clears it.
#[test]
fn clipping_a_nosing_is_flagged_and_a_higher_apex_clears_it() {
    let run = |lift: f64| {
        evaluate(&format!(
            r#"{{"preset": "paper-fig8", "gait": {{"hip_height": 0.55, "apex_lift": {lift}}},
                "terrain": {{"kind": "stairs", "rise": 0.2}},
                "hip": {{"x_sd": 0.15, "x_ed": 0.3}}}}"#
        ))
        .margin
    };
    let low = run(0.08);
    assert!(low.terrain_clearance.unwrap() < 0.0);
    assert!(low.warnings.iter().any(|w| w.code == "terrain_collision"));
    let high = run(0.16);
    assert!(high.terrain_clearance.unwrap() > 0.0);
    assert!(!high.warnings.iter().any(|w| w.code == "terrain_collision"));
}

/// docs/api.md "Terrain": bad terrains are 422s naming the field.
#[test]
fn bad_terrains_name_their_field() {
    let field = |terrain: &str, gait: &str| {
        let body = format!(
            r#"{{"terrain": {terrain}, "gait": {{{gait}}}, "hip": {{"x_sd": 0.1, "x_ed": 0.3}}}}"#
        );
        match api::evaluate_json(body.as_bytes()) {
            Err(e) => (e.code(), e.field_name().unwrap_or_default().to_string()),
            Ok(_) => panic!("{terrain} was accepted"),
        }
    };
    let invalid = |t: &str, g: &str, want: &str| {
        assert_eq!(field(t, g), ("invalid_field", want.to_string()), "{t}");
    };
    invalid(r#"{"kind": "ramp"}"#, "", "terrain.kind");
    invalid(r#"{"kind": "slope"}"#, "", "terrain.angle");
    invalid(r#"{"kind": "stairs"}"#, "", "terrain.rise");
    invalid(
        r#"{"kind": "slope", "angle": 0.1, "rise": 0.1}"#,
        "",
        "terrain.rise",
    );
    invalid(
        r#"{"kind": "stairs", "rise": 0.1, "angle": 0.1}"#,
        "",
        "terrain.angle",
    );
    invalid(
        r#"{"kind": "level", "riser_offset": 0.2}"#,
        "",
        "terrain.riser_offset",
    );
    invalid(
        r#"{"kind": "slope", "riser_offset": 0.2, "angle": 0.1}"#,
        "",
        "terrain.riser_offset",
    );
    invalid(r#"{"kind": "slope", "angle": 0.36}"#, "", "terrain.angle");
    invalid(r#"{"kind": "slope", "angle": -0.351}"#, "", "terrain.angle");
    invalid(r#"{"kind": "stairs", "rise": 0.31}"#, "", "terrain.rise");
    invalid(
        r#"{"kind": "stairs", "rise": 0.1, "riser_offset": 0.13}"#,
        "",
        "terrain.riser_offset",
    );
    invalid(
        r#"{"kind": "stairs", "rise": 0.1, "riser_offset": 0.4}"#,
        "",
        "terrain.riser_offset",
    );
    // The step length is checked before the riser offset.
    invalid(
        r#"{"kind": "stairs", "rise": 0.1, "riser_offset": 0.1}"#,
        r#""step_length": 0.23"#,
        "gait.step_length",
    );
    invalid(
        r#"{"kind": "stairs", "rise": 0.1}"#,
        r#""step_length": 0.2"#,
        "gait.step_length",
    );
    invalid(
        r#"{"kind": "slope", "angle": 0.1, "slope": 2}"#,
        "",
        "terrain.slope",
    );
    // The extremes are accepted (at a hip height that reaches them).
    for t in [
        r#"{"kind": "slope", "angle": 0.35}"#,
        r#"{"kind": "stairs", "rise": -0.3}"#,
        r#"{"kind": "level"}"#,
    ] {
        let body = format!(
            r#"{{"terrain": {t}, "gait": {{"hip_height": 0.3}}, "hip": {{"x_sd": 0.1, "x_ed": 0.3}}}}"#
        );
        if let Err(e) = api::evaluate_json(body.as_bytes()) {
            assert_ne!(e.code(), "invalid_field", "{t}: {e}");
        }
    }
}

/// Out of reach on a terrain: the usual codes, with the hip height to try.
#[test]
fn unreachable_terrain_says_how_low_the_hip_must_go() {
    let e = api::plan_json(
        br#"{"terrain": {"kind": "stairs", "rise": -0.3}, "search": {"resolution": 0.05}}"#,
    )
    .unwrap_err();
    assert_eq!(e.code(), "no_feasible_point");
    assert!(e.to_string().contains("gait.hip_height"), "{e}");
    assert!(e.to_string().contains("0.295 m"), "{e}");
    let e = api::evaluate_json(
        br#"{"terrain": {"kind": "stairs", "rise": -0.3}, "hip": {"x_sd": 0.1, "x_ed": 0.3}}"#,
    )
    .unwrap_err();
    assert_eq!(e.code(), "unreachable");
    assert!(e.to_string().contains("lower gait.hip_height"), "{e}");
    // Level messages are unchanged.
    let e = api::evaluate_json(br#"{"hip": {"x_sd": 2.0, "x_ed": 0.3}}"#).unwrap_err();
    assert!(!e.to_string().contains("hip_height"), "{e}");
    // Whole walks are answered on a terrain, their steady phase the
    // steady margin.
    let r = evaluate(
        r#"{"terrain": {"kind": "slope", "angle": 0.1}, "gait": {"hip_height": 0.6},
            "steps": 2, "hip": {"x_sd": 0.15, "x_ed": 0.28}}"#,
    );
    close(
        "walk",
        r.walk.unwrap().margin.steady.min,
        r.margin.min,
        1e-9,
    );
}

/// A rolling foot rolls on its own ground line on every terrain: its pivot
/// neither lifts nor slides, with either stride end.
#[test]
fn rolling_feet_roll_on_their_own_ground_line() {
    for t in [
        r#"{"kind": "slope", "angle": 0.15}"#,
        r#"{"kind": "slope", "angle": -0.1}"#,
        r#"{"kind": "stairs", "rise": 0.1}"#,
        r#"{"kind": "stairs", "rise": -0.1}"#,
    ] {
        for ends in ["clamped", "rest"] {
            let m = evaluate(&format!(
                r#"{{"terrain": {t}, "gait": {{"hip_height": 0.6, "foot_model": "rolling",
                    "stride_ends": "{ends}"}}, "hip": {{"x_sd": 0.15, "x_ed": 0.3}}}}"#
            ))
            .margin;
            assert!(m.pivot_error < 1e-12, "{t} {ends}: {}", m.pivot_error);
            assert!(m.pivot_slip < 1e-12, "{t} {ends}: {}", m.pivot_slip);
            assert!(!m.warnings.iter().any(|w| w.code == "pivot_lift"), "{t}");
        }
    }
}

/// `plan` (with the heel-off search) and `optimise` on a terrain: the plan's
/// margin is `evaluate`'s at its best point, searching `T_h` never loses,
/// and the optimiser never ends below its start.
#[test]
fn plan_and_optimise_on_terrain() {
    let inputs = r#""preset": "paper-fig7", "gait": {"hip_height": 0.595},
        "terrain": {"kind": "stairs", "rise": 0.1}"#;
    let plan = |search: &str| {
        api::plan_json(format!(r#"{{{inputs}, "search": {{{search}}}}}"#).as_bytes()).unwrap()
    };
    let p = plan(r#""resolution": 0.01"#);
    let e = evaluate(&format!(
        r#"{{{inputs}, "hip": {{"x_sd": {}, "x_ed": {}}}}}"#,
        p.hip.x_sd, p.hip.x_ed
    ));
    assert_eq!(p.margin.min, e.margin.min);
    assert!(p.margin.terrain_clearance.is_some());
    let delays = plan(r#""resolution": 0.01, "heel_off_delay": [0.0, 0.1, 0.05]"#);
    assert!(delays.hip.heel_off_delay.is_some());
    assert!(delays.margin.min >= p.margin.min);
    let o = api::optimise_json(format!(r#"{{{inputs}, "max_iterations": 5}}"#).as_bytes()).unwrap();
    assert!(
        o.margin.min >= o.start_margin - 1e-12,
        "{} < {}",
        o.margin.min,
        o.start_margin
    );
    let slope = api::optimise_json(
        br#"{"terrain": {"kind": "slope", "angle": -0.1}, "gait": {"hip_height": 0.65},
            "knots_per_phase": 1, "max_iterations": 5}"#,
    )
    .unwrap();
    assert!(slope.margin.min >= slope.start_margin - 1e-12);
}
