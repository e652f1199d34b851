//! Replay: re-run a controller on the sensor stream a run recorded and compare its commands with
//! the recorded ones, reporting the first divergence. A recorded (HIL) run becomes a regression
//! oracle for the controller.
//!
//! The recording's folder holds the run's summary.json: it names the scenario file, the
//! controller (by its recording file) and the digest of the model the run used. The replay
//! rebuilds that controller from the scenario (optionally with changed gains), starts it
//! bumplessly exactly as the loop did (the command holding the scenario's initial equilibrium, at
//! the first recorded level), feeds it the recorded `y_cm`, `yr_cm` and `dyr_cm_per_s` period by
//! period, and compares `u_steps`.

use crate::laws::build_controller;
use crate::run::prepare;
use crate::scenario::{self, ControllerSpec, Scenario};
use crate::summary::{model_digest, plant_for};
use controller::{Controller, RefSample};
use reports::columns::Columns;
use serde::Serialize;
use std::path::{Path, PathBuf};
use wire::Seconds;

/// Why a replay could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The inputs do not make a replay: no summary.json beside the recording or no controller
    /// in it that wrote this file, a scenario that does not load, a model whose digest is not
    /// the run's, a missing column, an unknown or absent gain in `--set`. The message says
    /// which.
    #[error("{0}")]
    Input(String),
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

/// Replays the recording at `recording`. `scenario_override` replaces the scenario path of the
/// summary (for a recording moved elsewhere); `sets` change gains; a command differing from the
/// recorded one by more than `tolerance_steps` is a divergence. A long recording's read reports
/// its progress to `progress`.
pub fn replay(
    recording: &Path,
    scenario_override: Option<&Path>,
    sets: &[(String, f64)],
    tolerance_steps: i64,
    progress: &mut dyn FnMut(intake::Progress),
) -> Result<ReplayReport, ReplayError> {
    let input = |m: String| ReplayError::Input(m);
    let dir = recording.parent().unwrap_or_else(|| Path::new("."));
    let file_name = recording
        .file_name()
        .and_then(|f| f.to_str())
        .ok_or_else(|| input(format!("{}: not a file name", recording.display())))?;
    let summary_path = dir.join("summary.json");
    let summary: serde_json::Value = intake::read_to_string(&summary_path, intake::RUN_JSON)
        .map_err(|e| {
            input(format!(
                "{}: {e} (a replay needs the run's summary.json beside the recording)",
                summary_path.display()
            ))
        })
        .and_then(|t| {
            serde_json::from_str(&t).map_err(|e| input(format!("{}: {e}", summary_path.display())))
        })?;
    let entry = summary["controllers"]
        .as_array()
        .and_then(|cs| cs.iter().find(|c| c["recording"] == file_name))
        .ok_or_else(|| {
            input(format!(
                "{}: no controller recorded `{file_name}`",
                summary_path.display()
            ))
        })?;
    let name = entry["name"].as_str().unwrap_or_default().to_string();
    let scenario_path: PathBuf = match scenario_override {
        Some(p) => p.to_path_buf(),
        None => PathBuf::from(summary["scenario_file"].as_str().unwrap_or_default()),
    };
    let sc: Scenario = scenario::load(&scenario_path).map_err(|e| input(e.to_string()))?;
    let recorded_digest = summary["model_digest"].as_str().unwrap_or("");
    let digest = model_digest(&sc.model_text);
    if recorded_digest != digest {
        return Err(input(format!(
            "{}: the run used model digest `{recorded_digest}`, {} has `{digest}`: the recording is from another model version",
            recording.display(),
            sc.model_origin
        )));
    }
    let mut spec = sc
        .file
        .controllers
        .iter()
        .find(|c| c.name == name)
        .cloned()
        .ok_or_else(|| {
            input(format!(
                "{}: no controller `{name}`",
                scenario_path.display()
            ))
        })?;
    for (f, v) in sets {
        apply_set(&mut spec, f, *v)?;
    }
    let plant = plant_for(&sc, None).map_err(|e| input(e.to_string()))?;
    let p = prepare(&sc, &plant).map_err(|e| input(e.to_string()))?;
    let mut ctrl = build_controller(&spec, p.limits).map_err(input)?;
    let cols = Columns::read_with(recording, progress).map_err(|e| input(e.to_string()))?;
    let col = |n: &str| {
        cols.get(n)
            .ok_or_else(|| input(format!("{}: no column `{n}`", recording.display())))
    };
    let (t, y, yr, dyr, u) = (
        col("t_s")?,
        col("y_cm")?,
        col("yr_cm")?,
        col("dyr_cm_per_s")?,
        col("u_steps")?,
    );
    if t.is_empty() {
        return Err(input(format!("{}: no rows", recording.display())));
    }
    let h = p.spec.h;
    ctrl.reset(p.spec.u0, y[0]);
    let mut report = ReplayReport {
        recording: recording.display().to_string(),
        scenario: scenario_path.display().to_string(),
        controller: name,
        rows: t.len() as u64,
        tolerance_steps,
        max_abs_diff_steps: 0,
        first_divergence: None,
    };
    for k in 0..t.len() {
        if !u[k].is_finite() {
            return Err(input(format!(
                "{}:{}: u_steps is not a number",
                recording.display(),
                k + 2
            )));
        }
        let out = ctrl.update(
            y[k],
            RefSample {
                y_cm: yr[k],
                dy_cm_per_s: dyr[k],
            },
            Seconds(h.s()),
        );
        let recorded = u[k] as i64;
        let diff = (out.u.0 - recorded).abs();
        report.max_abs_diff_steps = report.max_abs_diff_steps.max(diff);
        if diff > tolerance_steps && report.first_divergence.is_none() {
            report.first_divergence = Some(Divergence {
                k: k as u64,
                t_s: t[k],
                recorded_steps: recorded,
                replayed_steps: out.u.0,
            });
        }
    }
    Ok(report)
}
