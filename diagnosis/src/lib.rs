//! Model-mismatch diagnosis for tidebench (issue 4): recalibrate a grey-box model by free-run
//! simulation error, localise the residual, fit the effect library at the model's ports, climb
//! a ladder of improved models on held-out data, and write the report, the improved model file
//! and the plots.
//!
//! Code map: [`model`] (the family interface), [`param`] (named, bounded parameters),
//! [`effects`] (the library at the ports), [`problem`] (the weighted residuals a fit works on),
//! [`lm`] (Levenberg-Marquardt, nalgebra), [`engine`] (recalibration, ladder, selection),
//! [`screen`] (the ladder's quick screen of candidates), [`par`] (the parallel map),
//! [`localise`] (regimes, bands, whiteness), [`normal`] (the normal quantiles of the rules),
//! [`recording`] (CSV, mapping, units, gaps),
//! [`network`] (any plant-emulator model without a drive, diagnosed as its components),
//! [`flume`], [`emps`] (families), [`report`] (report, summary, files), [`residual_plot`]
//! (the residual figures, flagged windows shaded), [`report_page`] (report.html).

pub mod effects;
pub mod emps;
pub mod engine;
pub mod error;
pub mod flume;
pub mod improved;
pub mod lm;
pub mod localise;
pub mod model;
pub mod network;
pub mod noise;
pub mod normal;
pub mod par;
pub mod param;
pub mod problem;
pub mod recording;
pub mod report;
pub mod report_page;
pub mod residual_plot;
pub mod screen;
pub mod untouched;
pub mod verdict;

use std::path::PathBuf;

pub use error::{DiagnoseError, SimError};
pub use report::{write_outputs, Report};
pub use verdict::Verdict;

use model::{Experiment, Rig};
use recording::{parse_mapping, read_csv, ReadOptions, RowCounts, TIME_UNITS};

/// What to diagnose.
#[derive(Clone, Debug)]
pub struct Request {
    /// Model file (a diagnosis model file with `[model] family = ...`).
    pub model: PathBuf,
    /// The model's text when it is not read from `model` (a model embedded in the binary:
    /// `model` then only names it in messages).
    pub model_text: Option<String>,
    /// Recording (CSV with a header row).
    pub recording: PathBuf,
    /// Column mapping `port=column[unit],...` (`t`, `u`, and the family's measured ports).
    pub columns: String,
    /// Mapping of a separately recorded held-out experiment in the same file (e.g. the
    /// Cascaded Tanks' `uVal`, `yVal`); without it the last `holdout_fraction` is held out.
    pub holdout_columns: Option<String>,
    /// Held-out share of the record when there is no held-out mapping (default 0.3).
    pub holdout_fraction: f64,
    /// Sample time \[s\] when the mapping has no `t`.
    pub sample_time_s: Option<f64>,
    /// Mapping of an untouched test experiment, never seen while fitting or selecting: scored
    /// once after the ladder ([`untouched`]). In `test_recording`, or else in the same file.
    pub test_columns: Option<String>,
    /// Recording holding the test experiment, when it is not `recording`.
    pub test_recording: Option<PathBuf>,
    /// Count ragged rows, non-numeric cells and absurd readings as gaps instead of refusing
    /// the recording ([`recording`]; `tidebench diagnose --gaps-allowed`).
    pub gaps_allowed: bool,
    /// Told how far the read of a long recording got (the CLI prints a line); none: silent.
    pub read_progress: Option<fn(&std::path::Path, intake::Progress)>,
}

impl Request {
    /// A request with the defaults.
    pub fn new(model: PathBuf, recording: PathBuf, columns: &str) -> Self {
        Self {
            model,
            model_text: None,
            recording,
            columns: columns.into(),
            holdout_columns: None,
            holdout_fraction: 0.3,
            sample_time_s: None,
            test_columns: None,
            test_recording: None,
            gaps_allowed: false,
            read_progress: None,
        }
    }
}

/// The text of a model file or (with `progress`) a recording, within its [`intake`] cap.
fn read(
    path: &std::path::Path,
    cap: intake::Cap,
    progress: Option<fn(&std::path::Path, intake::Progress)>,
) -> Result<String, DiagnoseError> {
    let mut tell = |p| {
        if let Some(f) = progress {
            f(path, p)
        }
    };
    intake::read_to_string_with(path, cap, &mut tell).map_err(|e| DiagnoseError::Io {
        path: path.display().to_string(),
        detail: e.to_string(),
    })
}

fn num(v: &toml::Value, key: &str, path: &str) -> Result<f64, DiagnoseError> {
    v.get("parameters")
        .and_then(|p| p.get(key))
        .and_then(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
        .filter(|x| x.is_finite())
        .ok_or_else(|| DiagnoseError::Model {
            path: path.into(),
            detail: format!("[parameters] {key}: missing or not a finite number"),
        })
}

/// Build experiments from the recording for ports `ports` (each with its unit table); the
/// first `required` ports (`u` and the controlled output) must be mapped, the others may be.
fn experiments(
    req: &Request,
    ports: &[(&str, &[(&str, f64)])],
    required: usize,
) -> Result<Vec<Experiment>, DiagnoseError> {
    Ok(experiments_counted(req, ports, required)?.0)
}

/// [`experiments`], with what the rows of each mapping were.
fn experiments_counted(
    req: &Request,
    ports: &[(&str, &[(&str, f64)])],
    required: usize,
) -> Result<(Vec<Experiment>, Vec<RowCounts>), DiagnoseError> {
    let path = req.recording.display().to_string();
    let text = read(&req.recording, intake::RECORDING, req.read_progress)?;
    let mut specs = vec![(req.columns.clone(), true)];
    if let Some(h) = &req.holdout_columns {
        specs.push((h.clone(), false));
    }
    let mut out = Vec::new();
    let mut counts = Vec::new();
    let opts = ReadOptions {
        gaps_allowed: req.gaps_allowed,
    };
    for (i, (spec, train)) in specs.iter().enumerate() {
        let map = parse_mapping(spec)?;
        let mut units: Vec<&[(&str, f64)]> = Vec::new();
        for m in &map {
            if m.port == "t" {
                units.push(TIME_UNITS);
            } else if let Some((_, u)) = ports.iter().find(|(p, _)| *p == m.port) {
                units.push(u);
            } else {
                return Err(DiagnoseError::Columns(format!(
                    "port `{}` is not one of this model's ports: t, {}",
                    m.port,
                    ports.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
                )));
            }
        }
        for (p, _) in &ports[..required] {
            if !map.iter().any(|m| m.port == *p) {
                return Err(DiagnoseError::Columns(format!(
                    "the mapping `{spec}` has no `{p}=column[unit]`"
                )));
            }
        }
        let tab = read_csv(&text, &path, &map, &units, opts)?;
        counts.push(tab.rows);
        let col = |p: &str| {
            map.iter()
                .position(|m| m.port == p)
                .map(|i| tab.columns[i].clone())
        };
        let n = tab.columns[0].len();
        let t_s = match (col("t"), req.sample_time_s) {
            (Some(t), _) => t,
            (None, Some(dt)) if dt > 0.0 => (0..n).map(|k| k as f64 * dt).collect(),
            _ => {
                return Err(DiagnoseError::Columns(
                    "no `t` column and no sample time".into(),
                ))
            }
        };
        let y: Vec<Vec<f64>> = ports.iter().skip(1).filter_map(|(p, _)| col(p)).collect();
        let trainv = if req.holdout_columns.is_some() {
            vec![*train; n]
        } else {
            let cut = t_s[0] + (1.0 - req.holdout_fraction) * (t_s[n - 1] - t_s[0]);
            t_s.iter().map(|&t| t < cut).collect()
        };
        if n < 20 {
            return Err(DiagnoseError::NotEnoughData(format!(
                "{path}: {n} usable rows"
            )));
        }
        out.push(Experiment {
            name: if i == 0 {
                "estimation".into()
            } else {
                "validation".into()
            },
            u: col(ports[0].0).unwrap_or_default(),
            t_s,
            y,
            train: trainv,
            segment_starts: tab.segment_starts,
        });
    }
    Ok((out, counts))
}

/// Diagnose a recording against a model: see the crate doc. Never panics on bad input.
pub fn diagnose(request: &Request) -> Result<Report, DiagnoseError> {
    let mpath = request.model.display().to_string();
    let text = match &request.model_text {
        Some(t) => t.clone(),
        None => read(&request.model, intake::MODEL, None)?,
    };
    let v: toml::Value = toml::from_str(&text).map_err(|e| DiagnoseError::Model {
        path: mpath.clone(),
        detail: e.to_string(),
    })?;
    let flume_file = v.get("weir").is_some() && v.get("drive").is_some();
    let family = v
        .get("model")
        .and_then(|m| m.get("family"))
        .and_then(|f| f.as_str())
        .unwrap_or(if flume_file {
            "padova-flume"
        } else {
            network::FAMILY
        });
    let t0 = std::time::Instant::now();
    let rows;
    let rig: Box<dyn Rig> = match family {
        "emps-force" => {
            const V: &[(&str, f64)] = &[("V", 1.0)];
            const M: &[(&str, f64)] = &[("m", 1.0), ("mm", 1e-3), ("um", 1e-6)];
            let (exps, r) = experiments_counted(request, &[("u", V), ("q", M)], 2)?;
            rows = r;
            let gtau = num(&v, "gtau_n_per_v", &mpath)?;
            let mass = num(&v, "mass_kg", &mpath)?;
            let e = &exps[0];
            let force: Vec<f64> = e.u.iter().map(|x| gtau * x).collect();
            Box::new(emps::Emps::new(&e.t_s, &e.y[0], &force, mass, 2.0)?)
        }
        "padova-flume" => {
            const S: &[(&str, f64)] = &[("steps", 1.0)];
            const CM: &[(&str, f64)] = &[("cm", 1.0), ("mm", 0.1), ("m", 100.0)];
            const MM: &[(&str, f64)] = &[("mm", 1.0), ("cm", 10.0), ("m", 1000.0)];
            let ports: &[(&str, &[(&str, f64)])] = &[("u", S), ("probe_inlet", CM), ("weir_pot", MM), ("probe_sea", CM)];
            let (exps, r) = experiments_counted(request, ports, 2)?;
            rows = r;
            let mapped = |port: &str| parse_mapping(&request.columns).map(|m| m.iter().any(|c| c.port == port));
            let present = flume::Present { pot: mapped("weir_pot")?, sea: mapped("probe_sea")? };
            let plant = plant_emulator::parse_model(&text, &mpath).map_err(|e| DiagnoseError::Model { path: mpath.clone(), detail: e.to_string() })?;
            for port in ["probe_inlet", "weir_pot", "probe_sea"] {
                if mapped(port)? && !plant.sensors().iter().any(|c| c.name == port) {
                    return Err(DiagnoseError::Columns(format!(
                        "port `{port}` is mapped, but the model file {mpath} has no sensor named `{port}` (its sensors: {})",
                        plant.sensors().iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
                    )));
                }
            }
            if plant.saint_venant().is_some() {
                // the flume family is eqs (2)-(5), the two control volumes: diagnosing a channel
                // model with it would silently change the model under the user's feet
                return Err(DiagnoseError::Model {
                    path: mpath.clone(),
                    detail: "[sea] model = \"saint-venant\": the diagnosis's flume family is the two-volume model (eqs 2-5); diagnose against the two-volume model file (e.g. models/padova-flume.toml)".into(),
                });
            }
            Box::new(flume::Flume::new(&plant, &text, &mpath, exps, present, 2)?)
        }
        network::FAMILY => {
            let plant = network::load(&text, &mpath)?;
            let (exps, mapped, r) = network::experiments(request, &plant)?;
            rows = r;
            Box::new(network::Network::new(&plant, exps, &mapped, &mpath)?)
        }
        other => {
            return Err(DiagnoseError::Model {
                path: mpath,
                detail: format!(
                    "[model] family = `{other}`: known families are emps-force and padova-flume; any other plant-emulator model file (no `family`) is diagnosed as its components"
                ),
            })
        }
    };
    // read and checked now, on a rig of its own; scored once, after the ladder
    let test = untouched::prepare(request, family, &v, &text, &mpath)?;
    let mut report = report::build(
        rig.as_ref(),
        &mpath,
        &request.recording.display().to_string(),
        &text,
        t0,
    )?;
    report.recording_rows = rows;
    report.test = test
        .map(|t| t.score(report.final_model(), &report.baseline))
        .transpose()?;
    Ok(report)
}
