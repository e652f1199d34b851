//! The run's figures as charts: what each shows and on which axes. Each controller is drawn in
//! its palette colour (`chart::style::of_index` of its position in the run) in every figure; the
//! reference is drawn last, black and dashed, on top of the controllers' lines.

use super::latency::Latency;
use super::velocity::Velocity;
use super::RunView;
use crate::chart::{style, Chart, Figure, Series, Shading};
use crate::columns::Columns;
use std::path::Path;

/// A controller whose largest error after the transient is more than this many times the best
/// controller's is left off the scale of the zoomed error figure.
pub const ZOOM_DECADE: f64 = 10.0;

/// What the figures draw, per controller, derived once from its recording.
pub struct Traces {
    minutes: Vec<Vec<f64>>,
    level: Vec<Vec<f64>>,
    level_names: Vec<String>,
    /// After the transient: t [min] and e [cm].
    after: Vec<(Vec<f64>, Vec<f64>)>,
    zoom: Option<(f64, f64)>,
    zoom_names: Vec<String>,
    saturated: Vec<Vec<(f64, f64)>>,
    command_titles: Vec<(String, String)>,
    crest: Vec<Option<Vec<f64>>>,
    velocity: Option<Velocity>,
    latency: Latency,
}

fn col<'c>(r: &'c Columns, name: &Option<String>) -> Option<&'c [f64]> {
    name.as_ref().and_then(|n| r.get(n))
}

/// Runs of `flag` >= 0.5 as `(t of the first, t of the last + one period)`.
fn flagged_spans(t: &[f64], flag: &[f64]) -> Vec<(f64, f64)> {
    let dt = if t.len() > 1 { t[1] - t[0] } else { 0.0 };
    let mut out = Vec::new();
    let mut start = None;
    for (k, (tk, f)) in t.iter().zip(flag).enumerate() {
        match (start, *f >= 0.5) {
            (None, true) => start = Some(*tk),
            (Some(s), false) => {
                out.push((s, t[k - 1] + dt));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(last)) = (start, t.last()) {
        out.push((s, last + dt));
    }
    out
}

/// The zoomed error axis, `(-h, h)` cm: `h` is 1.15 times the largest after-transient |e| among
/// the controllers within [`ZOOM_DECADE`] of the best one. Why: a control engineer reads the
/// steady-state error of the controllers that track, on one shared scale so that they compare
/// at a glance; a controller a decade worse (the literal i-PI's 2 cm against the rule i-PI's
/// 0.04 cm) would flatten them to a line, and its error is in the whole-run figure above, so here
/// it leaves the frame and its legend entry says by how much. `None` when no error is finite.
pub fn zoom_half_range_cm(max_abs_after_cm: &[f64]) -> Option<f64> {
    let finite = || {
        max_abs_after_cm
            .iter()
            .copied()
            .filter(|m| m.is_finite() && *m > 0.0)
    };
    let best = finite().fold(f64::INFINITY, f64::min);
    let h = finite()
        .filter(|m| *m <= ZOOM_DECADE * best)
        .fold(0.0, f64::max);
    (h > 0.0).then_some(1.15 * h)
}

/// The samples from `transient_s` on: t [min] and e [cm].
fn after_transient(minutes: &[f64], e: &[f64], transient_s: f64) -> (Vec<f64>, Vec<f64>) {
    minutes
        .iter()
        .zip(e)
        .filter(|(t_min, _)| **t_min * 60.0 >= transient_s)
        .map(|(t, e)| (*t, *e))
        .unzip()
}

/// The largest finite |v| (0 when none).
fn max_abs(v: &[f64]) -> f64 {
    v.iter()
        .filter(|v| v.is_finite())
        .fold(0.0, |m, v| v.abs().max(m))
}

/// The zoomed figure's legend entries: each name with its max |e|, said beyond the axis when it
/// is.
fn zoom_labels<'n>(
    names: impl Iterator<Item = &'n str>,
    max_after_cm: &[f64],
    half_cm: Option<f64>,
) -> Vec<String> {
    names
        .zip(max_after_cm)
        .map(|(n, m)| match half_cm {
            Some(h) if *m > h => format!("{n} (beyond the axis: max |e| {m:.3} cm)"),
            _ => format!("{n} (max |e| {m:.3} cm)"),
        })
        .collect()
}

impl Traces {
    /// Derives the traces of every controller of `view`.
    pub fn of(view: &RunView<'_>) -> Traces {
        let cols = &view.columns;
        let recs: Vec<&Columns> = view.controllers.iter().map(|c| c.data).collect();
        let minutes: Vec<Vec<f64>> = recs
            .iter()
            .map(|r| {
                r.get(&cols.t)
                    .unwrap_or(&[])
                    .iter()
                    .map(|t| t / 60.0)
                    .collect()
            })
            .collect();
        let level: Vec<Vec<f64>> = recs
            .iter()
            .map(|r| col(r, &cols.true_level).unwrap_or(r.get(&cols.measured).unwrap_or(&[])))
            .map(<[f64]>::to_vec)
            .collect();
        let after: Vec<(Vec<f64>, Vec<f64>)> = recs
            .iter()
            .zip(&minutes)
            .map(|(r, m)| after_transient(m, r.get(&cols.error).unwrap_or(&[]), view.transient_s))
            .collect();
        let max_after: Vec<f64> = after.iter().map(|(_, e)| max_abs(e)).collect();
        let half = zoom_half_range_cm(&max_after);
        let names = || view.controllers.iter().map(|c| c.name);
        let saturated = recs
            .iter()
            .zip(&minutes)
            .map(|(r, m)| col(r, &cols.saturated).map_or_else(Vec::new, |s| flagged_spans(m, s)))
            .collect();
        let titles = |n: &str| {
            (
                format!("Command u of {n}"),
                format!("F-hat of {n} (ultra-local model dy/dt = F + alpha u)"),
            )
        };
        Traces {
            level_names: names().map(|n| format!("y, {n}")).collect(),
            command_titles: names().map(titles).collect(),
            crest: recs
                .iter()
                .map(|r| col(r, &cols.crest).map(<[f64]>::to_vec))
                .collect(),
            velocity: Velocity::of(view, &level),
            latency: Latency::of(view),
            zoom_names: zoom_labels(names(), &max_after, half),
            zoom: half.map(|h| (-h, h)),
            minutes,
            level,
            after,
            saturated,
        }
    }
}

/// The level label: noise-free when the recording has the true level.
fn level_label(view: &RunView<'_>) -> &'static str {
    if view.columns.true_level.is_some() {
        "level at the inlet, noise-free [cm]"
    } else {
        "measured level [cm]"
    }
}

/// Every figure of the page, in page order, and each controller's ps.
pub fn all<'a>(
    view: &'a RunView<'a>,
    tr: &'a Traces,
    out_dir: &Path,
) -> (Vec<Figure<'a>>, Vec<(String, f64)>) {
    let stem = |s: &str| out_dir.join(s);
    let mut figs = vec![
        (vec![level(view, tr)], stem("level")),
        (vec![error(view, tr)], stem("error")),
        (vec![error_after(tr)], stem("error-after-transient")),
    ];
    for (i, c) in view.controllers.iter().enumerate() {
        let slug = c
            .recording
            .trim_start_matches("recording-")
            .trim_end_matches(".csv");
        figs.push((command(view, tr, i), stem(&format!("command-{slug}"))));
    }
    figs.push((vec![weir(view, tr)], stem("weir")));
    let mut ps = Vec::new();
    if let Some(v) = &tr.velocity {
        figs.push((vec![v.chart(level_label(view))], stem("velocity-stage")));
        ps.clone_from(&v.ps);
    }
    if let Some(c) = tr.latency.chart() {
        figs.push((vec![c], stem("latency")));
    }
    (figs, ps)
}

fn level<'a>(view: &'a RunView<'a>, tr: &'a Traces) -> Chart<'a> {
    let mut series: Vec<Series<'a>> = tr
        .level_names
        .iter()
        .enumerate()
        .map(|(i, n)| Series::line(n, &tr.minutes[i], &tr.level[i]).styled(style::of_index(i)))
        .collect();
    if let (Some(c), Some(m)) = (view.controllers.first(), tr.minutes.first()) {
        let yr = c.data.get(&view.columns.reference).unwrap_or(&[]);
        series.push(Series::line("reference yr", m, yr).styled(style::REFERENCE));
    }
    Chart::new("Reference and level", "t [min]", level_label(view), series)
}

fn error<'a>(view: &'a RunView<'a>, tr: &'a Traces) -> Chart<'a> {
    let series = view
        .controllers
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let e = c.data.get(&view.columns.error).unwrap_or(&[]);
            Series::line(c.name, &tr.minutes[i], e).styled(style::of_index(i))
        })
        .collect();
    Chart::new(
        "Tracking error e = yr - y (measured), the whole run",
        "t [min]",
        "e [cm]",
        series,
    )
}

fn error_after(tr: &Traces) -> Chart<'_> {
    let series = tr
        .after
        .iter()
        .enumerate()
        .map(|(i, (t, e))| Series::line(&tr.zoom_names[i], t, e).styled(style::of_index(i)))
        .collect();
    Chart {
        y_range: tr.zoom,
        ..Chart::new(
            "Tracking error after the transient (axis set by the controllers that track)",
            "t [min]",
            "e [cm]",
            series,
        )
    }
}

/// Controller `i`'s command, and its F-hat when it estimates one, the limited periods shaded.
fn command<'a>(view: &'a RunView<'a>, tr: &'a Traces, i: usize) -> Vec<Chart<'a>> {
    let c = &view.controllers[i];
    let st = style::of_index(i);
    let shade = || Shading {
        label: "command limited (saturated); darker: more of the time",
        spans: tr.saturated[i].clone(),
    };
    let u = c.data.get(&view.columns.command).unwrap_or(&[]);
    let mut panels = vec![Chart {
        shaded: Some(shade()),
        ..Chart::new(
            &tr.command_titles[i].0,
            "t [min]",
            "command u [steps]",
            vec![Series::line("u", &tr.minutes[i], u).styled(st)],
        )
    }];
    if let Some(f) = col(c.data, &view.columns.f_hat).filter(|_| c.estimates_f) {
        panels.push(Chart {
            shaded: Some(shade()),
            ..Chart::new(
                &tr.command_titles[i].1,
                "t [min]",
                "F-hat [cm/s]",
                vec![Series::line("F-hat", &tr.minutes[i], f).styled(st)],
            )
        });
    }
    panels
}

fn weir<'a>(view: &'a RunView<'a>, tr: &'a Traces) -> Chart<'a> {
    let series = view
        .controllers
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let u = c.data.get(&view.columns.command).unwrap_or(&[]);
            let y = tr.crest[i].as_deref().unwrap_or(u);
            Series::line(c.name, &tr.minutes[i], y).styled(style::of_index(i))
        })
        .collect();
    let y_label = if view.columns.crest.is_some() {
        "weir crest travel [mm]"
    } else {
        "command u [steps]"
    };
    Chart::new("Weir position", "t [min]", y_label, series)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_zoom_is_set_by_the_controllers_within_a_decade_of_the_best() {
        // the paper sinusoid: PI 0.234 cm, rule i-PI 0.038 cm, literal i-PI 2.25 cm
        let h = zoom_half_range_cm(&[0.234, 0.038, 2.25]).unwrap();
        assert!((h - 1.15 * 0.234).abs() < 1e-12, "{h}");
        let h = zoom_half_range_cm(&[0.038, 2.25]).unwrap();
        assert!((h - 1.15 * 0.038).abs() < 1e-12, "{h}");
        assert_eq!(zoom_half_range_cm(&[f64::NAN]), None);
    }

    #[test]
    fn saturated_periods_become_spans_of_time() {
        let t = [0.0, 0.1, 0.2, 0.3, 0.4];
        let s = flagged_spans(&t, &[0.0, 1.0, 1.0, 0.0, 1.0]);
        assert_eq!(s.len(), 2);
        assert!((s[0].0 - 0.1).abs() < 1e-12 && (s[0].1 - 0.3).abs() < 1e-12);
        assert!((s[1].0 - 0.4).abs() < 1e-12 && (s[1].1 - 0.5).abs() < 1e-12);
    }
}
