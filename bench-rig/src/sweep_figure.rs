//! The sweep's figure, `sweep-itse.svg`/`.png`: the ITSE of every run against the first varied
//! parameter's factor, one scatter per controller in its run-report colour, on a log axis (a
//! sweep's ITSE spans decades: 120 for the rule i-PI, 20 000 for the PI), and each ITSE gate of
//! the scenario's `[sweep]` as a dashed line at its max in the gated controller's colour.

use crate::scenario::Scenario;
use crate::sweep::SweepSummary;
use reports::chart::{self, style, Chart, ChartError, Series};
use std::path::{Path, PathBuf};

/// The metric the figure draws (and whose gates it draws).
pub const METRIC: &str = "itse_cm2_s2";

/// Per controller of the scenario: its ITSE in every run (NaN where it has none).
fn itse_per_controller(sc: &Scenario, s: &SweepSummary) -> Vec<Vec<f64>> {
    sc.file
        .controllers
        .iter()
        .map(|c| {
            s.results
                .iter()
                .map(|r| {
                    r.controllers
                        .iter()
                        .find(|f| f.controller == c.name)
                        .map_or(f64::NAN, |f| f.itse_cm2_s2)
                })
                .collect()
        })
        .collect()
}

/// Writes `<dir>/sweep-itse.svg` and `.png`; `None` when the sweep varies no parameter.
pub fn write(
    sc: &Scenario,
    s: &SweepSummary,
    dir: &Path,
) -> Result<Option<(PathBuf, PathBuf)>, ChartError> {
    let Some(parameter) = s.parameters.first() else {
        return Ok(None);
    };
    let factors: Vec<f64> = s.results.iter().map(|r| r.factors[0]).collect();
    let ys = itse_per_controller(sc, s);
    let span = factors
        .iter()
        .filter(|f| f.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), f| {
            (a.min(*f), b.max(*f))
        });
    let gates: Vec<(usize, String, [f64; 2], [f64; 2])> = s
        .gates
        .iter()
        .filter(|g| g.metric == METRIC && g.max.is_finite() && span.0 <= span.1)
        .filter_map(|g| {
            let i = sc
                .file
                .controllers
                .iter()
                .position(|c| c.name == g.controller)?;
            let label = format!("gate: {} q{} <= {}", g.controller, g.quantile, g.max);
            Some((i, label, [span.0, span.1], [g.max, g.max]))
        })
        .collect();
    let mut series: Vec<Series<'_>> = sc
        .file
        .controllers
        .iter()
        .zip(&ys)
        .enumerate()
        .map(|(i, (c, y))| Series::scatter(&c.name, &factors, y).styled(style::of_index(i)))
        .collect();
    for (i, label, x, y) in &gates {
        let st = style::Style {
            width_px: 2,
            dashed: true,
            ..style::of_index(*i)
        };
        series.push(Series::line(label, x, y).styled(st));
    }
    let x_label = format!("factor on {parameter}");
    let chart = Chart {
        y_log: true,
        ..Chart::new(
            "ITSE of every run of the sweep (log axis), with its gates",
            &x_label,
            "ITSE [cm² s²]",
            series,
        )
    };
    chart::render(&chart, &dir.join("sweep-itse")).map(Some)
}
