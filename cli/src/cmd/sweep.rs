//! `tidebench sweep`: the scenario's `[sweep]` (plant variations and seeds) on the local cores,
//! gated on quantiles; with `--partition K/N` only that share, written as a part for
//! `sweep-merge`. The summary writer both commands share.

use crate::error::{CliError, Status};
use crate::{load, out};
use bench_rig::scenario::Scenario;
use bench_rig::sweep::SweepSummary;
use std::path::{Path, PathBuf};

/// `tidebench sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// Scenario file with a `[sweep]` table.
    scenario: PathBuf,
    /// Run only share K of N (`K/N`) and write `part-K-of-N.json`.
    #[arg(long)]
    partition: Option<String>,
    /// Output folder (default: a fresh folder under reports/runs/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: the machine's cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the command's result as JSON on stdout (the tables and notes go to stderr).
    #[arg(long)]
    json: bool,
}

/// Runs the sweep (or a share of it).
pub fn run(a: &SweepArgs) -> Result<Status, CliError> {
    out::set_json(a.json);
    let sc = load::scenario(Some(&a.scenario))?;
    let part = a
        .partition
        .as_deref()
        .map(bench_rig::sweep::parse_partition)
        .transpose()
        .map_err(CliError::input)?;
    let threads = a.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let out = out::claim(a.out.clone(), &format!("sweep-{}", sc.file.scenario.name))?;
    let dir = out.path();
    let started = std::time::Instant::now();
    let share = bench_rig::sweep::run_part(&sc, part.unwrap_or((1, 1)), threads, &out::progress)
        .map_err(CliError::input)?;
    // Wall time goes to the terminal only: sweep.json must not depend on the machine.
    say!(
        "sweep {}: {} runs in {:.1} s on {threads} threads",
        sc.file.scenario.name,
        share.results.len(),
        started.elapsed().as_secs_f64()
    );
    if let Some((k, n)) = part {
        let path = dir.join(format!("part-{k}-of-{n}.json"));
        std::fs::write(&path, serde_json::to_string(&share).unwrap_or_default())
            .map_err(|e| CliError::io(&path, e))?;
        say!(
            "sweep {}: share {k}/{n}, {} runs, wrote {}",
            sc.file.scenario.name,
            share.results.len(),
            path.display()
        );
        return Ok(Status::Done);
    }
    let s = bench_rig::sweep::merge(&sc, &[share]).map_err(CliError::input)?;
    let status = write_sweep_summary(&sc, &s, dir)?;
    out::emit_json(&s)?;
    Ok(status)
}

/// Prints the spreads and gates, writes sweep.json and the ITSE figure; [`Status::Finding`] when
/// a gate fails.
pub fn write_sweep_summary(
    sc: &Scenario,
    s: &SweepSummary,
    dir: &Path,
) -> Result<Status, CliError> {
    let path = dir.join("sweep.json");
    let json = serde_json::to_string_pretty(s).unwrap_or_default() + "\n";
    std::fs::write(&path, json).map_err(|e| CliError::io(&path, e))?;
    say!(
        "sweep {}: {} runs, parameters {}",
        s.scenario,
        s.runs,
        s.parameters.join(", ")
    );
    say!(
        "  {:<28} {:<34} {:>12} {:>12} {:>12} {:>10}",
        "controller",
        "metric",
        "p50",
        "p95",
        "max",
        "completed"
    );
    for sp in &s.spreads {
        say!(
            "  {:<28} {:<34} {:>12.4} {:>12.4} {:>12.4} {:>10}",
            sp.controller,
            sp.metric,
            sp.p50,
            sp.p95,
            sp.max,
            sp.completed
        );
    }
    // ITSE of every run against the first varied parameter's factor, with the ITSE gates
    bench_rig::sweep_figure::write(sc, s, dir).map_err(CliError::run)?;
    let mut failed = false;
    for g in &s.gates {
        say!(
            "  gate {} {} q{} = {:.4} (max {}): {}{}",
            g.controller,
            g.metric,
            g.quantile,
            g.value,
            g.max,
            reports::verdict::Word::held(g.passed),
            g.reason
                .as_ref()
                .map(|r| format!(" ({r})"))
                .unwrap_or_default()
        );
        failed |= !g.passed;
    }
    if s.gates.is_empty() {
        say!("  sweep: ungated (the scenario's [sweep] sets no [[sweep.gate]])");
    }
    say!("  wrote {}", path.display());
    Ok(if failed {
        Status::Finding
    } else {
        Status::Done
    })
}
