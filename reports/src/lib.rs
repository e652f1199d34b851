//! Reports of bench runs: tracking metrics and the terminal table.
//!
//! Code map:
//! - [`metrics`]: streaming accumulator of ITSE, ISE, IAE, ITAE, RMS, max |e|, total variation of
//!   the command and its direction reversals; no allocation per sample.
//! - [`table`]: the fixed-width comparison table `tidebench run` prints.
//! - [`columns`]: a recording CSV read back as named columns.
//! - [`lines`]: the lines of the records a `csv` reader reads, for errors naming a record's line.
//! - [`chart`]: line and scatter charts as SVG and PNG (plotters), with min/max decimation.
//! - [`page`]: the one-page HTML report of a run, its figures and the inlet's ps.
//! - [`html`]: what the HTML pages share (maud templates): the document, an inlined figure.
//! - [`suite`]: the index page and JUnit XML of a `tidebench check` suite.
//! - [`verdict`]: the one verdict vocabulary (pass, fail, ungated, error) every output uses.
//! - [`mcap_file`]: a recording as MCAP (a channel per signal with its unit, attachments, metadata).
//! - [`parquet_file`]: a recording as Parquet (a typed column per signal, units and end record as
//!   metadata).
//!
//! Architecture invariant: this crate knows numbers and their units, not the plant, the controller
//! or how a run was transported.

pub mod chart;
pub mod columns;
pub mod html;
pub mod lines;
pub mod mcap_file;
pub mod metrics;
pub mod page;
pub mod parquet_file;
pub mod suite;
pub mod table;
pub mod verdict;

pub use metrics::{MetricsAccumulator, TrackingMetrics};
