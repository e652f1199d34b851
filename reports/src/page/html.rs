//! The text of report.html: heading, the metrics table, the notes, the inlined figures with
//! links to their PNG and SVG, the recordings and summary.json, the comparisons.

use super::{ControllerView, RunView};
use crate::html::{document, figure};
use maud::{html, Markup};

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:1000px;color:#222}\
table{border-collapse:collapse;font-size:0.9em}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}\
th:first-child,td:first-child{text-align:left}.pass{color:#1a7f37;font-weight:bold}.fail,.error{color:#c00;font-weight:bold}.ungated{color:#8a6d00;font-weight:bold}\
figure{margin:1.5em 0}figcaption{font-size:0.85em;color:#555}svg{max-width:100%;height:auto}";

/// The metrics table's column headings, in order.
const HEADINGS: [&str; 12] = [
    "controller",
    "ITSE [cm² s²]",
    "ISE [cm² s]",
    "IAE [cm s]",
    "ITAE [cm s²]",
    "RMS e [cm]",
    "max |e| [cm]",
    "max |e| after transient [cm]",
    "TV(u) [steps]",
    "reversals",
    "ps",
    "verdict",
];

/// The page; `inline` holds each figure's stem and SVG text, in page order.
pub fn page(view: &RunView<'_>, ps: &[(String, f64)], inline: &[(String, String)]) -> String {
    let body = html! {
        h1 { (view.title) }
        p { (view.subtitle) }
        (table(view, ps))
        ul {
            @for c in &view.controllers {
                @for n in &c.notes {
                    li { b { (c.name) } ": " (n) }
                }
            }
        }
        @for (stem, svg) in inline {
            (figure(stem, svg))
        }
        p {
            @for c in &view.controllers {
                a href=(c.recording) { (c.recording) } " · "
            }
            a href="summary.json" { "summary.json" }
        }
        @for l in &view.footer_lines {
            p { (l) }
        }
    };
    document(view.title, STYLE, body)
}

fn table(view: &RunView<'_>, ps: &[(String, f64)]) -> Markup {
    html! {
        table {
            tr { @for h in HEADINGS { th { (h) } } }
            @for c in &view.controllers {
                (row(c, ps.iter().find(|(n, _)| n == c.name).map(|(_, p)| *p)))
            }
        }
    }
}

/// A controller's row: its name, metrics, ps (`-` when there is none) and verdict.
fn row(c: &ControllerView<'_>, ps: Option<f64>) -> Markup {
    let m = c.metrics;
    let ps = ps.map(|p| format!("{p:.3}")).unwrap_or_else(|| "-".into());
    html! {
        tr {
            td { (c.name) }
            td { (format!("{:.1}", m.itse_cm2_s2)) }
            td { (format!("{:.4}", m.ise_cm2_s)) }
            td { (format!("{:.3}", m.iae_cm_s)) }
            td { (format!("{:.1}", m.itae_cm_s2)) }
            td { (format!("{:.4}", m.rms_error_cm)) }
            td { (format!("{:.4}", m.max_abs_error_cm)) }
            td { (format!("{:.4}", m.max_abs_error_after_transient_cm)) }
            td { (format!("{:.0}", m.tv_u_steps)) }
            td { (m.reversals) }
            td { (ps) }
            td class=(c.verdict) { (c.verdict) }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::columns::Columns;
    use crate::page::ColumnNames;

    const HOSTILE: &str = "<script>&\"'";
    const ESCAPED: &str = "&lt;script&gt;&amp;&quot;'";

    fn text(view: &RunView<'_>) -> String {
        page(view, &[("PI".into(), 1.25)], &[])
    }

    /// The page reads no column; the figures, not written here, would.
    fn columns() -> ColumnNames {
        let name = |s: &str| s.to_string();
        ColumnNames {
            t: name("t_s"),
            reference: name("yr_cm"),
            measured: name("y_cm"),
            error: name("e_cm"),
            command: name("u_steps"),
            saturated: None,
            f_hat: None,
            true_level: None,
            crest: None,
            inlet_flow: None,
        }
    }

    fn view<'a>(name: &'a str, data: &'a Columns, m: &'a crate::TrackingMetrics) -> RunView<'a> {
        let c = ControllerView {
            name,
            recording: name,
            data,
            estimates_f: false,
            metrics: m,
            verdict: "pass",
            notes: vec![name.to_string()],
        };
        RunView {
            title: name,
            subtitle: name.to_string(),
            columns: columns(),
            inlet_area_m2: None,
            transient_s: 0.0,
            controllers: vec![c],
            footer_lines: vec![name.to_string()],
            latency: vec![],
        }
    }

    #[test]
    fn a_row_per_controller_with_its_ps_and_its_verdict_as_class() {
        let data = Columns::parse("t_s\n0", "x").unwrap();
        let m = crate::MetricsAccumulator::new(wire::Seconds(0.0)).finish();
        let h = text(&view("PI", &data, &m));
        assert_eq!(h.matches("<tr>").count(), 2, "the headings and one row");
        assert!(
            h.contains("<th>controller</th><th>ITSE [cm² s²]</th>"),
            "{h}"
        );
        assert!(h.contains("<tr><td>PI</td><td>0.0</td>"), "{h}");
        assert!(
            h.contains("<td>1.250</td><td class=\"pass\">pass</td></tr>"),
            "{h}"
        );
        assert!(h.contains("<li><b>PI</b>: PI</li>"), "{h}");
        assert!(
            h.contains("<a href=\"PI\">PI</a> · <a href=\"summary.json\">"),
            "{h}"
        );
    }

    #[test]
    fn a_hostile_scenario_and_controller_name_is_escaped_everywhere() {
        let data = Columns::parse("t_s\n0", "x").unwrap();
        let m = crate::MetricsAccumulator::new(wire::Seconds(0.0)).finish();
        let h = text(&view(HOSTILE, &data, &m));
        assert!(!h.contains("<script"), "{h}");
        assert!(h.contains(&format!("<title>{ESCAPED}</title>")), "{h}");
        assert!(h.contains(&format!("<h1>{ESCAPED}</h1>")), "{h}");
        assert!(h.contains(&format!("<tr><td>{ESCAPED}</td>")), "{h}");
        assert!(
            h.contains(&format!("<a href=\"{ESCAPED}\">{ESCAPED}</a>")),
            "{h}"
        );
        // title, heading, subtitle, note (name and text), table, recording link (twice), footer
        assert_eq!(h.matches(ESCAPED).count(), 9, "{h}");
    }
}
