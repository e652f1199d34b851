//! The suite's index page: a row per scenario and controller, linking each run's report.

use super::SuiteCase;
use crate::verdict::Counts;
use std::fmt::Write;

fn xml(s: &str) -> String {
    super::junit::xml(s)
}

/// The index page of the suite.
pub fn index_html(title: &str, cases: &[SuiteCase]) -> String {
    let mut h = String::new();
    let counts = Counts::of(cases.iter().map(|c| c.verdict));
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title><style>\
         body{{font-family:sans-serif;margin:2em auto;max-width:1000px;color:#222}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #ccc;padding:3px 8px}}.pass{{color:#1a7f37;font-weight:bold}}.fail,.error{{color:#c00;font-weight:bold}}\
         .ungated{{color:#8a6d00;font-weight:bold}}</style></head><body>\n\
         <h1>{t}</h1>\n<p>{} checks: {}.</p>\n<table><tr><th>scenario</th><th>controller / check</th><th>ITSE [cm² s²]</th>\
         <th>max |e| after transient [cm]</th><th>verdict</th><th>why</th></tr>\n",
        cases.len(),
        counts.line(),
        t = xml(title)
    );
    for c in cases {
        let scen = match &c.report_href {
            Some(href) => format!("<a href=\"{}\">{}</a>", xml(href), xml(&c.scenario)),
            None => xml(&c.scenario),
        };
        let num =
            |v: Option<f64>, p: usize| v.map(|v| format!("{v:.p$}")).unwrap_or_else(|| "-".into());
        let class = c.verdict.as_str();
        let _ = writeln!(
            h,
            "<tr><td>{scen}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"{class}\">{class}</td><td>{}</td></tr>",
            xml(&c.case),
            num(c.itse_cm2_s2, 1),
            num(c.max_abs_error_after_transient_cm, 4),
            xml(&c.failures.join("; "))
        );
    }
    h.push_str("</table></body></html>\n");
    h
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
}
