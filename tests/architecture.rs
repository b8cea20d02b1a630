//! The layering of docs/architecture.md, checked from the source: every
//! `crate::…` path in `src/` names the file it uses; between the folders
//! of `src/` those edges only point down, and no files form a circle.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, lowest first; a folder may use only folders of a lower rank.
const LAYERS: [(&str, u8); 8] = [
    ("model", 0),
    ("motion", 1),
    ("plan", 2),
    ("api", 3),
    ("export", 4),
    ("plot", 4),
    ("service", 5),
    ("cli", 6),
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module path of a file: `src/plan/walk.rs` → `plan::walk`.
fn module_of(file: &Path) -> String {
    let rel = file.strip_prefix(src()).unwrap().with_extension("");
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_str().unwrap().to_string())
        .filter(|p| p != "mod")
        .collect();
    parts.join("::")
}

/// Every `crate::a::b::…` path in `text`, as its segments.
fn crate_paths(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("crate::") {
        let before = rest[..i].chars().last();
        rest = &rest[i + "crate::".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let mut segments = Vec::new();
        let mut tail = rest;
        loop {
            let end = tail
                .find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(tail.len());
            if end == 0 {
                break;
            }
            segments.push(tail[..end].to_string());
            match tail[end..].strip_prefix("::") {
                Some(t) => tail = t,
                None => break,
            }
        }
        out.push(segments);
    }
    out
}

/// The file-level dependency graph of `src/`: module → modules it uses.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let modules: BTreeSet<String> = files.iter().map(|f| module_of(f)).collect();
    let mut edges = BTreeMap::new();
    for file in &files {
        let from = module_of(file);
        let text = std::fs::read_to_string(file).unwrap();
        let mut to = BTreeSet::new();
        for segments in crate_paths(&text) {
            // The longest prefix that is a module file.
            let target = (1..=segments.len())
                .rev()
                .map(|n| segments[..n].join("::"))
                .find(|m| modules.contains(m));
            if let Some(t) = target.filter(|t| *t != from) {
                to.insert(t);
            }
        }
        edges.insert(from, to);
    }
    edges
}

fn layer(module: &str) -> Option<(&'static str, u8)> {
    let top = module.split("::").next().unwrap();
    LAYERS.iter().copied().find(|(name, _)| *name == top)
}

#[test]
fn folders_only_use_the_layers_below_them() {
    let mut wrong = Vec::new();
    for (from, tos) in graph() {
        let Some((a, ra)) = layer(&from) else {
            continue; // lib.rs, main.rs: the crate root sees every layer
        };
        for to in tos {
            let Some((b, rb)) = layer(&to) else {
                wrong.push(format!("{from} -> {to} (the crate root)"));
                continue;
            };
            if a != b && rb >= ra {
                wrong.push(format!("{from} -> {to}"));
            }
        }
    }
    assert!(wrong.is_empty(), "upward or sideways uses: {wrong:#?}");
}

#[test]
fn no_files_form_a_circle() {
    let g = graph();
    // Depth-first search; `path` is the current chain of modules.
    fn visit(
        m: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        done: &mut BTreeSet<String>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == m) {
            let mut cycle = path[i..].to_vec();
            cycle.push(m.to_string());
            return Some(cycle);
        }
        if done.contains(m) {
            return None;
        }
        path.push(m.to_string());
        for next in g.get(m).into_iter().flatten() {
            if let Some(c) = visit(next, g, done, path) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(m.to_string());
        None
    }
    let mut done = BTreeSet::new();
    for m in g.keys() {
        if let Some(cycle) = visit(m, &g, &mut done, &mut Vec::new()) {
            panic!("dependency circle: {}", cycle.join(" -> "));
        }
    }
}

#[test]
fn the_scanner_sees_paths_and_resolves_them_to_files() {
    let paths = crate_paths("use crate::plan::walk::{Walk, X};\n// [`crate::model`]\nxcrate::no");
    assert_eq!(
        paths,
        vec![
            vec!["plan".to_string(), "walk".into()],
            vec!["model".to_string()],
        ]
    );
    let g = graph();
    assert!(
        g["plan::walk"].contains("motion::contact"),
        "{:?}",
        g["plan::walk"]
    );
}
