//! The `[[controller]]` tables: at least one, names that make distinct file names, a known kind
//! with exactly the gains it needs (each finite and positive), its differentiator, and
//! thresholds and a paper figure that are numbers a run can be held to.

use super::locate::{Cx, Seg};
use super::{names, ControllerSpec, DerivativeSpec, LawKind, ScenarioError};
use toml::Spanned;

/// Checks every controller of the file (module doc).
pub fn check(cs: &[ControllerSpec], cx: &Cx<'_>) -> Result<(), ScenarioError> {
    if cs.is_empty() {
        return Err(ScenarioError::Invalid {
            path: cx.shown.to_string(),
            line: 1,
            col: 1,
            message: "expected at least one [[controller]] table".into(),
        });
    }
    names::check(cs, cx.text, cx.shown)?;
    for (i, c) in cs.iter().enumerate() {
        let kind = law(c, cx)?;
        gains(c, kind, cx)?;
        delay(c, kind, cx)?;
        derivative(c, kind, cx)?;
        figures(c, i, cx)?;
    }
    Ok(())
}

fn law(c: &ControllerSpec, cx: &Cx<'_>) -> Result<LawKind, ScenarioError> {
    LawKind::parse(c.kind.get_ref()).ok_or_else(|| {
        cx.at(
            c.kind.span(),
            "kind",
            "one of pi, ip, ipi, ipd, ipid, ipi-delay",
            format!("`{}`", c.kind.get_ref()),
        )
    })
}

/// A gain: present, finite and positive when the kind needs it, absent otherwise.
fn need(
    c: &ControllerSpec,
    cx: &Cx<'_>,
    v: &Option<Spanned<f64>>,
    field: &str,
    what: &str,
    required: bool,
) -> Result<(), ScenarioError> {
    let kind = c.kind.get_ref();
    match v {
        Some(x) if required => cx.positive(x, field, what),
        Some(x) => Err(cx.at(
            x.span(),
            field,
            &format!("no `{field}` for kind `{kind}`"),
            format!("{}", x.get_ref()),
        )),
        None if required => Err(cx.at(
            c.kind.span(),
            field,
            &format!("`{field}` ({what}) for kind `{kind}`"),
            "nothing".into(),
        )),
        None => Ok(()),
    }
}

fn gains(c: &ControllerSpec, kind: LawKind, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    let g = |v, field, what, required| need(c, cx, v, field, what, required);
    g(
        &c.kp_steps_per_cm,
        "kp_steps_per_cm",
        "a positive gain in steps/cm",
        true,
    )?;
    g(
        &c.ti_s,
        "ti_s",
        "a positive integral time in s",
        kind.has_integral(),
    )?;
    g(
        &c.td_s,
        "td_s",
        "a positive derivative time in s",
        kind.has_derivative(),
    )?;
    g(
        &c.alpha_cm_per_s_step,
        "alpha_cm_per_s_step",
        "a positive alpha in cm/(s step)",
        kind.is_model_free(),
    )?;
    // Optional for `ipi-delay` (default alpha), refused for every other kind.
    match &c.predictor_gain_cm_per_s_step {
        Some(x) if kind == LawKind::IpiDelay => cx.positive(
            x,
            "predictor_gain_cm_per_s_step",
            "a positive input gain in cm/(s step)",
        ),
        v => g(
            v,
            "predictor_gain_cm_per_s_step",
            "a positive input gain in cm/(s step)",
            false,
        ),
    }
}

fn delay(c: &ControllerSpec, kind: LawKind, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    let max = controller::delay_aware::MAX_DELAY_SAMPLES;
    match (&c.delay_samples, kind == LawKind::IpiDelay) {
        (None, true) => Err(cx.at(
            c.kind.span(),
            "delay_samples",
            "`delay_samples` (the predictor's delay in control periods) for kind `ipi-delay`",
            "nothing".into(),
        )),
        (Some(d), false) => Err(cx.at(
            d.span(),
            "delay_samples",
            &format!("no `delay_samples` for kind `{}`", c.kind.get_ref()),
            format!("{}", d.get_ref()),
        )),
        (Some(d), true) if *d.get_ref() > max => Err(cx.at(
            d.span(),
            "delay_samples",
            &format!("at most {max} samples"),
            format!("{}", d.get_ref()),
        )),
        _ => Ok(()),
    }
}

fn derivative(c: &ControllerSpec, kind: LawKind, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    let kspan = c.kind.span();
    match (&c.derivative, kind.is_model_free()) {
        (None, true) => Err(cx.at(
            kspan,
            "derivative",
            "a derivative estimator table for a model-free law",
            "nothing".into(),
        )),
        (Some(_), false) => Err(cx.at(
            kspan,
            "derivative",
            "no derivative estimator for kind `pi`",
            "one".into(),
        )),
        (Some(DerivativeSpec::Levant { l_cm_per_s2, .. }), true)
            if !(l_cm_per_s2.is_finite() && *l_cm_per_s2 > 0.0) =>
        {
            Err(cx.at(
                kspan,
                "derivative.l_cm_per_s2",
                "a positive Levant gain in cm/s^2",
                format!("{l_cm_per_s2}"),
            ))
        }
        (Some(DerivativeSpec::Algebraic { window_samples }), true)
            if !(2..=64).contains(window_samples) =>
        {
            Err(cx.at(
                kspan,
                "derivative.window_samples",
                "a window of 2 to 64 samples",
                format!("{window_samples}"),
            ))
        }
        _ => Ok(()),
    }
}

/// The thresholds and the paper's figure: finite and >= 0 (a NaN bound compares false with
/// everything, a negative one no run can keep; an infinite one gates nothing: leave it out).
fn figures(c: &ControllerSpec, i: usize, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    let t = &c.thresholds;
    let bounds = [
        (
            "thresholds",
            "itse_max_cm2_s2",
            t.itse_max_cm2_s2,
            "cm^2 s^2",
        ),
        (
            "thresholds",
            "max_abs_error_after_transient_cm",
            t.max_abs_error_after_transient_cm,
            "cm",
        ),
        (
            "thresholds",
            "rms_error_after_transient_cm",
            t.rms_error_after_transient_cm,
            "cm",
        ),
        ("thresholds", "tv_u_max_steps", t.tv_u_max_steps, "steps"),
        ("", "paper_itse_cm2_s2", c.paper_itse_cm2_s2, "cm^2 s^2"),
    ];
    for (table, field, v, unit) in bounds {
        let Some(x) = v else { continue };
        if x.is_finite() && x >= 0.0 {
            continue;
        }
        let mut path = vec![Seg::Key("controller"), Seg::Ix(i)];
        if !table.is_empty() {
            path.push(Seg::Key(table));
        }
        path.push(Seg::Key(field));
        return Err(cx.invalid(
            &path,
            field,
            &format!("a finite value >= 0 in {unit} (leave the field out for no bound)"),
            format!("{x:?}"),
        ));
    }
    Ok(())
}
