//! One threshold and how a run fared against it (a leaf: summaries and fault invariants both
//! give verdicts), and the rule that no gate passes on nothing: a figure taken over a window
//! with too few valid samples is not a measurement.

use reports::verdict::Word;
use reports::TrackingMetrics;
use serde::{Serialize, Serializer};

/// The smallest share of a window's control periods whose tracking error must be finite (a
/// valid sample) before any figure taken over that window may pass a gate: 0.95.
///
/// Why 95 %: the metrics leave non-finite errors out of their sums, so a figure over a window
/// with a share f of valid samples describes only that share of the run; a threshold that
/// passes on it says nothing of the rest. With at least 95 % valid, the part left out is at
/// most 5 % of the window, small beside the margins the shipped thresholds leave (about 1.5x
/// what the models give), and still above what the shipped fault scenarios lose on purpose
/// (scenarios/faults-sensor.toml: 3.6 % of its periods, 4.1 % of those after its transient,
/// read NaN by its `nan` and `dropout` faults). A run that loses more than 5 % of its readings is a broken run, not a
/// measured one.
pub const MIN_VALID_FRACTION: f64 = 0.95;

/// `1 -` [`MIN_VALID_FRACTION`], written out: the limit of the `invalid_sample_fraction`
/// verdict, the largest share of a run's periods whose error may be non-finite.
pub const MAX_INVALID_FRACTION: f64 = 0.05;

/// The name of the verdict every controller's run gets: the share of its periods whose error
/// was not finite must be at most `1 - MIN_VALID_FRACTION`.
pub const INVALID_SAMPLE_FRACTION: &str = "invalid_sample_fraction";

/// The name of the verdict a run gets unless its thresholds say `must_complete = false`.
pub const COMPLETED: &str = "completed";

/// Whether `check` is a precondition of a measurement ([`COMPLETED`], [`INVALID_SAMPLE_FRACTION`])
/// rather than a gate the scenario sets on the run: a precondition can fail a run, but a run
/// that only met its preconditions was not asked anything, so it is `ungated`, not `pass`.
pub fn is_precondition(check: &str) -> bool {
    check == COMPLETED || check == INVALID_SAMPLE_FRACTION
}

/// The verdict of a set of checks: `fail` if one failed, `pass` if they held and one of them
/// is a gate (not a [precondition](is_precondition)), `ungated` otherwise.
pub fn word_of(verdicts: &[Verdict]) -> Word {
    if verdicts.iter().any(|v| !v.passed) {
        Word::Fail
    } else if verdicts.iter().any(|v| !is_precondition(&v.check)) {
        Word::Pass
    } else {
        Word::Ungated
    }
}

/// Writes a gate's `passed` as the vocabulary's `pass` or `fail` (summary.json says `verdict`).
pub fn pass_or_fail<S: Serializer>(passed: &bool, s: S) -> Result<S::Ok, S::Error> {
    Word::held(*passed).serialize(s)
}

/// One threshold and how the run fared against it.
#[derive(Clone, Debug, Serialize)]
pub struct Verdict {
    /// What was checked, named as the metric or invariant it gates: a `[controller.thresholds]`
    /// metric (`itse_cm2_s2`, `max_abs_error_after_transient_cm`, `rms_error_after_transient_cm`,
    /// `tv_u_steps`), `completed`, `invalid_sample_fraction` (every run), or a
    /// `[faults.must_hold]` verdict (`no_nan_command`, `weir_within_travel_mm`,
    /// `safe_state_within_periods`, `true_itse_cm2_s2`).
    pub check: String,
    /// The largest value that passes, in the unit the check's name carries (1 for `completed`;
    /// 0 for the fault invariants that count violations or measure an excursion;
    /// [`MAX_INVALID_FRACTION`] for `invalid_sample_fraction`, a share of the periods).
    pub limit: f64,
    /// What the run measured, in the same unit (`completed`: 1 if it ran every period, else 0).
    pub value: f64,
    /// Whether the run held the threshold: `value <= limit` over a window with enough valid
    /// samples, or for `completed` whether the run completed. summary.json writes it as
    /// `"verdict": "pass"` or `"fail"`.
    #[serde(rename = "verdict", serialize_with = "pass_or_fail")]
    pub passed: bool,
    /// Why the verdict failed when `value <= limit` alone does not say it: the window it was
    /// taken over is empty or has too few valid samples (e.g. `valid samples 0 of 14400 (min
    /// 95 %)`), or the invariant had nothing to check. Absent when there is no such reason.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

impl Verdict {
    /// `value <= limit`, failed with `reason` when there is one (a window without enough
    /// valid samples: the value is not a measurement).
    pub fn at_most(check: &str, limit: f64, value: f64, reason: Option<String>) -> Verdict {
        Verdict {
            check: check.into(),
            limit,
            value,
            passed: reason.is_none() && value <= limit,
            reason,
        }
    }
}

/// Which samples a figure is taken over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Window {
    /// Every period of the run (ITSE, ISE, IAE, ITAE, RMS, max abs(e), TV(u), reversals).
    Run,
    /// The periods from `transient_s` on (the `*_after_transient_*` figures).
    AfterTransient,
}

impl Window {
    /// The window of a metric of summary.json, by name.
    pub fn of_metric(name: &str) -> Window {
        if name.contains("after_transient") {
            Window::AfterTransient
        } else {
            Window::Run
        }
    }
}

/// Whether `valid` finite-error samples of a window of `of` periods make a measurement: at
/// least one, and at least [`MIN_VALID_FRACTION`] of them.
pub fn enough_valid(valid: u64, of: u64) -> bool {
    of > 0 && valid > 0 && valid as f64 >= MIN_VALID_FRACTION * of as f64
}

/// Why a figure over `window` of `m` is not a measurement, or `None` when at least
/// [`MIN_VALID_FRACTION`] of the window's periods (and at least one) had a finite error.
pub fn not_measured(m: &TrackingMetrics, window: Window) -> Option<String> {
    let (valid, of) = match window {
        Window::Run => (m.valid_samples(), m.samples),
        Window::AfterTransient => (m.valid_samples_after_transient, m.samples_after_transient),
    };
    if enough_valid(valid, of) {
        return None;
    }
    let min = format!("(min {:.0} %)", MIN_VALID_FRACTION * 100.0);
    Some(match window {
        Window::Run => format!("valid samples {valid} of {of} {min}"),
        Window::AfterTransient if of == 0 => format!(
            "valid samples after the transient 0 of 0 {min}: no period of the {} s run starts at or after transient_s = {} s",
            m.run_length_s, m.transient_s
        ),
        Window::AfterTransient => format!(
            "valid samples after the transient (t >= {} s) {valid} of {of} {min}",
            m.transient_s
        ),
    })
}

/// The `invalid_sample_fraction` verdict of a run's metrics: the share of its periods whose
/// error was not finite (1 for a run of no period), at most [`MAX_INVALID_FRACTION`]; it fails
/// with its reason whenever [`not_measured`] finds the run's window short of valid samples.
pub fn valid_samples(m: &TrackingMetrics) -> Verdict {
    let value = if m.samples == 0 {
        1.0
    } else {
        m.non_finite_errors as f64 / m.samples as f64
    };
    Verdict::at_most(
        INVALID_SAMPLE_FRACTION,
        MAX_INVALID_FRACTION,
        value,
        not_measured(m, Window::Run),
    )
}
