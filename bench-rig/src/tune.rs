//! `tidebench tune`: identification experiment, FOPDT with its uncertainty, and the PI and
//! i-PI parameters it gives, written as a scenario file that `tidebench check` runs.
//!
//! The experiment is the step test of [`crate::identify`] repeated `repeats` times with
//! independent probe-noise seeds (scenario seed + i); the FOPDT parameters are reported as the
//! mean and the sample standard deviation over the repeats (the spread a lab would see
//! repeating the test; on the emulator it is the noise's share of the uncertainty, not the
//! model-structure error, which the fit rms shows).
//!
//! From the mean model:
//! * PI, SIMC (Skogestad 2003) with `tau_c = max(tau, 10 theta)/4` (as `tidebench design`) and
//!   AMIGO (Åström & Hägglund 2006): [`controller::tuning::simc_pi`], [`amigo_pi`];
//! * i-PI by the documented rule ([`controller::tuning::ipi_from_rule`]): alpha from the
//!   measured input gain b = K/tau, KP and TI from the critically damped target error dynamics,
//!   Levant's L from the measured noise; L is then raised, if needed, to twice the largest
//!   curvature |d^2 yr/dt^2| of the scenario's reference, the condition for Levant's
//!   differentiator to stay exact on the trajectory it is asked to follow (Levant 1998: exact
//!   for signals with |d^2 y/dt^2| <= L);
//! * the delay-aware i-PI ([`controller::delay_aware`]) when the dead time rounds to at least
//!   one control period (theta >= h/2): delay `d = round(theta/h)` samples, the same rule with
//!   only the residual `|theta - d h|` as dead time (the predictor removes the rest).
//!
//! Thresholds of the tuned controllers are the base scenario's (its first PI's for the AMIGO
//! PI, its first model-free controller's that must complete for the i-PIs), so `tidebench
//! check` on the tuned file asks the retuned controllers to do what the foundation's had to.
//! The SIMC PI only has to complete (its `tau_c` is the conservative one of `tidebench design`).

use crate::design::{ipi_rule, IpiDesign};
use crate::identify::{self, Identification, StepTest};
use crate::scenario::{ControllerSpec, LawKind, PlantScale, Scenario, Thresholds};
use crate::summary::{plant_for, BenchError};
use controller::pi::PiGains;
use controller::reference::Reference;
use controller::tuning::{amigo_pi, simc_pi, Fopdt};
use plant_emulator::{Fidelity, Plant};
use serde::Serialize;
use std::path::{Component, Path, PathBuf};
use wire::Seconds;

/// Mean and sample standard deviation over the repeated experiments.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Estimate {
    /// Mean over the repeats.
    pub mean: f64,
    /// Sample standard deviation over the repeats (n - 1 in the denominator; 0 for one).
    pub std: f64,
}

impl Estimate {
    fn of(v: &[f64]) -> Estimate {
        let n = v.len().max(1) as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = if v.len() > 1 {
            v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        Estimate {
            mean,
            std: var.sqrt(),
        }
    }
}

/// The identified FOPDT with its uncertainty.
#[derive(Clone, Debug, Serialize)]
pub struct FopdtEstimate {
    /// Static gain K \[cm/step\].
    pub gain_cm_per_step: Estimate,
    /// Time constant tau \[s\].
    pub tau_s: Estimate,
    /// Dead time theta \[s\].
    pub delay_s: Estimate,
    /// Input gain b = K/tau of each repeat [cm s^-1 step^-1].
    pub input_gain_cm_per_s_step: Estimate,
    /// Probe noise sigma over each hold \[cm\].
    pub noise_sigma_cm: Estimate,
    /// RMS of each fit's residual \[cm\].
    pub fit_rms_cm: Estimate,
    /// Closed loop before each hold until the level settled (0 for a plant started at rest).
    pub settle_s: Estimate,
    /// Samples lost or unusable over every hold and record.
    pub lost_samples: u64,
    /// Step tests made.
    pub repeats: u32,
    /// Their command step \[steps\].
    pub step_steps: i64,
    /// The operating level they were made at \[cm\].
    pub level_cm: f64,
    /// Where and how the step tests ran.
    pub experiment: String,
}

/// Everything `tune` proposes.
#[derive(Clone, Debug, Serialize)]
pub struct Tuning {
    /// The identified model with its spread.
    pub fopdt: FopdtEstimate,
    /// The scenario's control period \[s\].
    pub h_s: f64,
    /// PI by SIMC with tau_c = max(tau, 10 theta)/4.
    pub simc: Gains,
    /// PI by AMIGO.
    pub amigo: Gains,
    /// i-PI by the rule, on the mean model with its full dead time (its own Levant gain; the
    /// one written is [`Tuning::levant_l_cm_per_s2`]).
    pub ipi: IpiDesign,
    /// Largest |d^2 yr/dt^2| of the reference over the run \[cm/s^2\].
    pub reference_curvature_cm_per_s2: f64,
    /// The Levant gain written (the rule's, or twice the curvature if larger).
    pub levant_l_cm_per_s2: f64,
    /// Samples of delay d = round(theta/h).
    pub delay_samples: u32,
    /// The delay-aware i-PI design (None when d = 0).
    pub ipi_delay: Option<IpiDesign>,
}

/// PI gains, serialisable.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Gains {
    /// Proportional gain kp \[steps/cm\].
    pub kp_steps_per_cm: f64,
    /// Integral time ti = kp/ki \[s\].
    pub ti_s: f64,
}

impl From<PiGains> for Gains {
    fn from(g: PiGains) -> Gains {
        Gains {
            kp_steps_per_cm: g.kp_steps_per_cm,
            ti_s: g.ti_s,
        }
    }
}

/// The scenario with extra `[[plant.scale]]` entries (the `--scale` flags).
pub fn with_scales(sc: &Scenario, scales: &[PlantScale]) -> Scenario {
    let mut s = sc.clone();
    let plant = s.file.plant.get_or_insert_with(Default::default);
    plant.scale.extend(scales.iter().cloned());
    s
}

/// Parses `component.field=factor` (a `--scale` flag).
pub fn parse_scale(s: &str) -> Result<PlantScale, String> {
    let (name, factor) = s
        .split_once('=')
        .ok_or_else(|| format!("--scale `{s}`: expected component.field=factor"))?;
    let (component, field) = name
        .split_once('.')
        .ok_or_else(|| format!("--scale `{s}`: expected component.field=factor"))?;
    let factor: f64 = factor
        .trim()
        .parse()
        .map_err(|_| format!("--scale `{s}`: factor `{factor}` is not a number"))?;
    if !(factor.is_finite() && factor > 0.0) {
        return Err(format!("--scale `{s}`: expected a finite factor > 0"));
    }
    Ok(PlantScale {
        component: component.trim().into(),
        field: field.trim().into(),
        factor,
    })
}

/// Runs the repeated step test on the scenario's plant (its `[plant]` changes included), in
/// process, each repeat from rest at the operating level.
pub fn identify_repeated(
    sc: &Scenario,
    plant: &Plant,
    repeats: u32,
) -> Result<(FopdtEstimate, Vec<Identification>), BenchError> {
    let sensor = sc.file.scenario.controlled_sensor.get_ref();
    let idx = plant
        .sensors()
        .iter()
        .position(|c| &c.name == sensor)
        .ok_or_else(|| {
            BenchError::Model(format!("controlled_sensor `{sensor}` is not a sensor"))
        })?;
    let h = Seconds(*sc.file.scenario.control_period_s.get_ref());
    let reduced = plant.with_fidelity(Fidelity::Reduced);
    let repeats = repeats.max(1);
    let mut ids = Vec::with_capacity(repeats as usize);
    for i in 0..repeats {
        let seed = sc.file.scenario.seed.wrapping_add(i as u64);
        let test = StepTest::at(&reduced, sc.operating_level_cm(), seed, h);
        ids.push(identify::step_test(&reduced, idx, &test).map_err(BenchError::Model)?);
    }
    let est = estimate(&ids, sc.operating_level_cm(), IN_PROCESS)?;
    Ok((est, ids))
}

/// How [`identify_repeated`]'s experiments were made (the tuned file's header says it).
pub const IN_PROCESS: &str = "in process, on the emulated plant at rest";

/// Mean and spread of repeated identifications; `experiment` says how they were made.
pub fn estimate(
    ids: &[Identification],
    level_cm: f64,
    experiment: &str,
) -> Result<FopdtEstimate, BenchError> {
    let first = ids
        .first()
        .ok_or_else(|| BenchError::Model("no step test to estimate from".into()))?;
    let col = |f: fn(&Identification) -> f64| Estimate::of(&ids.iter().map(f).collect::<Vec<_>>());
    Ok(FopdtEstimate {
        gain_cm_per_step: col(|i| i.gain_cm_per_step),
        tau_s: col(|i| i.tau_s),
        delay_s: col(|i| i.delay_s),
        input_gain_cm_per_s_step: col(|i| i.input_gain_cm_per_s_step),
        noise_sigma_cm: col(|i| i.noise_sigma_cm),
        fit_rms_cm: col(|i| i.fit_rms_cm),
        settle_s: col(|i| i.settle_s),
        lost_samples: ids.iter().map(|i| i.lost_samples).sum(),
        repeats: ids.len() as u32,
        step_steps: first.step_steps,
        level_cm,
        experiment: experiment.to_string(),
    })
}

/// Largest |d^2 yr/dt^2| of the scenario's reference, from its exact derivative differenced
/// over the control period \[cm/s^2\].
pub fn reference_curvature(sc: &Scenario) -> Result<f64, BenchError> {
    let r = crate::laws::build_reference(&sc.file.reference).map_err(BenchError::Model)?;
    let h = *sc.file.scenario.control_period_s.get_ref();
    let n = (*sc.file.scenario.duration_s.get_ref() / h).round() as u64;
    let mut prev = r.sample(Seconds(0.0)).dy_cm_per_s;
    let mut worst: f64 = 0.0;
    for k in 1..=n {
        let d = r.sample(Seconds(k as f64 * h)).dy_cm_per_s;
        worst = worst.max(((d - prev) / h).abs());
        prev = d;
    }
    Ok(worst)
}

/// Identifies the scenario's plant and applies the tuning rules (module doc).
pub fn tune(sc: &Scenario, repeats: u32) -> Result<Tuning, BenchError> {
    let plant = plant_for(sc, None)?;
    let (est, ids) = identify_repeated(sc, &plant, repeats)?;
    design(sc, &plant, est, &ids[0])
}

/// The tuning rules (module doc) applied to an identification, however it was made; `first`
/// is one of its step tests (for u0 and the step size).
pub fn design(
    sc: &Scenario,
    plant: &Plant,
    est: FopdtEstimate,
    first: &Identification,
) -> Result<Tuning, BenchError> {
    let h = *sc.file.scenario.control_period_s.get_ref();
    let rate = crate::run::limits_for(sc, plant).max_rate_steps_per_s;
    let mean = Identification {
        gain_cm_per_step: est.gain_cm_per_step.mean,
        tau_s: est.tau_s.mean,
        delay_s: est.delay_s.mean,
        input_gain_cm_per_s_step: est.input_gain_cm_per_s_step.mean,
        noise_sigma_cm: est.noise_sigma_cm.mean,
        fit_rms_cm: est.fit_rms_cm.mean,
        ..*first
    };
    let f = Fopdt {
        gain_cm_per_step: mean.gain_cm_per_step,
        tau_s: mean.tau_s,
        delay_s: mean.delay_s,
    };
    let simc = simc_pi(&f, f.tau_s.max(10.0 * f.delay_s) / 4.0);
    let amigo = amigo_pi(&f);
    let ipi = ipi_rule(&mean, h, rate).map_err(BenchError::Model)?;
    let curvature = reference_curvature(sc)?;
    let l = ipi.levant_l_cm_per_s2.max(2.0 * curvature);
    let d = (mean.delay_s / h).round().max(0.0) as u32;
    let d = d.min(controller::delay_aware::MAX_DELAY_SAMPLES);
    let ipi_delay = if d > 0 {
        let residual = Identification {
            delay_s: (mean.delay_s - d as f64 * h).abs(),
            ..mean
        };
        Some(ipi_rule(&residual, h, rate).map_err(BenchError::Model)?)
    } else {
        None
    };
    Ok(Tuning {
        fopdt: est,
        h_s: h,
        simc: simc.into(),
        amigo: amigo.into(),
        ipi,
        reference_curvature_cm_per_s2: curvature,
        levant_l_cm_per_s2: l,
        delay_samples: d,
        ipi_delay,
    })
}

/// Names of the controllers a tuned scenario holds: the SIMC PI (it only has to complete).
pub const SIMC_NAME: &str = "PI (SIMC, tuned)";
/// The AMIGO PI (held to the base scenario's first PI's thresholds).
pub const AMIGO_NAME: &str = "PI (AMIGO, tuned)";
/// The i-PI by the rule (held to the base scenario's model-free thresholds).
pub const IPI_NAME: &str = "i-PI (tuned)";
/// The delay-aware i-PI, written only when the dead time is at least half a control period
/// (d = round(theta/h) > 0).
pub const IPI_DELAY_NAME: &str = "i-PI delay-aware (tuned)";

fn thresholds_of(sc: &Scenario, pick: fn(&ControllerSpec) -> bool) -> Thresholds {
    sc.file
        .controllers
        .iter()
        .find(|c| pick(c))
        .map(|c| c.thresholds.clone())
        .unwrap_or_default()
}

fn thresholds_table(t: &Thresholds) -> toml::Table {
    let mut m = toml::Table::new();
    let mut put = |k: &str, v: Option<f64>| {
        if let Some(v) = v {
            m.insert(k.into(), toml::Value::Float(v));
        }
    };
    put("itse_max_cm2_s2", t.itse_max_cm2_s2);
    put(
        "max_abs_error_after_transient_cm",
        t.max_abs_error_after_transient_cm,
    );
    put(
        "rms_error_after_transient_cm",
        t.rms_error_after_transient_cm,
    );
    put("tv_u_max_steps", t.tv_u_max_steps);
    if let Some(b) = t.must_complete {
        m.insert("must_complete".into(), toml::Value::Boolean(b));
    }
    m
}

/// `to` expressed relative to directory `from` (both made absolute against the current
/// directory; no symlink resolution).
pub fn relative_path(to: &Path, from: &Path) -> PathBuf {
    let abs = |p: &Path| -> Vec<String> {
        let full = if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_default().join(p)
        };
        let mut out: Vec<String> = Vec::new();
        for c in full.components() {
            match c {
                Component::ParentDir => {
                    out.pop();
                }
                Component::Normal(s) => out.push(s.to_string_lossy().into_owned()),
                _ => {}
            }
        }
        out
    };
    let (t, f) = (abs(to), abs(from));
    let common = t.iter().zip(&f).take_while(|(a, b)| a == b).count();
    let mut p = PathBuf::new();
    for _ in common..f.len() {
        p.push("..");
    }
    for s in &t[common..] {
        p.push(s);
    }
    p
}

fn float(v: f64) -> toml::Value {
    // Four significant digits: what the identification can support.
    toml::Value::Float(format!("{v:.4e}").parse().unwrap_or(v))
}

/// The tuned scenario: the base scenario's header, reference, limits and `[plant]` (with the
/// model and any gauge file re-pointed relative to `out`), and the tuned controllers.
pub fn tuned_scenario_text(
    sc: &Scenario,
    t: &Tuning,
    out: &Path,
    command: &str,
) -> Result<String, BenchError> {
    let mut doc: toml::Table = toml::from_str(&sc.text)
        .map_err(|e| BenchError::Model(format!("{}: cannot re-read: {e}", sc.path.display())))?;
    doc.remove("controller");
    doc.remove("compare");
    doc.remove("sweep");
    let base = sc.path.parent().unwrap_or_else(|| Path::new("."));
    let out_dir = out.parent().unwrap_or_else(|| Path::new("."));
    let rel = |p: &str| relative_path(&base.join(p), out_dir).display().to_string();
    if let Some(toml::Value::Table(h)) = doc.get_mut("scenario") {
        let name = h
            .get("name")
            .and_then(|v| v.as_str())
            .unwrap_or("scenario")
            .to_string();
        h.insert("name".into(), toml::Value::String(format!("{name}-tuned")));
        h.insert(
            "description".into(),
            toml::Value::String(format!("controllers tuned by `{command}`")),
        );
        h.insert(
            "model".into(),
            toml::Value::String(rel(sc.file.scenario.model.get_ref())),
        );
    }
    if let Some(toml::Value::Table(r)) = doc.get_mut("reference") {
        if let Some(file) = r.get("file").and_then(|v| v.as_str()).map(str::to_string) {
            r.insert("file".into(), toml::Value::String(rel(&file)));
        }
    }
    if let Some(pl) = &sc.file.plant {
        let mut p = toml::Table::new();
        if !pl.sensor_delay_s.is_empty() {
            let mut d = toml::Table::new();
            for (k, v) in &pl.sensor_delay_s {
                d.insert(k.clone(), toml::Value::Float(*v));
            }
            p.insert("sensor_delay_s".into(), toml::Value::Table(d));
        }
        if !pl.scale.is_empty() {
            let arr = pl
                .scale
                .iter()
                .map(|s| {
                    let mut m = toml::Table::new();
                    m.insert("component".into(), toml::Value::String(s.component.clone()));
                    m.insert("field".into(), toml::Value::String(s.field.clone()));
                    m.insert("factor".into(), toml::Value::Float(s.factor));
                    toml::Value::Table(m)
                })
                .collect();
            p.insert("scale".into(), toml::Value::Array(arr));
        }
        doc.insert("plant".into(), toml::Value::Table(p));
    }
    let pi_th = thresholds_of(sc, |c| c.law_kind() == LawKind::Pi);
    let ipi_th = thresholds_of(sc, |c| {
        c.law_kind().is_model_free() && c.thresholds.must_complete != Some(false)
    });
    let levant = |l: f64| {
        let mut m = toml::Table::new();
        m.insert("kind".into(), toml::Value::String("levant".into()));
        m.insert("l_cm_per_s2".into(), float(l));
        m.insert(
            "discretisation".into(),
            toml::Value::String("implicit".into()),
        );
        toml::Value::Table(m)
    };
    let mut ctrls = Vec::new();
    // SIMC with tau_c = max(tau, 10 theta)/4 is the conservative rule `tidebench design`
    // prints; it must complete but is not held to the base PI's tracking gates (docs/tuning.md
    // shows where it lands). AMIGO is.
    let none = Thresholds::default();
    for (name, g, th) in [(SIMC_NAME, t.simc, &none), (AMIGO_NAME, t.amigo, &pi_th)] {
        let mut m = toml::Table::new();
        m.insert("name".into(), toml::Value::String(name.into()));
        m.insert("kind".into(), toml::Value::String("pi".into()));
        m.insert("kp_steps_per_cm".into(), float(g.kp_steps_per_cm));
        m.insert("ti_s".into(), float(g.ti_s));
        m.insert(
            "thresholds".into(),
            toml::Value::Table(thresholds_table(th)),
        );
        ctrls.push(toml::Value::Table(m));
    }
    let ipi_entry = |name: &str, kind: &str, d: &IpiDesign, delay: Option<u32>| {
        let mut m = toml::Table::new();
        m.insert("name".into(), toml::Value::String(name.into()));
        m.insert("kind".into(), toml::Value::String(kind.into()));
        m.insert("alpha_cm_per_s_step".into(), float(d.alpha_cm_per_s_step));
        m.insert("kp_steps_per_cm".into(), float(d.kp_steps_per_cm));
        m.insert("ti_s".into(), float(d.ti_s));
        if let Some(ds) = delay {
            m.insert("delay_samples".into(), toml::Value::Integer(ds as i64));
            m.insert(
                "predictor_gain_cm_per_s_step".into(),
                float(t.fopdt.input_gain_cm_per_s_step.mean),
            );
        }
        m.insert(
            "derivative".into(),
            levant(
                d.levant_l_cm_per_s2
                    .max(2.0 * t.reference_curvature_cm_per_s2),
            ),
        );
        m.insert(
            "thresholds".into(),
            toml::Value::Table(thresholds_table(&ipi_th)),
        );
        toml::Value::Table(m)
    };
    ctrls.push(ipi_entry(IPI_NAME, "ipi", &t.ipi, None));
    if let Some(dd) = &t.ipi_delay {
        ctrls.push(ipi_entry(
            IPI_DELAY_NAME,
            "ipi-delay",
            dd,
            Some(t.delay_samples),
        ));
    }
    doc.insert("controller".into(), toml::Value::Array(ctrls));
    let body = toml::to_string(&doc)
        .map_err(|e| BenchError::Model(format!("cannot write the tuned scenario: {e}")))?;
    let f = &t.fopdt;
    Ok(format!(
        "# Written by `{command}` (bench-rig/src/tune.rs); do not edit by hand, re-run it.\n\
         # Identification: {} step tests of {} steps at {} cm, h = {} s (mean +- sample std):\n\
         #   K = {:.4e} +- {:.1e} cm/step, tau = {:.2} +- {:.2} s, theta = {:.2} +- {:.2} s,\n\
         #   b = K/tau = {:.4e} +- {:.1e} cm/(s step), noise sigma = {:.4} cm, fit rms = {:.4} cm\n\
         #   delay estimate d = round(theta/h) = {} samples; reference curvature {:.3e} cm/s^2\n\
         #   experiment: {}; {}\n\n{body}",
        f.repeats,
        f.step_steps,
        f.level_cm,
        t.h_s,
        f.gain_cm_per_step.mean,
        f.gain_cm_per_step.std,
        f.tau_s.mean,
        f.tau_s.std,
        f.delay_s.mean,
        f.delay_s.std,
        f.input_gain_cm_per_s_step.mean,
        f.input_gain_cm_per_s_step.std,
        f.noise_sigma_cm.mean,
        f.fit_rms_cm.mean,
        t.delay_samples,
        t.reference_curvature_cm_per_s2,
        f.experiment,
        approach_line(f),
    ))
}

/// The closed-loop approach and the lost samples, in one line.
fn approach_line(f: &FopdtEstimate) -> String {
    let settle = if f.settle_s.mean > 0.0 {
        format!(
            "settled in closed loop in {:.1} +- {:.1} s before each hold",
            f.settle_s.mean, f.settle_s.std
        )
    } else {
        "started at rest".to_string()
    };
    format!(
        "{settle}; {} sample(s) lost over the holds and records",
        f.lost_samples
    )
}

/// A human-readable account of a tuning (what `tidebench tune` prints).
pub fn describe(t: &Tuning) -> String {
    let f = &t.fopdt;
    let mut s = format!(
        "FOPDT ({} step tests, mean +- std): K = {:.4e} +- {:.1e} cm/step, tau = {:.2} +- {:.2} s, \
         theta = {:.2} +- {:.2} s, b = {:.4e} +- {:.1e} cm/(s step), sigma = {:.4} cm\n\
         experiment: {}; {}\n\
         delay estimate d = round(theta/h) = {} samples (h = {} s)\n\
         PI, SIMC: kp_steps_per_cm = {:.4e}, ti_s = {:.2}\n\
         PI, AMIGO: kp_steps_per_cm = {:.4e}, ti_s = {:.2}\n\
         i-PI (rule, limited by {}): alpha = {:.4e}, KP = {:.4e}, TI = {:.2}, L = {:.4e}\n",
        f.repeats,
        f.gain_cm_per_step.mean,
        f.gain_cm_per_step.std,
        f.tau_s.mean,
        f.tau_s.std,
        f.delay_s.mean,
        f.delay_s.std,
        f.input_gain_cm_per_s_step.mean,
        f.input_gain_cm_per_s_step.std,
        f.noise_sigma_cm.mean,
        f.experiment,
        approach_line(f),
        t.delay_samples,
        t.h_s,
        t.simc.kp_steps_per_cm,
        t.simc.ti_s,
        t.amigo.kp_steps_per_cm,
        t.amigo.ti_s,
        t.ipi.limited_by,
        t.ipi.alpha_cm_per_s_step,
        t.ipi.kp_steps_per_cm,
        t.ipi.ti_s,
        t.levant_l_cm_per_s2,
    );
    if let Some(d) = &t.ipi_delay {
        s.push_str(&format!(
            "i-PI delay-aware (d = {}, limited by {}): alpha = {:.4e}, KP = {:.4e}, TI = {:.2}, L = {:.4e}\n",
            t.delay_samples,
            d.limited_by,
            d.alpha_cm_per_s_step,
            d.kp_steps_per_cm,
            d.ti_s,
            d.levant_l_cm_per_s2.max(2.0 * t.reference_curvature_cm_per_s2)
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_flags_parse_and_reject_nonsense() {
        let s = parse_scale("weir.discharge_coefficient=1.3").unwrap();
        assert_eq!(
            (s.component.as_str(), s.field.as_str(), s.factor),
            ("weir", "discharge_coefficient", 1.3)
        );
        for bad in [
            "weir=1.3",
            "weir.x",
            "weir.x=abc",
            "weir.x=-1",
            "weir.x=inf",
        ] {
            assert!(parse_scale(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn relative_paths_climb_and_descend() {
        assert_eq!(
            relative_path(Path::new("/a/b/models/m.toml"), Path::new("/a/b/scenarios")),
            PathBuf::from("../models/m.toml")
        );
        assert_eq!(
            relative_path(Path::new("/a/models/m.toml"), Path::new("/a/x/y")),
            PathBuf::from("../../models/m.toml")
        );
    }

    #[test]
    fn estimate_is_mean_and_sample_std() {
        let e = Estimate::of(&[1.0, 2.0, 3.0]);
        assert_eq!(e.mean, 2.0);
        assert!((e.std - 1.0).abs() < 1e-12);
    }
}
