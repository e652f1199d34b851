//! The suite's index page: a row per scenario and controller, linking each run's report.

use super::SuiteCase;
use crate::html::document;
use crate::verdict::Counts;
use maud::{html, Markup};

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:1000px;color:#222}table{border-collapse:collapse}\
td,th{border:1px solid #ccc;padding:3px 8px}.pass{color:#1a7f37;font-weight:bold}.fail,.error{color:#c00;font-weight:bold}\
.ungated{color:#8a6d00;font-weight:bold}";

/// The table's column headings, in order.
const HEADINGS: [&str; 6] = [
    "scenario",
    "controller / check",
    "ITSE [cm² s²]",
    "max |e| after transient [cm]",
    "verdict",
    "why",
];

/// The index page of the suite.
pub fn index_html(title: &str, cases: &[SuiteCase]) -> String {
    let counts = Counts::of(cases.iter().map(|c| c.verdict));
    let body = html! {
        h1 { (title) }
        p { (cases.len()) " checks: " (counts.line()) "." }
        table {
            tr { @for h in HEADINGS { th { (h) } } }
            @for c in cases { (row(c)) }
        }
    };
    document(title, STYLE, body)
}

/// A case's row: the scenario (linking its report when it has one), the case, its two numbers
/// (`-` for a comparison), the verdict (also the cell's class) and why.
fn row(c: &SuiteCase) -> Markup {
    let num =
        |v: Option<f64>, p: usize| v.map(|v| format!("{v:.p$}")).unwrap_or_else(|| "-".into());
    let class = c.verdict.as_str();
    html! {
        tr {
            td {
                @match &c.report_href {
                    Some(href) => a href=(href) { (c.scenario) },
                    None => (c.scenario),
                }
            }
            td { (c.case) }
            td { (num(c.itse_cm2_s2, 1)) }
            td { (num(c.max_abs_error_after_transient_cm, 4)) }
            td class=(class) { (class) }
            td { (c.failures.join("; ")) }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::suite::fixtures::{cases, more};
    use crate::verdict::Word;

    #[test]
    fn index_has_a_row_per_case_and_links_reports() {
        let h = index_html("check", &cases());
        assert_eq!(h.matches("<tr><td>").count(), 2);
        assert!(h.contains("<a href=\"paper-sinusoid/report.html\">paper-sinusoid</a>"));
        assert!(h.contains("2 checks: 1 pass, 1 fail."));
    }

    #[test]
    fn the_index_counts_an_ungated_case_and_an_error_in_its_own_words() {
        let mut all = cases();
        all.push(more(
            Word::Ungated,
            "no threshold is set for this controller",
        ));
        all.push(more(Word::Error, "x.toml: cannot read scenario"));
        let h = index_html("check", &all);
        assert!(h.contains("<td class=\"ungated\">ungated</td>"));
        assert!(
            h.contains("4 checks: 1 pass, 1 fail, 1 ungated, 1 error."),
            "{h}"
        );
    }

    #[test]
    fn a_hostile_scenario_and_controller_name_is_escaped() {
        let hostile = "<script>&\"'";
        let escaped = "&lt;script&gt;&amp;&quot;'";
        let mut all = cases();
        all[0].scenario = hostile.into();
        all[0].case = hostile.into();
        all[0].report_href = Some(format!("{hostile}/report.html"));
        all[1].failures = vec![hostile.into()];
        let h = index_html(hostile, &all);
        assert!(!h.contains("<script"), "{h}");
        assert!(h.contains(&format!("<title>{escaped}</title>")), "{h}");
        assert!(h.contains(&format!("<h1>{escaped}</h1>")), "{h}");
        assert!(h.contains(&format!(
            "<tr><td><a href=\"{escaped}/report.html\">{escaped}</a></td><td>{escaped}</td>"
        )));
        assert!(h.contains(&format!("<td>{escaped}</td></tr>")), "{h}");
    }
}
