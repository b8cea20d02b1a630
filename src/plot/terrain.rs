//! The terrain sweep (docs/terrain.md): how the paper's two patterns fare
//! on slopes and stairs, drawn from [`crate::plan::sweep`]'s result.

use super::{draw_err, svg, PlotError, FONT, GREY, LEFT, RIGHT};
use crate::plan::sweep::{Best, PresetSweep, Row};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::Path;

/// One curve: label, colour, dashed, points `(x, y, hits a stair)`.
struct Curve {
    label: String,
    color: RGBColor,
    dashed: bool,
    points: Vec<(f64, f64, bool)>,
}

fn curves(
    sweeps: &[PresetSweep],
    kind: &str,
    scale: f64,
    pick: impl Fn(&Best) -> f64,
    y_of: &str,
) -> Vec<Curve> {
    let mut out = Vec::new();
    for (s, color) in sweeps.iter().zip([LEFT, RIGHT]) {
        let rows: Vec<&Row> = s.rows.iter().filter(|r| r.kind == kind).collect();
        out.push(Curve {
            label: format!("{} ({y_of}, apex_lift {:.2} m)", s.preset, s.apex_lift),
            color,
            dashed: false,
            points: rows
                .iter()
                .map(|r| (r.value, pick(&r.best) * scale, r.best.collides))
                .collect(),
        });
        let cleared: Vec<_> = rows
            .iter()
            .filter_map(|r| r.cleared.map(|c| (r.value, pick(&c) * scale, c.collides)))
            .collect();
        if !cleared.is_empty() {
            out.push(Curve {
                label: format!("{}, apex_lift raised to clear the stairs", s.preset),
                color,
                dashed: true,
                points: cleared,
            });
        }
    }
    out
}

fn panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    curves: &[Curve],
    zero_line: bool,
) -> Result<(), PlotError> {
    let xs = curves.iter().flat_map(|c| c.points.iter().map(|p| p.0));
    let ys = curves.iter().flat_map(|c| c.points.iter().map(|p| p.1));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (mut y0, mut y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if zero_line {
        y0 = y0.min(0.0);
    }
    let pad = 0.08 * (y1 - y0).max(1e-6);
    y0 -= pad;
    y1 += pad + 0.35 * (y1 - y0); // room for the legend
    let dx = 0.05 * (x1 - x0);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 20))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d((x0 - dx)..(x1 + dx), y0..y1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FONT, 17))
        .label_style((FONT, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)?;
    if zero_line {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x0 - dx, 0.0), (x1 + dx, 0.0)],
                GREY.stroke_width(1),
            )))
            .map_err(draw_err)?;
    }
    for c in curves {
        let style = c.color.stroke_width(2);
        let pts = c.points.iter().map(|p| (p.0, p.1));
        let drawn = if c.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 8, 5, style))
        } else {
            chart.draw_series(LineSeries::new(pts, style))
        }
        .map_err(draw_err)?;
        let (color, dashed) = (c.color, c.dashed);
        drawn.label(c.label.clone()).legend(move |(x, y)| {
            let pts = vec![(x, y), (x + 24, y)];
            if dashed {
                DashedPathElement::new(pts, 6, 4, color.stroke_width(2)).into_dyn()
            } else {
                PathElement::new(pts, color.stroke_width(2)).into_dyn()
            }
        });
        // Filled: a walkable swing; hollow: the swing hits a stair.
        chart
            .draw_series(c.points.iter().map(|&(x, y, hits)| {
                if hits {
                    Circle::new((x, y), 5, c.color.stroke_width(2))
                } else {
                    Circle::new((x, y), 4, c.color.filled())
                }
            }))
            .map_err(draw_err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, 13))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

/// Lines of the notes under the figure: hip heights lowered, apex lifts.
fn notes(sweeps: &[PresetSweep]) -> Vec<String> {
    let mut out = vec![
        "hollow marker: the best point's swing hits a stair (terrain_collision), not a walkable gait"
            .to_string(),
    ];
    for s in sweeps {
        let lowered: Vec<String> = s
            .rows
            .iter()
            .filter(|r| r.hip_lowered > 0.0)
            .map(|r| {
                format!(
                    "{} {:+.2}: hip_height {:.3} m ({:.0} mm lower)",
                    r.kind,
                    r.value,
                    r.hip_height,
                    r.hip_lowered * 1e3
                )
            })
            .collect();
        let lifts: Vec<String> = s
            .rows
            .iter()
            .filter(|r| r.best.collides)
            .map(|r| match (r.clearing_lift, r.cleared) {
                (Some(l), Some(c)) => format!(
                    "rise {:+.2} m: {:.2} m ({:+.1} mm)",
                    r.value,
                    l,
                    c.margin * 1e3
                ),
                _ => format!("rise {:+.2} m: none up to 0.40 m", r.value),
            })
            .collect();
        out.push(format!(
            "{}: {}",
            s.preset,
            if lowered.is_empty() {
                "its hip_height reaches a grid point on every terrain shown".to_string()
            } else {
                lowered.join(", ")
            }
        ));
        if !lifts.is_empty() {
            out.push(format!(
                "    apex_lift that clears the stairs (margin then): {}",
                lifts.join(", ")
            ));
        }
    }
    out
}

/// Best margin and the friction it needs against slope angle and stair
/// rise, both presets.
pub fn sweep_figure(path: &Path, sweeps: &[PresetSweep]) -> Result<(), PlotError> {
    let root = svg(path, (1400, 1110))?;
    let (body, foot) = root.split_vertically(960);
    let cells = body.split_evenly((2, 2));
    let margin = |b: &Best| b.margin;
    let friction = |b: &Best| b.friction;
    panel(
        &cells[0],
        "Best margin on a slope",
        "slope angle α [rad] (+ = uphill)",
        "best margin d [mm]",
        &curves(sweeps, "slope", 1e3, margin, "margin"),
        true,
    )?;
    panel(
        &cells[1],
        "Best margin on stairs",
        "stair rise H [m] (+ = up)",
        "best margin d [mm]",
        &curves(sweeps, "stairs", 1e3, margin, "margin"),
        true,
    )?;
    panel(
        &cells[2],
        "Friction needed at the best point, slope",
        "slope angle α [rad]",
        "friction_required |F_t|/F_n",
        &curves(sweeps, "slope", 1.0, friction, "friction"),
        false,
    )?;
    panel(
        &cells[3],
        "Friction needed at the best point, stairs",
        "stair rise H [m]",
        "friction_required |F_t|/F_n",
        &curves(sweeps, "stairs", 1.0, friction, "friction"),
        false,
    )?;
    for (k, line) in notes(sweeps).iter().enumerate() {
        foot.draw(&Text::new(
            line.clone(),
            (20, 8 + 24 * k as i32),
            (FONT, 15).into_font(),
        ))
        .map_err(draw_err)?;
    }
    root.present().map_err(draw_err)
}
