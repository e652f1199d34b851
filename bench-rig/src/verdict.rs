//! One threshold and how a run fared against it (a leaf: summaries and fault invariants both
//! give verdicts).

use serde::Serialize;

/// One threshold and how the run fared against it.
#[derive(Clone, Debug, Serialize)]
pub struct Verdict {
    /// What was checked, named as the metric or invariant it gates: a `[controller.thresholds]`
    /// metric (`itse_cm2_s2`, `max_abs_error_after_transient_cm`, `rms_error_after_transient_cm`,
    /// `tv_u_steps`), `completed`, or a `[faults.must_hold]` verdict (`no_nan_command`,
    /// `weir_within_travel_mm`, `safe_state_within_periods`, `true_itse_cm2_s2`).
    pub check: String,
    /// The largest value that passes, in the unit the check's name carries (1 for `completed`;
    /// 0 for the fault invariants that count violations or measure an excursion).
    pub limit: f64,
    /// What the run measured, in the same unit (`completed`: 1 if it ran every period, else 0).
    pub value: f64,
    /// Whether the run held the threshold: `value <= limit`, or for `completed` whether the run
    /// completed.
    pub passed: bool,
}
