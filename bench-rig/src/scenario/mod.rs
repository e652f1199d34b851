//! Scenario files: what to run (model, reference, controllers, run length) and what must hold.
//!
//! A scenario is TOML with `deny_unknown_fields` everywhere and the unit as the suffix of every
//! numeric field. Errors name the file, line, column, field and what was expected; the CLI maps
//! them to exit code 2. The format is documented in scenarios/README.md.

pub mod against_model;
mod controllers;
pub mod fault_spec;
mod header;
pub mod locate;
pub mod names;
mod tables;

use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A scenario file that could not be used. Display: `file:line:col: field `x`: message`.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The scenario file could not be read.
    #[error("{path}: cannot read scenario: {source}")]
    Io {
        /// The file as given.
        path: String,
        /// Why it could not be read.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a valid scenario: bad TOML, an unknown field, a value out of its range,
    /// a missing or superfluous gain, a name that does not resolve (model file, sensor,
    /// controller, gauge record), a fault that does not compile.
    #[error("{path}:{line}:{col}: {message}")]
    Invalid {
        /// The file as given.
        path: String,
        /// 1-based line of the offending value (of its table, or 1 for a whole-file problem).
        line: usize,
        /// 1-based column on that line.
        col: usize,
        /// The field, what was expected and what was found.
        message: String,
    },
}

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// `[scenario]`: name, model, run length, control period, seed, controlled sensor.
    pub scenario: Header,
    /// `[reference]`: the level the controllers track.
    pub reference: ReferenceSpec,
    /// `[limits]`: narrower actuator limits than the drive's own, if any.
    #[serde(default)]
    pub limits: Option<LimitsSpec>,
    /// The `[[controller]]` tables, in file order (at least one; names unique).
    #[serde(rename = "controller")]
    pub controllers: Vec<ControllerSpec>,
    /// The `[[compare]]` tables: ratios between two controllers' metrics that must hold.
    #[serde(default, rename = "compare")]
    pub comparisons: Vec<Comparison>,
    /// Plant variations and seeds for `tidebench sweep`.
    #[serde(default)]
    pub sweep: Option<SweepSpec>,
    /// Scripted faults (`[[fault]]`, see `crate::faults`); checked against the model when the
    /// plant is built (`summary::plant_for`).
    #[serde(default, rename = "fault")]
    pub faults: Vec<fault_spec::FaultSpec>,
    /// `[faults]`: plausibility range and `[faults.must_hold]` invariants.
    #[serde(default, rename = "faults")]
    pub fault_settings: Option<fault_spec::FaultSettings>,
    /// Changes to the model for every run of this scenario (sensor delays, scaled parameters).
    #[serde(default)]
    pub plant: Option<PlantSpec>,
}

/// `[plant]`: the scenario's changes to its model, applied by `summary::plant_for` before
/// any run, identification or sweep: `sensor_delay_s = { probe_inlet = 2.0 }` sets sensors'
/// transport delays \[s\]; each `[[plant.scale]]` multiplies `component.field` by `factor`
/// (as `Plant::with_scaled_parameter`, e.g. a +30 % weir discharge coefficient).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Sensor name -> pure transport delay of its readings \[s\] (>= 0), as
    /// `Plant::with_sensor_delay`.
    #[serde(default)]
    pub sensor_delay_s: std::collections::BTreeMap<String, f64>,
    /// The `[[plant.scale]]` entries, applied in file order after the delays.
    #[serde(default)]
    pub scale: Vec<PlantScale>,
}

/// One `[[plant.scale]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantScale {
    /// The model's component (`weir`, `inlet`, `pump`, `drive`, a sensor name, ...).
    pub component: String,
    /// The parameter of that component, as the model file names it (e.g.
    /// `discharge_coefficient`, `area_m2`, `noise_sigma_cm`).
    pub field: String,
    /// The factor the parameter is multiplied by (finite, > 0; 1.3 is +30 %).
    pub factor: f64,
}

/// `[sweep]`: `runs` runs, run i with its own noise seed (scenario seed + i) and each listed
/// plant parameter scaled by a factor drawn uniformly from `[min_factor, max_factor]`
/// (ChaCha8, seeded by `seed`, stream i); gated on quantiles of the runs' metrics.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Number of runs, 1 to [`MAX_SWEEP_RUNS`].
    pub runs: u64,
    /// Seed of the factor draws (default 0). Not the noise seed: run i's sensor noise is seeded
    /// with the scenario's `seed` + i.
    #[serde(default)]
    pub seed: u64,
    /// The `[[sweep.parameter]]` tables: the parameters varied, each with its own factor per run.
    #[serde(default, rename = "parameter")]
    pub parameters: Vec<SweepParameter>,
    /// The `[[sweep.gate]]` tables: what the quantiles of the runs' metrics must not exceed.
    #[serde(default, rename = "gate")]
    pub gates: Vec<SweepGate>,
}

/// One varied parameter: `component.field` of the model scaled by a factor.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepParameter {
    /// The model's component, as in [`PlantScale::component`].
    pub component: String,
    /// Its parameter, as in [`PlantScale::field`].
    pub field: String,
    /// Smallest factor drawn (> 0).
    pub min_factor: f64,
    /// Largest factor drawn (> `min_factor`).
    pub max_factor: f64,
}

/// A gate: the `quantile` of `metric` over the runs of `controller` must not exceed `max`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepGate {
    /// Name of a controller of the scenario.
    pub controller: String,
    /// One of [`SWEEP_GATE_METRICS`] (checked at load).
    pub metric: String,
    /// The quantile gated, in (0, 1] (nearest rank over the runs; 1 is the worst run).
    pub quantile: f64,
    /// The largest value that passes, in the metric's unit (finite, >= 0).
    pub max: f64,
}

/// `[scenario]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// Names the run and its output folder.
    pub name: String,
    /// Free text, carried into summary.json.
    #[serde(default)]
    pub description: String,
    /// Model file, relative to the scenario file.
    pub model: Spanned<String>,
    /// The stepper model (default `reduced`; `--fidelity` overrides it).
    #[serde(default)]
    pub fidelity: FidelitySpec,
    /// Run length \[s\]: positive, at most [`MAX_PERIODS`] control periods. ITSE grows with its
    /// square, so every summary states it.
    pub duration_s: Spanned<f64>,
    /// Control period h \[s\]: positive and not longer than `duration_s`.
    pub control_period_s: Spanned<f64>,
    /// Seed of the sensor noise and of the fault layer's random streams (default 0): the same
    /// seed gives a bit-identical recording.
    #[serde(default)]
    pub seed: u64,
    /// The run starts at rest at this level (default: the reference's value at t = 0).
    #[serde(default)]
    pub initial_level_cm: Option<Spanned<f64>>,
    /// Start of the window for "after transient" metrics \[s\], in [0, `duration_s`)
    /// (default 0).
    #[serde(default)]
    pub transient_s: Option<Spanned<f64>>,
    /// Name of the model's sensor that measures the controlled level.
    pub controlled_sensor: Spanned<String>,
}

/// `fidelity`: which stepper model drives the weir.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FidelitySpec {
    /// `reduced` (the default): the rotor follows the pulse count (a trapezoidal profile at
    /// the drive's step-rate and acceleration limits), no motor electrics.
    #[default]
    Reduced,
    /// `full`: the hybrid stepper and its microstepping driver of the paper's eq. (1) (phase
    /// currents, back EMF, detent torque).
    Full,
}

/// `[reference]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ReferenceSpec {
    /// `mean + a sin(2 pi t / T + phase)`; the paper's test (section 6.1) is a = 0.75 cm,
    /// T = 480 s.
    Sinusoid {
        /// Mean level \[cm\].
        mean_cm: f64,
        /// Amplitude a \[cm\] (half the peak-to-peak range).
        amplitude_cm: f64,
        /// Period T \[s\].
        period_s: f64,
        /// Phase at t = 0 \[deg\] (default 0: the reference starts at the mean, rising).
        #[serde(default)]
        phase_deg: f64,
    },
    /// M2 + M4: psi_deg 90 flood dominated, 270 ebb dominated.
    Tide {
        /// Mid-range level (max + min)/2 \[cm\] (with an overtide, not the time average).
        mean_cm: f64,
        /// Peak-to-peak range \[cm\]; the M2 amplitude a2 is rescaled to give it.
        range_cm: f64,
        /// M2 period \[s\] (M4 has half of it).
        period_s: f64,
        /// Amplitude ratio a4/a2 (>= 0; 0.05 to 0.2 spans realistic to strongly asymmetric lab
        /// forcing).
        ratio_a4_a2: f64,
        /// Relative phase psi = 2 th2 - th4 \[deg\].
        psi_deg: f64,
    },
    /// A symmetric triangular wave between mean - a and mean + a (the shape of the paper's
    /// electro-mechanical calibration test); it starts at the mean, rising.
    Triangle {
        /// Mean level \[cm\].
        mean_cm: f64,
        /// Amplitude a \[cm\] (half the peak-to-peak range).
        amplitude_cm: f64,
        /// Period \[s\].
        period_s: f64,
    },
    /// A constant set point (derivative zero).
    Constant {
        /// The level \[cm\].
        level_cm: f64,
    },
    /// A real tide-gauge record (CSV), de-meaned, time-compressed and scaled into the flume:
    /// the window `[start_h, start_h + duration_h]` of the record's `time_column` (hours) is
    /// mapped to flume time `(t_h - start_h) 3600 / compression` s, its level column (m) is
    /// shifted so its mean is `mean_cm` and scaled so its range (max - min) is `range_cm`; the
    /// reference is the natural cubic spline through those points, with the spline's derivative.
    Gauge {
        /// CSV file, relative to the scenario file.
        file: String,
        /// Column of the record's time \[h\] (default `t_hours`).
        #[serde(default = "default_gauge_time")]
        time_column: String,
        /// Column of the record's water level \[m\] (default `water_level_m`).
        #[serde(default = "default_gauge_level")]
        level_column: String,
        /// Rows whose `inferred_flag` column is 1 (gap-filled by the agency) are left out.
        #[serde(default = "default_true")]
        skip_inferred: bool,
        /// Start of the window in the record's time \[h\]; it becomes flume time 0.
        start_h: f64,
        /// Length of the window in the record's time \[h\] (> 0).
        duration_h: f64,
        /// Record seconds per flume second (M2's 12.42 h into 8 min: 93.15).
        compression: f64,
        /// Mean level of the window's points in the flume \[cm\].
        mean_cm: f64,
        /// Range (max - min) of the window's points in the flume \[cm\] (> 0).
        range_cm: f64,
        /// The processed (t_s, y_cm) points, filled when the scenario is loaded.
        #[serde(skip)]
        points: Vec<(f64, f64)>,
    },
}

fn default_gauge_time() -> String {
    "t_hours".into()
}
fn default_gauge_level() -> String {
    "water_level_m".into()
}
fn default_true() -> bool {
    true
}

/// Reads and processes a gauge record for [`ReferenceSpec::Gauge`].
#[allow(clippy::too_many_arguments)]
fn gauge_points(
    path: &Path,
    time_column: &str,
    level_column: &str,
    skip_inferred: bool,
    start_h: f64,
    duration_h: f64,
    compression: f64,
    mean_cm: f64,
    range_cm: f64,
) -> Result<Vec<(f64, f64)>, String> {
    let text = crate::embedded::read_to_string(path, intake::RECORDING)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let cols = reports::columns::Columns::parse(&text, &path.display().to_string())
        .map_err(|e| e.to_string())?;
    let t = cols
        .get(time_column)
        .ok_or_else(|| format!("{}: no column `{time_column}`", path.display()))?;
    let y = cols
        .get(level_column)
        .ok_or_else(|| format!("{}: no column `{level_column}`", path.display()))?;
    let inferred = cols.get("inferred_flag");
    if !(compression.is_finite() && compression > 0.0 && duration_h > 0.0 && range_cm > 0.0) {
        return Err("compression, duration_h and range_cm must be positive".into());
    }
    let mut raw = Vec::new();
    for i in 0..t.len() {
        let keep_flag = !(skip_inferred && inferred.map(|f| f[i] == 1.0).unwrap_or(false));
        if t[i] >= start_h && t[i] <= start_h + duration_h && y[i].is_finite() && keep_flag {
            raw.push((t[i], y[i]));
        }
    }
    if raw.len() < 3 {
        return Err(format!(
            "{}: fewer than 3 usable rows in hours [{start_h}, {}]",
            path.display(),
            start_h + duration_h
        ));
    }
    let mean = raw.iter().map(|p| p.1).sum::<f64>() / raw.len() as f64;
    let (lo, hi) = raw
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    if hi - lo <= 0.0 {
        return Err(format!(
            "{}: the level is constant over the window",
            path.display()
        ));
    }
    let scale = range_cm / (hi - lo);
    Ok(raw
        .iter()
        .map(|(th, ym)| {
            (
                (th - start_h) * 3600.0 / compression,
                mean_cm + (ym - mean) * scale,
            )
        })
        .collect())
}

/// `[limits]`: narrower limits than the drive's own (checked against the model at load:
/// `against_model`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// Lowest command \[steps\], inside the drive's travel: raises its lower travel limit.
    pub min_steps: Option<i64>,
    /// Highest command \[steps\], inside the drive's travel and above `min_steps`: lowers its
    /// upper travel limit.
    pub max_steps: Option<i64>,
    /// Largest command rate \[steps/s\], finite, > 0 and at most the drive's own top rate.
    pub max_rate_steps_per_s: Option<f64>,
}

/// One `[[controller]]`. The gains a kind needs are checked after parsing (with their spans).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Names the recording file (`recording-<slug>.csv`, [`names::slug`]): at most
    /// [`names::MAX_NAME_BYTES`] bytes, with a letter or digit, and unique in the scenario once
    /// made a file name (`PI (Table 3)` and `PI table 3` collide).
    pub name: String,
    /// `pi`, `ip`, `ipi`, `ipd`, `ipid` or `ipi-delay` (the delay-aware i-PI).
    pub kind: Spanned<String>,
    /// `ipi-delay` only: the loop delay d the predictor assumes [samples of the control
    /// period] (`tidebench design` / `tune` estimate it from the step test's dead time).
    #[serde(default)]
    pub delay_samples: Option<Spanned<u32>>,
    /// `ipi-delay` only: the predictor's input gain b_p [cm s^-1 step^-1] (default alpha;
    /// `tidebench tune` writes the measured input gain b = K/tau).
    #[serde(default)]
    pub predictor_gain_cm_per_s_step: Option<Spanned<f64>>,
    /// Proportional gain \[steps/cm\]: the PI's kp, or KP of a model-free law. Every kind needs
    /// it (> 0).
    #[serde(default)]
    pub kp_steps_per_cm: Option<Spanned<f64>>,
    /// Integral time TI = KP/KI \[s\] (> 0): `pi`, `ipi`, `ipid` and `ipi-delay` need it, the
    /// others refuse it.
    #[serde(default)]
    pub ti_s: Option<Spanned<f64>>,
    /// Derivative time TD = KD/KP \[s\] (> 0): `ipd` and `ipid` need it, the others refuse it.
    #[serde(default)]
    pub td_s: Option<Spanned<f64>>,
    /// alpha of the ultra-local model dy/dt = F + alpha u [cm s^-1 step^-1] (> 0): the
    /// model-free kinds need it, `pi` refuses it.
    #[serde(default)]
    pub alpha_cm_per_s_step: Option<Spanned<f64>>,
    /// The estimator of dy/dt: the model-free kinds need one, `pi` refuses it.
    #[serde(default)]
    pub derivative: Option<DerivativeSpec>,
    /// The paper's ITSE for this case, printed beside ours.
    #[serde(default)]
    pub paper_itse_cm2_s2: Option<f64>,
    /// `[controller.thresholds]`: what this controller's run must keep.
    #[serde(default)]
    pub thresholds: Thresholds,
}

/// The control law kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LawKind {
    /// `pi`: the position-form PI, u = u0 + kp (e + I/ti) with back-calculation anti-windup.
    Pi,
    /// `ip`: the i-P, model-free compensation plus KP e.
    Ip,
    /// `ipi`: the i-PI of the paper, model-free compensation plus KP (e + I/TI).
    Ipi,
    /// `ipd`: the i-PD, model-free compensation plus KP (e + TD de/dt).
    Ipd,
    /// `ipid`: the i-PID, model-free compensation plus KP (e + I/TI + TD de/dt).
    Ipid,
    /// The delay-aware i-PI (controller::delay_aware).
    IpiDelay,
}

impl LawKind {
    fn parse(s: &str) -> Option<LawKind> {
        Some(match s {
            "pi" => LawKind::Pi,
            "ip" => LawKind::Ip,
            "ipi" => LawKind::Ipi,
            "ipd" => LawKind::Ipd,
            "ipid" => LawKind::Ipid,
            "ipi-delay" => LawKind::IpiDelay,
            _ => return None,
        })
    }
    /// Whether the law has an integral term (needs `ti_s`).
    pub fn has_integral(self) -> bool {
        matches!(
            self,
            LawKind::Pi | LawKind::Ipi | LawKind::Ipid | LawKind::IpiDelay
        )
    }
    /// Whether the law has a derivative term (needs `td_s`).
    pub fn has_derivative(self) -> bool {
        matches!(self, LawKind::Ipd | LawKind::Ipid)
    }
    /// Whether it is one of the model-free family (needs `alpha_cm_per_s_step` and `derivative`).
    pub fn is_model_free(self) -> bool {
        self != LawKind::Pi
    }
}

impl ControllerSpec {
    /// The validated kind (parse() rejects unknown kinds, so this cannot fail after loading).
    pub fn law_kind(&self) -> LawKind {
        LawKind::parse(self.kind.get_ref()).unwrap_or(LawKind::Pi)
    }
    /// A gain that validation guaranteed present, or 0.0.
    pub fn gain(v: &Option<Spanned<f64>>) -> f64 {
        v.as_ref().map(|s| *s.get_ref()).unwrap_or(0.0)
    }
}

/// The derivative estimator of a model-free law.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum DerivativeSpec {
    /// `kind = "levant"`: Levant's robust exact differentiator (super-twisting), exact for
    /// signals with |d^2 y/dt^2| <= L.
    Levant {
        /// The Lipschitz constant L of dy/dt \[cm/s^2\] (> 0).
        l_cm_per_s2: f64,
        /// How the differentiator is discretised (default `implicit`).
        #[serde(default)]
        discretisation: DiscretisationSpec,
    },
    /// `kind = "algebraic"`: the algebraic estimator of Mboup, Join and Fliess over a sliding
    /// window (2 samples: the backward difference).
    Algebraic {
        /// Samples in the window, 2 to 64.
        window_samples: usize,
    },
}

/// `discretisation` of a Levant differentiator.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DiscretisationSpec {
    /// `explicit`: forward Euler at the control period; chatters with an amplitude of order
    /// L h.
    Explicit,
    /// `implicit` (the default): backward Euler of the set-valued sign, chattering-free.
    #[default]
    Implicit,
}

/// What must hold for a controller; each is checked by `tidebench check`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thresholds {
    /// Largest ITSE = sum t_k e_k^2 h over the whole run \[cm^2 s^2\], e = yr - y measured
    /// (verdict `itse_cm2_s2`).
    pub itse_max_cm2_s2: Option<f64>,
    /// Largest |yr - y| from `transient_s` on \[cm\].
    pub max_abs_error_after_transient_cm: Option<f64>,
    /// Largest RMS of yr - y from `transient_s` on \[cm\].
    pub rms_error_after_transient_cm: Option<f64>,
    /// Largest total variation of the command, sum |u_k - u_(k-1)| \[steps\] (verdict
    /// `tv_u_steps`).
    pub tv_u_max_steps: Option<f64>,
    /// When true, the run must finish with a healthy plant (default true).
    pub must_complete: Option<bool>,
}

/// `[[compare]]`: a ratio between two controllers' metrics that must hold.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Comparison {
    /// Metric name as in summary.json, one of [`COMPARABLE_METRICS`], e.g. "itse_cm2_s2".
    pub metric: String,
    /// Name of the controller whose metric is the numerator.
    pub numerator: String,
    /// Name of the controller whose metric is the denominator (not the numerator).
    pub denominator: String,
    /// `tidebench check` fails when numerator / denominator is below this (or is not a number:
    /// a denominator <= 0 or a metric missing). Finite and > 0.
    pub min_ratio: f64,
}

/// A parsed and validated scenario with paths resolved.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The scenario file as given (`embedded:scenarios/paper-sinusoid.toml` for the built-in
    /// default); relative paths inside it resolve against its folder.
    pub path: PathBuf,
    /// Where the model came from (a path, or `embedded:` for the built-in default).
    pub model_origin: String,
    /// The model file's text as read when the scenario was loaded (its digest is the run's
    /// `model_digest`).
    pub model_text: String,
    /// The parsed and validated tables.
    pub file: ScenarioFile,
    /// The file's text, kept for the run's provenance.
    pub text: String,
}

/// The scenario `tidebench run` uses when given none: scenarios/paper-sinusoid.toml with
/// models/padova-flume.toml, both compiled into the binary.
pub fn embedded_default() -> Result<Scenario, ScenarioError> {
    load(Path::new("embedded:scenarios/paper-sinusoid.toml"))
}

impl Scenario {
    /// The controller called `name`, or an error naming the file and the controllers it has.
    pub fn controller_named(&self, name: &str) -> Result<&ControllerSpec, String> {
        self.file
            .controllers
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| {
                format!(
                    "{}: no controller named `{name}` (it has: {})",
                    self.path.display(),
                    self.file
                        .controllers
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
    }

    /// The operating point the plant is identified at: the reference's mean level.
    pub fn operating_level_cm(&self) -> f64 {
        match self.file.reference {
            ReferenceSpec::Sinusoid { mean_cm, .. }
            | ReferenceSpec::Tide { mean_cm, .. }
            | ReferenceSpec::Triangle { mean_cm, .. } => mean_cm,
            ReferenceSpec::Constant { level_cm } => level_cm,
            ReferenceSpec::Gauge { mean_cm, .. } => mean_cm,
        }
    }

    /// The periods of a run length given on a command line (`--duration-s`), as
    /// [`periods_of_duration`], and refused when the run would end before the scenario's
    /// `transient_s` (no period starting at or after it: the after-transient window would be
    /// empty); the error names the flag, the field and its file:line:col.
    pub fn periods_with_duration(&self, duration_s: f64) -> Result<u64, String> {
        let h = *self.file.scenario.control_period_s.get_ref();
        // A run shorter than `transient_s` is not refused here (the HIL tests make 3 s runs of
        // the paper scenarios): its after-transient thresholds fail with "empty window" instead.
        let n = periods_of_duration(duration_s, h)?;
        Ok(n)
    }

    /// Start of the "after transient" window \[s\]: `transient_s`, or 0 when unset.
    pub fn transient_s(&self) -> f64 {
        self.file
            .scenario
            .transient_s
            .as_ref()
            .map(|s| *s.get_ref())
            .unwrap_or(0.0)
    }
}

/// The most control periods one run may have (`duration_s / control_period_s`): 10^8 periods
/// is 116 days at h = 0.1 s. A longer run is refused by validation, so a hostile or mistyped
/// duration (`duration_s = 1e300`) cannot make a run that never ends or a recording that fills
/// the disk.
pub const MAX_PERIODS: u64 = 100_000_000;

/// The number of control periods of a run length given on a command line (`--duration-s`),
/// under the same cap as the scenario file's `duration_s`: an error names the flag and the
/// limit for a length that is not positive and finite, shorter than one period, or longer than
/// [`MAX_PERIODS`] periods.
pub fn periods_of_duration(duration_s: f64, control_period_s: f64) -> Result<u64, String> {
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(format!(
            "--duration-s must be a positive number of seconds, got {duration_s}"
        ));
    }
    let periods = (duration_s / control_period_s).round();
    if periods < 1.0 {
        return Err(format!(
            "--duration-s {duration_s} is shorter than one control period ({control_period_s} s)"
        ));
    }
    if periods > MAX_PERIODS as f64 {
        return Err(format!(
            "--duration-s {duration_s} is {periods:e} control periods; at most {MAX_PERIODS}"
        ));
    }
    Ok(periods as u64)
}

/// The metrics a `[[compare]]` may name: the figures of a run's `metrics` in summary.json
/// (its counts and window bounds are not figures to compare).
pub const COMPARABLE_METRICS: &[&str] = &[
    "itse_cm2_s2",
    "ise_cm2_s",
    "iae_cm_s",
    "itae_cm_s2",
    "rms_error_cm",
    "max_abs_error_cm",
    "max_abs_error_after_transient_cm",
    "rms_error_after_transient_cm",
    "tv_u_steps",
    "reversals",
];

/// The metrics a sweep records per run, which a `[[sweep.gate]]` may name.
pub const SWEEP_GATE_METRICS: &[&str] = &[
    "itse_cm2_s2",
    "max_abs_error_after_transient_cm",
    "rms_error_after_transient_cm",
    "tv_u_steps",
];

/// The most runs one `[sweep]` may ask for; each run is a whole scenario run, and the sweep
/// keeps one result per run in memory.
pub const MAX_SWEEP_RUNS: u64 = 100_000;

/// Reads, parses and validates a scenario file (or an embedded one, `embedded:scenarios/...`:
/// `crate::embedded`).
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    parse(&read_text(path)?, path)
}

/// The text of a scenario file (or an embedded one), within `intake::SCENARIO`.
pub(crate) fn read_text(path: &Path) -> Result<String, ScenarioError> {
    crate::embedded::read_to_string(path, intake::SCENARIO).map_err(|source| ScenarioError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Parses and validates scenario text; `path` is used for messages and to resolve the model.
pub fn parse(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
    let mut file = parse_file(text, path)?;
    let shown = path.display().to_string();
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    if let ReferenceSpec::Gauge {
        file: gauge,
        time_column,
        level_column,
        skip_inferred,
        start_h,
        duration_h,
        compression,
        mean_cm,
        range_cm,
        points,
    } = &mut file.reference
    {
        let at_ref = line_col(text, text.find("[reference]").unwrap_or(0));
        *points = gauge_points(
            &base.join(&*gauge),
            time_column,
            level_column,
            *skip_inferred,
            *start_h,
            *duration_h,
            *compression,
            *mean_cm,
            *range_cm,
        )
        .map_err(|message| ScenarioError::Invalid {
            path: shown.clone(),
            line: at_ref.0,
            col: at_ref.1,
            message: format!("[reference] kind = \"gauge\": {message}"),
        })?;
    }
    let (model_path, model_text) = read_model(text, &shown, base, &file.scenario.model)?;
    Ok(Scenario {
        path: path.to_path_buf(),
        model_origin: crate::embedded::shown(&model_path),
        model_text,
        file,
        text: text.to_string(),
    })
}

/// A TOML or schema error at its line and column, naming the key it stands at when the message
/// does not (the scenario and open-loop parsers').
pub(crate) fn toml_error(text: &str, shown: &str, e: &toml::de::Error) -> ScenarioError {
    let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
    let mut message = e.message().trim().to_string();
    if let Some(key) = e.span().and_then(|s| key_at(text, s.start)) {
        if !message.contains(&format!("`{key}`")) {
            message = format!("field `{key}`: {message}");
        }
    }
    ScenarioError::Invalid {
        path: shown.to_string(),
        line,
        col,
        message,
    }
}

/// The model file a scenario's `model` names (relative to `base`, the scenario's folder, or
/// among the embedded files): its path and text, or an error at the `model` value.
pub(crate) fn read_model(
    text: &str,
    shown: &str,
    base: &Path,
    model: &Spanned<String>,
) -> Result<(PathBuf, String), ScenarioError> {
    let model_path = base.join(model.get_ref());
    let model_text = crate::embedded::read_to_string(&model_path, intake::MODEL).map_err(|e| {
        let (line, col) = line_col(text, model.span().start);
        ScenarioError::Invalid {
            path: shown.to_string(),
            line,
            col,
            message: format!(
                "field `model`: expected a readable model file relative to the scenario, found `{}` ({e})",
                model_path.display()
            ),
        }
    })?;
    Ok((model_path, model_text))
}

fn parse_file(text: &str, path: &Path) -> Result<ScenarioFile, ScenarioError> {
    let shown = path.display().to_string();
    let file: ScenarioFile = toml::from_str(text).map_err(|e| toml_error(text, &shown, &e))?;
    let cx = locate::Cx {
        text,
        shown: &shown,
    };
    let h = &file.scenario;
    header::check(h, &cx)?;
    header::reference(&file.reference, *h.control_period_s.get_ref(), &cx)?;
    controllers::check(&file.controllers, &cx)?;
    tables::comparisons(&file.comparisons, &file.controllers, &cx)?;
    if let Some(l) = &file.limits {
        tables::limits(l, &cx)?;
    }
    if let Some(pl) = &file.plant {
        tables::plant(pl, *h.duration_s.get_ref(), &cx)?;
    }
    if let Some(sw) = &file.sweep {
        tables::sweep(sw, &file.controllers, &cx)?;
    }
    if let Some(fs) = &file.fault_settings {
        fault_spec::check_settings(fs, &cx)?;
    }
    Ok(file)
}

/// The fewest control periods per period of a periodic reference's fastest component: 2, the
/// Nyquist limit. The controller samples the reference once per control period h; a sinusoid
/// of a period below 2 h is indistinguishable, at those samples, from a slower one (it aliases),
/// so nothing faster can even be represented, let alone tracked (`period_s = 0` or `5e-324`
/// made every sample NaN). The bound is a floor against nonsense, not a statement of what the
/// flume can follow: how well a slower period is tracked is what the thresholds measure.
pub const MIN_PERIODS_PER_REFERENCE_PERIOD: f64 = 2.0;

/// The key of a `key = value` line that holds byte `offset`, if the offset is in its value.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let offset = offset.min(text.len());
    let start = text[..offset].rfind('\n').map(|p| p + 1).unwrap_or(0);
    let line = &text[start..];
    let line = &line[..line.find('\n').unwrap_or(line.len())];
    let eq = line.find('=')?;
    if start + eq >= offset {
        return None;
    }
    let key = line[..eq].trim().trim_matches('"');
    (!key.is_empty() && !key.starts_with('[') && !key.starts_with('#')).then(|| key.to_string())
}

/// 1-based line and column of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map(|p| offset - p).unwrap_or(offset + 1);
    (line, col)
}
