//! `tidebench check`: run scenarios, name every broken threshold, write index.html and
//! junit.xml (and, asked, docs/faults.md's table).

use crate::error::{CliError, Status};
use crate::{load, out, publish};
use bench_rig::summary;
use hil::args::FidelityArg;
use std::path::PathBuf;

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
}

/// Runs every scenario; [`Status::Finding`] when a threshold is broken.
pub fn run(a: &CheckArgs) -> Result<Status, CliError> {
    let fidelity = a.fidelity.map(FidelityArg::spec);
    let mut failed = Vec::new();
    let mut cases = Vec::new();
    let mut with_faults = Vec::new();
    let suite = out::claim(a.out.clone(), "check")?;
    let mut slugs: Vec<String> = Vec::new();
    for p in &a.scenarios {
        let sc = load::scenario(Some(p))?;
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
        let s = summary::run_scenario_with(&sc, dir, fidelity, None, &mut load::timed_run)?;
        print!("{}", summary::table(&s));
        publish::publish(&sc, &s, dir, fidelity)?;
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
        if bench_rig::faults::enabled(&sc) {
            with_faults.push(s);
        }
    }
    let suite_dir = suite.path();
    let index = suite_dir.join("index.html");
    let junit = suite_dir.join("junit.xml");
    if let Some(path) = &a.faults_table {
        let runs: Vec<&summary::Summary> = with_faults.iter().collect();
        let md = bench_rig::faults_table::markdown(&runs, &path.display().to_string());
        print!("{md}");
        std::fs::write(path, &md).map_err(|e| CliError::io(path, e))?;
        println!("check: wrote {}", path.display());
    }
    std::fs::write(
        &index,
        reports::suite::index_html("tidebench check", &cases),
    )
    .and_then(|_| std::fs::write(&junit, reports::suite::junit_xml("tidebench check", &cases)))
    .map_err(|e| CliError::io(suite_dir, e))?;
    println!("check: wrote {} and {}", index.display(), junit.display());
    if failed.is_empty() {
        println!(
            "check: {} scenario(s), every threshold holds",
            a.scenarios.len()
        );
        return Ok(Status::Done);
    }
    for f in &failed {
        eprintln!("FAIL {f}");
    }
    eprintln!("check: {} threshold(s) broken", failed.len());
    Ok(Status::Finding)
}
