//! The figures: every file is written, parses as SVG (XML with an `svg`
//! root) and carries its axis labels and legend entries as text. A coarse
//! grid keeps the planning behind them fast.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitplan-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// All text of an SVG file, after checking that it is well-formed SVG.
fn svg_text(path: &Path) -> String {
    let raw = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&raw)
        .unwrap_or_else(|e| panic!("{} is not XML: {e}", path.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.is_text())
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join("\n")
}

const EXPECTED: [(&str, &[&str]); 8] = [
    (
        "fig6a_foot_angles.svg",
        &[
            "time t [s]",
            "foot angle θ_a [rad]",
            "left foot",
            "right foot",
            "steady",
        ],
    ),
    (
        "fig6b_foot_heights.svg",
        &["time t [s]", "ankle height z_a [m]", "left ankle"],
    ),
    (
        "fig6c_foot_hip_x.svg",
        &["time t [s]", "x [m]", "hip", "right ankle"],
    ),
    (
        "walk_zmp.svg",
        &[
            "time t [s]",
            "x [m]",
            "ZMP x_zmp",
            "stable region x_max",
            "end",
        ],
    ),
    (
        "fig6d_zmp_hip_frame.svg",
        &[
            "time in the step t − kT_c [s]",
            "x relative to the hip [m]",
            "ZMP x_zmp − x_h",
            "min d =",
        ],
    ),
    (
        "fig7_walk_sticks.svg",
        &["x [m]", "z [m]", "left leg", "right leg"],
    ),
    (
        "margin_map.svg",
        &[
            "x_sd: hip ahead",
            "x_ed: hip ahead",
            "margin d [mm]",
            "optimum (",
        ],
    ),
    (
        "fig9_knee.svg",
        &[
            "knee torque τ [N·m]",
            "knee angular velocity [rad/s]",
            "paper-fig7: peak",
            "paper-fig8: peak",
        ],
    ),
];

fn check_dir(dir: &Path) {
    for (name, labels) in EXPECTED {
        let path = dir.join(name);
        assert!(path.is_file(), "{} was not written", path.display());
        let text = svg_text(&path);
        for label in labels {
            assert!(text.contains(label), "{name} lacks {label:?}");
        }
    }
}

#[test]
fn write_figures_produces_every_figure_with_its_labels() {
    let dir = scratch("lib");
    let req: gaitplan::api::PlanRequest = gaitplan::api::decode_json(
        br#"{"preset": "paper-fig7", "search": {"resolution": 0.025}, "steps": 1}"#,
    )
    .unwrap();
    let files = gaitplan::cli::plots::plan(&req)
        .unwrap()
        .draw(&dir)
        .unwrap();
    assert_eq!(files.len(), EXPECTED.len());
    check_dir(&dir);
    // The ZMP figure names where the minimum is and why.
    let zmp = svg_text(&dir.join("fig6d_zmp_hip_frame.svg"));
    let kinds = [
        "sample",
        "contact_switch",
        "phase_boundary_left",
        "phase_boundary_right",
    ];
    assert!(
        kinds
            .iter()
            .any(|k| zmp.contains(&format!("min_kind \"{k}\""))),
        "{zmp}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_plan_writes_the_plots_and_prints_the_plan() {
    let dir = scratch("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let request = dir.join("request.json");
    std::fs::write(
        &request,
        r#"{"preset": "paper-fig8", "search": {"resolution": 0.025}}"#,
    )
    .unwrap();
    let figures = dir.join("figures");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args(["plan", "--input"])
        .arg(&request)
        .arg("--plots")
        .arg(&figures)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plan: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(plan["margin"]["min"].is_number());
    assert!(plan["actuators"]["peak_torque"]["left_knee"].is_number());
    check_dir(&figures);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_rejects_an_unknown_preset_with_the_api_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args(["plan", "--preset", "paper-fig99"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let body: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(body["error"]["code"], "invalid_field");
    assert_eq!(body["error"]["field"], "preset");
}

/// One search feeds the figures and the answer: the answer printed with
/// `--plots` is the plan the request gets without it, whatever it asks for.
#[test]
fn the_answer_with_figures_is_the_answer_without() {
    use gaitplan::plan::Job;
    for body in [
        r#"{"preset": "paper-fig8", "search": {"resolution": 0.025}}"#,
        r#"{"preset": "paper-fig7", "search": {"resolution": 0.025, "map": true}, "output": {"series": true}, "steps": 1}"#,
    ] {
        let req: gaitplan::api::PlanRequest = gaitplan::api::decode_json(body.as_bytes()).unwrap();
        let plain = serde_json::to_string(&req.job().and_then(|j| j.run()).unwrap()).unwrap();
        let planned = gaitplan::cli::plots::plan(&req).unwrap();
        let with = serde_json::to_string(&planned.answer().unwrap()).unwrap();
        assert_eq!(plain, with, "{body}");
    }
}

/// The longest black polyline of an SVG, in points: the ground profile of
/// the stick figure.
fn longest_black_path(path: &Path) -> usize {
    let raw = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&raw).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some("#000000"))
        .map(|n| {
            n.attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .count()
        })
        .max()
        .unwrap_or(0)
}

/// On stairs the stick figure walks over treads and risers, and the ZMP
/// figure says on which plane its ZMP is taken; on a slope, along it.
#[test]
fn terrain_plots_draw_the_ground_and_name_it() {
    for (terrain, title, zmp_note, min_points) in [
        (
            r#"{"kind": "stairs", "rise": 0.1}"#,
            "stairs of 0.1 m",
            "(on the rear tread)",
            // Two points per riser crossed (three in a walk of one step),
            // and the two ends.
            8,
        ),
        (
            r#"{"kind": "slope", "angle": 0.1}"#,
            "slope 0.1 rad",
            "(along it)",
            2,
        ),
    ] {
        let dir = scratch("terrain");
        let body = format!(
            r#"{{"preset": "paper-fig7", "terrain": {terrain}, "gait": {{"hip_height": 0.6}},
                "search": {{"resolution": 0.025}}, "steps": 1}}"#
        );
        let req: gaitplan::api::PlanRequest = gaitplan::api::decode_json(body.as_bytes()).unwrap();
        gaitplan::cli::plots::plan(&req)
            .unwrap()
            .draw(&dir)
            .unwrap();
        check_dir(&dir);
        let sticks = dir.join("fig7_walk_sticks.svg");
        assert!(svg_text(&sticks).contains(title), "{terrain}");
        assert!(longest_black_path(&sticks) >= min_points, "{terrain}");
        let zmp = svg_text(&dir.join("fig6d_zmp_hip_frame.svg"));
        assert!(zmp.contains(zmp_note), "{terrain}: {zmp}");
        let _ = std::fs::remove_dir_all(&dir);
    }
    // Level ground keeps its flat line and plain titles.
    let dir = scratch("level");
    let req: gaitplan::api::PlanRequest =
        gaitplan::api::decode_json(br#"{"search": {"resolution": 0.025}, "steps": 1}"#).unwrap();
    gaitplan::cli::plots::plan(&req)
        .unwrap()
        .draw(&dir)
        .unwrap();
    let sticks = dir.join("fig7_walk_sticks.svg");
    assert!(!svg_text(&sticks).contains("stairs"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The terrain sweep: both presets over every slope and stair of the
/// figure, the level rows of both kinds equal, and the figure with its
/// panels, legends and notes; the CLI prints the same sweep.
#[test]
fn terrain_sweep_figure_and_command() {
    use gaitplan::plan::sweep::{terrain_sweep, ANGLES, RISES};
    let sweeps = terrain_sweep(0.05).unwrap();
    assert_eq!(sweeps.len(), 2);
    for s in &sweeps {
        assert_eq!(s.rows.len(), ANGLES.len() + RISES.len());
        let level: Vec<_> = s.rows.iter().filter(|r| r.value == 0.0).collect();
        assert_eq!(level.len(), 2);
        assert_eq!(level[0].best, level[1].best, "{}", s.preset);
        for r in &s.rows {
            // Raising the apex is only tried where the swing hits a stair,
            // and what it finds does not.
            assert_eq!(r.clearing_lift.is_some(), r.cleared.is_some());
            if let Some(c) = r.cleared {
                assert!(r.best.collides && !c.collides, "{} {}", s.preset, r.value);
            }
            assert!(r.hip_lowered >= 0.0);
        }
    }
    // paper-fig8's 2 cm apex hits the stairs going up.
    let fig8 = &sweeps[1];
    assert!(fig8
        .rows
        .iter()
        .filter(|r| r.kind == "stairs" && r.value > 0.0)
        .all(|r| r.best.collides));

    let dir = scratch("sweep");
    let out = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args(["terrain-sweep", "--resolution", "0.05", "--plots"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(printed, serde_json::to_value(&sweeps).unwrap());
    let text = svg_text(&dir.join("terrain_sweep.svg"));
    for label in [
        "slope angle α [rad] (+ = uphill)",
        "stair rise H [m] (+ = up)",
        "best margin d [mm]",
        "friction_required |F_t|/F_n",
        "paper-fig7 (margin, apex_lift 0.16 m)",
        "paper-fig8, apex_lift raised to clear the stairs",
        "hollow marker",
        "apex_lift that clears the stairs",
    ] {
        assert!(text.contains(label), "terrain_sweep.svg lacks {label:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    let bad = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
        .args(["terrain-sweep", "--resolution", "0"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

/// The lateral figures' files and the labels each must carry.
const LATERAL: [(&str, &[&str]); 3] = [
    (
        "lateral_footprint.svg",
        &[
            "x [m] (forward)",
            "y [m] (left)",
            "left sole (footholds 0, 2D_s)",
            "right sole (footholds D_s, 3D_s)",
            "support polygon, double support",
            "support polygon, single support",
            "ZMP (x_zmp, y_zmp)",
            "hip (x_h, y_h)",
            "3-D minimum d =",
            "mirrored in y",
        ],
    ),
    (
        "lateral_frontal.svg",
        &[
            "y [m]",
            "z [m]",
            "left leg",
            "right leg",
            "t = 0.000 s: heel strike (right)",
            "heel strike (left)",
            "mid single support",
            "support polygon's y extent",
        ],
    ),
    (
        "lateral_sway.svg",
        &[
            "time t [s]",
            "y [m] (left)",
            "lateral hip y_h",
            "ZMP y_zmp",
            "support polygon y_min",
            "support polygon y_max",
            "double support",
            "lateral_min",
            "3-D min d =",
        ],
    ),
];

fn check_lateral_dir(dir: &Path) {
    for (name, labels) in LATERAL {
        let path = dir.join(name);
        assert!(path.is_file(), "{} was not written", path.display());
        let text = svg_text(&path);
        for label in labels {
            assert!(text.contains(label), "{name} lacks {label:?}");
        }
    }
}

/// `(x, y)` pixel points of every polyline of `stroke` in an SVG.
fn polylines(path: &Path, stroke: &str) -> Vec<Vec<(i64, i64)>> {
    let raw = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&raw).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(stroke))
        .map(|n| {
            n.attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

fn count_tag(path: &Path, tag: &str) -> usize {
    let raw = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&raw).unwrap();
    doc.descendants().filter(|n| n.has_tag_name(tag)).count()
}

/// A 3-D plan draws its lateral figures from its own series: the footprint
/// holds the support polygons of both steps and the ZMP path twice, the
/// second step being the first mirrored in y and moved on by a step.
#[test]
fn lateral_figures_draw_the_3d_plan_over_two_steps() {
    use gaitplan::plan::Job;
    // The answer is the one without figures, whatever it asks for.
    let asking = r#"{"preset": "paper-fig7", "lateral": {"step_width": 0.24},
        "search": {"resolution": 0.025, "map": true}, "output": {"series": true}}"#;
    let body = r#"{"preset": "paper-fig8", "lateral": {}, "search": {"resolution": 0.025}}"#;
    let mut planned = None;
    for body in [asking, body] {
        let req: gaitplan::api::PlanRequest = gaitplan::api::decode_json(body.as_bytes()).unwrap();
        let p = gaitplan::cli::plots::plan(&req).unwrap();
        let plain = req.call_job().and_then(|j| j.run()).unwrap();
        let with = serde_json::to_value(p.answer().unwrap()).unwrap();
        assert_eq!(serde_json::to_value(&plain).unwrap(), with, "{body}");
        assert!(with["hip"]["y_s"].is_number());
        let asked = body == asking;
        assert_eq!(with.get("series").is_some(), asked, "{body}");
        assert_eq!(with["search"]["lateral"].get("map").is_some(), asked);
        planned = Some(p);
    }
    let planned = planned.unwrap();

    let dir = scratch("lateral");
    let files = planned.draw(&dir).unwrap();
    assert_eq!(files.len(), LATERAL.len());
    check_lateral_dir(&dir);
    // Only the lateral figures: a 3-D plan has no Fig. 6–9 to draw.
    assert!(!dir.join("fig6d_zmp_hip_frame.svg").exists());

    let footprint = dir.join("lateral_footprint.svg");
    // The support polygon of each contact phase, in both steps: fig8's
    // flat feet have one double and one single support phase a step.
    assert_eq!(count_tag(&footprint, "polygon"), 4);
    // The ZMP path of each step (black), with every sample of the period.
    let zmp = polylines(&footprint, "#000000");
    let zmp: Vec<_> = zmp.iter().filter(|p| p.len() == 181).collect();
    assert_eq!(zmp.len(), 2, "two ZMP paths of 181 samples");
    let (a, b) = (zmp[0], zmp[1]);
    // Mirrored and shifted, to the pixel: x moves by one step length, y is
    // reflected about y = 0.
    let dx = b[0].0 - a[0].0;
    let sy = b[0].1 + a[0].1;
    assert!(dx > 100, "the second step is ahead: {dx} px");
    for (p, q) in a.iter().zip(b.iter()) {
        assert!((q.0 - p.0 - dx).abs() <= 1, "{p:?} {q:?}");
        assert!((q.1 + p.1 - sy).abs() <= 1, "{p:?} {q:?}");
    }
    // Four sole rectangles (closed, five points), two per side.
    for color in ["#1F77B4", "#D62728"] {
        let soles = polylines(&footprint, color)
            .into_iter()
            .filter(|p| p.len() == 5 && p[0] == p[4])
            .count();
        assert_eq!(soles, 2, "{color}");
    }
    // The frontal view: two legs (hip, knee, ankle, sole) in each of six
    // panels.
    let frontal = dir.join("lateral_frontal.svg");
    for color in ["#1F77B4", "#D62728"] {
        let legs = polylines(&frontal, color)
            .into_iter()
            .filter(|p| p.len() == 6)
            .count();
        assert_eq!(legs, 6, "{color}");
    }
    let _ = std::fs::remove_dir_all(&dir);

    // `steps` with lateral: the 3-D walk, answered as without figures
    // (its series dropped when not asked for), and bad `steps` the same 422.
    let req: gaitplan::api::PlanRequest = gaitplan::api::decode_json(
        br#"{"lateral": {}, "search": {"resolution": 0.025}, "steps": 1}"#,
    )
    .unwrap();
    let answer = gaitplan::cli::plots::plan(&req).unwrap().answer().unwrap();
    let plain = req.call_job().and_then(|j| j.run()).unwrap();
    assert_eq!(answer, plain);
    let gaitplan::plan::PlanAnswer::Lateral(p) = &answer else {
        panic!("a lateral plan")
    };
    let walk = p.walk.as_ref().unwrap();
    assert!(walk.series.is_none() && walk.margin.whole.lateral_min.is_some());
    let a = walk.actuators.as_ref().unwrap();
    assert!(a.series.is_none() && a.peak_torque.left_hip_roll.is_some());
    let bad = gaitplan::api::PlanRequest {
        steps: Some(0),
        ..req
    };
    let err = gaitplan::cli::plots::plan(&bad).err().unwrap();
    let plain = bad.call_job().and_then(|j| j.run()).unwrap_err();
    assert_eq!(err.field_name(), Some("steps"));
    assert_eq!(plain.field_name(), Some("steps"));
}

/// `gaitplan plan` answers a lateral request with and without `--plots`
/// alike, and writes the lateral figures.
#[test]
fn cli_plans_a_lateral_request_with_its_figures() {
    let dir = scratch("cli-lateral");
    std::fs::create_dir_all(&dir).unwrap();
    let request = dir.join("request.json");
    std::fs::write(
        &request,
        r#"{"preset": "paper-fig7", "lateral": {}, "search": {"resolution": 0.025}}"#,
    )
    .unwrap();
    let run = |plots: Option<&Path>| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_gaitplan"));
        cmd.args(["plan", "--input"]).arg(&request);
        if let Some(p) = plots {
            cmd.arg("--plots").arg(p);
        }
        let out = cmd.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let figures = dir.join("figures");
    let with = run(Some(&figures));
    assert!(with["margin"]["lateral_min"].is_number());
    assert_eq!(with, run(None));
    check_lateral_dir(&figures);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The committed lateral figures (README, docs/model.md §11) are what
/// `gaitplan plan --plots` draws for both presets with the default lateral
/// plane.
#[test]
fn committed_lateral_figures_are_the_drawn_ones() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/figures");
    for preset in ["fig7", "fig8"] {
        let body = format!(r#"{{"preset": "paper-{preset}", "lateral": {{}}}}"#);
        let req: gaitplan::api::PlanRequest = gaitplan::api::decode_json(body.as_bytes()).unwrap();
        let dir = scratch(&format!("lateral-{preset}"));
        gaitplan::cli::plots::plan(&req)
            .unwrap()
            .draw(&dir)
            .unwrap();
        for (name, _) in LATERAL {
            let drawn = std::fs::read_to_string(dir.join(name)).unwrap();
            let kept = committed.join(name.replace(".svg", &format!("_{preset}.svg")));
            let kept = std::fs::read_to_string(&kept)
                .unwrap_or_else(|e| panic!("{}: {e}", kept.display()));
            assert!(
                drawn == kept,
                "{} differs from the drawn figure (regenerate it: docs/model.md §11)",
                name
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
