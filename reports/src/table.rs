//! The fixed-width table `tidebench run` prints: one row per controller, the paper's figure beside.
//!
//! Laid out by `comfy-table` in a style of its own (`STYLE`): no borders, two spaces between
//! columns, the header's two lines (names over units) above a rule of `-`, the look the
//! hand-written table had. Columns are as wide as their cells look, not as their bytes count:
//! a controller named in non-ASCII letters keeps its row aligned.

use crate::TrackingMetrics;
use comfy_table::{CellAlignment, LineStyle, Table, TableStyle};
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

/// Each column's name and unit, the header's two lines.
const COLUMNS: [(&str, &str); 13] = [
    ("controller", ""),
    ("ITSE", "cm2 s2"),
    ("paper ITSE", "cm2 s2"),
    ("ISE", "cm2 s"),
    ("IAE", "cm s"),
    ("ITAE", "cm s2"),
    ("RMS e", "cm"),
    ("max|e|", "cm"),
    ("max|e| >tr", "cm"),
    ("TV(u)", "steps"),
    ("reversals", ""),
    ("x real time", ""),
    ("verdict", ""),
];

/// No borders and no lines between columns (their padding parts them); a rule under the header
/// as wide as the cells.
const STYLE: TableStyle = TableStyle::new().header_separator(LineStyle::none().fill('-'));

/// Spaces before each column but the first.
const GAP: u16 = 2;

/// One row's cells, in the order of [`COLUMNS`].
fn cells(r: &Row<'_>) -> [String; 13] {
    let m = r.metrics;
    [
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
    ]
}

/// Renders the rows as a plain-text table under `title`: names and units, a rule, a line per
/// row; the controller left-aligned, every other column right-aligned, each line indented by two.
pub fn render(title: &str, rows: &[Row<'_>]) -> String {
    let mut t = Table::new();
    t.load_style(STYLE);
    t.set_header(COLUMNS.map(|(name, unit)| format!("{name}\n{unit}")));
    t.add_rows(rows.iter().map(cells));
    for (i, column) in t.column_iter_mut().enumerate() {
        let first = i == 0;
        column.set_padding((if first { 0 } else { GAP }, 0));
        column.set_cell_alignment(if first {
            CellAlignment::Left
        } else {
            CellAlignment::Right
        });
    }
    let mut s = format!("{title}\n");
    for line in t.lines() {
        let _ = writeln!(s, "  {}", line.trim_end());
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MetricsAccumulator;
    use wire::{Seconds, Steps};
    /// The look the hand-written table had, byte for byte: a column's name over its unit,
    /// a rule as wide as the cells, the controller left-aligned and the rest right-aligned,
    /// two spaces between columns and before the first, no trailing spaces.
    const EXPECTED: &str = concat!(
        "title\n",
        "  controller      ITSE  paper ITSE     ISE    IAE   ITAE   RMS e  max|e|  max|e| >tr  TV(u)  reversals  x real time  verdict\n",
        "                cm2 s2      cm2 s2   cm2 s   cm s  cm s2      cm      cm          cm  steps\n",
        "  --------------------------------------------------------------------------------------------------------------------------\n",
        "  PI (Table 3)     0.0        9980  0.0250  0.050    0.0  0.5000  0.5000      0.5000      0          0        23263     pass\n",
        "  i-PI             0.0        9980  0.0250  0.050    0.0  0.5000  0.5000      0.5000      0          0        23263  ungated\n",
    );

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

    #[test]
    fn the_look_names_over_units_a_rule_and_right_aligned_numbers() {
        let mut acc = MetricsAccumulator::new(Seconds(0.0));
        acc.push(Seconds(0.0), 0.5, Steps(3), Seconds(0.1));
        let m = acc.finish();
        let row = |controller, verdict| Row {
            controller,
            metrics: &m,
            paper_itse_cm2_s2: Some(9980.0),
            real_time_factor: 23263.4,
            verdict,
        };
        let t = render(
            "title",
            &[row("PI (Table 3)", "pass"), row("i-PI", "ungated")],
        );
        assert_eq!(t, EXPECTED, "\n{t}");
    }

    #[test]
    fn a_non_ascii_name_keeps_its_row_aligned() {
        let m = MetricsAccumulator::new(Seconds(0.0)).finish();
        let row = |controller| Row {
            controller,
            metrics: &m,
            paper_itse_cm2_s2: None,
            real_time_factor: 1.0,
            verdict: "pass",
        };
        let t = render("title", &[row("Kühn PI"), row("Kuhn PI")]);
        let widths: Vec<usize> = t.lines().skip(1).map(|l| l.chars().count()).collect();
        assert_eq!(widths[0], widths[3], "{t}");
        assert_eq!(widths[3], widths[4], "{t}");
    }
}
