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
