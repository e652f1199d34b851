//! Replay: re-run a controller on the sensor stream a run recorded and compare its commands with
//! the recorded ones, reporting the first divergence. A recorded (HIL) run becomes a regression
//! oracle for the controller.
//!
//! The recording's folder holds the run's summary.json: it names the scenario file, the
//! controller (by its recording file) and the digest of the model the run used; without it
//! (a killed run) the scenario comes from `--scenario` or the recording's MCAP ([`source`]).
//! The replay rebuilds that controller from the scenario (optionally with changed gains), starts
//! it bumplessly exactly as the loop did (the command holding the scenario's initial
//! equilibrium, at the first recorded level), feeds it the recorded `y_cm`, `yr_cm` and
//! `dyr_cm_per_s` period by period, and compares `u_steps`.
//!
//! The recording is read strictly ([`rows`]): a non-numeric cell or a ragged row is an error
//! naming file, line and column, and a recording whose end marker disagrees with its rows is
//! damaged (an error naming the marker's line). A recording without its end marker (cut short)
//! is replayed as far as it goes, and its outcome is [`Outcome::Truncated`], never
//! [`Outcome::Reproduced`]: the rest of the run is not in it.

pub mod rows;
pub mod source;

use crate::laws::build_controller;
use crate::recording::readback::Ending;
use crate::run::prepare;
use crate::scenario::ControllerSpec;
use crate::summary::plant_for;
use controller::{Controller, RefSample};
use serde::Serialize;
use std::path::Path;
use wire::Seconds;

/// Why a replay could not be made (each is bad input: `tidebench replay` exits 2).
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The inputs do not make a replay: no summary.json, MCAP or `--scenario` for the
    /// recording, or no controller in them that wrote this file, a scenario that does not
    /// load, a model whose digest is not the run's, a missing column, an unknown or absent gain
    /// in `--set`. The message says which.
    #[error("{0}")]
    Input(String),
    /// A cell of a column the replay reads is not what the recorder writes there.
    #[error("{path}:{line}: column `{column}`: `{found}` is not {expected}")]
    Cell {
        /// The recording.
        path: String,
        /// 1-based line.
        line: usize,
        /// The column.
        column: &'static str,
        /// The cell as it is in the file.
        found: String,
        /// What the recorder writes there.
        expected: &'static str,
    },
    /// A data row with another number of cells than the header.
    #[error("{path}:{line}: {found} cells, the header has {expected}")]
    Ragged {
        /// The recording.
        path: String,
        /// 1-based line.
        line: usize,
        /// Cells in the row.
        found: usize,
        /// Cells in the header.
        expected: usize,
    },
    /// The recording is not one the recorder wrote: an end marker whose row count or digest
    /// disagrees with the rows above it, lines after the end marker, not UTF-8, no header.
    #[error("{path}:{line}: damaged recording: {detail}")]
    Damaged {
        /// The recording.
        path: String,
        /// 1-based line of the problem.
        line: usize,
        /// What is wrong.
        detail: String,
    },
}

/// How a replay ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Every command of a complete recording (end marker present and agreeing) matched.
    Reproduced,
    /// A command differed by more than the tolerance (`first_divergence` says where).
    Diverged,
    /// Every recorded command matched, but the recording has no end marker: it was cut short
    /// (a killed run, a failed disk), and the rest of the run is not in it.
    Truncated,
}

/// Where the replayed commands first left the recorded ones.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Divergence {
    /// Row of the recording, 0 first (the period number of a recording from its start).
    pub k: u64,
    /// The row's `t_s` \[s\].
    pub t_s: f64,
    /// The command the run applied, `u_steps`.
    pub recorded_steps: i64,
    /// The command the replayed controller gives.
    pub replayed_steps: i64,
}

/// The outcome of a replay.
#[derive(Clone, Debug, Serialize)]
pub struct ReplayReport {
    /// The recording replayed.
    pub recording: String,
    /// The scenario file the controller was rebuilt from.
    pub scenario: String,
    /// Where the scenario and controller were found: the summary.json, `--scenario`, the MCAP.
    pub source: String,
    /// How it ended: reproduced, diverged, truncated.
    pub outcome: Outcome,
    /// How the recording ends (`complete: ...` or `truncated after row N at t=... s ...`).
    pub ending: String,
    /// What could not be checked (without a summary.json: the run's model digest).
    pub warnings: Vec<String>,
    /// The controller's name.
    pub controller: String,
    /// Rows replayed.
    pub rows: u64,
    /// The largest difference \[steps\] that is not a divergence.
    pub tolerance_steps: i64,
    /// Largest |replayed - recorded| over all rows \[steps\].
    pub max_abs_diff_steps: i64,
    /// The first row differing by more than `tolerance_steps` (None: the replay matches).
    pub first_divergence: Option<Divergence>,
}

/// A gain to change before replaying, `field=value` (`kp_steps_per_cm`, `ti_s`, `td_s`,
/// `alpha_cm_per_s_step`).
pub fn parse_set(s: &str) -> Result<(String, f64), ReplayError> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| ReplayError::Input(format!("--set `{s}`: expected field=value")))?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| ReplayError::Input(format!("--set `{s}`: `{v}` is not a number")))?;
    Ok((k.trim().to_string(), v))
}

fn apply_set(spec: &mut ControllerSpec, field: &str, value: f64) -> Result<(), ReplayError> {
    let slot = match field {
        "kp_steps_per_cm" => &mut spec.kp_steps_per_cm,
        "ti_s" => &mut spec.ti_s,
        "td_s" => &mut spec.td_s,
        "alpha_cm_per_s_step" => &mut spec.alpha_cm_per_s_step,
        _ => {
            return Err(ReplayError::Input(format!(
                "--set: unknown gain `{field}` (kp_steps_per_cm, ti_s, td_s, alpha_cm_per_s_step)"
            )))
        }
    };
    match slot {
        Some(s) => *s.get_mut() = value,
        None => {
            return Err(ReplayError::Input(format!(
                "--set: controller `{}` has no `{field}`",
                spec.name
            )))
        }
    }
    Ok(())
}

/// Replays the recording at `recording`. `scenario_flag` replaces the scenario path of the
/// summary (for a recording moved elsewhere), or names the scenario of a recording without one
/// ([`source`]); `sets` change gains; a command differing from the recorded one by more than
/// `tolerance_steps` is a divergence. A long recording's read reports its progress to
/// `progress`; the read stops at [`intake::RECORDING`].
pub fn replay(
    recording: &Path,
    scenario_flag: Option<&Path>,
    sets: &[(String, f64)],
    tolerance_steps: i64,
    progress: &mut dyn FnMut(intake::Progress),
) -> Result<ReplayReport, ReplayError> {
    let input = ReplayError::Input;
    let src = source::locate(recording, scenario_flag)?;
    let mut spec = src
        .sc
        .file
        .controllers
        .iter()
        .find(|c| c.name == src.controller)
        .cloned()
        .ok_or_else(|| {
            input(format!(
                "{}: no controller `{}`",
                src.scenario_file, src.controller
            ))
        })?;
    for (f, v) in sets {
        apply_set(&mut spec, f, *v)?;
    }
    let plant = plant_for(&src.sc, None).map_err(|e| input(e.to_string()))?;
    let p = prepare(&src.sc, &plant).map_err(|e| input(e.to_string()))?;
    let mut ctrl = build_controller(&spec, p.limits).map_err(input)?;
    let shown = recording.display().to_string();
    let bytes = intake::read_with(recording, intake::RECORDING, progress)
        .map_err(|e| input(format!("{shown}: {e}")))?;
    let end = crate::recording::readback::sidecar(recording).map_err(|e| input(e.to_string()))?;
    let rec = rows::read(&bytes, &shown, end.as_ref())?;
    if rec.t_s.is_empty() {
        return Err(input(format!("{shown}: no complete data row")));
    }
    let h = p.spec.h;
    ctrl.reset(p.spec.u0, rec.y_cm[0]);
    let mut report = ReplayReport {
        recording: shown,
        scenario: src.scenario_file,
        source: src.from,
        outcome: Outcome::Reproduced,
        ending: rec.ending.to_string(),
        warnings: src.warnings,
        controller: src.controller,
        rows: rec.t_s.len() as u64,
        tolerance_steps,
        max_abs_diff_steps: 0,
        first_divergence: None,
    };
    for k in 0..rec.t_s.len() {
        let r = RefSample {
            y_cm: rec.yr_cm[k],
            dy_cm_per_s: rec.dyr_cm_per_s[k],
        };
        let out = ctrl.update(rec.y_cm[k], r, Seconds(h.s()));
        let recorded = rec.u_steps[k];
        let diff = out.u.0.abs_diff(recorded).min(i64::MAX as u64) as i64;
        report.max_abs_diff_steps = report.max_abs_diff_steps.max(diff);
        if diff > tolerance_steps && report.first_divergence.is_none() {
            report.first_divergence = Some(Divergence {
                k: k as u64,
                t_s: rec.t_s[k],
                recorded_steps: recorded,
                replayed_steps: out.u.0,
            });
        }
    }
    report.outcome = match (&report.first_divergence, &rec.ending) {
        (Some(_), _) => Outcome::Diverged,
        (None, Ending::Truncated { .. }) => Outcome::Truncated,
        (None, Ending::Complete { .. }) => Outcome::Reproduced,
    };
    Ok(report)
}
