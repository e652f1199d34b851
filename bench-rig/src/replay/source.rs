//! Where a replay's controller comes from, in this order:
//! 1. the run's summary.json beside the recording (the scenario file it names, or
//!    `--scenario`; the model's digest must be the run's);
//! 2. without a summary (a run that was killed, or whose summary was removed), an explicit
//!    `--scenario FILE`: the controller is the one whose recording file this is
//!    (`recording-<slug>.csv`); the model's digest cannot be checked, and a warning says so;
//! 3. without either, the recording's MCAP beside it (`recording-<slug>.mcap`): the scenario
//!    and model files attached to it when the run ended, the scenario file's path and the
//!    model's digest from its `run` metadata. A run killed before its end wrote no MCAP (the
//!    MCAP is made from the finished recording), so for a killed run this is `--scenario`.

use super::ReplayError;
use crate::run::recording_file_name;
use crate::scenario::{self, Scenario};
use crate::summary::model_digest;
use std::path::{Path, PathBuf};

/// The scenario and controller a replay rebuilds, and how they were found.
pub struct Source {
    /// The scenario, its model text the run's (or, from `--scenario` alone, as it is now).
    pub sc: Scenario,
    /// The scenario file, as shown in the report.
    pub scenario_file: String,
    /// The controller's name.
    pub controller: String,
    /// Where they came from: `summary.json`, `--scenario` or the MCAP file.
    pub from: String,
    /// What could not be checked (no summary: the model digest).
    pub warnings: Vec<String>,
}

/// Finds the source of the recording at `recording` (module doc).
pub fn locate(recording: &Path, scenario_flag: Option<&Path>) -> Result<Source, ReplayError> {
    let dir = recording.parent().unwrap_or_else(|| Path::new("."));
    let file_name = recording
        .file_name()
        .and_then(|f| f.to_str())
        .ok_or_else(|| ReplayError::Input(format!("{}: not a file name", recording.display())))?;
    let summary = dir.join("summary.json");
    let mcap = recording.with_extension("mcap");
    if summary.is_file() {
        return from_summary(recording, &summary, file_name, scenario_flag);
    }
    if let Some(p) = scenario_flag {
        return from_flag(recording, p, file_name);
    }
    if mcap.is_file() {
        return from_mcap(&mcap, file_name);
    }
    Err(ReplayError::Input(format!(
        "{}: not found, and neither is {}: a replay needs the run's summary.json beside the recording, its MCAP, or --scenario FILE (a run that was killed leaves only its recording: give its scenario)",
        summary.display(),
        mcap.display()
    )))
}

fn from_summary(
    recording: &Path,
    summary_path: &Path,
    file_name: &str,
    scenario_flag: Option<&Path>,
) -> Result<Source, ReplayError> {
    let input = ReplayError::Input;
    let summary: serde_json::Value = intake::read_to_string(summary_path, intake::RUN_JSON)
        .map_err(|e| input(format!("{}: {e}", summary_path.display())))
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
    let controller = entry["name"].as_str().unwrap_or_default().to_string();
    let path: PathBuf = match scenario_flag {
        Some(p) => p.to_path_buf(),
        None => PathBuf::from(summary["scenario_file"].as_str().unwrap_or_default()),
    };
    let sc = match (scenario_flag, load_named(&path)) {
        (_, Ok(sc)) => sc,
        (Some(_), Err(e)) => return Err(input(e.to_string())),
        (None, Err(e)) => {
            // the scenario file moved or was removed: the MCAP carries the run's own copy
            let mcap = recording.with_extension("mcap");
            if mcap.is_file() {
                let mut s = from_mcap(&mcap, file_name)?;
                s.warnings.push(format!(
                    "{e}: the run's summary names it, so the scenario comes from the copy attached to {}",
                    mcap.display()
                ));
                return Ok(s);
            }
            return Err(input(format!(
                "{e} (the scenario file {} names): give the run's scenario with --scenario FILE",
                summary_path.display()
            )));
        }
    };
    let recorded = summary["model_digest"].as_str().unwrap_or("");
    let digest = model_digest(&sc.model_text);
    if recorded != digest {
        return Err(input(format!(
            "{}: the run used model digest `{recorded}`, {} has `{digest}`: the recording is from another model version",
            recording.display(),
            sc.model_origin
        )));
    }
    Ok(Source {
        sc,
        scenario_file: path.display().to_string(),
        controller,
        from: summary_path.display().to_string(),
        warnings: Vec::new(),
    })
}

/// The scenario at `path`, or the built-in default when `path` is the name a run on it records
/// (`embedded:scenarios/paper-sinusoid.toml`).
fn load_named(path: &Path) -> Result<Scenario, scenario::ScenarioError> {
    let embedded = scenario::embedded_default()?;
    if path == embedded.path {
        Ok(embedded)
    } else {
        scenario::load(path)
    }
}

fn from_flag(recording: &Path, path: &Path, file_name: &str) -> Result<Source, ReplayError> {
    let sc = scenario::load(path).map_err(|e| ReplayError::Input(e.to_string()))?;
    let controller = controller_of(&sc, file_name, &path.display().to_string())?;
    let warnings = vec![format!(
        "no summary.json beside {} (a run that was killed, or a summary removed): the run's model digest is unknown, so the replay uses {} as {} names it now",
        recording.display(),
        sc.model_origin,
        path.display()
    )];
    Ok(Source {
        sc,
        scenario_file: path.display().to_string(),
        controller,
        from: "--scenario".into(),
        warnings,
    })
}

fn from_mcap(mcap: &Path, file_name: &str) -> Result<Source, ReplayError> {
    let shown = mcap.display().to_string();
    let bad = |m: String| ReplayError::Input(format!("{shown}: {m}"));
    let p = reports::mcap_file::read_provenance(mcap).map_err(|e| bad(e.message))?;
    let text = |name: &str| {
        let bytes = p
            .attachment(name)
            .ok_or_else(|| bad(format!("no attachment `{name}`")))?;
        String::from_utf8(bytes.to_vec())
            .map_err(|_| bad(format!("attachment `{name}` is not UTF-8")))
    };
    let (scenario_text, model_text) = (text("scenario.toml")?, text("model.toml")?);
    let path = p.meta("run", "scenario_file").ok_or_else(|| {
        bad("no `scenario_file` in its `run` metadata (written before replays read it): give --scenario FILE".into())
    })?;
    if let Some(d) = p.meta("run", "model_digest") {
        if d != model_digest(&model_text) {
            return Err(bad(format!(
                "the attached model.toml does not have the run's model digest `{d}`: the file is damaged"
            )));
        }
    }
    // Relative paths in the scenario (its model, a gauge file) resolve as in the run; the
    // model the run used is the attached one, whatever the file on disk says now.
    let mut sc = scenario::parse(&scenario_text, Path::new(path)).map_err(|e| {
        bad(format!(
            "its attached scenario.toml, read as {path}: {e} (give --scenario FILE)"
        ))
    })?;
    sc.model_text = model_text;
    sc.model_origin = format!("{shown} (attachment model.toml)");
    let controller = controller_of(&sc, file_name, &shown)?;
    let warnings = vec![format!(
        "no summary.json beside the recording: the scenario and model are the ones attached to {shown}"
    )];
    Ok(Source {
        sc,
        scenario_file: format!("{shown} (attachment scenario.toml, run as {path})"),
        controller,
        from: shown,
        warnings,
    })
}

/// The controller of `sc` whose recording is called `file_name`.
fn controller_of(sc: &Scenario, file_name: &str, shown: &str) -> Result<String, ReplayError> {
    let cs = &sc.file.controllers;
    cs.iter()
        .find(|c| recording_file_name(&c.name) == file_name)
        .map(|c| c.name.clone())
        .ok_or_else(|| {
            ReplayError::Input(format!(
                "{shown}: no controller records `{file_name}` (its controllers record: {})",
                cs.iter()
                    .map(|c| recording_file_name(&c.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
}
