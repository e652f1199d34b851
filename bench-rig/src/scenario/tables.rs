//! The tables around the controllers that need no model to check: `[[compare]]`, `[limits]`,
//! `[plant]`, `[sweep]`. What needs the model (a sensor's name, the drive's travel) is
//! `against_model`'s.

use super::locate::{Cx, Seg};
use super::{
    Comparison, ControllerSpec, LimitsSpec, PlantSpec, ScenarioError, SweepSpec,
    COMPARABLE_METRICS, MAX_SWEEP_RUNS, SWEEP_GATE_METRICS,
};

/// Refuses a reference to a controller the scenario does not define (`[[compare]]` numerator
/// and denominator, `[[sweep.gate]]` controller), at the referring value.
fn defined(
    cs: &[ControllerSpec],
    name: &str,
    cx: &Cx<'_>,
    doc: &[Seg<'_>],
    field: &str,
) -> Result<(), ScenarioError> {
    if cs.iter().any(|c| c.name == name) {
        return Ok(());
    }
    let names: Vec<&str> = cs.iter().map(|c| c.name.as_str()).collect();
    Err(cx.invalid(
        doc,
        field,
        &format!(
            "the name of a controller of this scenario (one of: {})",
            names.join(", ")
        ),
        format!("`{name}`"),
    ))
}

/// A known metric name, at the `metric` value.
fn known_metric(
    metric: &str,
    known: &[&str],
    cx: &Cx<'_>,
    doc: &[Seg<'_>],
) -> Result<(), ScenarioError> {
    if known.contains(&metric) {
        return Ok(());
    }
    Err(cx.invalid(
        doc,
        "metric",
        &format!("one of {}", known.join(", ")),
        format!("`{metric}`"),
    ))
}

/// `[[compare]]`: two different controllers of the scenario, a metric of summary.json, and a
/// finite positive ratio (a NaN one compares false with every ratio: the gate would hold
/// nothing; 0 or less, every ratio passes).
pub fn comparisons(
    cmps: &[Comparison],
    cs: &[ControllerSpec],
    cx: &Cx<'_>,
) -> Result<(), ScenarioError> {
    for (i, c) in cmps.iter().enumerate() {
        let at = |key| [Seg::Key("compare"), Seg::Ix(i), Seg::Key(key)];
        defined(cs, &c.numerator, cx, &at("numerator"), "numerator")?;
        defined(cs, &c.denominator, cx, &at("denominator"), "denominator")?;
        if c.numerator == c.denominator {
            return Err(cx.invalid(
                &at("denominator"),
                "denominator",
                "a controller other than the numerator (the ratio of a run to itself is 1)",
                format!("`{}`", c.denominator),
            ));
        }
        known_metric(&c.metric, COMPARABLE_METRICS, cx, &at("metric"))?;
        if !(c.min_ratio.is_finite() && c.min_ratio > 0.0) {
            return Err(cx.invalid(
                &at("min_ratio"),
                "min_ratio",
                "a finite ratio > 0",
                format!("{:?}", c.min_ratio),
            ));
        }
    }
    Ok(())
}

/// `[limits]`: a finite positive rate and, with both ends given, a lower end below the upper.
/// (Within the drive's own travel and rate: `against_model`.)
pub fn limits(l: &LimitsSpec, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    let at = |key| [Seg::Key("limits"), Seg::Key(key)];
    if let Some(r) = l.max_rate_steps_per_s {
        if !(r.is_finite() && r > 0.0) {
            return Err(cx.invalid(
                &at("max_rate_steps_per_s"),
                "max_rate_steps_per_s",
                "a finite rate > 0 in steps/s",
                format!("{r:?}"),
            ));
        }
    }
    if let (Some(lo), Some(hi)) = (l.min_steps, l.max_steps) {
        if lo >= hi {
            return Err(cx.invalid(
                &at("max_steps"),
                "max_steps",
                &format!("a command above min_steps = {lo} steps"),
                hi,
            ));
        }
    }
    Ok(())
}

/// `[plant]`: each sensor delay finite, >= 0 and shorter than the run (a reading delayed by
/// the whole run never reaches the controller); each scale factor finite and > 0.
pub fn plant(pl: &PlantSpec, duration_s: f64, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    for (name, d) in &pl.sensor_delay_s {
        if !(d.is_finite() && *d >= 0.0 && *d < duration_s) {
            return Err(cx.invalid(
                &[
                    Seg::Key("plant"),
                    Seg::Key("sensor_delay_s"),
                    Seg::Key(name),
                ],
                &format!("sensor_delay_s.{name}"),
                &format!("a transport delay >= 0 in s, shorter than the run (duration_s = {duration_s} s)"),
                format!("{d:?}"),
            ));
        }
    }
    for (i, sc) in pl.scale.iter().enumerate() {
        if !(sc.factor.is_finite() && sc.factor > 0.0) {
            return Err(cx.invalid(
                &[
                    Seg::Key("plant"),
                    Seg::Key("scale"),
                    Seg::Ix(i),
                    Seg::Key("factor"),
                ],
                "factor",
                &format!("a finite factor > 0 for {}.{}", sc.component, sc.field),
                format!("{:?}", sc.factor),
            ));
        }
    }
    Ok(())
}

/// `[sweep]`: 1 to [`MAX_SWEEP_RUNS`] runs, each parameter's factors 0 < min < max (finite),
/// each gate on a controller of the scenario, a metric a sweep records, a quantile in (0, 1]
/// and a finite bound >= 0.
pub fn sweep(sw: &SweepSpec, cs: &[ControllerSpec], cx: &Cx<'_>) -> Result<(), ScenarioError> {
    if sw.runs == 0 || sw.runs > MAX_SWEEP_RUNS {
        return Err(cx.invalid(
            &[Seg::Key("sweep"), Seg::Key("runs")],
            "runs",
            &format!("1 to {MAX_SWEEP_RUNS} runs"),
            sw.runs,
        ));
    }
    for (i, p) in sw.parameters.iter().enumerate() {
        let ok = p.min_factor.is_finite()
            && p.max_factor.is_finite()
            && p.min_factor > 0.0
            && p.min_factor < p.max_factor;
        if !ok {
            return Err(cx.invalid(
                &[Seg::Key("sweep"), Seg::Key("parameter"), Seg::Ix(i), Seg::Key("max_factor")],
                "max_factor",
                &format!("0 < min_factor < max_factor, finite, for {}.{} (not an empty or inverted range)", p.component, p.field),
                format!("[{}, {}]", p.min_factor, p.max_factor),
            ));
        }
    }
    for (i, g) in sw.gates.iter().enumerate() {
        let at = |key| {
            [
                Seg::Key("sweep"),
                Seg::Key("gate"),
                Seg::Ix(i),
                Seg::Key(key),
            ]
        };
        defined(cs, &g.controller, cx, &at("controller"), "controller")?;
        known_metric(&g.metric, SWEEP_GATE_METRICS, cx, &at("metric"))?;
        if !(g.quantile > 0.0 && g.quantile <= 1.0) {
            return Err(cx.invalid(
                &at("quantile"),
                "quantile",
                "a value in (0, 1]",
                format!("{:?}", g.quantile),
            ));
        }
        if !(g.max.is_finite() && g.max >= 0.0) {
            return Err(cx.invalid(
                &at("max"),
                "max",
                "a finite bound >= 0 in the metric's unit",
                format!("{:?}", g.max),
            ));
        }
    }
    Ok(())
}
