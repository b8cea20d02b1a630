//! The lateral plane's figures (docs/model.md §11), drawn from a 3-D plan's
//! series of one steady step.
//!
//! Every figure covers two steps: the series holds step 0 (the right foot is
//! the stance foot), and step 1 is step 0 mirrored in `y` and moved on by
//! the step length (`y_h(t + T_c) = −y_h(t)`; the feet, the polygons and the
//! ZMP follow, docs/model.md §11), the legs trading places. Nothing is
//! planned or evaluated again; the frontal view solves the drawn legs from
//! the series' hip and ankles with the model's own leg chain.

use super::{
    draw_err, line_panel, nearest, svg, Band, Line, PlotError, FONT, GREY, HIP, LEFT, RIGHT,
};
use crate::model::error::Leg;
use crate::model::jet::Jet;
use crate::model::lateral::Lateral;
use crate::model::Model;
use crate::motion::spatial::{spatial_leg, Vec3};
use crate::plan::report::Series;
use crate::plan::spatial::LateralPlan;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// File names of the lateral figures, in the order they are written.
pub const LATERAL_FIGURES: [&str; 3] = [
    "lateral_footprint.svg",
    "lateral_frontal.svg",
    "lateral_sway.svg",
];

const DOUBLE: RGBColor = RGBColor(255, 160, 0);
const SINGLE: RGBColor = RGBColor(44, 160, 44);
const ZMP: RGBColor = RGBColor(0, 0, 0);

/// What the lateral figures are drawn from: a planned 3-D result.
pub struct LateralFigures<'a> {
    pub model: &'a Model,
    pub lateral: &'a Lateral,
    /// The plan, with its series.
    pub plan: &'a LateralPlan,
}

/// One step's worth of the series, possibly mirrored onto the next step.
struct Step<'a> {
    s: &'a Series,
    /// 0 for the series' own step, 1 for the mirrored one.
    k: usize,
    tc: f64,
    d: f64,
}

impl Step<'_> {
    fn sign(&self) -> f64 {
        if self.k == 0 {
            1.0
        } else {
            -1.0
        }
    }
    fn t(&self, i: usize) -> f64 {
        self.s.t[i] + self.k as f64 * self.tc
    }
    fn x(&self, x: f64) -> f64 {
        x + self.k as f64 * self.d
    }
    fn y(&self, y: f64) -> f64 {
        self.sign() * y
    }
    fn zmp(&self, i: usize) -> (f64, f64) {
        (self.x(self.s.zmp_x[i]), self.y(self.s.zmp_y[i]))
    }
    fn hip(&self, i: usize) -> (f64, f64) {
        (self.x(self.s.hip_x[i]), self.y(self.s.hip_y[i]))
    }
    fn polygon(&self, i: usize) -> Vec<(f64, f64)> {
        self.s.region[i]
            .iter()
            .map(|p| (self.x(p[0]), self.y(p[1])))
            .collect()
    }
    /// `[y_min, y_max]` of the polygon.
    fn y_extent(&self, i: usize) -> (f64, f64) {
        self.polygon(i)
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            })
    }
}

fn steps<'a>(s: &'a Series, model: &Model) -> [Step<'a>; 2] {
    let g = &model.gait;
    [0, 1].map(|k| Step {
        s,
        k,
        tc: g.step_period,
        d: g.step_length,
    })
}

fn series(plan: &LateralPlan) -> Result<&Series, PlotError> {
    plan.series
        .as_ref()
        .filter(|s| !s.zmp_y.is_empty() && s.region.len() == s.t.len())
        .ok_or_else(|| {
            PlotError::Draw("the lateral figures need a 3-D plan with its series".into())
        })
}

/// The support polygon of each contact phase of one step (a run of
/// samples whose polygon has the same vertex count and spans the same
/// feet), drawn at the run's middle sample, with whether it spans both feet
/// (double support). Within a phase the polygon moves only as far as the
/// rolling soles' pivots do.
fn shapes(step: &Step<'_>) -> Vec<(Vec<(f64, f64)>, bool)> {
    let key = |i: usize| {
        let (lo, hi) = step.y_extent(i);
        (step.s.region[i].len(), lo < 0.0 && hi > 0.0)
    };
    let n = step.s.t.len();
    let mut out = Vec::new();
    let mut from = 0;
    for i in 1..=n {
        if i == n || key(i) != key(from) {
            let (count, double) = key(from);
            if count >= 3 {
                out.push((step.polygon((from + i - 1) / 2), double));
            }
            from = i;
        }
    }
    out
}

/// The sole rectangles of the footholds over both steps: the left foot on
/// `0` and `2D_s`, the right on `D_s` and `3D_s` (docs/model.md §4, §11),
/// as (corners, is left).
fn footholds(model: &Model, lateral: &Lateral) -> Vec<(Vec<(f64, f64)>, bool)> {
    let f = &model.robot.foot;
    let d = model.gait.step_length;
    let (w, half) = (0.5 * lateral.step_width, 0.5 * lateral.foot_width);
    (0..4)
        .map(|j| {
            let left = j % 2 == 0;
            let (x, y) = (j as f64 * d, if left { w } else { -w });
            let (x0, x1) = (x - f.heel_length, x + f.toe_length);
            (
                vec![
                    (x0, y - half),
                    (x1, y - half),
                    (x1, y + half),
                    (x0, y + half),
                    (x0, y - half),
                ],
                left,
            )
        })
        .collect()
}

fn phases(n: usize) -> String {
    match n {
        1 => "one contact phase a step".to_string(),
        n => format!("{n} contact phases a step"),
    }
}

/// (a) The footprints seen from above over two steps: the soles of the
/// footholds, every distinct support polygon, the ZMP path inside them and
/// the hip's.
fn footprint_figure(path: &Path, fig: &LateralFigures<'_>) -> Result<(), PlotError> {
    let LateralFigures {
        model,
        lateral,
        plan,
    } = *fig;
    let s = series(plan)?;
    let both = steps(s, model);
    let soles = footholds(model, lateral);
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (c, _) in &soles {
        for p in c {
            (x0, x1, y0, y1) = (x0.min(p.0), x1.max(p.0), y0.min(p.1), y1.max(p.1));
        }
    }
    let pad = 0.05;
    let (x0, x1) = (x0 - pad, x1 + pad);
    // Room for the legend above the feet.
    let (y0, y1) = (y0 - pad, y1 + pad + 0.45 * (y1 - y0));
    let width = 1600u32;
    let plot_w = width as f64 - 110.0;
    let height = (plot_w * (y1 - y0) / (x1 - x0)) as u32 + 120;
    let root = svg(path, (width, height.max(420)))?;
    let m = &plan.margin;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Footprints from above, two steps at (x_sd, x_ed, y_s, y_e) = ({:.3}, {:.3}, {:.3}, {:.3}) m: \
                 3-D margin {:.2} mm, lateral_min {:.2} mm",
                plan.hip.x_sd,
                plan.hip.x_ed,
                plan.hip.y_s,
                plan.hip.y_e,
                m.min * 1e3,
                m.lateral_min.unwrap_or(f64::NAN) * 1e3
            ),
            (FONT, 20),
        )
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("x [m] (forward)")
        .y_desc("y [m] (left)")
        .axis_desc_style((FONT, 18))
        .label_style((FONT, 14))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()
        .map_err(draw_err)?;
    let mut counts = [0usize; 2];
    for step in &both {
        for (shape, double) in shapes(step) {
            let color = if double { DOUBLE } else { SINGLE };
            counts[usize::from(double)] += 1;
            chart
                .draw_series(std::iter::once(Polygon::new(
                    shape.clone(),
                    color.mix(0.10).filled(),
                )))
                .map_err(draw_err)?;
            let mut ring = shape.clone();
            ring.push(shape[0]);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    ring,
                    color.mix(0.8).stroke_width(1),
                )))
                .map_err(draw_err)?;
        }
    }
    for (corners, left) in &soles {
        let color = if *left { LEFT } else { RIGHT };
        chart
            .draw_series(std::iter::once(PathElement::new(
                corners.clone(),
                color.stroke_width(2),
            )))
            .map_err(draw_err)?;
    }
    let n = s.t.len();
    for step in &both {
        let hip: Vec<(f64, f64)> = (0..n).map(|i| step.hip(i)).collect();
        chart
            .draw_series(DashedLineSeries::new(hip, 6, 4, HIP.stroke_width(2)))
            .map_err(draw_err)?;
        let zmp: Vec<(f64, f64)> = (0..n).map(|i| step.zmp(i)).collect();
        chart
            .draw_series(LineSeries::new(zmp, ZMP.stroke_width(2)))
            .map_err(draw_err)?;
    }
    // The margin's minimum, in both steps.
    let i = nearest(&s.t, m.min_time);
    chart
        .draw_series(
            both.iter()
                .map(|step| Circle::new(step.zmp(i), 7, RIGHT.stroke_width(2))),
        )
        .map_err(draw_err)?;
    let legend: [(String, RGBColor, bool); 7] = [
        ("left sole (footholds 0, 2D_s)".into(), LEFT, false),
        ("right sole (footholds D_s, 3D_s)".into(), RIGHT, false),
        (
            format!(
                "support polygon, double support ({})",
                phases(counts[1] / 2)
            ),
            DOUBLE,
            false,
        ),
        (
            format!(
                "support polygon, single support ({})",
                phases(counts[0] / 2)
            ),
            SINGLE,
            false,
        ),
        ("ZMP (x_zmp, y_zmp)".into(), ZMP, false),
        ("hip (x_h, y_h)".into(), HIP, true),
        (
            format!(
                "3-D minimum d = {:.2} mm at t = {:.3} s (+ T_c mirrored)",
                m.min * 1e3,
                m.min_time
            ),
            RIGHT,
            false,
        ),
    ];
    for (k, (label, color, dashed)) in legend.into_iter().enumerate() {
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            .map_err(draw_err)?
            .label(label)
            .legend(move |(x, y)| {
                let pts = vec![(x, y), (x + 24, y)];
                if k == 6 {
                    Circle::new((x + 12, y), 6, color.stroke_width(2)).into_dyn()
                } else if dashed {
                    DashedPathElement::new(pts, 6, 4, color.stroke_width(2)).into_dyn()
                } else {
                    PathElement::new(pts, color.stroke_width(2)).into_dyn()
                }
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(draw_err)?;
    let note = format!(
        "step 1 (t in [T_c, 2T_c]) is step 0 mirrored in y and moved on by D_s = {} m: y_h(t + T_c) = −y_h(t)",
        model.gait.step_length
    );
    chart
        .draw_series(std::iter::once(Text::new(
            note,
            (x0 + 0.01 * (x1 - x0), y0 + 0.04 * (y1 - y0)),
            (FONT, 14).into_font().color(&GREY),
        )))
        .map_err(draw_err)?;
    root.present().map_err(draw_err)
}

/// One body seen from the front at an instant: the hip joints, both legs
/// (hip → knee → ankle → sole), the ZMP and the polygon's `y` extent.
struct Pose {
    t: f64,
    label: &'static str,
    /// Hip centre `(y, z)`.
    hip: (f64, f64),
    /// Left, right: hip joint, knee, ankle, `(y, z)`.
    legs: [[(f64, f64); 3]; 2],
    /// Sole height under each ankle (m).
    soles: [f64; 2],
    zmp_y: f64,
    support: (f64, f64),
}

/// The pose at series sample `i` of `step` (the mirrored step swaps the
/// legs: its left leg is step 0's right one, mirrored).
fn pose(
    fig: &LateralFigures<'_>,
    step: &Step<'_>,
    i: usize,
    label: &'static str,
) -> Result<Pose, PlotError> {
    let LateralFigures { model, lateral, .. } = *fig;
    let s = step.s;
    let r = &model.robot;
    let (x_h, y_h, z_h) = (s.hip_x[i], s.hip_y[i], s.hip_z[i]);
    let feet = [&s.left, &s.right];
    let side_y = [0.5 * lateral.step_width, -0.5 * lateral.step_width];
    let hip_y = [0.5 * lateral.hip_width, -0.5 * lateral.hip_width];
    let mut legs = [[(0.0, 0.0); 3]; 2];
    let mut soles = [0.0; 2];
    for (k, leg) in [Leg::Left, Leg::Right].into_iter().enumerate() {
        let f = feet[k];
        let hip = Vec3::constant([x_h, y_h + hip_y[k], z_h]);
        let ankle = Vec3::constant([f.x[i], side_y[k], f.z[i]]);
        let solved = spatial_leg(r, hip, ankle, Jet::constant(f.angle[i]), leg, s.t[i])?;
        let yz = |v: &Vec3| (step.y(v.y.v), v.z.v);
        // Mirrored, step 0's left leg is step 1's right one.
        let to = if step.k == 0 { k } else { 1 - k };
        legs[to] = [yz(&solved.hip), yz(&solved.knee), yz(&solved.ankle)];
        soles[to] = f.z[i] - r.foot.ankle_height * f.angle[i].cos();
    }
    let (lo, hi) = step.y_extent(i);
    Ok(Pose {
        t: step.t(i),
        label,
        hip: (step.y(y_h), z_h),
        legs,
        soles,
        zmp_y: step.zmp(i).1,
        support: (lo.min(hi), hi.max(lo)),
    })
}

/// (b) The frontal view (y–z) of the sway at six instants of two steps.
fn frontal_figure(path: &Path, fig: &LateralFigures<'_>) -> Result<(), PlotError> {
    let LateralFigures {
        model,
        lateral,
        plan,
    } = *fig;
    let s = series(plan)?;
    let g = &model.gait;
    let both = steps(s, model);
    let (td, tc) = (g.double_support, g.step_period);
    let first = nearest(&s.t, 0.0);
    let end_ds = nearest(&s.t, td);
    let mid_ss = nearest(&s.t, 0.5 * (td + tc));
    let mut poses = Vec::with_capacity(6);
    for (step, names) in both.iter().zip([
        [
            "heel strike (right)",
            "end of double support",
            "mid single support",
        ],
        [
            "heel strike (left)",
            "end of double support",
            "mid single support",
        ],
    ]) {
        for (i, name) in [first, end_ds, mid_ss].into_iter().zip(names) {
            poses.push(pose(fig, step, i, name)?);
        }
    }
    let r = &model.robot;
    let reach = 0.5 * lateral.step_width.max(lateral.hip_width) + 0.5 * lateral.foot_width;
    let (ya, yb) = (-reach - 0.08, reach + 0.08);
    let top = g.hip_height + r.trunk.length * g.trunk_angle.sin() + 0.05;
    let (za, zb) = (-0.05, top);
    let root = svg(path, (1500, 760))?;
    let (head, body) = root.split_vertically(80);
    let lines = [
        format!(
            "Frontal view of the sway (from the front: the robot's left, +y, on the right), \
             w_h = {} m, W = {} m, w_f = {} m",
            lateral.hip_width, lateral.step_width, lateral.foot_width
        ),
        "blue: left leg, red: right leg (hip → knee → ankle → sole); black: hip joints and trunk; \
         green dot: hip (y_h, z_h); orange bar: support polygon's y extent; black dot: ZMP y_zmp"
            .to_string(),
    ];
    for (k, (line, size)) in lines.iter().zip([20, 15]).enumerate() {
        head.draw(&Text::new(
            line.clone(),
            (20, 12 + 32 * k as i32),
            (FONT, size).into_font(),
        ))
        .map_err(draw_err)?;
    }
    let panels = body.split_evenly((1, poses.len()));
    for (panel, p) in panels.iter().zip(&poses) {
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("t = {:.3} s: {}", p.t, p.label), (FONT, 14))
            .margin(6)
            .x_label_area_size(40)
            .y_label_area_size(44)
            .build_cartesian_2d(ya..yb, za..zb)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc("y [m]")
            .y_desc("z [m]")
            .axis_desc_style((FONT, 14))
            .label_style((FONT, 11))
            .x_labels(5)
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(draw_err)?;
        let ground = vec![(ya, 0.0), (yb, 0.0)];
        chart
            .draw_series(std::iter::once(PathElement::new(
                ground,
                GREY.stroke_width(1),
            )))
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(p.support.0, 0.0), (p.support.1, 0.0)],
                DOUBLE.stroke_width(6),
            )))
            .map_err(draw_err)?;
        let trunk_top = (p.hip.0, p.hip.1 + r.trunk.length * g.trunk_angle.sin());
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![p.legs[0][0], p.legs[1][0]],
                BLACK.stroke_width(3),
            )))
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![p.hip, trunk_top],
                BLACK.stroke_width(2),
            )))
            .map_err(draw_err)?;
        let half = 0.5 * lateral.foot_width;
        for (k, color) in [(0, LEFT), (1, RIGHT)] {
            let [hj, knee, ankle] = p.legs[k];
            let sole = p.soles[k];
            let pts = vec![
                hj,
                knee,
                ankle,
                (ankle.0 - half, sole),
                (ankle.0 + half, sole),
                ankle,
            ];
            chart
                .draw_series(std::iter::once(PathElement::new(
                    pts,
                    color.stroke_width(2),
                )))
                .map_err(draw_err)?;
        }
        chart
            .draw_series([
                Circle::new(p.hip, 4, HIP.filled()),
                Circle::new((p.zmp_y, 0.0), 5, ZMP.filled()),
            ])
            .map_err(draw_err)?;
    }
    root.present().map_err(draw_err)
}

/// (c) The lateral hip `y_h(t)` and the ZMP's `y` over two steps, with the
/// support polygon's `y` extent.
fn sway_figure(path: &Path, fig: &LateralFigures<'_>) -> Result<(), PlotError> {
    let LateralFigures { model, plan, .. } = *fig;
    let s = series(plan)?;
    let both = steps(s, model);
    let n = s.t.len();
    let mut cols: [Vec<f64>; 5] = Default::default();
    for step in &both {
        for i in 0..n {
            let (lo, hi) = step.y_extent(i);
            for (c, v) in cols
                .iter_mut()
                .zip([step.t(i), step.hip(i).1, step.zmp(i).1, lo, hi])
            {
                c.push(v);
            }
        }
    }
    let [t, hip, zmp, lo, hi] = &cols;
    let lines = [
        Line::new("lateral hip y_h", t, hip, HIP),
        Line::new("ZMP y_zmp", t, zmp, ZMP),
        Line::new("support polygon y_min", t, lo, RIGHT).dashed(),
        Line::new("support polygon y_max", t, hi, LEFT).dashed(),
    ];
    let g = &model.gait;
    let (tc, td) = (g.step_period, g.double_support);
    let bands = [
        Band {
            from: 0.0,
            to: td,
            label: "double support",
            color: DOUBLE,
        },
        Band {
            from: tc,
            to: tc + td,
            label: "double support",
            color: DOUBLE,
        },
    ];
    let m = &plan.margin;
    let i = nearest(&s.t, m.min_time);
    let mark = (
        s.t[i],
        s.zmp_y[i],
        format!(
            "3-D min d = {:.2} mm at t = {:.3} s (min_kind {})",
            m.min * 1e3,
            m.min_time,
            serde_json::to_string(&m.min_kind).expect("kinds serialise"),
        ),
    );
    let root = svg(path, (1200, 620))?;
    line_panel(
        &root,
        &format!(
            "Lateral sway over two steps, (y_s, y_e) = ({:.3}, {:.3}) m, y_h(t + T_c) = −y_h(t): \
             lateral_min {:.2} mm, sagittal_min {:.2} mm",
            plan.hip.y_s,
            plan.hip.y_e,
            m.lateral_min.unwrap_or(f64::NAN) * 1e3,
            m.sagittal_min.unwrap_or(f64::NAN) * 1e3
        ),
        "time t [s] (step 0: right stance foot; step 1: left)",
        "y [m] (left)",
        &lines,
        &bands,
        &[mark],
    )?;
    root.present().map_err(draw_err)
}

type Drawer = fn(&Path, &LateralFigures<'_>) -> Result<(), PlotError>;

/// Writes the three lateral figures into `dir` (created if missing).
pub fn write_lateral_figures(
    fig: &LateralFigures<'_>,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(draw_err)?;
    let draw: [Drawer; 3] = [footprint_figure, frontal_figure, sway_figure];
    let mut files = Vec::with_capacity(3);
    for (name, draw) in LATERAL_FIGURES.iter().zip(draw) {
        let path = dir.join(name);
        draw(&path, fig)?;
        files.push(path);
    }
    Ok(files)
}
