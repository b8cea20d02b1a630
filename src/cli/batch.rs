//! `gaitplan batch`: a parameter sweep answered offline, the NDJSON of
//! `POST /v1/batch` without a server.
//!
//! One request per input line; one response or `{"error": …}` line per
//! request, in order; blank lines are skipped. A bad line is reported (on
//! stderr, with its line number, and as its error line) and the others are
//! answered. `--shard I --shards N` answers only the I-th of N contiguous
//! slices of the requests, so the outputs of shards `0 … N-1` put end to end
//! are exactly the output of one run over the whole sweep (a Kubernetes
//! Indexed Job runs one shard per pod: `deploy/k8s/batch-job.yaml`).

use crate::api::call::Call;
use crate::api::design::DesignRequest;
use crate::api::{self, ErrorBody, EvaluateRequest, OptimiseRequest, PlanRequest};
use crate::plan::Job;
use rayon::prelude::*;
use std::io::{self, IsTerminal, Read, Write};
use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The call every line of a sweep is a request for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Op {
    Evaluate,
    Plan,
    Optimise,
    Design,
}

/// Arguments of `gaitplan batch`.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct Args {
    /// NDJSON sweep, one request per line, or `-` for standard input.
    #[arg(long, short)]
    pub input: String,
    /// Where to write the NDJSON results, or `-` for standard output. A file
    /// is written next to itself as `<output>.part` and renamed when complete.
    #[arg(long, short)]
    pub output: String,
    /// What every line is a request for.
    #[arg(long, value_enum, default_value = "evaluate")]
    pub op: Op,
    /// Which slice of the sweep to answer, from 0 (an Indexed Job passes its
    /// completion index).
    #[arg(long, env = "GAITPLAN_SHARD", default_value_t = 0)]
    pub shard: usize,
    /// How many slices the sweep is cut into.
    #[arg(long, env = "GAITPLAN_SHARDS", default_value = "1")]
    pub shards: NonZeroUsize,
}

/// One request of a sweep: its 1-based line number in the input and its text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Line<'a> {
    pub number: usize,
    pub text: &'a [u8],
}

/// The non-blank lines of `input`, numbered from 1.
pub fn requests(input: &[u8]) -> Vec<Line<'_>> {
    let mut lines: Vec<&[u8]> = input.split(|&b| b == b'\n').collect();
    if lines.last().is_some_and(|l| l.is_empty()) {
        lines.pop();
    }
    lines
        .into_iter()
        .enumerate()
        .filter(|(_, l)| !l.trim_ascii().is_empty())
        .map(|(i, text)| Line {
            number: i + 1,
            text,
        })
        .collect()
}

/// The requests shard `shard` of `shards` answers: the contiguous slice
/// `[shard·n/shards, (shard+1)·n/shards)` of the `n` requests.
pub fn shard_range(n: usize, shard: usize, shards: NonZeroUsize) -> std::ops::Range<usize> {
    let k = shards.get();
    assert!(shard < k, "shard {shard} of {k}");
    // u128: no overflow for any realistic n·k.
    let at = |i: usize| (i as u128 * n as u128 / k as u128) as usize;
    at(shard)..at(shard + 1)
}

/// One answered request: its NDJSON line (without the newline) and, for a
/// bad request, its error.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    pub line: usize,
    pub json: Vec<u8>,
    pub error: Option<ErrorBody>,
}

fn answer<C: Call>(line: Line<'_>) -> Answer {
    let (json, error) = match api::decode_json::<C>(line.text).and_then(|req| req.job()?.run()) {
        Ok(out) => (serde_json::to_vec(&out).expect("responses serialise"), None),
        Err(e) => {
            let body = ErrorBody::from(&e);
            (
                serde_json::to_vec(&body).expect("errors serialise"),
                Some(body),
            )
        }
    };
    Answer {
        line: line.number,
        json,
        error,
    }
}

/// Answers `lines` in parallel, in order, counting each one done in `done`.
pub fn answer_all(op: Op, lines: &[Line<'_>], done: &AtomicUsize) -> Vec<Answer> {
    let one = |l: &Line<'_>| {
        let a = match op {
            Op::Evaluate => answer::<EvaluateRequest>(*l),
            Op::Plan => answer::<PlanRequest>(*l),
            Op::Optimise => answer::<OptimiseRequest>(*l),
            Op::Design => answer::<DesignRequest>(*l),
        };
        done.fetch_add(1, Ordering::Relaxed);
        a
    };
    lines.par_iter().map(one).collect()
}

/// What a batch run did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Summary {
    /// Requests in the whole sweep.
    pub total: usize,
    /// The requests of this shard (0-based indices into the sweep).
    pub range: std::ops::Range<usize>,
    /// Requests answered with an error line.
    pub errors: usize,
}

/// Why a batch could not run to the end (a bad request is not one of these).
#[derive(Debug)]
pub enum Failure {
    /// `--shard` is not below `--shards`.
    Usage(String),
    Io(String),
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Usage(m) | Failure::Io(m) => f.write_str(m),
        }
    }
}

fn read_input(path: &str) -> Result<Vec<u8>, Failure> {
    let mut buf = Vec::new();
    let read = if path == "-" {
        io::stdin().read_to_end(&mut buf).map(|_| ())
    } else {
        std::fs::File::open(path).and_then(|mut f| f.read_to_end(&mut buf).map(|_| ()))
    };
    read.map_err(|e| Failure::Io(format!("cannot read {path}: {e}")))?;
    Ok(buf)
}

/// Draws `done/total` on stderr every 100 ms until `finished` is set.
pub fn progress(done: &AtomicUsize, total: usize, finished: &AtomicBool, label: &str) {
    let start = Instant::now();
    let draw = |n: usize| {
        const WIDTH: usize = 30;
        let filled = (n * WIDTH).checked_div(total).unwrap_or(WIDTH);
        let percent = (n * 100).checked_div(total).unwrap_or(100);
        let mut err = io::stderr().lock();
        let _ = write!(
            err,
            "\r{label} [{}{}] {n}/{total} {percent:>3}% {:.0?}",
            "#".repeat(filled),
            "-".repeat(WIDTH - filled),
            Duration::from_secs(start.elapsed().as_secs())
        );
        let _ = err.flush();
    };
    while !finished.load(Ordering::Relaxed) {
        draw(done.load(Ordering::Relaxed));
        std::thread::sleep(Duration::from_millis(100));
    }
    draw(done.load(Ordering::Relaxed));
    eprintln!();
}

/// Writes to `<path>.part`, renamed to `path` by [`Output::finish`], or to stdout.
enum Output {
    Stdout(io::BufWriter<io::Stdout>),
    File {
        file: io::BufWriter<std::fs::File>,
        part: PathBuf,
        path: PathBuf,
    },
}

impl Output {
    fn create(path: &str) -> Result<Output, Failure> {
        if path == "-" {
            return Ok(Output::Stdout(io::BufWriter::new(io::stdout())));
        }
        let path = PathBuf::from(path);
        let mut part = path.clone().into_os_string();
        part.push(".part");
        let part = PathBuf::from(part);
        let file = std::fs::File::create(&part)
            .map_err(|e| Failure::Io(format!("cannot create {}: {e}", part.display())))?;
        Ok(Output::File {
            file: io::BufWriter::new(file),
            part,
            path,
        })
    }

    fn writer(&mut self) -> &mut dyn Write {
        match self {
            Output::Stdout(w) => w,
            Output::File { file, .. } => file,
        }
    }

    fn finish(self) -> io::Result<()> {
        match self {
            Output::Stdout(mut w) => w.flush(),
            Output::File { file, part, path } => {
                let file = file.into_inner().map_err(|e| e.into_error())?;
                file.sync_all()?;
                drop(file);
                std::fs::rename(&part, &path)
            }
        }
    }
}

/// Runs `gaitplan batch`: answers this shard's requests, writes one line per
/// request and reports every bad line on stderr.
pub fn run(args: &Args) -> Result<Summary, Failure> {
    if args.shard >= args.shards.get() {
        return Err(Failure::Usage(format!(
            "--shard {} must be below --shards {}",
            args.shard, args.shards
        )));
    }
    let input = read_input(&args.input)?;
    let all = requests(&input);
    let range = shard_range(all.len(), args.shard, args.shards);
    let lines = &all[range.clone()];
    let mut output = Output::create(&args.output)?;
    let write_failed = |e: io::Error| Failure::Io(format!("cannot write {}: {e}", args.output));

    let done = AtomicUsize::new(0);
    let finished = AtomicBool::new(false);
    let label = format!("gaitplan batch {}/{}", args.shard, args.shards);
    let show_progress = io::stderr().is_terminal();
    // Chunks bound the memory held by answers not yet written.
    let chunk = 64 * rayon::current_num_threads();
    let mut errors = 0;
    std::thread::scope(|scope| {
        if show_progress {
            scope.spawn(|| progress(&done, lines.len(), &finished, &label));
        }
        let result = (|| {
            for part in lines.chunks(chunk.max(1)) {
                for a in answer_all(args.op, part, &done) {
                    if let Some(e) = &a.error {
                        errors += 1;
                        if show_progress {
                            eprint!("\r\x1b[K");
                        }
                        eprintln!(
                            "gaitplan: {}: line {}: {}: {}",
                            args.input, a.line, e.error.code, e.error.message
                        );
                    }
                    let w = output.writer();
                    w.write_all(&a.json).map_err(write_failed)?;
                    w.write_all(b"\n").map_err(write_failed)?;
                }
            }
            Ok(())
        })();
        finished.store(true, Ordering::Relaxed);
        result
    })?;
    output.finish().map_err(write_failed)?;
    Ok(Summary {
        total: all.len(),
        range,
        errors,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nz(n: usize) -> NonZeroUsize {
        NonZeroUsize::new(n).unwrap()
    }

    #[test]
    fn shards_cover_the_requests_once_in_order() {
        for n in [0, 1, 2, 7, 48, 100] {
            for k in 1..=9 {
                let ranges: Vec<_> = (0..k).map(|i| shard_range(n, i, nz(k))).collect();
                assert_eq!(ranges[0].start, 0);
                assert_eq!(ranges[k - 1].end, n);
                for w in ranges.windows(2) {
                    assert_eq!(w[0].end, w[1].start, "n={n} k={k}");
                }
                let sizes: Vec<usize> = ranges.iter().map(|r| r.len()).collect();
                let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(hi - lo <= 1, "n={n} k={k}: {sizes:?}");
            }
        }
    }

    #[test]
    fn requests_are_the_non_blank_lines_numbered_from_one() {
        let lines = requests(b"a\n\n  \nb\r\nc");
        let numbers: Vec<usize> = lines.iter().map(|l| l.number).collect();
        assert_eq!(numbers, [1, 4, 5]);
        assert_eq!(lines[1].text, b"b\r");
        assert!(requests(b"").is_empty());
        assert!(requests(b"\n\n").is_empty());
    }
}
