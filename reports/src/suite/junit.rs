//! The suite as JUnit XML: a testsuite per scenario, a testcase per controller and comparison.

use super::SuiteCase;
use crate::verdict::{Counts, Word};
use std::fmt::Write;

/// Escapes text for XML content and attributes. JUnit XML stays string building, unlike the HTML
/// pages: maud writes HTML (its doctype, HTML's void elements), and a few fixed XML lines with one
/// escaper are clearer than a second template crate or an XML writer for them.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::suite::fixtures::{cases, more};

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
    }
}
