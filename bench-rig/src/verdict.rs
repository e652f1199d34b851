//! One threshold and how a run fared against it (a leaf: summaries and fault invariants both
//! give verdicts).

use serde::Serialize;

/// One threshold and how the run fared against it.
#[derive(Clone, Debug, Serialize)]
pub struct Verdict {
    pub check: String,
    pub limit: f64,
    pub value: f64,
    pub passed: bool,
}
