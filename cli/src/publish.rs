//! What `run` and `check` write beside summary.json: report.html with its figures, the MCAP
//! recordings (and, asked, the Parquet ones), and the rows of the check's index.html and
//! junit.xml.

use crate::error::CliError;
use bench_rig::scenario::{FidelitySpec, Scenario};
use bench_rig::summary::{self, Summary};
use reports::verdict::Word;
use std::path::Path;

/// Why a controller is `ungated` (JUnit's `<skipped>` message, index.html's "why").
pub const UNGATED: &str = "no threshold is set for this controller ([controller.thresholds] or [faults.must_hold]): ungated, not passed";

/// Writes report.html, its figures and the MCAP recordings beside summary.json, and with
/// `parquet` the Parquet recordings, from the recordings `ahead` has been reading since each run
/// ended (any it has not started, read now).
pub fn publish(
    sc: &Scenario,
    s: &Summary,
    dir: &Path,
    fidelity: Option<FidelitySpec>,
    ahead: bench_rig::mcaps::Readahead,
    parquet: bool,
) -> Result<(), CliError> {
    let report_err = |e: String| CliError::Run(format!("report: {e}"));
    let plant = summary::plant_for(sc, fidelity).map_err(|e| report_err(e.to_string()))?;
    let (recordings, open): (Vec<_>, Vec<_>) = ahead
        .finish(s, dir)
        .map_err(report_err)?
        .into_iter()
        .unzip();
    let read: Vec<(&str, &reports::columns::Columns)> = s
        .controllers
        .iter()
        .zip(&recordings)
        .map(|(c, cols)| (c.run.recording.as_str(), &**cols))
        .collect();
    // The MCAPs (then the Parquets) on a second thread while the figures are drawn: two cores,
    // two jobs.
    let (report, recordings_written) = std::thread::scope(|scope| {
        let files = scope.spawn(|| {
            let mcaps = bench_rig::mcaps::write_open(sc, s, dir, &recordings, open)?;
            let parquets = match parquet {
                true => bench_rig::parquets::write(s, dir, &recordings)?,
                false => Vec::new(),
            };
            Ok::<_, String>((mcaps, parquets))
        });
        let report = bench_rig::report::write(sc, &plant, s, &read, dir);
        let files = files
            .join()
            .unwrap_or_else(|_| Err("the MCAP or Parquet writer panicked".into()));
        (report, files)
    });
    let report = report.map_err(|e| report_err(e.to_string()))?;
    let (mcaps, parquets) = recordings_written.map_err(report_err)?;
    for (name, st) in &mcaps {
        if st.non_finite > 0 || st.dropped_rows > 0 {
            say!(
                "  {name}: MCAP has {} non-finite values (null) and {} dropped rows",
                st.non_finite,
                st.dropped_rows
            );
        }
    }
    say!(
        "  wrote {} ({} figures, {} MCAP recordings)",
        report.html.display(),
        report.figures.len(),
        mcaps.len()
    );
    if parquet {
        say!("  wrote {} Parquet recordings", parquets.len());
    }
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
            verdict: c.verdict,
            failures: match c.verdict {
                Word::Ungated => vec![UNGATED.into()],
                _ => failures
                    .iter()
                    .filter(|f| f.starts_with(&format!("{} / {}:", s.scenario, c.run.name)))
                    .cloned()
                    .collect(),
            },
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
            verdict: Word::held(c.passed),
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
