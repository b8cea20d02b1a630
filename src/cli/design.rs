//! `gaitplan design`: a design answered offline, whole or one shard of it,
//! and `--merge` of the shards' answers into the answer of one run (a
//! Kubernetes Indexed Job runs one shard per pod: `deploy/k8s/design-job.yaml`).

use crate::api::design::DesignRequest;
use crate::api::{decode_json, ErrorBody};
use crate::plan::design::{design_range, merge, Design, Shard};
use crate::plan::Job;
use std::io::{self, IsTerminal, Read, Write};
use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Arguments of `gaitplan design`.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct Args {
    /// Design request JSON (docs/api.md `design`), or `-` for standard input.
    #[arg(
        long,
        short,
        required_unless_present = "merge",
        conflicts_with = "merge"
    )]
    pub input: Option<String>,
    /// Where to write the answer, or `-` for standard output. A file is
    /// written as `<output>.part` and renamed when complete.
    #[arg(long, short, default_value = "-")]
    pub output: String,
    /// Which slice of the candidates to evaluate, from 0 (an Indexed Job
    /// passes its completion index).
    #[arg(long, env = "GAITPLAN_SHARD", default_value_t = 0)]
    pub shard: usize,
    /// How many slices the candidates are cut into.
    #[arg(long, env = "GAITPLAN_SHARDS", default_value = "1")]
    pub shards: NonZeroUsize,
    /// Combine the answers of every shard of one design (files) into the
    /// answer one run gives.
    #[arg(long, num_args = 1..)]
    pub merge: Vec<String>,
    /// Also draw the front (peak knee torque, margin) as SVG here.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Why `gaitplan design` failed.
#[derive(Debug)]
pub enum Failure {
    /// The request is bad or has no answer: its error body.
    Request(ErrorBody),
    /// Bad arguments or shard files that do not make one design.
    Usage(String),
    Io(String),
}

fn read(path: &str) -> Result<Vec<u8>, Failure> {
    let mut buf = Vec::new();
    let r = if path == "-" {
        io::stdin().read_to_end(&mut buf).map(|_| ())
    } else {
        std::fs::File::open(path).and_then(|mut f| f.read_to_end(&mut buf).map(|_| ()))
    };
    r.map_err(|e| Failure::Io(format!("cannot read {path}: {e}")))?;
    Ok(buf)
}

/// Evaluates this shard's candidates, drawing progress on a terminal.
fn evaluate(args: &Args, input: &str) -> Result<Design, Failure> {
    if args.shard >= args.shards.get() {
        return Err(Failure::Usage(format!(
            "--shard {} must be below --shards {}",
            args.shard, args.shards
        )));
    }
    let request = |e: crate::Error| Failure::Request(ErrorBody::from(&e));
    let req: DesignRequest = decode_json(&read(input)?).map_err(request)?;
    let problem = req.resolve().map_err(request)?;
    let range = crate::cli::batch::shard_range(problem.candidates(), args.shard, args.shards);
    let done = AtomicUsize::new(0);
    let finished = AtomicBool::new(false);
    let label = format!("gaitplan design {}/{}", args.shard, args.shards);
    let total = range.len();
    let result = std::thread::scope(|scope| {
        if io::stderr().is_terminal() {
            scope.spawn(|| crate::cli::batch::progress(&done, total, &finished, &label));
        }
        let r = design_range(&problem, range, &|| false, &done);
        finished.store(true, Ordering::Relaxed);
        r
    });
    let mut out = result.map_err(request)?;
    if args.shards.get() > 1 {
        out.shard = Some(Shard {
            index: args.shard,
            count: args.shards.get(),
        });
    }
    Ok(out)
}

/// Runs `gaitplan design`: the answer, written to `args.output`.
pub fn run(args: &Args) -> Result<Design, Failure> {
    let out = match &args.input {
        Some(input) => evaluate(args, input)?,
        None => {
            let parts = args
                .merge
                .iter()
                .map(|p| {
                    serde_json::from_slice::<Design>(&read(p)?)
                        .map_err(|e| Failure::Usage(format!("{p} is no design answer: {e}")))
                })
                .collect::<Result<Vec<_>, _>>()?;
            merge(parts).map_err(Failure::Usage)?
        }
    };
    let text = serde_json::to_string_pretty(&out).expect("responses serialise");
    write(&args.output, text.as_bytes())?;
    if let Some(path) = &args.plot {
        plot(args, &out, path)?;
    }
    Ok(out)
}

/// The front, with the paper's two foot motions planned for the same robot
/// and hip search when the request is at hand (not when merging).
fn plot(args: &Args, out: &Design, path: &std::path::Path) -> Result<(), Failure> {
    let request = |e: crate::Error| Failure::Request(ErrorBody::from(&e));
    let mut papers = Vec::new();
    let mut knee_limit = None;
    if let Some(input) = &args.input {
        let req: DesignRequest = decode_json(&read(input)?).map_err(request)?;
        knee_limit = req
            .limits
            .as_ref()
            .and_then(|l| l.get("knee"))
            .and_then(|k| k.torque);
        for (label, preset) in [
            ("paper Fig. 7", "paper-fig7"),
            ("paper Fig. 8", "paper-fig8"),
        ] {
            let single = DesignRequest {
                preset: Some(preset.into()),
                robot: req.robot.clone(),
                sampling: req.sampling.clone(),
                hip_search: req.hip_search.clone(),
                ..DesignRequest::default()
            };
            if let Some(c) = single
                .resolve()
                .and_then(|p| p.run())
                .map_err(request)?
                .recommended
            {
                papers.push((label, c));
            }
        }
    }
    let marks: Vec<crate::plot::design::Mark<'_>> = papers
        .iter()
        .map(|(label, candidate)| crate::plot::design::Mark { label, candidate })
        .collect();
    crate::plot::design::draw(out, &marks, knee_limit, path).map_err(Failure::Io)
}

/// Writes `text` and a newline to stdout (a reader that stops early is no
/// error) or to `path` through `<path>.part`.
pub fn write(path: &str, text: &[u8]) -> Result<(), Failure> {
    let failed = |e: io::Error| Failure::Io(format!("cannot write {path}: {e}"));
    if path == "-" {
        let mut out = io::stdout().lock();
        return match out.write_all(text).and_then(|()| out.write_all(b"\n")) {
            Err(e) if e.kind() != io::ErrorKind::BrokenPipe => Err(failed(e)),
            _ => Ok(()),
        };
    }
    let part = format!("{path}.part");
    let mut file = std::fs::File::create(&part).map_err(failed)?;
    file.write_all(text)
        .and_then(|()| file.write_all(b"\n"))
        .and_then(|()| file.sync_all())
        .map_err(failed)?;
    drop(file);
    std::fs::rename(&part, path).map_err(failed)
}
