//! A suite of scenario runs (`tidebench check`): one index page with a row per scenario and
//! controller, and JUnit XML that CI systems read (a testsuite per scenario, a testcase per
//! controller and comparison; a broken threshold is a `<failure>` whose message says by how much,
//! a controller with no threshold is `<skipped/>`, an input that did not load is an `<error>`).

use crate::verdict::Word;

mod index;
mod junit;

pub use index::index_html;
pub use junit::junit_xml;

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

/// Cases the writers' tests share.
#[cfg(test)]
mod fixtures {
    use super::*;

    pub fn cases() -> Vec<SuiteCase> {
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

    pub fn more(verdict: Word, why: &str) -> SuiteCase {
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
}
