//! The fixed-width table `tidebench run` prints: one row per controller, the paper's figure beside.

use crate::TrackingMetrics;
use std::fmt::Write;

/// One row of the table.
pub struct Row<'a> {
    /// Controller name, the row's first cell.
    pub controller: &'a str,
    /// The run's tracking metrics.
    pub metrics: &'a TrackingMetrics,
    /// The paper's ITSE for this reference and controller, when it reports one.
    pub paper_itse_cm2_s2: Option<f64>,
    /// Real-time factor of the run (simulated seconds per wall-clock second).
    pub real_time_factor: f64,
    /// The controller's verdict, a word of [`crate::verdict::Word`] (`pass`, `fail`, `ungated`).
    pub verdict: &'a str,
}

/// From this magnitude on a cell is written in exponent form (`1.000e308`, not 309 digits).
pub const EXPONENT_FROM: f64 = 1e9;

/// `x` with `decimals` decimals, or in exponent form from [`EXPONENT_FROM`] on.
fn num(x: f64, decimals: usize) -> String {
    if x.is_finite() && x.abs() >= EXPONENT_FROM {
        format!("{x:.3e}")
    } else {
        format!("{x:.decimals$}")
    }
}

/// Renders the rows as a plain-text table with a units line.
pub fn render(title: &str, rows: &[Row<'_>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{title}");
    let header = [
        "controller",
        "ITSE",
        "paper ITSE",
        "ISE",
        "IAE",
        "ITAE",
        "RMS e",
        "max|e|",
        "max|e| >tr",
        "TV(u)",
        "reversals",
        "x real time",
        "verdict",
    ];
    let units = [
        "", "cm2 s2", "cm2 s2", "cm2 s", "cm s", "cm s2", "cm", "cm", "cm", "steps", "", "", "",
    ];
    let mut cells: Vec<Vec<String>> = vec![
        header.iter().map(|h| h.to_string()).collect(),
        units.iter().map(|u| u.to_string()).collect(),
    ];
    for r in rows {
        let m = r.metrics;
        cells.push(vec![
            r.controller.to_string(),
            num(m.itse_cm2_s2, 1),
            r.paper_itse_cm2_s2
                .map(|p| num(p, 0))
                .unwrap_or_else(|| "-".into()),
            num(m.ise_cm2_s, 4),
            num(m.iae_cm_s, 3),
            num(m.itae_cm_s2, 1),
            num(m.rms_error_cm, 4),
            num(m.max_abs_error_cm, 4),
            num(m.max_abs_error_after_transient_cm, 4),
            num(m.tv_u_steps, 0),
            format!("{}", m.reversals),
            num(r.real_time_factor, 0),
            r.verdict.to_string(),
        ]);
    }
    let ncol = header.len();
    let widths: Vec<usize> = (0..ncol)
        .map(|c| cells.iter().map(|row| row[c].len()).max().unwrap_or(0))
        .collect();
    for (i, row) in cells.iter().enumerate() {
        let line: Vec<String> = row
            .iter()
            .enumerate()
            .map(|(c, v)| {
                if c == 0 {
                    format!("{v:<w$}", w = widths[c])
                } else {
                    format!("{v:>w$}", w = widths[c])
                }
            })
            .collect();
        let _ = writeln!(s, "  {}", line.join("  ").trim_end());
        if i == 1 {
            let total: usize = widths.iter().sum::<usize>() + 2 * (ncol - 1);
            let _ = writeln!(s, "  {}", "-".repeat(total));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MetricsAccumulator;
    use wire::{Seconds, Steps};

    #[test]
    fn a_huge_metric_is_one_short_cell_in_exponent_form() {
        assert_eq!(num(1e308, 4), "1.000e308");
        assert_eq!(num(-2.5e12, 1), "-2.500e12");
        assert_eq!(num(123.456, 1), "123.5");
        assert_eq!(num(f64::INFINITY, 1), "inf");
    }

    #[test]
    fn table_has_one_line_per_row_plus_header_units_rule_and_title() {
        let mut acc = MetricsAccumulator::new(Seconds(0.0));
        acc.push(Seconds(0.0), 0.5, Steps(0), Seconds(0.1));
        let m = acc.finish();
        let rows = [
            Row {
                controller: "PI",
                metrics: &m,
                paper_itse_cm2_s2: Some(55060.0),
                real_time_factor: 1e5,
                verdict: "pass",
            },
            Row {
                controller: "i-PI",
                metrics: &m,
                paper_itse_cm2_s2: None,
                real_time_factor: 1e5,
                verdict: "fail",
            },
        ];
        let t = render("title", &rows);
        assert_eq!(t.lines().count(), 1 + 2 + 1 + 2);
        assert!(t.contains("55060"));
        assert!(t.contains("fail"));
    }
}
