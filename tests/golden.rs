//! Golden responses: a fixed set of requests (evaluate, plan, optimise, a
//! walk, NDJSON batches; both paper presets) answered by the `gaitplan`
//! binary must match the files recorded in `tests/data/golden/` byte for
//! byte. They were recorded before the source tree was split into layers,
//! so any change of a number, a field order or an error text shows up here.
//!
//! `GOLDEN_BLESS=1 cargo test --release --test golden` rewrites the
//! expected files after a deliberate change of the responses.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden")
}

/// The command line that answers `request`, from its file name:
/// `<op>-….request.json` (a `walk-…` is an evaluate with `steps`) or
/// `batch-<op>.request.ndjson`.
fn command_for(request: &Path) -> Vec<String> {
    let name = request.file_name().unwrap().to_str().unwrap();
    let (op, rest) = name.split_once('-').expect("<op>-<case> file name");
    let path = request.to_str().unwrap().to_string();
    match op {
        "batch" => {
            let op = rest.split_once('.').unwrap().0;
            ["batch", "--op", op, "--input", &path, "--output", "-"]
                .map(String::from)
                .to_vec()
        }
        "walk" => vec!["evaluate".into(), "--input".into(), path],
        "evaluate" | "plan" | "optimise" => vec![op.into(), "--input".into(), path],
        other => panic!("{name}: unknown operation {other:?}"),
    }
}

fn expected_path(request: &Path) -> PathBuf {
    let name = request.to_str().unwrap().replace(".request.", ".response.");
    PathBuf::from(name)
}

#[test]
fn responses_are_byte_identical_to_the_recorded_ones() {
    let mut requests: Vec<PathBuf> = std::fs::read_dir(dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_str().unwrap().contains(".request."))
        .collect();
    requests.sort();
    assert!(requests.len() >= 11, "golden requests: {requests:?}");
    let bless = std::env::var_os("GOLDEN_BLESS").is_some();
    let mut mismatched = Vec::new();
    for request in &requests {
        let out = Command::new(env!("CARGO_BIN_EXE_gaitplan"))
            .args(command_for(request))
            .output()
            .unwrap();
        assert!(
            out.status.code().is_some_and(|c| c == 0 || c == 2),
            "{}: {:?}, stderr {}",
            request.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        let expected = expected_path(request);
        if bless {
            std::fs::write(&expected, &out.stdout).unwrap();
            continue;
        }
        let want =
            std::fs::read(&expected).unwrap_or_else(|e| panic!("{}: {e}", expected.display()));
        if out.stdout != want {
            mismatched.push(expected.display().to_string());
        }
    }
    assert!(mismatched.is_empty(), "responses changed: {mismatched:?}");
}

#[test]
fn the_cases_cover_every_operation_and_both_presets() {
    let names: Vec<String> = std::fs::read_dir(dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.contains(".request."))
        .collect();
    for op in ["evaluate", "plan", "optimise", "walk", "batch"] {
        assert!(
            names.iter().any(|n| n.starts_with(&format!("{op}-"))),
            "{op}"
        );
    }
    for preset in ["paper-fig7", "paper-fig8"] {
        for op in ["evaluate", "plan", "optimise", "walk"] {
            let covered = names.iter().filter(|n| n.starts_with(op)).any(|n| {
                std::fs::read_to_string(dir().join(n))
                    .unwrap()
                    .contains(preset)
            });
            assert!(covered, "{op} with {preset}");
        }
    }
}
