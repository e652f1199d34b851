//! `tidebench replay`: re-run the controller of a recording on its recorded sensor stream and
//! compare the commands; the first divergence is named.

use crate::error::{CliError, Status};
use std::path::PathBuf;

/// `tidebench replay`.
#[derive(clap::Args)]
pub struct ReplayArgs {
    /// A recording-NAME.csv with its run's summary.json beside it.
    recording: PathBuf,
    /// The scenario file, when it is no longer where the summary says.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Change a gain before replaying, `field=value` (repeatable).
    #[arg(long = "set")]
    sets: Vec<String>,
    /// Largest command difference still counted as equal, steps.
    #[arg(long, default_value_t = 0)]
    tolerance_steps: i64,
}

/// Replays; [`Status::Finding`] at a divergence.
pub fn run(a: &ReplayArgs) -> Result<Status, CliError> {
    let sets = a
        .sets
        .iter()
        .map(|s| bench_rig::replay::parse_set(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(CliError::input)?;
    let r = bench_rig::replay::replay(
        &a.recording,
        a.scenario.as_deref(),
        &sets,
        a.tolerance_steps,
        &mut |p| crate::out::reading(&a.recording, p),
    )
    .map_err(CliError::input)?;
    println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
    match r.first_divergence {
        None => {
            println!(
                "replay: {} commands of `{}` reproduced (max difference {} steps)",
                r.rows, r.controller, r.max_abs_diff_steps
            );
            Ok(Status::Done)
        }
        Some(d) => {
            eprintln!(
                "replay: `{}` diverges at t = {} s (period {}): recorded {} steps, replayed {}",
                r.controller, d.t_s, d.k, d.recorded_steps, d.replayed_steps
            );
            Ok(Status::Finding)
        }
    }
}
