//! The velocity-stage figure at the inlet (after the transient): the inlet velocity against the
//! level, one path per controller in its colour (the state's loop, period after period), and
//! each controller's ps.

use super::{peak_ratio, RunView};
use crate::chart::{style, Chart, Series};

/// The scatters and ps of every controller whose recording has the inlet flow.
pub struct Velocity {
    /// Per controller: legend entry (with ps), level [cm], velocity (or flow), palette index.
    series: Vec<(String, Vec<f64>, Vec<f64>, usize)>,
    /// The vertical axis' label with its unit.
    unit: &'static str,
    /// Per controller: ps.
    pub ps: Vec<(String, f64)>,
}

impl Velocity {
    /// `None` when the recordings have no inlet flow column; `level` is each controller's level.
    pub fn of(view: &RunView<'_>, level: &[Vec<f64>]) -> Option<Velocity> {
        let flow_col = view.columns.inlet_flow.as_ref()?;
        let area = view.inlet_area_m2.unwrap_or(f64::NAN);
        // L/s to cm/s through the area in m^2: 1e-3 m^3/L / area * 100 cm/m
        let (scale, unit) = if area.is_finite() && area > 0.0 {
            (1e-3 / area * 100.0, "inlet velocity [cm/s]")
        } else {
            (1.0, "inlet flow [L/s]")
        };
        let mut v = Velocity {
            series: Vec::new(),
            unit,
            ps: Vec::new(),
        };
        for (i, c) in view.controllers.iter().enumerate() {
            let t = c.data.get(&view.columns.t).unwrap_or(&[]);
            let Some(q) = c.data.get(flow_col) else {
                continue;
            };
            let n = t.len().min(q.len()).min(level[i].len());
            let keep: Vec<usize> = (0..n).filter(|&k| t[k] >= view.transient_s).collect();
            let p = peak_ratio(t, q, view.transient_s);
            v.series.push((
                format!("{} (ps = {p:.3})", c.name),
                keep.iter().map(|&k| level[i][k]).collect(),
                keep.iter().map(|&k| q[k] * scale).collect(),
                i,
            ));
            v.ps.push((c.name.to_string(), p));
        }
        Some(v)
    }

    /// The chart, its horizontal axis labelled `level_label`.
    pub fn chart<'a>(&'a self, level_label: &'a str) -> Chart<'a> {
        let series = self
            .series
            .iter()
            .map(|(n, x, y, i)| Series::path(n, x, y).styled(style::of_index(*i)))
            .collect();
        Chart::new(
            "Velocity-stage at the inlet (after the transient)",
            level_label,
            self.unit,
            series,
        )
    }
}
