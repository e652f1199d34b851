//! Open-loop emulation of any rig a model file describes (issue 15): the rig's input follows a
//! schedule in its own unit (or there is none: a draining tank), the emulator samples every
//! sensor each `sample_period_s`, and the run writes `recording.csv`, `summary.json` and a
//! figure. No controller acts: the bench's control laws act on a stepper drive in steps and a
//! level in cm (the flume's), so a rig without a `[drive]` is emulated open loop; its recording
//! is what `tidebench diagnose` reads, and `summary.json` carries the column mapping for it.
//!
//! Recording columns: `t_s`, the input (`<name>_<unit>`, when the rig has one), every sensor
//! (`<sensor>_<unit>`), every noise-free truth channel (`true_<name>_<unit>`), `health`. Floats
//! in the shortest form that round-trips (ryu), so a seed gives the same bytes on every run; the
//! digest is FNV-1a over the data rows.

pub mod figure;
pub mod file;
pub mod input;

use crate::recording::column_name;
use crate::scenario::locate::{Cx, Seg};
use crate::scenario::ScenarioError;
use crate::summary::{model_digest, BenchError};
use file::EmulationFile;
use plant_emulator::{Health, Plant, PlantState, Seconds};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A loaded open-loop scenario: the file, its model's text and the plant it emulates.
#[derive(Debug, Clone)]
pub struct Emulation {
    /// The scenario file as given.
    pub path: PathBuf,
    /// Where the model came from.
    pub model_origin: String,
    /// The model file's text (its digest is the run's `model_digest`).
    pub model_text: String,
    /// The parsed tables.
    pub file: EmulationFile,
    /// The file's text.
    pub text: String,
}

/// Reads and parses an open-loop scenario (or an embedded one) and its model file.
pub fn load(path: &Path) -> Result<Emulation, ScenarioError> {
    parse(&crate::scenario::read_text(path)?, path)
}

/// Parses open-loop scenario text; `path` names it in messages and resolves the model.
pub fn parse(text: &str, path: &Path) -> Result<Emulation, ScenarioError> {
    let shown = path.display().to_string();
    let file = file::parse(text, &shown)?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    let (model_path, model_text) =
        crate::scenario::read_model(text, &shown, base, &file.emulation.model)?;
    Ok(Emulation {
        path: path.to_path_buf(),
        model_origin: crate::embedded::shown(&model_path),
        model_text,
        file,
        text: text.to_string(),
    })
}

impl Emulation {
    fn cx(&self) -> (String, &str) {
        (self.path.display().to_string(), &self.text)
    }

    /// The emulated plant: the model file with the `[plant]` changes, everything the file asks
    /// of it checked (input schedule against the input's range, initial levels against the
    /// volumes, sample period against `max_dt_s`).
    pub fn plant(&self) -> Result<Plant, BenchError> {
        let mut p = plant_emulator::parse_model(&self.model_text, &self.model_origin)
            .map_err(|e| BenchError::Model(e.to_string()))?;
        let (shown, text) = self.cx();
        let cx = Cx {
            text,
            shown: &shown,
        };
        if let Some(pl) = &self.file.plant {
            let refused = |doc: &[Seg<'_>], field: &str, e: plant_emulator::ModelError| {
                cx.invalid(doc, field, "a change the model accepts", e)
            };
            if let Some(s) = &pl.max_substep_s {
                p = p.with_max_substep_s(*s.get_ref()).map_err(|e| {
                    refused(
                        &[Seg::Key("plant"), Seg::Key("max_substep_s")],
                        "max_substep_s",
                        e,
                    )
                })?;
            }
            for (i, s) in pl.set.iter().enumerate() {
                let doc = [
                    Seg::Key("plant"),
                    Seg::Key("set"),
                    Seg::Ix(i),
                    Seg::Key("field"),
                ];
                p = p
                    .with_parameter(&s.component, &s.field, s.value)
                    .map_err(|e| refused(&doc, "field", e))?;
            }
            for (i, s) in pl.scale.iter().enumerate() {
                let doc = [
                    Seg::Key("plant"),
                    Seg::Key("scale"),
                    Seg::Ix(i),
                    Seg::Key("field"),
                ];
                p = p
                    .with_scaled_parameter(&s.component, &s.field, s.factor)
                    .map_err(|e| refused(&doc, "field", e))?;
            }
        }
        self.check_against(&p, &cx)?;
        Ok(p)
    }

    fn check_against(&self, p: &Plant, cx: &Cx<'_>) -> Result<(), ScenarioError> {
        let h = &self.file.emulation;
        let dt = *h.sample_period_s.get_ref();
        if dt > p.max_dt_s() || dt > *h.duration_s.get_ref() {
            return Err(cx.at(
                h.sample_period_s.span(),
                "sample_period_s",
                &format!(
                    "at most the run's length and the model's max_dt_s ({} s)",
                    p.max_dt_s()
                ),
                format!("{dt} s"),
            ));
        }
        let volumes = p.volumes();
        for (name, level) in &h.initial_level_m {
            let doc = [
                Seg::Key("emulation"),
                Seg::Key("initial_level_m"),
                Seg::Key(name),
            ];
            match volumes.iter().find(|v| &v.name == name) {
                None => {
                    let names: Vec<&str> = volumes.iter().map(|v| v.name.as_str()).collect();
                    return Err(cx.invalid(
                        &doc,
                        "initial_level_m",
                        &format!("a volume of the model (one of: {})", names.join(", ")),
                        format!("`{name}`"),
                    ));
                }
                Some(v) if *level > v.max_level_m => {
                    return Err(cx.invalid(
                        &doc,
                        "initial_level_m",
                        &format!("at most the volume's max_level_m ({} m)", v.max_level_m),
                        level,
                    ));
                }
                Some(_) => {}
            }
        }
        match (p.input(), &self.file.input) {
            (None, None) => Ok(()),
            (None, Some(i)) => Err(cx.at(
                i.span(),
                "input",
                "no [input] table: the model has no input",
                "an [input] schedule".into(),
            )),
            (Some(spec), None) => Err(cx.invalid(
                &[Seg::Key("emulation")],
                "input",
                &format!(
                    "an [input] schedule for the model's input `{}` ({})",
                    spec.name,
                    spec.unit.symbol()
                ),
                "none",
            )),
            (Some(spec), Some(i)) => {
                let outside = i
                    .get_ref()
                    .values()
                    .into_iter()
                    .find(|(_, v)| *v < spec.min || *v > spec.max);
                match outside {
                    Some((field, v)) => Err(cx.invalid(
                        &[Seg::Key("input"), Seg::Key(field)],
                        field,
                        &format!(
                            "values within the input `{}`'s range [{}, {}] {}",
                            spec.name,
                            spec.min,
                            spec.max,
                            spec.unit.symbol()
                        ),
                        v,
                    )),
                    None => Ok(()),
                }
            }
        }
    }

    /// The run's initial state: the model's levels, with `initial_level_m`'s in place.
    fn initial_state(&self, p: &Plant) -> Result<PlantState, BenchError> {
        let h = &self.file.emulation;
        let levels: Vec<f64> = p
            .volumes()
            .iter()
            .map(|v| {
                h.initial_level_m
                    .get(&v.name)
                    .copied()
                    .unwrap_or(v.initial_level_m)
            })
            .collect();
        p.state_at_levels(&levels, h.seed)
            .map_err(|e| BenchError::Model(format!("{}: {e}", self.path.display())))
    }
}

/// What an emulation run produced (summary.json).
#[derive(Debug, Clone, serde::Serialize)]
pub struct EmulationSummary {
    /// Always `emulation` (a closed-loop run's summary has controllers instead).
    pub kind: &'static str,
    /// `[emulation] name`.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The scenario file as given.
    pub scenario_file: String,
    /// The model file.
    pub model_file: String,
    /// FNV-1a of the model file's text.
    pub model_digest: String,
    /// Run length \[s\].
    pub duration_s: f64,
    /// Sample period \[s\].
    pub sample_period_s: f64,
    /// Noise seed.
    pub seed: u64,
    /// Rows recorded.
    pub samples: u64,
    /// FNV-1a over the recording's data rows.
    pub recording_digest: String,
    /// The recording's file name.
    pub recording: String,
    /// The figure's SVG (a PNG beside it).
    pub figure: String,
    /// Health at the end (`ok`, or the first problem; the run stops at it).
    pub health: String,
    /// The `--columns` mapping that gives this recording to `tidebench diagnose`.
    pub diagnose_columns: String,
    /// Wall time of the emulation loop \[s\] (the CLI's clock; 0 when not timed).
    pub wall_time_s: f64,
}

fn health_text(h: &Health) -> String {
    match h {
        Health::Ok => "ok".into(),
        Health::NonFinite { quantity } => format!("non_finite:{quantity}"),
        Health::OutOfRange { quantity, value } => format!("out_of_range:{quantity}={value}"),
    }
}

/// Column names of the recording, and the diagnose mapping of its time, input and sensors.
fn columns(p: &Plant) -> (Vec<String>, String) {
    let mut cols = vec!["t_s".to_string()];
    let mut map = vec!["t=t_s[s]".to_string()];
    if let Some(i) = p.input() {
        let c = column_name("", &i.name, i.unit.symbol());
        map.push(format!("{}={c}[{}]", i.name, i.unit.symbol()));
        cols.push(c);
    }
    for s in p.sensors() {
        let c = column_name("", &s.name, s.unit);
        map.push(format!("{}={c}[{}]", s.name, s.unit));
        cols.push(c);
    }
    for t in p.truth_channels() {
        cols.push(column_name("true_", &t.name, t.unit));
    }
    cols.push("health".into());
    (cols, map.join(","))
}

/// Runs the emulation into `dir` (recording.csv, summary.json); `clock` gives seconds for the
/// loop's wall time (the library has no wall clock of its own).
pub fn run(
    em: &Emulation,
    dir: &Path,
    clock: &dyn crate::run::WallClock,
) -> Result<EmulationSummary, BenchError> {
    let p = em.plant()?;
    let mut st = em.initial_state(&p)?;
    let h = &em.file.emulation;
    let dt = *h.sample_period_s.get_ref();
    let n = (*h.duration_s.get_ref() / dt).round() as u64;
    let (cols, mapping) = columns(&p);
    let io = |path: &Path| {
        let shown = path.display().to_string();
        move |source| BenchError::Io {
            path: shown,
            source,
        }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let rec = dir.join("recording.csv");
    let mut w = std::io::BufWriter::new(std::fs::File::create(&rec).map_err(io(&rec))?);
    writeln!(w, "{}", cols.join(",")).map_err(io(&rec))?;
    let mut player = em.file.input.as_ref().map(|i| i.get_ref().player());
    let mut y = vec![0.0; p.sensors().len()];
    let mut truth = vec![0.0; p.truth_channels().len()];
    let mut line = String::new();
    let mut digest = Digest::new();
    let mut health = Health::Ok;
    let mut kept = figure::Kept::new(n, y.len(), p.volumes().len());
    let started = clock.now_s();
    let mut rows = 0;
    for k in 0..n {
        let t = k as f64 * dt;
        let u = player.as_mut().map(|pl| pl.at(t));
        p.sense(&mut st, &mut y);
        p.truth(&st, &mut truth);
        line.clear();
        row(&mut line, t, u, &y, &truth, &health);
        kept.push(k, t, u, &y, &truth);
        digest.push(line.as_bytes());
        w.write_all(line.as_bytes()).map_err(io(&rec))?;
        rows += 1;
        if health != Health::Ok {
            break;
        }
        health = p.step_input(&mut st, u.unwrap_or(0.0), Seconds(dt)).health;
    }
    let wall_time_s = clock.now_s() - started;
    w.flush().map_err(io(&rec))?;
    let figure = figure::draw(&p, &kept, dir).map_err(|e| BenchError::Io {
        path: dir.join("emulation.svg").display().to_string(),
        source: std::io::Error::other(e.to_string()),
    })?;
    let s = EmulationSummary {
        kind: "emulation",
        name: h.name.clone(),
        description: h.description.clone(),
        scenario_file: crate::embedded::shown(&em.path),
        model_file: em.model_origin.clone(),
        model_digest: model_digest(&em.model_text),
        duration_s: *h.duration_s.get_ref(),
        sample_period_s: dt,
        seed: h.seed,
        samples: rows,
        recording_digest: digest.hex(),
        recording: "recording.csv".into(),
        figure: figure
            .file_name()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
        health: health_text(&health),
        diagnose_columns: mapping,
        wall_time_s,
    };
    let json = dir.join("summary.json");
    let text = serde_json::to_string_pretty(&s).map_err(|e| BenchError::Model(e.to_string()))?;
    std::fs::write(&json, text + "\n").map_err(io(&json))?;
    Ok(s)
}

/// One recording row into `line` (with its newline).
fn row(line: &mut String, t: f64, u: Option<f64>, y: &[f64], truth: &[f64], h: &Health) {
    let mut b = ryu::Buffer::new();
    let mut num = |line: &mut String, v: f64| match v {
        v if v.is_finite() => line.push_str(b.format_finite(v)),
        v if v.is_nan() => line.push_str("NaN"),
        v if v > 0.0 => line.push_str("inf"),
        _ => line.push_str("-inf"),
    };
    num(line, t);
    for v in u.iter().chain(y).chain(truth) {
        line.push(',');
        num(line, *v);
    }
    line.push(',');
    line.push_str(&health_text(h));
    line.push('\n');
}

/// FNV-1a over bytes, 64 bit.
struct Digest(u64);

impl Digest {
    fn new() -> Self {
        Digest(0xcbf2_9ce4_8422_2325)
    }
    fn push(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= *b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

/// The run's table for the terminal: what was emulated, where it went, and the command that
/// diagnoses it.
pub fn table(s: &EmulationSummary, dir: &Path) -> String {
    format!(
        "emulation `{}` (open loop, no controller): {} samples of {} s, health {}\n  model {} (digest {})\n  wrote {}\n  wrote {} (and .png)\n  diagnose it: tidebench diagnose --model {} --recording {} --columns '{}'\n",
        s.name,
        s.samples,
        s.sample_period_s,
        s.health,
        s.model_file,
        s.model_digest,
        dir.join(&s.recording).display(),
        dir.join(&s.figure).display(),
        s.model_file,
        dir.join(&s.recording).display(),
        s.diagnose_columns,
    )
}
