//! The fuzz targets' checks, as a library so that the targets share them;
//! the root crate's `tests/fuzz_corpus.rs` includes `checks.rs` directly.

pub mod checks;
