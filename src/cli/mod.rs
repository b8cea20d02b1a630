//! The command line's offline modes: NDJSON batches, designs, exports, figures, the
//! terrain sweep and the health probe.

pub mod batch;
pub mod design;
pub mod export;
pub mod plots;
pub mod probe;
pub mod sweep;
