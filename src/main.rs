//! The `gaitplan` command line: a thin layer over the library.

use clap::{Parser, Subcommand};
use gaitplan::api::{self, ErrorBody};
use gaitplan::plan::Job;
use serde::Serialize;
use std::io::{Read, Write};
use std::path::PathBuf;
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
    /// Evaluate one hip trajectory: prints the docs/api.md evaluate response.
    Evaluate {
        /// Request JSON file, or `-` for standard input.
        #[arg(long, short)]
        input: String,
        /// Include the time series (same as `output.series: true`).
        #[arg(long)]
        series: bool,
        /// The robot as a URDF file (the request's `robot.urdf.document`,
        /// docs/simulation.md "Import").
        #[arg(long)]
        robot_urdf: Option<PathBuf>,
    },
    /// Search the hip knots on a grid (the paper's eq. 17): prints the docs/api.md
    /// plan response.
    Plan {
        /// Request JSON file, or `-` for standard input.
        #[arg(
            long,
            short,
            required_unless_present = "preset",
            conflicts_with = "preset"
        )]
        input: Option<String>,
        /// Plan a preset of docs/api.md with every other input at its default
        /// (`paper-fig7`, `paper-fig8`), instead of reading a request.
        #[arg(long)]
        preset: Option<String>,
        /// Include the time series of the best point.
        #[arg(long)]
        series: bool,
        /// Also write the SVG figures (paper Fig. 6-9, margin map; the lateral
        /// figures with `lateral`) here.
        #[arg(long)]
        plots: Option<PathBuf>,
        /// The robot as a URDF file (the request's `robot.urdf.document`,
        /// docs/simulation.md "Import").
        #[arg(long)]
        robot_urdf: Option<PathBuf>,
    },
    /// Refine the hip knots with the SQP: prints the docs/api.md
    /// optimise response.
    Optimise {
        /// Request JSON file, or `-` for standard input.
        #[arg(long, short)]
        input: String,
        /// Include the time series of the result.
        #[arg(long)]
        series: bool,
        /// The robot as a URDF file (the request's `robot.urdf.document`,
        /// docs/simulation.md "Import").
        #[arg(long)]
        robot_urdf: Option<PathBuf>,
    },
    /// A footstep walk's continuation from the robot's measured state
    /// (`from`): prints the docs/api.md replan response.
    Replan {
        /// Request JSON file, or `-` for standard input.
        #[arg(long, short)]
        input: String,
        /// Include the time series of the continuation.
        #[arg(long)]
        series: bool,
    },
    /// Choose the foot motion for the robot's actuators: prints the
    /// docs/api.md design response; `--shard I --shards N` evaluates the
    /// I-th of N slices of the candidates, `--merge` combines the slices.
    Design(gaitplan::cli::design::Args),
    /// Write the planned motion for a simulator or a robot: MJCF, URDF, a ROS 2
    /// JointTrajectory or a CSV (docs/simulation.md).
    Export(gaitplan::cli::export::Args),
    /// Sweep both presets over slopes and stairs (docs/terrain.md): prints
    /// the best margin, friction and hip height per terrain as JSON.
    TerrainSweep(gaitplan::cli::sweep::Args),
    /// Serve the API over HTTP and gRPC until SIGTERM or SIGINT (docs/service.md).
    Serve(gaitplan::service::server::Config),
    /// Answer an NDJSON sweep offline, one response or error line per request
    /// line, in order; `--shard I --shards N` answers the I-th of N slices
    /// (deploy/README.md).
    Batch(gaitplan::cli::batch::Args),
    /// Ask a local `gaitplan serve` for `/readyz`: exit 0 when ready (a
    /// container health check without curl).
    Probe(gaitplan::cli::probe::Args),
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

/// Prints the response (exit 0) or the docs/api.md error body (exit 2) on stdout.
/// A reader that stops early (`| head`) is no error of ours: the output is
/// cut short quietly, with the same exit code.
fn respond<T: Serialize>(result: gaitplan::Result<T>) -> ExitCode {
    let (text, code) = match result {
        Ok(v) => (
            serde_json::to_string_pretty(&v).expect("responses serialise"),
            ExitCode::SUCCESS,
        ),
        Err(e) => (
            serde_json::to_string_pretty(&ErrorBody::from(&e)).expect("errors serialise"),
            ExitCode::from(2),
        ),
    };
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            eprintln!("gaitplan: cannot write the answer: {e}");
            ExitCode::FAILURE
        }
        _ => code,
    }
}

/// The request at `input`, with the robot of a `--robot-urdf` file.
fn read_request(input: &str, urdf: Option<PathBuf>) -> Result<Vec<u8>, ExitCode> {
    gaitplan::cli::export::robot_urdf(read_body(input)?, urdf.as_deref())
}

fn read_body(input: &str) -> Result<Vec<u8>, ExitCode> {
    read_input(input).map_err(|e| {
        eprintln!("gaitplan: cannot read {input}: {e}");
        ExitCode::from(1)
    })
}

/// Logs to stderr, as text or one JSON object per line.
fn init_tracing(config: &gaitplan::service::server::Config) -> Result<(), String> {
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
    // A panic is reported as a log line, in the span of the request it hit
    // (so JSON logs stay JSON); the catch-panic layer then answers 500.
    std::panic::set_hook(Box::new(|info| {
        let location = info.location().map(ToString::to_string);
        let message = gaitplan::service::panics::describe(info.payload());
        tracing::error!(panic = message, location, "panicked");
    }));
    Ok(())
}

fn serve(config: gaitplan::service::server::Config) -> ExitCode {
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
    let result = runtime.block_on(gaitplan::service::server::run(
        config,
        gaitplan::service::server::shutdown_signal(),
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

/// Exit 0 once every line is answered (bad lines included), 2 on a usage
/// error, 1 when the input cannot be read or the output written.
fn batch(args: &gaitplan::cli::batch::Args) -> ExitCode {
    match gaitplan::cli::batch::run(args) {
        Ok(s) => {
            eprintln!(
                "gaitplan: batch shard {}/{}: requests {}..{} of {}: {} answered, {} errors",
                args.shard,
                args.shards,
                s.range.start,
                s.range.end,
                s.total,
                s.range.len() - s.errors,
                s.errors
            );
            ExitCode::SUCCESS
        }
        Err(e @ gaitplan::cli::batch::Failure::Usage(_)) => {
            eprintln!("gaitplan: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("gaitplan: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Exit 0 with the answer, 2 with the error body on stdout for a bad
/// request (or on stderr for bad arguments), 1 when a file cannot be read
/// or written.
fn design(args: &gaitplan::cli::design::Args) -> ExitCode {
    use gaitplan::cli::design::{self as command, Failure};
    match command::run(args) {
        Ok(_) => ExitCode::SUCCESS,
        Err(Failure::Request(body)) => {
            let text = serde_json::to_string_pretty(&body).expect("errors serialise");
            match command::write("-", text.as_bytes()) {
                Ok(()) => ExitCode::from(2),
                Err(_) => ExitCode::FAILURE,
            }
        }
        Err(Failure::Usage(e)) => {
            eprintln!("gaitplan: {e}");
            ExitCode::from(2)
        }
        Err(Failure::Io(e)) => {
            eprintln!("gaitplan: {e}");
            ExitCode::FAILURE
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let output = api::OutputInput { series: Some(true) };
    match cli.command {
        Command::Serve(config) => serve(config),
        Command::Export(args) => gaitplan::cli::export::run(&args),
        Command::TerrainSweep(args) => gaitplan::cli::sweep::run(&args),
        Command::Batch(args) => batch(&args),
        Command::Design(args) => design(&args),
        Command::Probe(args) => match gaitplan::cli::probe::probe(&args) {
            Ok(_) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("gaitplan: probe: {e}");
                ExitCode::FAILURE
            }
        },
        Command::Evaluate {
            input,
            series,
            robot_urdf,
        } => {
            let body = match read_request(&input, robot_urdf) {
                Ok(b) => b,
                Err(code) => return code,
            };
            respond(
                api::decode_json::<api::EvaluateRequest>(&body).and_then(|mut req| {
                    if series {
                        req.output = Some(output);
                    }
                    req.job()?.run()
                }),
            )
        }
        Command::Optimise {
            input,
            series,
            robot_urdf,
        } => {
            let body = match read_request(&input, robot_urdf) {
                Ok(b) => b,
                Err(code) => return code,
            };
            respond(
                api::decode_json::<api::OptimiseRequest>(&body).and_then(|mut req| {
                    if series {
                        req.output = Some(output);
                    }
                    req.call_job()?.run()
                }),
            )
        }
        Command::Replan { input, series } => {
            let body = match read_request(&input, None) {
                Ok(b) => b,
                Err(code) => return code,
            };
            respond(
                api::decode_json::<api::replan::ReplanRequest>(&body).and_then(|mut req| {
                    if series {
                        req.output = Some(output);
                    }
                    req.call_job()?.run()
                }),
            )
        }
        Command::Plan {
            input,
            preset,
            series,
            plots,
            robot_urdf,
        } => {
            let body = match (input, preset) {
                (Some(input), _) => read_request(&input, robot_urdf),
                (None, preset) => {
                    let req = match preset {
                        Some(p) => serde_json::json!({ "preset": p }),
                        None => serde_json::json!({}),
                    };
                    let body = serde_json::to_vec(&req).expect("requests serialise");
                    gaitplan::cli::export::robot_urdf(body, robot_urdf.as_deref())
                }
            };
            let request = match body {
                Ok(b) => api::decode_json::<api::PlanRequest>(&b),
                Err(code) => return code,
            };
            let request = request.map(|mut req| {
                if series {
                    req.output = Some(output);
                }
                req
            });
            let Some(dir) = plots else {
                return respond(request.and_then(|r| r.call_job()?.run()));
            };
            let planned = request.and_then(|r| gaitplan::cli::plots::plan(&r));
            let code = respond(
                planned
                    .as_ref()
                    .map_err(Clone::clone)
                    .and_then(|p| p.answer()),
            );
            match planned {
                Ok(planned) if code == ExitCode::SUCCESS => match planned.draw(&dir) {
                    Ok(files) => {
                        for f in files {
                            eprintln!("gaitplan: wrote {}", f.display());
                        }
                        code
                    }
                    Err(e) => {
                        eprintln!("gaitplan: {e}");
                        ExitCode::from(1)
                    }
                },
                _ => code,
            }
        }
    }
}
