//! The suite as JUnit XML: a testsuite per scenario, a testcase per controller and comparison.
//!
//! Built on `quick-junit`, which counts tests, failures, errors and skipped cases on every
//! `<testsuite>` and on `<testsuites>`, and escapes names and messages, so neither can drift
//! from the cases written.

use super::SuiteCase;
use crate::verdict::Word;
use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
use std::time::Duration;

/// JUnit XML of the suite: a `<testsuite>` per scenario, in the order the cases first name them.
pub fn junit_xml(suite: &str, cases: &[SuiteCase]) -> String {
    let mut scenarios: Vec<&str> = Vec::new();
    for c in cases {
        if !scenarios.contains(&c.scenario.as_str()) {
            scenarios.push(&c.scenario);
        }
    }
    let mut report = Report::new(suite);
    report.set_time(seconds(cases.iter().map(|c| c.wall_time_s).sum()));
    for sc in scenarios {
        let mine: Vec<&SuiteCase> = cases.iter().filter(|c| c.scenario == sc).collect();
        let mut ts = TestSuite::new(sc);
        ts.set_time(seconds(mine.iter().map(|c| c.wall_time_s).sum()));
        ts.add_test_cases(mine.into_iter().map(testcase));
        report.add_test_suite(ts);
    }
    // Serializing into a Vec<u8> does no I/O that could fail.
    report
        .to_string()
        .expect("JUnit XML serializes into memory")
}

/// A duration of `s` seconds; zero for a negative or non-finite time (a clock that went back).
fn seconds(s: f64) -> Duration {
    Duration::try_from_secs_f64(s).unwrap_or_default()
}

/// One `<testcase>`: empty when it passed, else with its `<failure>`, `<skipped>` or `<error>`
/// whose message is the first line and whose text is every line.
fn testcase(c: &SuiteCase) -> TestCase {
    let mut status = match c.verdict {
        Word::Pass => TestCaseStatus::success(),
        Word::Fail => TestCaseStatus::non_success(NonSuccessKind::Failure),
        Word::Ungated => TestCaseStatus::skipped(),
        Word::Error => TestCaseStatus::non_success(NonSuccessKind::Error),
    };
    if c.verdict != Word::Pass {
        let msg = c
            .failures
            .first()
            .map_or(c.verdict.as_str(), |m| m.as_str());
        status.set_message(msg);
        if !c.failures.is_empty() {
            status.set_description(c.failures.join("\n"));
        }
    }
    let mut t = TestCase::new(c.case.as_str(), status);
    t.set_classname(c.scenario.as_str())
        .set_time(seconds(c.wall_time_s));
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::suite::fixtures::{cases, more};
    use roxmltree::{Document, Node};

    /// The element's `tests`, `failures`, `errors` and `skipped` counts.
    fn counts(n: Node) -> [usize; 4] {
        ["tests", "failures", "errors", "skipped"].map(|a| {
            let v = n.attribute(a).unwrap_or_else(|| panic!("no {a} on {n:?}"));
            v.parse().unwrap()
        })
    }

    /// The elements named `tag`, in document order.
    fn all<'a>(doc: &'a Document, tag: &str) -> Vec<Node<'a, 'a>> {
        doc.descendants().filter(|n| n.has_tag_name(tag)).collect()
    }

    /// The testcase named `name`.
    fn case<'a>(doc: &'a Document, name: &str) -> Node<'a, 'a> {
        let named = |n: &Node| n.attribute("name") == Some(name);
        all(doc, "testcase").into_iter().find(named).unwrap()
    }

    /// The element children of `n`.
    fn kids<'a>(n: Node<'a, 'a>) -> Vec<Node<'a, 'a>> {
        n.children().filter(|k| k.is_element()).collect()
    }

    #[test]
    fn junit_counts_tests_and_failures_and_escapes_names() {
        let x = junit_xml("tidebench check", &cases());
        let doc = Document::parse(&x).unwrap();
        let root = doc.root_element();
        assert!(root.has_tag_name("testsuites"));
        assert_eq!(root.attribute("name"), Some("tidebench check"));
        assert_eq!(counts(root), [2, 1, 0, 0]);
        assert_eq!(root.attribute("time"), Some("0.110"));
        let suites = all(&doc, "testsuite");
        assert_eq!(suites.len(), 1);
        assert_eq!(suites[0].attribute("name"), Some("paper-sinusoid"));
        assert_eq!(counts(suites[0]), [2, 1, 0, 0]);
        assert_eq!(all(&doc, "testcase").len(), 2);
        // the name went through escaping and came back whole
        assert!(x.contains("&lt;rule&gt; &amp; co"), "{x}");
        let failed = case(&doc, "i-PI <rule> & co");
        assert_eq!(failed.attribute("classname"), Some("paper-sinusoid"));
        assert_eq!(failed.attribute("time"), Some("0.050"));
        let f = kids(failed);
        assert_eq!(f.len(), 1);
        assert!(f[0].has_tag_name("failure"));
        let why = "itse_cm2_s2 = 120 exceeds the limit 100 by 20 (+20.0 %)";
        assert_eq!(f[0].attribute("message"), Some(why));
        assert!(
            kids(case(&doc, "PI (Table 3)")).is_empty(),
            "a pass is empty"
        );
    }

    #[test]
    fn an_ungated_case_is_skipped_in_junit_and_an_unloadable_input_is_an_error() {
        let mut all_cases = cases();
        let why = "no threshold is set for this controller";
        all_cases.push(more(Word::Ungated, why));
        all_cases.push(more(Word::Error, "x.toml: cannot read scenario"));
        all_cases[3].case = "broken".into();
        let x = junit_xml("tidebench check", &all_cases);
        let doc = Document::parse(&x).unwrap();
        assert_eq!(counts(doc.root_element()), [4, 1, 1, 1], "{x}");
        let suites = all(&doc, "testsuite");
        assert_eq!(suites[1].attribute("name"), Some("other"));
        assert_eq!(counts(suites[1]), [2, 0, 1, 1], "{x}");
        let skipped = kids(case(&doc, "i-PI (Table 3, literal)"));
        assert!(skipped[0].has_tag_name("skipped"));
        assert_eq!(skipped[0].attribute("message"), Some(why));
        let error = kids(case(&doc, "broken"));
        assert!(error[0].has_tag_name("error"));
        let msg = "x.toml: cannot read scenario";
        assert_eq!(error[0].attribute("message"), Some(msg));
    }

    #[test]
    fn a_failure_says_its_first_line_as_message_and_every_line_as_text() {
        let mut c = more(Word::Fail, "first broken threshold");
        c.failures.push("second <broken> threshold".into());
        let x = junit_xml("s", &[c]);
        let doc = Document::parse(&x).unwrap();
        let f = all(&doc, "failure");
        assert_eq!(f[0].attribute("message"), Some("first broken threshold"));
        let text = "first broken threshold\nsecond <broken> threshold";
        assert_eq!(f[0].text(), Some(text));
    }

    #[test]
    fn scenarios_are_testsuites_in_the_order_first_named() {
        let mut c = cases();
        c.insert(0, more(Word::Pass, "unused"));
        c.push(more(Word::Pass, "unused"));
        let x = junit_xml("s", &c);
        let doc = Document::parse(&x).unwrap();
        let names: Vec<_> = all(&doc, "testsuite")
            .iter()
            .map(|s| s.attribute("name").unwrap())
            .collect();
        assert_eq!(names, ["other", "paper-sinusoid"]);
        assert_eq!(counts(all(&doc, "testsuite")[0]), [2, 0, 0, 0]);
        for t in all(&doc, "testcase") {
            let suite = t.parent_element().unwrap().attribute("name");
            assert_eq!(t.attribute("classname"), suite);
        }
    }
}
