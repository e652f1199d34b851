//! `tidebench replay`: re-run the controller of a recording on its recorded sensor stream and
//! compare the commands; the first divergence is named. A recording cut short (no end marker)
//! is "truncated", never "reproduced".

use crate::error::{CliError, Status};
use bench_rig::replay::Outcome;
use std::path::PathBuf;

/// `tidebench replay`.
#[derive(clap::Args)]
pub struct ReplayArgs {
    /// A recording-NAME.csv with its run's summary.json beside it (or its MCAP, or --scenario).
    recording: PathBuf,
    /// The scenario file, when it is no longer where the summary says, or when there is no
    /// summary (a run that was killed).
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
    for w in &r.warnings {
        eprintln!("replay: warning: {w}");
    }
    match (r.outcome, r.first_divergence) {
        (_, Some(d)) => {
            eprintln!(
                "replay: `{}` diverges at t = {} s (period {}): recorded {} steps, replayed {}",
                r.controller, d.t_s, d.k, d.recorded_steps, d.replayed_steps
            );
            Ok(Status::Finding)
        }
        (Outcome::Truncated, None) => {
            eprintln!(
                "replay: `{}`: the {} recorded commands match (max difference {} steps), but the recording is {}: the rest of the run is not in it, so it is not reproduced",
                r.controller, r.rows, r.max_abs_diff_steps, r.ending
            );
            Ok(Status::Finding)
        }
        _ => {
            println!(
                "replay: {} commands of `{}` reproduced (max difference {} steps)",
                r.rows, r.controller, r.max_abs_diff_steps
            );
            Ok(Status::Done)
        }
    }
}
