//! The command line's offline modes: NDJSON batches and the health probe.

pub mod batch;
pub mod probe;
