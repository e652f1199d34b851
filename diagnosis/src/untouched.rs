//! Untouched test experiments (issue 11, item 7). The diagnosis fits and selects on the
//! estimation record only; a test experiment named by `Request::test_columns` (in the same
//! recording, or in `Request::test_recording`) is scored only after the ladder has chosen every
//! rung and fitted every parameter: the final model (the last rung, the improved model file's
//! structure and values) and the recalibrated baseline are simulated once on it, and its
//! free-run RMS per channel goes into `report.json`'s `test` section and one line of the
//! terminal summary. Nothing of the test record reaches the fit or the selection: not its
//! samples, not the channel weights (those come from the estimation rig), not a rung. It is
//! read before the fit, onto a rig of its own that the fit never sees, only so that a bad
//! mapping fails at once instead of after the ladder.
//!
//! Families: component models (the test record starts with each measured volume at its first
//! reading and the unmeasured ones at the estimation record's fitted initial levels, the Cascaded
//! Tanks benchmark's convention that both records start from the same unknown state, as
//! [`crate::network`] documents) and EMPS (the test record gets the estimation record's IDIM preprocessing; the
//! residual is the force residual). The flume family takes no test experiment yet: an error
//! says so rather than scoring it some other way.

use std::path::Path;

use serde::Serialize;

use crate::engine::FittedModel;
use crate::error::DiagnoseError;
use crate::model::{Experiment, Rig};
use crate::{emps, network, Request};

/// What "untouched" means, written into every test section.
const UNTOUCHED: &str = "untouched: never seen while fitting or selecting; scored after the ladder had chosen every rung on the estimation record, by one simulation of the final model and one of the recalibrated baseline";

/// The untouched test result (`report.json`'s `test` section).
#[derive(Clone, Debug, Serialize)]
pub struct TestReport {
    /// Recording holding the test experiment.
    pub recording: String,
    /// Its column mapping.
    pub columns: String,
    /// What "untouched" means here.
    pub untouched: &'static str,
    /// Compared samples per channel.
    pub samples: Vec<usize>,
    /// RMS of the measured test channel (the scale of the errors below).
    pub measured_rms: Vec<f64>,
    /// Free-run RMS of the error per channel, recalibrated baseline.
    pub rms_baseline: Vec<f64>,
    /// Free-run RMS of the error per channel, final model (the ladder's last rung).
    pub rms_final: Vec<f64>,
    /// The final model's effects, `name at place` (empty: the final model is the baseline).
    pub final_effects: Vec<String>,
}

impl TestReport {
    /// The terminal summary's line, e.g. `untouched test (...): y 0.2 V (baseline 0.6 V), ...`.
    pub fn summary_line(&self, channels: &[(String, String)]) -> String {
        let per: Vec<String> = channels
            .iter()
            .enumerate()
            .map(|(c, (name, unit))| {
                format!(
                    "{name} {:.4} {unit} (recalibrated baseline {:.4} {unit})",
                    self.rms_final[c], self.rms_baseline[c]
                )
            })
            .collect();
        format!(
            "  untouched test `{}` in {} (never seen while fitting or selecting), free-run RMS: {}, {} samples\n",
            self.columns,
            self.recording,
            per.join("; "),
            self.samples.first().copied().unwrap_or(0)
        )
    }
}

/// The test experiment on its own rig, read and checked before the fit (so a bad mapping fails
/// at once) but scored only after the ladder, by [`Prepared::score`].
pub struct Prepared {
    rig: Box<dyn Rig>,
    experiment: usize,
    recording: String,
    columns: String,
}

/// Read the request's test experiment, if it names one, onto a rig of its own (module doc).
/// `model` is the model file's TOML, `model_path` its name for errors.
pub fn prepare(
    request: &Request,
    family: &str,
    model: &toml::Value,
    model_text: &str,
    model_path: &str,
) -> Result<Option<Prepared>, DiagnoseError> {
    let Some(columns) = &request.test_columns else {
        return match &request.test_recording {
            Some(p) => Err(DiagnoseError::Columns(format!(
                "test recording {} given without test columns (the mapping of its test experiment)",
                p.display()
            ))),
            None => Ok(None),
        };
    };
    let recording = request
        .test_recording
        .as_ref()
        .unwrap_or(&request.recording);
    refuse_seen(request, recording, columns)?;
    let (rig, experiment) = test_rig(
        request,
        family,
        (model, model_text),
        model_path,
        recording,
        columns,
    )?;
    Ok(Some(Prepared {
        rig,
        experiment,
        recording: recording.display().to_string(),
        columns: columns.clone(),
    }))
}

impl Prepared {
    /// Simulate the final model (`Report::final_model`: the last rung, or the baseline when the
    /// ladder is empty) and the recalibrated `baseline` once on the test experiment.
    pub fn score(
        &self,
        final_model: &FittedModel,
        baseline: &FittedModel,
    ) -> Result<TestReport, DiagnoseError> {
        let fin = score(self.rig.as_ref(), self.experiment, final_model)?;
        let base = score(self.rig.as_ref(), self.experiment, baseline)?;
        Ok(TestReport {
            recording: self.recording.clone(),
            columns: self.columns.clone(),
            untouched: UNTOUCHED,
            samples: fin.samples,
            measured_rms: fin.measured_rms,
            rms_baseline: base.rms,
            rms_final: fin.rms,
            final_effects: final_model
                .effects
                .iter()
                .map(|x| format!("{} at {}", x.name(), x.place))
                .collect(),
        })
    }
}

/// A test mapping that is the estimation or the held-out mapping of the same file would not be
/// untouched: refuse it.
fn refuse_seen(request: &Request, recording: &Path, columns: &str) -> Result<(), DiagnoseError> {
    let squeeze = |s: &str| s.split_whitespace().collect::<String>();
    let mut seen = std::iter::once(&request.columns).chain(&request.holdout_columns);
    if recording == request.recording && seen.any(|m| squeeze(m) == squeeze(columns)) {
        return Err(DiagnoseError::Columns(format!(
            "the test mapping `{columns}` is the estimation or held-out mapping: it would not be untouched"
        )));
    }
    Ok(())
}

/// The family on the test experiment, and the index of the test experiment in it.
fn test_rig(
    request: &Request,
    family: &str,
    (model, model_text): (&toml::Value, &str),
    model_path: &str,
    recording: &Path,
    columns: &str,
) -> Result<(Box<dyn Rig>, usize), DiagnoseError> {
    let test_request = Request {
        recording: recording.to_path_buf(),
        columns: columns.into(),
        holdout_columns: None,
        test_columns: None,
        test_recording: None,
        ..request.clone()
    };
    let read = |req: &Request, ports| -> Result<Experiment, DiagnoseError> {
        let mut e = crate::experiments(req, ports, ports.len())?.remove(0);
        e.train.iter_mut().for_each(|t| *t = false);
        Ok(e)
    };
    match family {
        network::FAMILY => {
            // the estimation experiment first: the test one takes its fitted unmeasured levels
            let plant = network::load(model_text, model_path)?;
            Ok((Box::new(network::with_test(request, &test_request, &plant, model_path)?), 1))
        }
        "emps-force" => {
            let test = read(&test_request, emps::PORTS)?;
            Ok((Box::new(emps::Emps::from_model(&test, model, model_path)?), 0))
        }
        other => Err(DiagnoseError::Model {
            path: model_path.into(),
            detail: format!(
                "family `{other}`: an untouched test experiment is implemented for component models and emps-force only"
            ),
        }),
    }
}

/// Per-channel scores of one model on the test experiment.
struct Scores {
    /// Compared samples.
    samples: Vec<usize>,
    /// RMS of the measured channel.
    measured_rms: Vec<f64>,
    /// RMS of the free-run error.
    rms: Vec<f64>,
}

/// Free-run RMS of `m`'s error per channel on experiment `e` of `rig`, over the samples where
/// both the simulation and the measurement are finite. A channel with no such sample is an
/// error, never a score.
fn score(rig: &dyn Rig, e: usize, m: &FittedModel) -> Result<Scores, DiagnoseError> {
    let mut sim = Vec::new();
    rig.simulate(&m.effects, &m.theta, &mut sim)?;
    let meas = rig.measured();
    let mut out = Scores {
        samples: Vec::new(),
        measured_rms: Vec::new(),
        rms: Vec::new(),
    };
    for (c, ch) in rig.channels().iter().enumerate() {
        let (mut n, mut y2, mut r2) = (0usize, 0.0, 0.0);
        for (s, y) in sim[e][c].iter().zip(&meas[e][c]) {
            if (s - y).is_finite() {
                n += 1;
                y2 += y * y;
                r2 += (s - y) * (s - y);
            }
        }
        if n == 0 {
            return Err(DiagnoseError::NotEnoughData(format!(
                "the test experiment has no sample of `{}` to compare",
                ch.name
            )));
        }
        out.samples.push(n);
        out.measured_rms.push((y2 / n as f64).sqrt());
        out.rms.push((r2 / n as f64).sqrt());
    }
    Ok(out)
}
