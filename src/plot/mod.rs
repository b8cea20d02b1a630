//! SVG figures in the manner of the paper's Fig. 6–9, drawn with plotters'
//! SVG backend only, so that no system font is needed (text stays `<text>`
//! elements that any viewer renders).
//!
//! [`write_figures`] draws planned results (the plan, its walk, both presets
//! for Fig. 9) into one file per figure; every axis carries its quantity and
//! unit; [`lateral::write_lateral_figures`] draws a 3-D plan's (docs/model.md
//! §11). They never plan: `gaitplan plan --plots` searches once.

pub mod design;
pub mod lateral;
pub mod terrain;

use crate::model::Model;
use crate::motion::dynamics::{Actuators, Body};
use crate::motion::foot::Side;
use crate::motion::hip::HipTrajectory;
use crate::plan::report::{InstantKind, MarginReport, Series};
use crate::plan::search::{MarginMap, Plan};
use crate::plan::walk::{Phase, Walk};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::fmt;
use std::path::{Path, PathBuf};

/// Steady steps of the walk drawn when the request asks for none.
pub const DEFAULT_PLOT_STEPS: i64 = 2;

/// Most steady steps drawn: longer walks only repeat the steady step and
/// would crowd the stick figures into an unreadable strip.
pub const MAX_PLOT_STEPS: usize = 6;

/// Interval between two stick figures of the walk strip (s).
const STICK_INTERVAL: f64 = 0.3;

#[derive(Debug)]
pub enum PlotError {
    /// The planning itself failed (docs/api.md error).
    Plan(crate::Error),
    /// Creating the directory or drawing a file failed.
    Draw(String),
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::Plan(e) => write!(f, "planning failed: {e}"),
            PlotError::Draw(e) => write!(f, "drawing failed: {e}"),
        }
    }
}

impl std::error::Error for PlotError {}

impl From<crate::Error> for PlotError {
    fn from(e: crate::Error) -> Self {
        PlotError::Plan(e)
    }
}

fn draw_err<E: fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

const LEFT: RGBColor = RGBColor(31, 119, 180);
const RIGHT: RGBColor = RGBColor(214, 39, 40);
const HIP: RGBColor = RGBColor(44, 160, 44);
const GREY: RGBColor = RGBColor(120, 120, 120);
const FONT: &str = "sans-serif";

/// A line to draw: label, points, colour, dashed.
struct Line {
    label: String,
    points: Vec<(f64, f64)>,
    color: RGBColor,
    dashed: bool,
}

impl Line {
    fn new(label: impl Into<String>, x: &[f64], y: &[f64], color: RGBColor) -> Line {
        Line {
            label: label.into(),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            color,
            dashed: false,
        }
    }

    fn dashed(mut self) -> Line {
        self.dashed = true;
        self
    }
}

/// Data range with a little headroom.
fn range(lines: &[Line], pick: impl Fn(&(f64, f64)) -> f64) -> (f64, f64) {
    let (lo, hi) = lines
        .iter()
        .flat_map(|l| l.points.iter().map(&pick))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let pad = 0.05 * (hi - lo).max(1e-6);
    (lo - pad, hi + pad)
}

/// A shaded time interval with a label at its top.
struct Band {
    from: f64,
    to: f64,
    label: &'static str,
    color: RGBColor,
}

/// One time-series panel: lines over optional shaded bands, marked points
/// with a note, a legend and labelled axes.
fn line_panel(
    area: &Area,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[Line],
    bands: &[Band],
    marks: &[(f64, f64, String)],
) -> Result<(), PlotError> {
    let (x0, x1) = range(lines, |p| p.0);
    let (y0, y1) = range(lines, |p| p.1);
    let y1 = y1 + 0.12 * (y1 - y0); // room for the legend
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FONT, 18))
        .label_style((FONT, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)?;
    for b in bands {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(b.from, y0), (b.to, y1)],
                b.color.mix(0.12).filled(),
            )))
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                b.label,
                (b.from + 0.01 * (x1 - x0), y1 - 0.02 * (y1 - y0)),
                (FONT, 14).into_font().color(&GREY),
            )))
            .map_err(draw_err)?;
    }
    for l in lines {
        let style = l.color.stroke_width(2);
        let color = l.color;
        let drawn = if l.dashed {
            chart.draw_series(DashedLineSeries::new(l.points.iter().copied(), 8, 5, style))
        } else {
            chart.draw_series(LineSeries::new(l.points.iter().copied(), style))
        }
        .map_err(draw_err)?;
        let dashed = l.dashed;
        drawn.label(l.label.clone()).legend(move |(x, y)| {
            let style = color.stroke_width(2);
            let pts = vec![(x, y), (x + 24, y)];
            if dashed {
                DashedPathElement::new(pts, 6, 4, style).into_dyn()
            } else {
                PathElement::new(pts, style).into_dyn()
            }
        });
    }
    for (x, y, text) in marks {
        chart
            .draw_series([
                Circle::new((*x, *y), 7, BLACK.stroke_width(2)),
                Circle::new((*x, *y), 2, BLACK.filled()),
            ])
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(*x, y0), (*x, y1)],
                4,
                4,
                BLACK.stroke_width(1),
            )))
            .map_err(draw_err)?;
        // Keep the note inside the plot: left of the mark on the right half.
        let right_half = *x > 0.5 * (x0 + x1);
        let anchor = if right_half {
            (*x - 0.02 * (x1 - x0), y0 + 0.1 * (y1 - y0))
        } else {
            (*x + 0.02 * (x1 - x0), y0 + 0.1 * (y1 - y0))
        };
        let pos = if right_half {
            Pos::new(HPos::Right, VPos::Center)
        } else {
            Pos::new(HPos::Left, VPos::Center)
        };
        for (k, line) in text.lines().enumerate() {
            let at = (anchor.0, anchor.1 + (k as f64) * -0.06 * (y1 - y0));
            chart
                .draw_series(std::iter::once(Text::new(
                    line.to_string(),
                    at,
                    TextStyle::from((FONT, 15).into_font()).pos(pos),
                )))
                .map_err(draw_err)?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

fn svg<'a>(path: &'a Path, size: (u32, u32)) -> Result<Area<'a>, PlotError> {
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    Ok(root)
}

fn phase_bands(walk: &Walk) -> Vec<Band> {
    walk.phases()
        .into_iter()
        .map(|(p, from, to)| match p {
            Phase::Start => Band {
                from,
                to,
                label: "start",
                color: RGBColor(255, 160, 0),
            },
            Phase::Steady => Band {
                from,
                to,
                label: "steady",
                color: RGBColor(80, 80, 80),
            },
            Phase::End => Band {
                from,
                to,
                label: "end",
                color: RGBColor(148, 103, 189),
            },
        })
        .collect()
}

/// Why the minimum is where it is, in words (docs/model.md §7 instant kinds).
pub fn explain_minimum(model: &Model, m: &MarginReport, series: &Series) -> String {
    let g = &model.gait;
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-9;
    // Which bound binds: the series sample nearest the minimum tells.
    let i = nearest(&series.t, m.min_time);
    let at_front = series.region_max[i] - series.zmp_x[i] < series.zmp_x[i] - series.region_min[i];
    let side = if at_front { "front" } else { "rear" };
    match m.min_kind {
        InstantKind::ContactSwitch => format!(
            "contact switch: a heel/toe crosses ε = {:.1} mm and stops counting; ZMP at the {side} bound",
            model.sampling.contact_tolerance * 1e3
        ),
        InstantKind::PhaseBoundaryLeft if near(m.min_time, g.step_period) => {
            format!("T_c⁻, just before heel strike: single support, ZMP at the stance foot's {}",
                if at_front { "toe" } else { "heel" })
        }
        InstantKind::PhaseBoundaryLeft => format!("left limit of a phase boundary; ZMP at the {side} bound"),
        InstantKind::PhaseBoundaryRight => format!("right limit of a phase boundary; ZMP at the {side} bound"),
        InstantKind::Sample => format!("ordinary sample; ZMP at the {side} bound"),
    }
}

fn nearest(t: &[f64], x: f64) -> usize {
    t.iter()
        .enumerate()
        .min_by(|a, b| (a.1 - x).abs().total_cmp(&(b.1 - x).abs()))
        .map_or(0, |(i, _)| i)
}

/// The paper's Fig. 6(d): ZMP and stable region relative to the hip over one
/// steady period, the minimum marked and explained.
fn zmp_figure(path: &Path, model: &Model, plan: &Plan) -> Result<(), PlotError> {
    let s = plan
        .series
        .as_ref()
        .ok_or_else(|| PlotError::Draw("the ZMP figure needs a plan with its series".into()))?;
    // The hip's position along the ground (its x off a slope), so that on
    // a slope ZMP and hip are both measured along it.
    let ground = &model.ground;
    let hip: Vec<f64> = s
        .hip_x
        .iter()
        .zip(&s.hip_z)
        .map(|(&x, &z)| ground.along((x, z)))
        .collect();
    let rel = |v: &[f64]| -> Vec<f64> { v.iter().zip(&hip).map(|(a, h)| a - h).collect() };
    let lines = [
        Line::new("ZMP x_zmp − x_h", &s.t, &rel(&s.zmp_x), RIGHT),
        Line::new("stable region x_min − x_h", &s.t, &rel(&s.region_min), LEFT).dashed(),
        Line::new("stable region x_max − x_h", &s.t, &rel(&s.region_max), HIP).dashed(),
    ];
    let m = &plan.margin;
    let i = nearest(&s.t, m.min_time);
    let mark = (
        m.min_time,
        s.zmp_x[i] - hip[i],
        format!(
            "min d = {:.2} mm at t = {:.4} s (min_kind {})\n{}",
            m.min * 1e3,
            m.min_time,
            serde_json::to_string(&m.min_kind).expect("kinds serialise"),
            explain_minimum(model, m, s)
        ),
    );
    let root = svg(path, (1100, 650))?;
    let g = &model.gait;
    let bands = [Band {
        from: 0.0,
        to: g.double_support,
        label: "double support",
        color: RGBColor(255, 160, 0),
    }];
    line_panel(
        &root,
        &format!(
            "(d) ZMP in the hip frame, steady period at (x_sd, x_ed) = ({:.3}, {:.3}) m{}",
            plan.hip.x_sd,
            plan.hip.x_ed,
            terrain_note(model)
        ),
        "time in the step t − kT_c [s]",
        "x relative to the hip [m]",
        &lines,
        &bands,
        &[mark],
    )?;
    root.present().map_err(draw_err)
}

/// The terrain named in a title (nothing on level ground).
fn terrain_note(model: &Model) -> String {
    match model.terrain {
        _ if model.ground.is_level() => String::new(),
        crate::model::terrain::Terrain::Slope { angle } => {
            format!(", slope {angle} rad (along it)")
        }
        crate::model::terrain::Terrain::Stairs { rise, .. } => {
            format!(", stairs of {rise} m (on the rear tread)")
        }
        crate::model::terrain::Terrain::Level => String::new(),
    }
}

/// The ground's profile from `x0` to `x1` (docs/model.md §10): a line on
/// level ground and slopes, treads and risers on stairs.
fn ground_profile(model: &Model, x0: f64, x1: f64) -> Vec<(f64, f64)> {
    let g = &model.ground;
    let mut pts = vec![(x0, g.surface(x0))];
    for (cx, _) in g.corners(x0, x1) {
        pts.push((cx, g.surface(cx - 1e-9)));
        pts.push((cx, g.surface(cx)));
    }
    pts.push((x1, g.surface(x1)));
    pts
}

/// The walk strip (the paper's Fig. 7/8): stick figures every
/// [`STICK_INTERVAL`], left leg blue, right leg red, over the ground.
fn stick_figure(path: &Path, model: &Model, walk: &Walk) -> Result<(), PlotError> {
    let r = &model.robot;
    let g = &model.gait;
    let te = walk.duration();
    let count = (te / STICK_INTERVAL).floor() as usize;
    let mut figures = Vec::with_capacity(count + 1);
    for i in 0..=count {
        let t = (i as f64 * STICK_INTERVAL).min(te);
        let side = if i == count { Side::Left } else { Side::Right };
        let body = Body::new(model, walk.hip(t), walk.feet(t, side), t)?;
        figures.push(body);
    }
    let x_end = (walk.steps() as f64 + 2.0) * g.step_length + r.foot.toe_length;
    let (x0, x1) = (-r.foot.heel_length - 0.1, x_end + 0.1);
    let profile = ground_profile(model, x0, x1);
    let (low, high) = profile
        .iter()
        .fold((0.0f64, 0.0f64), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let (bottom, top) = (low - 0.05, high + g.hip_height + r.trunk.length + 0.1);
    let width = 1800u32;
    let height = ((width as f64 - 120.0) * (top - bottom) / (x1 - x0)) as u32 + 140;
    let root = svg(path, (width, height.max(360)))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Walk of {} steady steps, a stick figure every {:.2} s (blue: left leg, red: right leg){}",
                walk.steps(),
                STICK_INTERVAL,
                terrain_note(model).replace(" (along it)", "").replace(" (on the rear tread)", "")
            ),
            (FONT, 22),
        )
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, bottom..top)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("z [m]")
        .axis_desc_style((FONT, 18))
        .label_style((FONT, 14))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()
        .map_err(draw_err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            profile,
            BLACK.stroke_width(2),
        )))
        .map_err(draw_err)?;
    let p = |j: &crate::model::jet::Jet2| (j.x.v, j.z.v);
    let (st, ct) = g.trunk_angle.sin_cos();
    for (n, body) in figures.iter().enumerate() {
        let fade = if n % 2 == 0 { 1.0 } else { 0.55 };
        let hip = p(&body.hip);
        let head = (hip.0 + r.trunk.length * ct, hip.1 + r.trunk.length * st);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![hip, head],
                BLACK.mix(fade).stroke_width(2),
            )))
            .map_err(draw_err)?;
        for (k, color) in [(0, LEFT), (1, RIGHT)] {
            let f = &body.feet[k];
            let pts = vec![
                hip,
                p(&body.legs[k].knee),
                p(&f.ankle),
                p(&f.heel(&r.foot)),
                p(&f.toe(&r.foot)),
                p(&f.ankle),
            ];
            chart
                .draw_series(std::iter::once(PathElement::new(
                    pts,
                    color.mix(fade).stroke_width(2),
                )))
                .map_err(draw_err)?;
        }
    }
    for (label, color) in [("left leg", LEFT), ("right leg", RIGHT), ("trunk", BLACK)] {
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            .map_err(draw_err)?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .draw()
        .map_err(draw_err)?;
    root.present().map_err(draw_err)
}

/// A perceptually ordered colour ramp (dark blue → green → yellow), `u` in [0, 1].
fn ramp(u: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.5, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    let u = u.clamp(0.0, 1.0);
    let k = STOPS.iter().position(|s| s.0 >= u).unwrap_or(4).max(1);
    let (a, b) = (STOPS[k - 1], STOPS[k]);
    let w = (u - a.0) / (b.0 - a.0);
    let c = |i: usize| (a.1[i] + w * (b.1[i] - a.1[i])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// Depth of the heat map's colour scale below the best margin (m): the map
/// reaches metres below zero far from the optimum, which would leave no
/// contrast where it matters.
const MAP_DEPTH: f64 = 0.25;

/// The margin map of the search as a heat map with the optimum marked.
fn map_figure(path: &Path, plan: &Plan, map: &MarginMap) -> Result<(), PlotError> {
    let values: Vec<f64> = map.margin.iter().flatten().flatten().copied().collect();
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lo = values
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .max(hi - MAP_DEPTH);
    let res = plan.search.resolution;
    let (xs, xe) = (&map.x_sd, &map.x_ed);
    let span = |v: &[f64]| (v[0] - 0.5 * res, v[v.len() - 1] + 0.5 * res);
    let (a0, a1) = span(xs);
    let (b0, b1) = span(xe);
    let root = svg(path, (1000, 820))?;
    let (main, bar) = root.split_horizontally(860);
    let mut chart = ChartBuilder::on(&main)
        .caption(
            format!(
                "Stability margin over the hip knots ({} grid, {} of {} points unreachable, grey)",
                format_args!("{:.0} mm", res * 1e3),
                plan.search.infeasible,
                plan.search.evaluated
            ),
            (FONT, 20),
        )
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(a0..a1, b0..b1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("x_sd: hip ahead of the rear ankle at kT_c [m]")
        .y_desc("x_ed: hip ahead of the rear ankle at kT_c + T_d [m]")
        .axis_desc_style((FONT, 17))
        .label_style((FONT, 14))
        .disable_mesh()
        .draw()
        .map_err(draw_err)?;
    let half = |v: &[f64], i: usize| {
        let l = if i == 0 {
            v[0] - 0.5 * res
        } else {
            0.5 * (v[i - 1] + v[i])
        };
        let h = if i + 1 == v.len() {
            v[i] + 0.5 * res
        } else {
            0.5 * (v[i] + v[i + 1])
        };
        (l, h)
    };
    let cells = map.margin.iter().enumerate().flat_map(|(i, row)| {
        row.iter().enumerate().map(move |(j, v)| {
            let (x0, x1) = half(xs, i);
            let (y0, y1) = half(xe, j);
            let color = match v {
                Some(v) => ramp((v - lo) / (hi - lo).max(1e-12)),
                None => RGBColor(200, 200, 200),
            };
            Rectangle::new([(x0, y0), (x1, y1)], color.filled())
        })
    });
    chart.draw_series(cells).map_err(draw_err)?;
    let best = (plan.hip.x_sd, plan.hip.x_ed);
    chart
        .draw_series([
            Circle::new(best, 9, WHITE.stroke_width(3)),
            Circle::new(best, 9, BLACK.stroke_width(1)),
        ])
        .map_err(draw_err)?
        .label(format!(
            "optimum ({:.3}, {:.3}) m: d = {:.2} mm",
            best.0,
            best.1,
            plan.margin.min * 1e3
        ))
        .legend(|(x, y)| Circle::new((x + 10, y), 6, BLACK.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .draw()
        .map_err(draw_err)?;
    let mut scale = ChartBuilder::on(&bar)
        .margin_top(50)
        .margin_bottom(62)
        .margin_right(8)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, lo * 1e3..hi * 1e3)
        .map_err(draw_err)?;
    scale
        .configure_mesh()
        .disable_x_axis()
        .disable_mesh()
        .y_desc(format!(
            "margin d [mm] (darkest: {:.0} mm or less)",
            lo * 1e3
        ))
        .axis_desc_style((FONT, 16))
        .label_style((FONT, 13))
        .draw()
        .map_err(draw_err)?;
    let steps = 100;
    scale
        .draw_series((0..steps).map(|k| {
            let u0 = k as f64 / steps as f64;
            let u1 = (k + 1) as f64 / steps as f64;
            let v = |u: f64| (lo + u * (hi - lo)) * 1e3;
            Rectangle::new([(0.0, v(u0)), (1.0, v(u1))], ramp(u0).filled())
        }))
        .map_err(draw_err)?;
    root.present().map_err(draw_err)
}

/// One knee over a whole gait cycle `[0, 2T_c]` from the steady period:
/// the left knee is the rear (then swing) knee in `[0, T_c]`, and what the
/// right knee does in `[0, T_c]` the left one does in `[T_c, 2T_c]`.
fn knee_cycle(model: &Model, a: &Actuators, torque: bool) -> Vec<(f64, f64)> {
    let s = a.series.as_ref().expect("actuators with series");
    let (l, r) = if torque {
        (&s.torque.left_knee, &s.torque.right_knee)
    } else {
        (&s.velocity.left_knee, &s.velocity.right_knee)
    };
    let tc = model.gait.step_period;
    let first = s.t.iter().copied().zip(l.iter().copied());
    let second = s.t.iter().map(|t| t + tc).zip(r.iter().copied());
    first.chain(second).collect()
}

/// The paper's Fig. 9 for both presets: (a) knee torque, (b) knee velocity.
fn knee_figure(path: &Path, both: &[(&str, &Model, &Plan); 2]) -> Result<(), PlotError> {
    if both
        .iter()
        .any(|(_, _, plan)| plan.actuators.series.is_none())
    {
        return Err(PlotError::Draw(
            "the knee figure needs plans with their series".into(),
        ));
    }
    let root = svg(path, (1500, 620))?;
    let panels = root.split_evenly((1, 2));
    for (panel, torque) in panels.iter().zip([true, false]) {
        let lines: Vec<Line> = both
            .iter()
            .zip([(RIGHT, true), (LEFT, false)])
            .map(|((name, model, plan), (color, dashed))| {
                let pts = knee_cycle(model, &plan.actuators, torque);
                let peak = if torque {
                    plan.actuators
                        .peak_torque
                        .left_knee
                        .max(plan.actuators.peak_torque.right_knee)
                } else {
                    plan.actuators
                        .peak_velocity
                        .left_knee
                        .max(plan.actuators.peak_velocity.right_knee)
                };
                let (unit, digits) = if torque { ("N·m", 1) } else { ("rad/s", 2) };
                let (x, y): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
                let l = Line::new(
                    format!(
                        "{name}: peak {peak:.digits$} {unit}, margin {:.2} mm",
                        plan.margin.min * 1e3
                    ),
                    &x,
                    &y,
                    color,
                );
                if dashed {
                    l.dashed()
                } else {
                    l
                }
            })
            .collect();
        let (title, y_desc) = if torque {
            (
                "(a) Knee torque over a gait cycle",
                "knee torque τ [N·m] (+ = flexion)",
            )
        } else {
            (
                "(b) Knee velocity over a gait cycle",
                "knee angular velocity [rad/s]",
            )
        };
        line_panel(
            panel,
            title,
            "time from the rear foot's toe-off t [s]",
            y_desc,
            &lines,
            &[],
            &[],
        )?;
    }
    root.present().map_err(draw_err)
}

/// The time-series figures (a)–(c) and the ZMP over the whole walk.
fn walk_figures(dir: &Path, walk: &Walk, s: &Series) -> Result<Vec<PathBuf>, PlotError> {
    let bands = phase_bands(walk);
    let specs: [(&str, &str, &str, Vec<Line>); 4] = [
        (
            "fig6a_foot_angles.svg",
            "(a) Foot angles over the walk",
            "foot angle θ_a [rad] (+ = toe up)",
            vec![
                Line::new("left foot", &s.t, &s.left.angle, LEFT),
                Line::new("right foot", &s.t, &s.right.angle, RIGHT).dashed(),
            ],
        ),
        (
            "fig6b_foot_heights.svg",
            "(b) Ankle heights over the walk",
            "ankle height z_a [m]",
            vec![
                Line::new("left ankle", &s.t, &s.left.z, LEFT),
                Line::new("right ankle", &s.t, &s.right.z, RIGHT).dashed(),
            ],
        ),
        (
            "fig6c_foot_hip_x.svg",
            "(c) Ankle and hip x over the walk",
            "x [m]",
            vec![
                Line::new("left ankle", &s.t, &s.left.x, LEFT),
                Line::new("right ankle", &s.t, &s.right.x, RIGHT).dashed(),
                Line::new("hip", &s.t, &s.hip_x, HIP),
            ],
        ),
        (
            "walk_zmp.svg",
            "ZMP and stable region over the walk",
            "x [m]",
            vec![
                Line::new("ZMP x_zmp", &s.t, &s.zmp_x, RIGHT),
                Line::new("stable region x_min", &s.t, &s.region_min, LEFT).dashed(),
                Line::new("stable region x_max", &s.t, &s.region_max, HIP).dashed(),
            ],
        ),
    ];
    let mut out = Vec::new();
    for (name, title, y_desc, lines) in specs {
        let path = dir.join(name);
        {
            let root = svg(&path, (1200, 600))?;
            line_panel(&root, title, "time t [s]", y_desc, &lines, &bands, &[])?;
            root.present().map_err(draw_err)?;
        }
        out.push(path);
    }
    Ok(out)
}

/// What the figures are drawn from: planned results, never planned again.
pub struct Figures<'a> {
    /// The model of the plan, with its best heel-off delay.
    pub model: &'a Model,
    /// The plan, searched with the margin map and the series.
    pub plan: &'a Plan,
    /// Its steady hip.
    pub hip: &'a HipTrajectory,
    /// Steady steps of the walk drawn (at most [`MAX_PLOT_STEPS`]).
    pub steps: usize,
    /// Both presets planned alike, for Fig. 9.
    pub presets: [(&'a str, &'a Model, &'a Plan); 2],
}

/// Writes every figure into `dir` (created if missing).
pub fn write_figures(figures: &Figures<'_>, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(draw_err)?;
    let Figures {
        model, plan, hip, ..
    } = *figures;
    let walk = Walk::new(model, hip, figures.steps.min(MAX_PLOT_STEPS));
    let report = walk.evaluate(true)?;
    let series = report.series.as_ref().expect("walk with series");
    let mut files = walk_figures(dir, &walk, series)?;
    let path = dir.join("fig6d_zmp_hip_frame.svg");
    zmp_figure(&path, model, plan)?;
    files.push(path);
    let path = dir.join("fig7_walk_sticks.svg");
    stick_figure(&path, model, &walk)?;
    files.push(path);
    let path = dir.join("margin_map.svg");
    let map = plan.search.map.as_ref().ok_or_else(|| {
        PlotError::Draw("the margin map figure needs a plan searched with the map".into())
    })?;
    map_figure(&path, plan, map)?;
    files.push(path);
    let path = dir.join("fig9_knee.svg");
    knee_figure(&path, &figures.presets)?;
    files.push(path);
    Ok(files)
}
