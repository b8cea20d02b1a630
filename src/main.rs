//! The `gaitplan` command line: a thin layer over the library.

use clap::{Parser, Subcommand};
use gaitplan::api::{self, ErrorBody};
use serde::Serialize;
use std::io::Read;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "gaitplan",
    version,
    about = "Walking-pattern planner for biped robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate one hip trajectory: prints the API.md evaluate response.
    Evaluate {
        /// Request JSON file, or `-` for standard input.
        #[arg(long, short)]
        input: String,
        /// Include the time series (same as `output.series: true`).
        #[arg(long)]
        series: bool,
    },
    /// Search the hip knots on a grid (the paper's eq. 17): prints the API.md
    /// plan response.
    Plan {
        /// Request JSON file, or `-` for standard input.
        #[arg(long, short)]
        input: String,
        /// Include the time series of the best point.
        #[arg(long)]
        series: bool,
    },
    /// Serve the API over HTTP and gRPC until SIGTERM or SIGINT (docs/service.md).
    Serve(gaitplan::server::Config),
}

fn read_input(path: &str) -> std::io::Result<Vec<u8>> {
    if path == "-" {
        let mut buf = Vec::new();
        std::io::stdin().read_to_end(&mut buf)?;
        Ok(buf)
    } else {
        std::fs::read(path)
    }
}

/// Prints the response (exit 0) or the API.md error body (exit 2) on stdout.
fn respond<T: Serialize>(result: gaitplan::Result<T>) -> ExitCode {
    match result {
        Ok(v) => {
            println!(
                "{}",
                serde_json::to_string_pretty(&v).expect("responses serialise")
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            let body = ErrorBody::from(&e);
            println!(
                "{}",
                serde_json::to_string_pretty(&body).expect("errors serialise")
            );
            ExitCode::from(2)
        }
    }
}

/// Logs to stderr, as text or one JSON object per line.
fn init_tracing(config: &gaitplan::server::Config) -> Result<(), String> {
    let filter =
        tracing_subscriber::EnvFilter::try_new(&config.log).map_err(|e| format!("--log: {e}"))?;
    let logs = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()));
    if config.json_logs {
        logs.json()
            .with_current_span(true)
            .with_span_list(false)
            .init();
    } else {
        logs.init();
    }
    Ok(())
}

fn serve(config: gaitplan::server::Config) -> ExitCode {
    if let Err(e) = init_tracing(&config) {
        eprintln!("gaitplan: {e}");
        return ExitCode::from(2);
    }
    let runtime = match tokio::runtime::Runtime::new() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("gaitplan: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let result = runtime.block_on(gaitplan::server::run(
        config,
        gaitplan::server::shutdown_signal(),
    ));
    // Computations abandoned at the drain timeout must not hold the exit.
    runtime.shutdown_background();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!(error = %e, "server failed");
            ExitCode::FAILURE
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let (input, series) = match &cli.command {
        Command::Evaluate { input, series } | Command::Plan { input, series } => (input, *series),
        Command::Serve(config) => return serve(config.clone()),
    };
    let body = match read_input(input) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("gaitplan: cannot read {input}: {e}");
            return ExitCode::from(1);
        }
    };
    let output = api::OutputInput { series: Some(true) };
    match cli.command {
        Command::Evaluate { .. } => respond(
            api::decode_json::<api::EvaluateRequest>(&body).and_then(|mut req| {
                if series {
                    req.output = Some(output);
                }
                let (model, hip) = req.resolve()?;
                gaitplan::evaluate(&model, hip, req.series())
            }),
        ),
        Command::Plan { .. } => respond(api::decode_json::<api::PlanRequest>(&body).and_then(
            |mut req| {
                if series {
                    req.output = Some(output);
                }
                let (model, grid) = req.resolve()?;
                gaitplan::search::plan(&model, &grid, req.map(), req.series())
            },
        )),
        Command::Serve(_) => unreachable!("served above"),
    }
}
