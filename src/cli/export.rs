//! `gaitplan export`: the request planned as its call plans it, the files
//! of the format written into a directory (docs/simulation.md).

use crate::api::ErrorBody;
use crate::export::{export_json, Format, Op};
use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct Args {
    /// `mjcf`, `urdf`, `joint-trajectory`, `csv` or `mcap`.
    #[arg(long, short)]
    pub format: String,
    /// Request JSON file, or `-` for standard input.
    #[arg(long, short)]
    pub input: String,
    /// The directory to write the files into (created if missing).
    #[arg(long, short)]
    pub output: PathBuf,
    /// The call the request is for: `evaluate` (default), `plan` or
    /// `optimise`.
    #[arg(long, default_value = "evaluate")]
    pub op: String,
    /// The robot as a URDF file (the request's `robot.urdf.document`).
    #[arg(long)]
    pub robot_urdf: Option<PathBuf>,
}

/// Puts the URDF document into the request as `robot.urdf.document` (the
/// `--robot-urdf FILE` of every planning command).
pub fn with_urdf(body: Vec<u8>, document: String) -> Vec<u8> {
    let Ok(serde_json::Value::Object(mut req)) = serde_json::from_slice(&body) else {
        return body; // not an object: decoding names the problem
    };
    let robot = req.entry("robot").or_insert_with(|| serde_json::json!({}));
    if let Some(robot) = robot.as_object_mut() {
        let urdf = robot.entry("urdf").or_insert_with(|| serde_json::json!({}));
        if let Some(urdf) = urdf.as_object_mut() {
            urdf.insert("document".into(), document.into());
        }
    }
    serde_json::to_vec(&req).expect("JSON values serialise")
}

/// `body` with the URDF file at `path` as its robot, if one is given;
/// exit 1 when the file cannot be read.
pub fn robot_urdf(body: Vec<u8>, path: Option<&std::path::Path>) -> Result<Vec<u8>, ExitCode> {
    match path {
        None => Ok(body),
        Some(path) => match std::fs::read_to_string(path) {
            Ok(doc) => Ok(with_urdf(body, doc)),
            Err(e) => {
                eprintln!("gaitplan: cannot read {}: {e}", path.display());
                Err(ExitCode::from(1))
            }
        },
    }
}

/// Writes the files (exit 0), or prints docs/api.md's error body on stdout
/// (exit 2); exit 1 when a file cannot be read or written.
pub fn run(args: &Args) -> ExitCode {
    let body = if args.input == "-" {
        let mut buf = Vec::new();
        std::io::stdin().read_to_end(&mut buf).map(|_| buf)
    } else {
        std::fs::read(&args.input)
    };
    let body = match body {
        Ok(b) => b,
        Err(e) => {
            eprintln!("gaitplan: cannot read {}: {e}", args.input);
            return ExitCode::from(1);
        }
    };
    let body = match robot_urdf(body, args.robot_urdf.as_deref()) {
        Ok(b) => b,
        Err(code) => return code,
    };
    let result = Format::parse(&args.format, "format").and_then(|format| {
        let op = Op::parse(&args.op, "op")?;
        export_json(op, format, &body)
    });
    let export = match result {
        Ok(x) => x,
        Err(e) => {
            let body =
                serde_json::to_string_pretty(&ErrorBody::from(&e)).expect("errors serialise");
            println!("{body}");
            return ExitCode::from(2);
        }
    };
    if let Err(e) = std::fs::create_dir_all(&args.output) {
        eprintln!("gaitplan: cannot create {}: {e}", args.output.display());
        return ExitCode::from(1);
    }
    for f in &export.files {
        let path = args.output.join(&f.name);
        if let Err(e) = std::fs::write(&path, f.bytes()) {
            eprintln!("gaitplan: cannot write {}: {e}", path.display());
            return ExitCode::from(1);
        }
        eprintln!("gaitplan: wrote {}", path.display());
    }
    ExitCode::SUCCESS
}
