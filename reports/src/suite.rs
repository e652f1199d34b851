//! A suite of scenario runs (`tidebench check`): one index page with a row per scenario and
//! controller, and JUnit XML that CI systems read (a testsuite per scenario, a testcase per
//! controller and comparison; a broken threshold is a `<failure>` whose message says by how much,
//! a controller with no threshold is `<skipped/>`, an input that did not load is an `<error>`).

use crate::verdict::{Counts, Word};
use std::fmt::Write;

/// One row of the suite.
#[derive(Clone, Debug)]
pub struct SuiteCase {
    /// Scenario name: the JUnit testsuite the case belongs to.
    pub scenario: String,
    /// Controller name, or `compare: ...` for a ratio between controllers.
    pub case: String,
    /// The case's verdict ([`Word`]).
    pub verdict: Word,
    /// One line per broken threshold (or, for `error`, why the input did not load; for
    /// `ungated`, why nothing was gated).
    pub failures: Vec<String>,
    /// Wall-clock time the case took, s.
    pub wall_time_s: f64,
    /// The run's ITSE, cm^2 s^2 (`None` for a comparison).
    pub itse_cm2_s2: Option<f64>,
    /// The run's largest absolute error after the transient, cm (`None` for a comparison).
    pub max_abs_error_after_transient_cm: Option<f64>,
    /// The run's report page, relative to the index.
    pub report_href: Option<String>,
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// JUnit XML of the suite.
pub fn junit_xml(suite: &str, cases: &[SuiteCase]) -> String {
    let mut scenarios: Vec<&str> = Vec::new();
    for c in cases {
        if !scenarios.contains(&c.scenario.as_str()) {
            scenarios.push(&c.scenario);
        }
    }
    let all = Counts::of(cases.iter().map(|c| c.verdict));
    let time: f64 = cases.iter().map(|c| c.wall_time_s).sum();
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<testsuites name=\"{}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"{}\" time=\"{time:.3}\">",
        xml(suite),
        cases.len(),
        all.fail,
        all.error,
        all.ungated
    );
    for sc in scenarios {
        let mine: Vec<&SuiteCase> = cases.iter().filter(|c| c.scenario == sc).collect();
        let n = Counts::of(mine.iter().map(|c| c.verdict));
        let t: f64 = mine.iter().map(|c| c.wall_time_s).sum();
        let _ = writeln!(
            x,
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"{}\" time=\"{t:.3}\">",
            xml(sc),
            mine.len(),
            n.fail,
            n.error,
            n.ungated
        );
        for c in mine {
            testcase(&mut x, sc, c);
        }
        x.push_str("  </testsuite>\n");
    }
    x.push_str("</testsuites>\n");
    x
}

/// One `<testcase>`: empty when it passed, else with its `<failure>`, `<skipped>` or `<error>`.
fn testcase(x: &mut String, suite: &str, c: &SuiteCase) {
    let _ = write!(
        x,
        "    <testcase classname=\"{}\" name=\"{}\" time=\"{:.3}\"",
        xml(suite),
        xml(&c.case),
        c.wall_time_s
    );
    let tag = match c.verdict {
        Word::Pass => {
            x.push_str("/>\n");
            return;
        }
        Word::Fail => "failure",
        Word::Ungated => "skipped",
        Word::Error => "error",
    };
    let msg = c
        .failures
        .first()
        .cloned()
        .unwrap_or_else(|| c.verdict.as_str().into());
    let _ = writeln!(
        x,
        ">\n      <{tag} message=\"{}\">{}</{tag}>\n    </testcase>",
        xml(&msg),
        xml(&c.failures.join("\n"))
    );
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

    fn cases() -> Vec<SuiteCase> {
        vec![
            SuiteCase {
                scenario: "paper-sinusoid".into(),
                case: "PI (Table 3)".into(),
                verdict: Word::Pass,
                failures: vec![],
                wall_time_s: 0.06,
                itse_cm2_s2: Some(20706.5),
                max_abs_error_after_transient_cm: Some(0.23),
                report_href: Some("paper-sinusoid/report.html".into()),
            },
            SuiteCase {
                scenario: "paper-sinusoid".into(),
                case: "i-PI <rule> & co".into(),
                verdict: Word::Fail,
                failures: vec!["itse_cm2_s2 = 120 exceeds the limit 100 by 20 (+20.0 %)".into()],
                wall_time_s: 0.05,
                itse_cm2_s2: Some(120.0),
                max_abs_error_after_transient_cm: Some(0.04),
                report_href: None,
            },
        ]
    }

    #[test]
    fn junit_counts_tests_and_failures_and_escapes_names() {
        let x = junit_xml("tidebench check", &cases());
        assert!(x.contains("<testsuites name=\"tidebench check\" tests=\"2\" failures=\"1\" errors=\"0\" skipped=\"0\""));
        assert!(x.contains("<testsuite name=\"paper-sinusoid\" tests=\"2\" failures=\"1\""));
        assert!(x.contains("name=\"i-PI &lt;rule&gt; &amp; co\""));
        assert!(x.contains(
            "<failure message=\"itse_cm2_s2 = 120 exceeds the limit 100 by 20 (+20.0 %)\">"
        ));
        assert_eq!(x.matches("<testcase").count(), 2);
    }

    #[test]
    fn index_has_a_row_per_case_and_links_reports() {
        let h = index_html("check", &cases());
        assert_eq!(h.matches("<tr><td>").count(), 2);
        assert!(h.contains("<a href=\"paper-sinusoid/report.html\">paper-sinusoid</a>"));
        assert!(h.contains("2 checks: 1 pass, 1 fail."));
    }

    fn more(verdict: Word, why: &str) -> SuiteCase {
        SuiteCase {
            scenario: "other".into(),
            case: "i-PI (Table 3, literal)".into(),
            verdict,
            failures: vec![why.into()],
            wall_time_s: 0.05,
            itse_cm2_s2: None,
            max_abs_error_after_transient_cm: None,
            report_href: None,
        }
    }

    #[test]
    fn an_ungated_case_is_skipped_in_junit_and_an_unloadable_input_is_an_error() {
        let mut all = cases();
        all.push(more(
            Word::Ungated,
            "no threshold is set for this controller",
        ));
        all.push(more(Word::Error, "x.toml: cannot read scenario"));
        let x = junit_xml("tidebench check", &all);
        assert!(
            x.contains("tests=\"4\" failures=\"1\" errors=\"1\" skipped=\"1\""),
            "{x}"
        );
        assert!(
            x.contains(
                "<testsuite name=\"other\" tests=\"2\" failures=\"0\" errors=\"1\" skipped=\"1\""
            ),
            "{x}"
        );
        assert!(x.contains("<skipped message=\"no threshold is set for this controller\">"));
        assert!(x.contains("<error message=\"x.toml: cannot read scenario\">"));
        let h = index_html("check", &all);
        assert!(h.contains("<td class=\"ungated\">ungated</td>"));
        assert!(
            h.contains("4 checks: 1 pass, 1 fail, 1 ungated, 1 error."),
            "{h}"
        );
    }
}
