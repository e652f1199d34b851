//! `[scenario]` and `[reference]`: a run of a bounded number of periods, a transient that
//! leaves a period after it, and a reference that every control period can sample.

use super::locate::{Cx, Seg};
use super::{Header, ReferenceSpec, ScenarioError, MAX_PERIODS, MIN_PERIODS_PER_REFERENCE_PERIOD};

/// Checks the run length, control period, initial level and transient of `[scenario]`.
pub fn check(h: &Header, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    cx.positive(&h.duration_s, "duration_s", "a positive duration in s")?;
    cx.positive(
        &h.control_period_s,
        "control_period_s",
        "a positive period in s",
    )?;
    if let Some(l) = &h.initial_level_cm {
        cx.positive(l, "initial_level_cm", "a positive level in cm")?;
    }
    let (duration, period) = (*h.duration_s.get_ref(), *h.control_period_s.get_ref());
    if period > duration {
        return Err(cx.at(
            h.control_period_s.span(),
            "control_period_s",
            "a period no longer than duration_s",
            format!("{period}"),
        ));
    }
    let periods = duration / period;
    if periods > MAX_PERIODS as f64 {
        return Err(cx.at(
            h.duration_s.span(),
            "duration_s",
            &format!("at most {MAX_PERIODS} control periods (duration_s / control_period_s)"),
            format!("{periods:e} periods"),
        ));
    }
    let Some(tr) = &h.transient_s else {
        return Ok(());
    };
    let x = *tr.get_ref();
    if !(x.is_finite() && x >= 0.0 && x < duration) {
        return Err(cx.at(
            tr.span(),
            "transient_s",
            "a time in [0, duration_s) in s",
            format!("{x}"),
        ));
    }
    // The run's last period starts at (n - 1) h (the loop's t = k h): a transient after it
    // leaves the "after transient" window empty, and its thresholds would gate nothing.
    let last_start = (periods.round() - 1.0).max(0.0) * period;
    if x > last_start {
        return Err(cx.at(
            tr.span(),
            "transient_s",
            &format!(
                "a time no later than the start of the run's last control period ({last_start} s), so the after-transient window holds a period"
            ),
            format!("{x}"),
        ));
    }
    Ok(())
}

/// Refuses a reference that is not finite, or a periodic one whose period is not finite and at
/// least [`MIN_PERIODS_PER_REFERENCE_PERIOD`] control periods `h` (of its fastest component, M4
/// for a tide), or whose amplitude or range is not finite and >= 0: such a reference makes every
/// sample NaN (or aliased), and a run of it would gate nothing.
pub fn reference(r: &ReferenceSpec, h: f64, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    let bad = |field: &str, expected: String, found: f64| {
        Err(cx.invalid(
            &[Seg::Key("reference"), Seg::Key(field)],
            field,
            &expected,
            format!("{found:?}"),
        ))
    };
    let finite = |field: &str, what: &str, x: f64| match x.is_finite() {
        true => Ok(()),
        false => bad(field, format!("a finite {what}"), x),
    };
    let non_negative = |field: &str, what: &str, x: f64| match x.is_finite() && x >= 0.0 {
        true => Ok(()),
        false => bad(field, format!("a finite {what} >= 0"), x),
    };
    // `fastest` is how many times faster than `period_s` the fastest component is (2 for M4).
    let period = |x: f64, fastest: f64| {
        let min = MIN_PERIODS_PER_REFERENCE_PERIOD * h * fastest;
        if x.is_finite() && x >= min {
            return Ok(());
        }
        let m4 = if fastest > 1.0 {
            " for its M4 half-period"
        } else {
            ""
        };
        bad(
            "period_s",
            format!("a finite period of at least {min} s ({MIN_PERIODS_PER_REFERENCE_PERIOD} control periods of {h} s{m4})"),
            x,
        )
    };
    // A sinusoid and a triangle: a mean, an amplitude, a period.
    let wave = |mean_cm, amplitude_cm, period_s| {
        finite("mean_cm", "level in cm", mean_cm)?;
        non_negative("amplitude_cm", "amplitude in cm", amplitude_cm)?;
        period(period_s, 1.0)
    };
    match *r {
        ReferenceSpec::Sinusoid {
            mean_cm,
            amplitude_cm,
            period_s,
            phase_deg,
        } => {
            wave(mean_cm, amplitude_cm, period_s)?;
            finite("phase_deg", "phase in deg", phase_deg)
        }
        ReferenceSpec::Triangle {
            mean_cm,
            amplitude_cm,
            period_s,
        } => wave(mean_cm, amplitude_cm, period_s),
        ReferenceSpec::Tide {
            mean_cm,
            range_cm,
            period_s,
            ratio_a4_a2,
            psi_deg,
        } => {
            finite("mean_cm", "level in cm", mean_cm)?;
            non_negative("range_cm", "range in cm", range_cm)?;
            period(period_s, 2.0)?;
            non_negative("ratio_a4_a2", "amplitude ratio", ratio_a4_a2)?;
            finite("psi_deg", "phase in deg", psi_deg)
        }
        ReferenceSpec::Constant { level_cm } => finite("level_cm", "level in cm", level_cm),
        ReferenceSpec::Gauge {
            start_h,
            duration_h,
            compression,
            mean_cm,
            range_cm,
            ..
        } => {
            finite("start_h", "start in h", start_h)?;
            finite("duration_h", "duration in h", duration_h)?;
            finite("compression", "compression", compression)?;
            finite("mean_cm", "level in cm", mean_cm)?;
            non_negative("range_cm", "range in cm", range_cm)
        }
    }
}
