//! HIL runs: each controller's sensor-to-command round trip against its percentile, on the
//! HdrHistogram plot's log axis of 1/(1-q).

use super::RunView;
use crate::chart::{self, style, Chart, Series};

/// Per controller: name, 1/(1-q), round trip [us], its position in the run (its colour).
pub struct Latency(Vec<(String, Vec<f64>, Vec<f64>, usize)>);

impl Latency {
    /// From the view's (nines, us) points: 1/(1-q) = 10^nines.
    pub fn of(view: &RunView<'_>) -> Latency {
        Latency(
            view.latency
                .iter()
                .enumerate()
                .map(|(k, (n, pts))| {
                    let x = pts.iter().map(|p| 10f64.powf(p.0)).collect();
                    let at = view.controllers.iter().position(|c| c.name == n);
                    (
                        n.clone(),
                        x,
                        pts.iter().map(|p| p.1).collect(),
                        at.unwrap_or(k),
                    )
                })
                .collect(),
        )
    }

    /// `None` when the run has no round trips (a run in process).
    pub fn chart(&self) -> Option<Chart<'_>> {
        if self.0.is_empty() {
            return None;
        }
        let series = self
            .0
            .iter()
            .map(|(n, x, y, i)| Series::line(n, x, y).styled(style::of_index(*i)))
            .collect();
        Some(Chart {
            x_log: true,
            x_ticks: Some(chart::percentile_tick),
            ..Chart::new(
                "Sensor-to-command round trip (percentile distribution; the maximum at 99.99 %)",
                "percentile (log axis of 1/(1-q))",
                "round trip [us]",
                series,
            )
        })
    }
}
