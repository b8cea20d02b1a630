//! `gaitplan terrain-sweep`: both presets' best margins against slope angle
//! and stair rise (docs/terrain.md), printed as JSON and, with `--plots`,
//! drawn.

use crate::api::ErrorBody;
use crate::plan::sweep::terrain_sweep;
use crate::plot::terrain::sweep_figure;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct Args {
    /// Grid resolution of every plan (m).
    #[arg(long, default_value_t = 0.01)]
    pub resolution: f64,
    /// Also write `terrain_sweep.svg` into this directory.
    #[arg(long)]
    pub plots: Option<PathBuf>,
}

/// Plans the sweep, prints it, and draws it when asked.
pub fn run(args: &Args) -> ExitCode {
    if !(args.resolution.is_finite() && (0.001..=0.1).contains(&args.resolution)) {
        eprintln!("gaitplan: --resolution must lie in [0.001, 0.1] m");
        return ExitCode::from(2);
    }
    let sweeps = match terrain_sweep(args.resolution) {
        Ok(s) => s,
        Err(e) => {
            let body = serde_json::to_string_pretty(&ErrorBody::from(&e)).expect("serialises");
            println!("{body}");
            return ExitCode::from(2);
        }
    };
    if let Some(dir) = &args.plots {
        let path = dir.join("terrain_sweep.svg");
        if let Err(e) = std::fs::create_dir_all(dir)
            .map_err(|e| e.to_string())
            .and_then(|()| sweep_figure(&path, &sweeps).map_err(|e| e.to_string()))
        {
            eprintln!("gaitplan: cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    }
    println!(
        "{}",
        serde_json::to_string_pretty(&sweeps).expect("sweeps serialise")
    );
    ExitCode::SUCCESS
}
