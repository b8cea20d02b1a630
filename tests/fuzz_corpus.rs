//! Replays the committed fuzz corpus (`fuzz/corpus/<target>/`) through the
//! very checks the cargo-fuzz targets run (`fuzz/src/checks.rs`), so that
//! every input the fuzzer kept, and every regression input, is checked by
//! the ordinary test suite on the stable toolchain. `docs/fuzzing.md` tells
//! how to fuzz for new ones.

#[path = "../fuzz/src/checks.rs"]
mod checks;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// Runs every file of `fuzz/corpus/<target>/` through `check`; fails
/// naming each file whose check panicked.
fn replay(target: &str, check: fn(&[u8]), describe: fn(&[u8]) -> String) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(
        files.len() >= 10,
        "{}: only {} inputs",
        dir.display(),
        files.len()
    );
    let failed: Vec<String> = files
        .iter()
        .filter(|path| {
            let data = std::fs::read(path).expect("a corpus file");
            catch_unwind(AssertUnwindSafe(|| check(&data))).is_err()
        })
        .map(|path| {
            let data = std::fs::read(path).expect("a corpus file");
            format!("{}: {}", path.display(), describe(&data))
        })
        .collect();
    assert!(
        failed.is_empty(),
        "{} of {} {target} inputs failed their check:\n{}",
        failed.len(),
        files.len(),
        failed.join("\n")
    );
}

#[test]
fn json_request_corpus() {
    replay("json_request", checks::json_request, |d| {
        String::from_utf8_lossy(d).into_owned()
    });
}

#[test]
fn proto_request_corpus() {
    replay("proto_request", checks::proto_request, |d| format!("{d:?}"));
}

#[test]
fn planner_corpus() {
    replay("planner", checks::planner, checks::describe_planner);
}

/// Writes the hand-made seeds into `fuzz/corpus/` (run once before fuzzing;
/// `docs/fuzzing.md`): the three presets (none, `paper-fig7`,
/// `paper-fig8`) for each call, `tests/data/check_*.json`, every JSON
/// request quoted in README.md and docs/service.md, those as protobuf for
/// each message they map onto, and planner inputs.
#[test]
#[ignore = "writes fuzz/corpus seeds; run by hand"]
fn write_seeds() {
    use prost::Message;
    use prost_reflect::{DescriptorPool, DynamicMessage};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut json: Vec<String> = Vec::new();
    for preset in [None, Some("paper-fig7"), Some("paper-fig8")] {
        let p = preset.map_or(serde_json::Value::Null, Into::into);
        let strip = |mut v: serde_json::Value| {
            if p.is_null() {
                v.as_object_mut().unwrap().remove("preset");
            }
            v.to_string()
        };
        let hip = serde_json::json!({"x_sd": 0.17, "x_ed": 0.30});
        json.push(strip(serde_json::json!({"preset": p, "hip": hip})));
        json.push(strip(
            serde_json::json!({"preset": p, "hip": hip, "output": {"series": true}, "steps": 1}),
        ));
        json.push(strip(
            serde_json::json!({"preset": p, "search": {"resolution": 0.05, "map": true}}),
        ));
        json.push(strip(serde_json::json!({
            "preset": p, "search": {"resolution": 0.1, "x_sd": [0.1, 0.2], "x_ed": [0.3, 0.35],
            "heel_off_delay": [0.0, 0.1, 0.05]}
        })));
        json.push(strip(serde_json::json!({
            "preset": p, "start": hip, "knots_per_phase": 2, "max_iterations": 3,
            "smoothness_weight": 1e-4, "tolerance": 1e-7
        })));
        json.push(strip(serde_json::json!({
            "preset": p, "hip": hip,
            "gait": {"foot_model": "rolling", "stride_ends": "rest", "heel_off_delay": 0.05},
            "sampling": {"dt": 0.01, "contact_tolerance": 0.002}
        })));
    }
    for name in ["check_a", "check_b", "check_c"] {
        let text = std::fs::read_to_string(root.join(format!("tests/data/{name}.json"))).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        json.push(v.to_string());
    }
    // Single-quoted JSON objects in the docs' shell examples.
    for doc in ["README.md", "docs/service.md"] {
        let text = std::fs::read_to_string(root.join(doc)).unwrap();
        for quoted in text.split('\'').skip(1).step_by(2) {
            if let Ok(v @ serde_json::Value::Object(_)) = serde_json::from_str(quoted) {
                json.push(v.to_string());
            }
        }
    }
    // The docs' grpcurl and NDJSON lines, and a few refusals.
    json.extend(
        [
            r#"{"hip": {"x_sd": 0.12}}"#,
            r#"{"robot": {"thigh": {"mass": 0}}, "hip": {"x_sd": 0.1, "x_ed": 0.3}}"#,
            r#"{"gait": {"double_support": 0.9}}"#,
            r#"{"sampling": {"dt": 0.007}}"#,
            r#"{"steps": 0, "hip": {"x_sd": 0.17, "x_ed": 0.3}}"#,
            r#"{"search": {"x_sd": [0.2, 0.1]}}"#,
            r#"{"knots_per_phase": 99}"#,
            r#"[]"#,
            r#"{"bogus": 1}"#,
        ]
        .map(String::from),
    );
    json.sort();
    json.dedup();
    let write = |target: &str, name: String, bytes: &[u8]| {
        let dir = root.join("fuzz/corpus").join(target);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(name), bytes).unwrap();
    };
    let pool = DescriptorPool::decode(gaitplan::api::proto::pb::FILE_DESCRIPTOR_SET).unwrap();
    for (i, text) in json.iter().enumerate() {
        write("json_request", format!("seed-{i:02}.json"), text.as_bytes());
        for message in ["EvaluateRequest", "PlanRequest", "OptimiseRequest"] {
            let desc = pool
                .get_message_by_name(&format!("gaitplan.v1.{message}"))
                .unwrap();
            let mut de = serde_json::Deserializer::from_str(text);
            if let Ok(msg) = DynamicMessage::deserialize(desc, &mut de) {
                write(
                    "proto_request",
                    format!("seed-{i:02}-{message}.pb"),
                    &msg.encode_to_vec(),
                );
            }
        }
    }
    // Planner: empty and all-zero inputs draw the default robot and gait
    // at the paper's hip; a few fixed pseudo-random ones spread out.
    write("planner", "seed-empty".into(), b"");
    write("planner", "seed-zeros".into(), &[0; 128]);
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    for i in 0..8 {
        let bytes: Vec<u8> = (0..160)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        write("planner", format!("seed-random-{i}"), &bytes);
    }
}
