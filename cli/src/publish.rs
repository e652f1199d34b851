//! What `run` and `check` write beside summary.json: report.html with its figures, the MCAP
//! recordings, and the rows of the check's index.html and junit.xml.

use crate::error::CliError;
use bench_rig::scenario::{FidelitySpec, Scenario};
use bench_rig::summary::{self, Summary};
use std::path::Path;

/// Writes report.html, its figures and the MCAP recordings beside summary.json.
pub fn publish(
    sc: &Scenario,
    s: &Summary,
    dir: &Path,
    fidelity: Option<FidelitySpec>,
) -> Result<(), CliError> {
    let report_err = |e: String| CliError::Run(format!("report: {e}"));
    let plant = summary::plant_for(sc, fidelity).map_err(|e| report_err(e.to_string()))?;
    let recordings =
        bench_rig::report::read_recordings(s, dir).map_err(|e| report_err(e.to_string()))?;
    let read: Vec<(&str, &reports::columns::Columns)> =
        recordings.iter().map(|(n, c)| (n.as_str(), c)).collect();
    let report = bench_rig::report::write(sc, &plant, s, &read, dir)
        .map_err(|e| report_err(e.to_string()))?;
    let mcaps = bench_rig::mcaps::write(sc, s, dir).map_err(report_err)?;
    for (name, st) in &mcaps {
        if st.non_finite > 0 || st.dropped_rows > 0 {
            println!(
                "  {name}: MCAP has {} non-finite values (null) and {} dropped rows",
                st.non_finite, st.dropped_rows
            );
        }
    }
    println!(
        "  wrote {} ({} figures, {} MCAP recordings)",
        report.html.display(),
        report.figures.len(),
        mcaps.len()
    );
    Ok(())
}

/// The check's rows for one scenario: one per controller, one per comparison.
pub fn suite_cases(s: &Summary, report_href: &str) -> Vec<reports::suite::SuiteCase> {
    let failures = summary::failures(s);
    let mut cases: Vec<reports::suite::SuiteCase> = s
        .controllers
        .iter()
        .map(|c| reports::suite::SuiteCase {
            scenario: s.scenario.clone(),
            case: c.run.name.clone(),
            passed: c.passed,
            failures: failures
                .iter()
                .filter(|f| f.starts_with(&format!("{} / {}:", s.scenario, c.run.name)))
                .cloned()
                .collect(),
            wall_time_s: c.run.wall_time_s,
            itse_cm2_s2: Some(c.run.metrics.itse_cm2_s2),
            max_abs_error_after_transient_cm: Some(c.run.metrics.max_abs_error_after_transient_cm),
            report_href: Some(report_href.to_string()),
        })
        .collect();
    for c in &s.comparisons {
        cases.push(reports::suite::SuiteCase {
            scenario: s.scenario.clone(),
            case: format!(
                "compare: {} {} / {} >= {}",
                c.metric, c.numerator, c.denominator, c.min_ratio
            ),
            passed: c.passed,
            failures: if c.passed {
                vec![]
            } else {
                vec![format!("ratio {:.3} is below {}", c.ratio, c.min_ratio)]
            },
            wall_time_s: 0.0,
            itse_cm2_s2: None,
            max_abs_error_after_transient_cm: None,
            report_href: Some(report_href.to_string()),
        });
    }
    cases
}
