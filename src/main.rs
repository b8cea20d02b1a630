//! The `gaitplan` command line: a thin layer over the library.

use clap::{Parser, Subcommand};
use gaitplan::api::{self, ErrorBody};
use std::io::Read;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "gaitplan", version, about = "Walking-pattern planner for biped robots")]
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Evaluate { input, series } => {
            let body = match read_input(&input) {
                Ok(b) => b,
                Err(e) => {
                    eprintln!("gaitplan: cannot read {input}: {e}");
                    return ExitCode::from(1);
                }
            };
            let result = api::decode_json::<api::EvaluateRequest>(&body).and_then(|mut req| {
                if series {
                    req.output.get_or_insert_with(Default::default).series = Some(true);
                }
                let (model, hip) = req.resolve()?;
                gaitplan::evaluate(&model, hip, req.series())
            });
            match result {
                Ok(report) => {
                    println!("{}", serde_json::to_string_pretty(&report).expect("reports serialise"));
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    println!("{}", serde_json::to_string_pretty(&ErrorBody::from(&e)).expect("errors serialise"));
                    ExitCode::from(2)
                }
            }
        }
    }
}
