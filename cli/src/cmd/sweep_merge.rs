//! `tidebench sweep-merge`: the parts of a partitioned sweep merged into the summary one
//! machine would write, byte for byte.

use crate::cmd::sweep::write_sweep_summary;
use crate::error::{CliError, Status};
use crate::{load, out};
use std::path::PathBuf;

/// `tidebench sweep-merge`.
#[derive(clap::Args)]
pub struct SweepMergeArgs {
    /// The scenario file the parts were run from.
    scenario: PathBuf,
    /// The `part-K-of-N.json` files.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// Output folder (default: a fresh folder under reports/runs/).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Merges the parts and writes the sweep's summary.
pub fn run(a: &SweepMergeArgs) -> Result<Status, CliError> {
    let sc = load::scenario(Some(&a.scenario))?;
    let mut shares = Vec::new();
    for p in &a.parts {
        let share = intake::read_to_string(p, intake::RUN_JSON)
            .map_err(|e| e.to_string())
            .and_then(|t| {
                serde_json::from_str::<bench_rig::sweep::SweepPart>(&t).map_err(|e| e.to_string())
            })
            .map_err(|e| CliError::Input(format!("{}: {e}", p.display())))?;
        shares.push(share);
    }
    let out = out::claim(a.out.clone(), &format!("sweep-{}", sc.file.scenario.name))?;
    let s = bench_rig::sweep::merge(&sc, &shares).map_err(CliError::input)?;
    write_sweep_summary(&sc, &s, out.path())
}
