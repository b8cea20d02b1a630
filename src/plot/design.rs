//! The design's figure: the Pareto front in (peak knee torque, margin),
//! with the paper's two foot motions (Fig. 7, Fig. 8) planned the same way
//! and marked, so that the paper's hand comparison and the front can be
//! read off one plot. Drawn as `plot` draws (plotters' SVG backend, text as
//! `<text>` elements).

use crate::plan::design::{Candidate, Design};
use plotters::prelude::*;
use std::path::Path;

const FONT: &str = "sans-serif";
const FRONT: RGBColor = RGBColor(31, 119, 180);
const FIG7: RGBColor = RGBColor(214, 39, 40);
const FIG8: RGBColor = RGBColor(44, 160, 44);

/// A foot motion marked on the figure: its label and its candidate.
pub struct Mark<'a> {
    pub label: &'a str,
    pub candidate: &'a Candidate,
}

fn point(c: &Candidate) -> (f64, f64) {
    (c.peaks["knee_torque"], c.margin * 1e3)
}

/// Draws `design`'s front with `marks` and the knee torque limit, if any,
/// as a dashed vertical line.
pub fn draw(
    design: &Design,
    marks: &[Mark<'_>],
    knee_limit: Option<f64>,
    path: &Path,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("drawing {} failed: {e}", path.display());
    let all: Vec<(f64, f64)> = design
        .front
        .iter()
        .chain(marks.iter().map(|m| m.candidate))
        .map(point)
        .chain(knee_limit.map(|l| (l, design.front.first().map_or(0.0, |c| c.margin * 1e3))))
        .collect();
    if all.is_empty() {
        return Err(format!(
            "drawing {}: the front is empty, nothing to draw",
            path.display()
        ));
    }
    let span = |f: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = all
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        let pad = 0.08 * (hi - lo).max(1.0);
        (lo - pad)..(hi + pad)
    };
    let (xs, ys) = (span(|p| p.0), span(|p| p.1));
    let root = SVGBackend::new(path, (900, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Pareto front of the foot motions: {} of {} candidates",
                design.front.len(),
                design.counts.candidates
            ),
            (FONT, 20),
        )
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(xs.clone(), ys.clone())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("peak knee torque, either leg [N·m]")
        .y_desc("stability margin d [mm]")
        .axis_desc_style((FONT, 17))
        .label_style((FONT, 14))
        .draw()
        .map_err(|e| err(&e))?;
    let mut front: Vec<(f64, f64)> = design.front.iter().map(point).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(front.clone(), FRONT.stroke_width(1)))
        .map_err(|e| err(&e))?;
    chart
        .draw_series(front.iter().map(|&p| Circle::new(p, 4, FRONT.filled())))
        .map_err(|e| err(&e))?
        .label("front (non-dominated within the limits)")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, FRONT.filled()));
    if let Some(r) = &design.recommended {
        chart
            .draw_series([Circle::new(point(r), 9, BLACK.stroke_width(2))])
            .map_err(|e| err(&e))?
            .label(format!(
                "recommended: d = {:.1} mm, knee {:.1} N·m",
                r.margin * 1e3,
                r.peaks["knee_torque"]
            ))
            .legend(|(x, y)| Circle::new((x + 10, y), 7, BLACK.stroke_width(2)));
    }
    for (m, color) in marks.iter().zip([FIG7, FIG8].into_iter().cycle()) {
        let p = point(m.candidate);
        chart
            .draw_series([TriangleMarker::new(p, 9, color.filled())])
            .map_err(|e| err(&e))?
            .label(format!(
                "{}: d = {:.1} mm, knee {:.1} N·m",
                m.label, p.1, p.0
            ))
            .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 7, color.filled()));
    }
    if let Some(l) = knee_limit {
        chart
            .draw_series([PathElement::new(
                vec![(l, ys.start), (l, ys.end)],
                BLACK.mix(0.6).stroke_width(1),
            )])
            .map_err(|e| err(&e))?
            .label(format!("knee limit {l} N·m"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}
