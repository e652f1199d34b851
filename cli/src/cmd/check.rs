//! `tidebench check`: run scenarios, name every broken threshold, write index.html and
//! junit.xml (and, asked, docs/faults.md's table).

use crate::error::{CliError, Status};
use crate::{load, out, publish};
use bench_rig::scenario::{FidelitySpec, Scenario};
use bench_rig::summary;
use hil::args::FidelityArg;
use reports::suite::SuiteCase;
use reports::verdict::{Counts, Word};
use std::path::{Path, PathBuf};

/// `tidebench check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// Scenario files.
    #[arg(required = true)]
    scenarios: Vec<PathBuf>,
    /// Output folder (one sub-folder per scenario; default: fresh folders under reports/runs/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the scenarios' stepper fidelity.
    #[arg(long, value_enum)]
    fidelity: Option<FidelityArg>,
    /// Also write the fault table (every fault tried, how often, what held) of the scenarios
    /// with faults to this markdown file (docs/faults.md's tables).
    #[arg(long)]
    faults_table: Option<PathBuf>,
    /// Also write each recording as Parquet, `recording-<controller>.parquet` beside its CSV:
    /// every column under its CSV name (Float64, Int64/UInt64 for the integer columns, Utf8
    /// for text), the units, scenario and end record (rows, digest) as file metadata.
    #[arg(long)]
    parquet: bool,
    /// Print the command's result as JSON on stdout (the tables and notes go to stderr).
    #[arg(long)]
    json: bool,
}

/// Loads and validates every scenario before running any; [`Status::Finding`] when a
/// threshold is broken. A file that does not load or does not fit its model is an `<error>`
/// in junit.xml and a row of index.html, and then nothing runs (exit 2).
pub fn run(a: &CheckArgs) -> Result<Status, CliError> {
    out::set_json(a.json);
    let fidelity = a.fidelity.map(FidelityArg::spec);
    let suite = out::claim(a.out.clone(), "check")?;
    let loaded: Vec<Result<Scenario, CliError>> =
        a.scenarios.iter().map(|p| validated(p, fidelity)).collect();
    let bad: Vec<(&PathBuf, &CliError)> = a
        .scenarios
        .iter()
        .zip(&loaded)
        .filter_map(|(p, r)| r.as_ref().err().map(|e| (p, e)))
        .collect();
    if !bad.is_empty() {
        let cases: Vec<SuiteCase> = bad.iter().map(|(p, e)| error_case(p, e)).collect();
        write_suite(suite.path(), &cases)?;
        out::emit_json(&suite_json(&cases, suite.path()))?;
        for (_, e) in &bad {
            eprintln!("error: {e}");
        }
        return Err(CliError::Input(format!(
            "{} of {} scenario file(s) did not load, so none was run (each is an <error> in junit.xml)",
            bad.len(),
            a.scenarios.len()
        )));
    }
    let scenarios: Vec<Scenario> = loaded.into_iter().filter_map(Result::ok).collect();
    let mut failed = Vec::new();
    let mut cases = Vec::new();
    let mut with_faults = Vec::new();
    let mut slugs: Vec<String> = Vec::new();
    for (p, sc) in a.scenarios.iter().zip(&scenarios) {
        // one folder and one JUnit suite per scenario file, also when two files share a
        // scenario name: the second gets `<slug>-2` and its file in the suite's name
        let base = bench_rig::run::slug(&sc.file.scenario.name);
        let twins = slugs.iter().filter(|s| **s == base).count();
        slugs.push(base.clone());
        let slug = match twins {
            0 => base,
            n => format!("{base}-{}", n + 1),
        };
        let held = match &a.out {
            Some(o) => out::claim_dir(o.join(&slug))?,
            None => out::claim(None, &sc.file.scenario.name)?,
        };
        let dir = held.path();
        let mut ahead = bench_rig::mcaps::Readahead::with_mcaps();
        let s = summary::run_scenario_with(
            sc,
            dir,
            fidelity,
            None,
            &mut load::reading_ahead(&mut ahead, load::timed_run),
        )?;
        say_raw!("{}", summary::table(&s));
        publish::publish(sc, &s, dir, fidelity, ahead, a.parquet)?;
        failed.extend(summary::failures(&s));
        let href = match &a.out {
            Some(_) => format!("{slug}/report.html"),
            None => dir.join("report.html").display().to_string(),
        };
        let mut these = publish::suite_cases(&s, &href);
        if twins > 0 {
            let label = format!("{} ({})", sc.file.scenario.name, p.display());
            these.iter_mut().for_each(|c| c.scenario = label.clone());
        }
        cases.extend(these);
        if bench_rig::faults::enabled(sc) {
            with_faults.push(s);
        }
    }
    if let Some(path) = &a.faults_table {
        let runs: Vec<&summary::Summary> = with_faults.iter().collect();
        let md = bench_rig::faults_table::markdown(&runs, &path.display().to_string());
        say_raw!("{md}");
        std::fs::write(path, &md).map_err(|e| CliError::io(path, e))?;
        say!("check: wrote {}", path.display());
    }
    write_suite(suite.path(), &cases)?;
    out::emit_json(&suite_json(&cases, suite.path()))?;
    let counts = Counts::of(cases.iter().map(|c| c.verdict));
    if failed.is_empty() && counts.pass == 0 {
        // nothing passes on nothing: a suite that gated nothing has not held anything
        eprintln!(
            "check: {} scenario(s), {}: no threshold or comparison is set anywhere, so nothing was checked (not a pass)",
            a.scenarios.len(),
            counts.line()
        );
        return Ok(Status::Finding);
    }
    if failed.is_empty() {
        say!(
            "check: {} scenario(s), {}: every threshold set holds",
            a.scenarios.len(),
            counts.line()
        );
        return Ok(Status::Done);
    }
    for f in &failed {
        eprintln!("fail: {f}");
    }
    eprintln!(
        "check: {} threshold(s) broken ({})",
        failed.len(),
        counts.line()
    );
    Ok(Status::Finding)
}

/// The scenario at `p`, loaded and checked against its model (every field, the initial level,
/// the faults), as a run would check it, but without running anything.
fn validated(p: &Path, fidelity: Option<FidelitySpec>) -> Result<Scenario, CliError> {
    let sc = load::scenario(Some(p))?;
    summary::plant_for(&sc, fidelity)?;
    Ok(sc)
}

/// The `<error>` row of a file that did not load: its path as the suite, the error as the why.
fn error_case(p: &Path, e: &CliError) -> SuiteCase {
    SuiteCase {
        scenario: p.display().to_string(),
        case: "load and validate the scenario".into(),
        verdict: Word::Error,
        failures: vec![e.to_string()],
        wall_time_s: 0.0,
        itse_cm2_s2: None,
        max_abs_error_after_transient_cm: None,
        report_href: None,
    }
}

/// `--json`'s result: the suite's verdict, its counts, every case, and the files written.
fn suite_json(cases: &[SuiteCase], dir: &Path) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = cases
        .iter()
        .map(|c| {
            serde_json::json!({
                "scenario": c.scenario, "case": c.case, "verdict": c.verdict,
                "failures": c.failures, "itse_cm2_s2": c.itse_cm2_s2,
                "report": c.report_href,
            })
        })
        .collect();
    serde_json::json!({
        "verdict": Word::of_parts(cases.iter().map(|c| c.verdict)),
        "counts": Counts::of(cases.iter().map(|c| c.verdict)),
        "cases": rows,
        "index_html": dir.join("index.html"),
        "junit_xml": dir.join("junit.xml"),
    })
}

/// index.html and junit.xml of `cases` in the suite's folder.
fn write_suite(dir: &Path, cases: &[SuiteCase]) -> Result<(), CliError> {
    let index = dir.join("index.html");
    let junit = dir.join("junit.xml");
    std::fs::write(&index, reports::suite::index_html("tidebench check", cases))
        .and_then(|_| std::fs::write(&junit, reports::suite::junit_xml("tidebench check", cases)))
        .map_err(|e| CliError::io(dir, e))?;
    say!("check: wrote {} and {}", index.display(), junit.display());
    Ok(())
}
