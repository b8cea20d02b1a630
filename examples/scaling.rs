//! Scaling study: time of one steady evaluation against the number of
//! samples (dt from 10 ms to 0.1 ms) and of a grid search against the number
//! of grid points, with the least-squares slope on log–log axes. Writes
//! `docs/figures/scaling.svg` (or the path given as the first argument).
//!
//! `cargo run --release --example scaling`

use gaitplan::plan::search::{plan, Grid};
use gaitplan::{evaluate, HipKnots, Model, Preset, Robot, Sampling};
use plotters::prelude::*;
use std::time::Instant;

/// Median wall time of `f` [s] over enough runs to fill about 0.3 s.
fn median(mut f: impl FnMut()) -> f64 {
    let t0 = Instant::now();
    f();
    let once = t0.elapsed().as_secs_f64().max(1e-7);
    let runs = ((0.3 / once) as usize).clamp(3, 2000);
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[runs / 2]
}

/// Least-squares slope of `ln y` against `ln x`.
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|&(x, y)| (x.ln(), y.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let cov: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let var: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    cov / var
}

fn model(dt: f64) -> Model {
    let s = Sampling {
        dt,
        ..Sampling::default()
    };
    Model::new(Robot::default(), Preset::PaperFig7.gait(), s).unwrap()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "docs/figures/scaling.svg".into());
    let hip = HipKnots {
        x_sd: 0.17,
        x_ed: 0.30,
    };
    let mut eval = Vec::new();
    for dt in [0.01, 0.005, 0.0025, 0.001, 0.0005, 0.00025, 0.0001] {
        let m = model(dt);
        let t = median(|| {
            evaluate(&m, hip, false).unwrap();
        });
        println!("evaluate  N = {:6}  {:10.1} µs", m.samples, t * 1e6);
        eval.push((m.samples as f64, t));
    }
    let m = model(0.005);
    let mut grid = Vec::new();
    for res in [0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125] {
        let g = Grid::paper(&m, res);
        let (a, b) = g.axes()?;
        let t = median(|| {
            plan(&m, &g, false, false).unwrap();
        });
        let points = (a.len() * b.len()) as f64;
        println!("plan      points = {points:8}  {:10.3} ms", t * 1e3);
        grid.push((points, t));
    }
    let (se, sg) = (slope(&eval), slope(&grid));
    println!("log-log slope: evaluate {se:.3}, plan {sg:.3}");

    let root = SVGBackend::new(&out, (1000, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 2));
    for (area, data, title, xlabel, s) in [
        (
            &panels[0],
            &eval,
            "evaluate vs samples",
            "samples per period N",
            se,
        ),
        (
            &panels[1],
            &grid,
            "plan vs grid points (2 cores)",
            "grid points",
            sg,
        ),
    ] {
        let (x0, x1) = (data[0].0 * 0.8, data[data.len() - 1].0 * 1.25);
        let ys: Vec<f64> = data.iter().map(|p| p.1 * 1e3).collect();
        let (y0, y1) = (
            ys.iter().cloned().fold(f64::INFINITY, f64::min) * 0.7,
            ys.iter().cloned().fold(0.0, f64::max) * 1.4,
        );
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{title}: slope {s:.2}"), ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        chart
            .configure_mesh()
            .x_desc(xlabel)
            .y_desc("median wall time [ms]")
            .draw()?;
        chart
            .draw_series(LineSeries::new(
                data.iter().map(|&(x, y)| (x, y * 1e3)),
                BLUE.stroke_width(2),
            ))?
            .label("measured")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE.stroke_width(2)));
        chart.draw_series(
            data.iter()
                .map(|&(x, y)| Circle::new((x, y * 1e3), 3, BLUE.filled())),
        )?;
        // Linear reference through the largest point.
        let (xl, yl) = data[data.len() - 1];
        chart
            .draw_series(LineSeries::new(
                [(x0, yl * 1e3 * x0 / xl), (x1, yl * 1e3 * x1 / xl)],
                BLACK.mix(0.4),
            ))?
            .label("slope 1 (linear)")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.4)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .draw()?;
    }
    root.present()?;
    println!("wrote {out}");
    Ok(())
}
