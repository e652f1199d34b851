//! A whole scenario run: every controller, the identification behind the design checks, the
//! threshold verdicts, and summary.json.

use crate::design::{self, DesignCheck};
use crate::identify::{self, Identification, StepTest};
use crate::laws::model_free_gains;
use crate::run::{limits_for, run_controller, ControllerRun, Outcome, RunError};
use crate::scenario::{ControllerSpec, DerivativeSpec, FidelitySpec, Scenario};
use plant_emulator::{Fidelity, Plant};
use reports::verdict::{Counts, Word};
use serde::Serialize;
use std::path::Path;
use wire::Seconds;

pub use crate::verdict::Verdict;
use crate::verdict::{not_measured, Window};

/// A controller's part of summary.json.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerSummary {
    /// The run itself: outcome, metrics, digest, recording (flattened into the JSON object).
    #[serde(flatten)]
    pub run: ControllerRun,
    /// The gains the scenario gives (`kp_steps_per_cm`, `ti_s`, `td_s`,
    /// `alpha_cm_per_s_step`, `derivative`), those present only.
    pub parameters: serde_json::Value,
    /// The paper's ITSE for this case \[cm^2 s^2\], from the scenario, printed beside ours.
    pub paper_itse_cm2_s2: Option<f64>,
    /// Model-free controllers: their gains checked against the plant's identification.
    pub design_check: Option<DesignCheck>,
    /// Every threshold the scenario sets for the controller, `completed` (unless
    /// `must_complete = false`), and the `[faults.must_hold]` invariants.
    pub verdicts: Vec<Verdict>,
    /// `fail` if a verdict failed; `pass` if they held and the scenario set a gate on this
    /// controller (a threshold or a fault invariant); `ungated` when only the preconditions
    /// (`completed`, `invalid_sample_fraction`) were checked (`verdict::word_of`).
    pub verdict: Word,
}

impl ControllerSummary {
    /// The controller's verdict as its word (`pass`, `fail`, `ungated`).
    pub fn verdict_word(&self) -> &'static str {
        self.verdict.as_str()
    }
}

/// A `[[compare]]` result.
#[derive(Clone, Debug, Serialize)]
pub struct ComparisonResult {
    /// The metric compared, as named in summary.json (e.g. `itse_cm2_s2`).
    pub metric: String,
    /// The controller whose metric is the numerator.
    pub numerator: String,
    /// The controller whose metric is the denominator.
    pub denominator: String,
    /// numerator / denominator of the measured-error metric (NaN when the denominator is
    /// not positive or the metric is not a number of summary.json).
    pub ratio: f64,
    /// The smallest ratio that passes.
    pub min_ratio: f64,
    /// `ratio >= min_ratio` (false for a NaN ratio), and both runs measured it: each completed
    /// and has enough valid samples in the metric's window (`verdict::MIN_VALID_FRACTION`).
    /// Written as `"verdict": "pass"` or `"fail"`.
    #[serde(rename = "verdict", serialize_with = "crate::verdict::pass_or_fail")]
    pub passed: bool,
    /// Why the comparison failed when the ratio alone does not say it (a run that did not
    /// complete, a window without enough valid samples); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

impl ComparisonResult {
    /// `metric A / B = ratio (must be >= min): pass|FAIL`, and the reason of a failure the
    /// ratio does not show.
    pub fn line(&self) -> String {
        format!(
            "{} {} / {} = {:.2} (must be >= {}): {}{}",
            self.metric,
            self.numerator,
            self.denominator,
            self.ratio,
            self.min_ratio,
            Word::held(self.passed),
            self.reason
                .as_ref()
                .map(|r| format!(" ({r})"))
                .unwrap_or_default()
        )
    }
}

/// summary.json.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// The workspace version (bench-rig's `CARGO_PKG_VERSION`) that made the run.
    pub tidebench_version: &'static str,
    /// The scenario's `name`.
    pub scenario: String,
    /// The scenario file as given (`embedded:...` for the built-in default).
    pub scenario_file: String,
    /// The scenario's `description`.
    pub description: String,
    /// The model's name, from the model file.
    pub model: String,
    /// Where the model came from: its path, or `embedded:...`.
    pub model_file: String,
    /// FNV-1a of the model file's text: a replay refuses a recording from another model version.
    pub model_digest: String,
    /// The stepper model the runs used, `reduced` or `full` (the scenario's, or `--fidelity`).
    pub fidelity: &'static str,
    /// Control period h \[s\].
    pub control_period_s: f64,
    /// The scenario's run length `duration_s` \[s\] (ITSE grows with its square).
    pub run_length_s: f64,
    /// Start of the "after transient" window \[s\].
    pub transient_s: f64,
    /// Noise seed of the runs.
    pub seed: u64,
    /// The open-loop step test on this plant behind the design checks.
    pub identification: Option<Identification>,
    /// Every controller run, in scenario order.
    pub controllers: Vec<ControllerSummary>,
    /// Every `[[compare]]` whose two controllers were run.
    pub comparisons: Vec<ComparisonResult>,
    /// The run's verdict over its controllers and comparisons (`Word::of_parts`): `fail` if one
    /// failed, `pass` if none failed and one passed, `ungated` if nothing was gated.
    pub verdict: Word,
    /// How many controllers and comparisons got each word.
    pub counts: Counts,
}

/// Failure to run a scenario at all.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The model or the experiment on it failed: a model file that does not parse, a
    /// `[plant]` change it refuses, a step test or tuning rule that cannot be made, a tuned
    /// scenario that cannot be written. The message names the file where there is one.
    #[error("{0}")]
    Model(String),
    /// The scenario is invalid against its model (e.g. a controlled sensor or a fault target
    /// the model does not have).
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// A controller's run could not be made.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The output folder or summary.json could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The folder or file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// FNV-1a (64 bit, hex) of a model file's text.
pub fn model_digest(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.as_bytes() {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Builds the scenario's plant at the requested fidelity: the model file, the scenario's
/// `[plant]` changes, then everything the scenario asks of it checked before any run
/// (`scenario::against_model`: controlled sensor, limits, control period, initial level, sweep
/// parameters) and its faults compiled. A model error names the model file, a scenario error
/// the scenario's line and field.
pub fn plant_for(sc: &Scenario, fidelity: Option<FidelitySpec>) -> Result<Plant, BenchError> {
    let model = plant_emulator::parse_model(&sc.model_text, &sc.model_origin)
        .map_err(|e| BenchError::Model(e.to_string()))?;
    let plant = crate::scenario::against_model::apply_plant(sc, model)?;
    let f = match fidelity.unwrap_or(sc.file.scenario.fidelity) {
        FidelitySpec::Reduced => Fidelity::Reduced,
        FidelitySpec::Full => Fidelity::Full,
    };
    let level0 = crate::laws::initial_level_cm(sc)
        .map_err(|e| BenchError::Model(format!("{}: {e}", sc.path.display())))?;
    crate::scenario::against_model::check(sc, &plant, level0)?;
    let plant = plant.with_fidelity(f);
    crate::faults::compile_all(sc, &plant)?;
    Ok(plant)
}

/// Identifies the scenario's plant at its operating level (the reference's mean), at reduced
/// fidelity (the drive's fidelity does not change the hydraulic gain).
pub fn identify_plant(sc: &Scenario, plant: &Plant) -> Result<Identification, BenchError> {
    let sensor = sc.file.scenario.controlled_sensor.get_ref();
    let idx = plant
        .sensors()
        .iter()
        .position(|c| &c.name == sensor)
        .ok_or_else(|| {
            BenchError::Model(format!(
                "controlled_sensor `{sensor}` is not a sensor of the model"
            ))
        })?;
    let h = Seconds(*sc.file.scenario.control_period_s.get_ref());
    let reduced = plant.with_fidelity(Fidelity::Reduced);
    let test = StepTest::at(&reduced, sc.operating_level_cm(), sc.file.scenario.seed, h);
    identify::step_test(&reduced, idx, &test).map_err(BenchError::Model)
}

fn parameters(spec: &ControllerSpec) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    let mut put = |k: &str, v: &Option<toml::Spanned<f64>>| {
        if let Some(v) = v {
            m.insert(k.into(), serde_json::json!(*v.get_ref()));
        }
    };
    put("kp_steps_per_cm", &spec.kp_steps_per_cm);
    put("ti_s", &spec.ti_s);
    put("td_s", &spec.td_s);
    put("alpha_cm_per_s_step", &spec.alpha_cm_per_s_step);
    match &spec.derivative {
        Some(DerivativeSpec::Levant {
            l_cm_per_s2,
            discretisation,
        }) => {
            m.insert("derivative".into(), serde_json::json!({"kind": "levant", "l_cm_per_s2": l_cm_per_s2, "discretisation": format!("{discretisation:?}").to_lowercase()}));
        }
        Some(DerivativeSpec::Algebraic { window_samples }) => {
            m.insert(
                "derivative".into(),
                serde_json::json!({"kind": "algebraic", "window_samples": window_samples}),
            );
        }
        None => {}
    }
    serde_json::Value::Object(m)
}

fn verdicts(spec: &ControllerSpec, run: &ControllerRun) -> Vec<Verdict> {
    let t = &spec.thresholds;
    let m = &run.metrics;
    let mut v = Vec::new();
    // A threshold over a window without enough valid samples fails with the reason: a figure
    // over nothing (ITSE 0.0 of an all-NaN run) is not a measurement that can pass.
    let mut max = |check: &str, limit: Option<f64>, value: f64, window: Window| {
        if let Some(limit) = limit {
            v.push(Verdict::at_most(
                check,
                limit,
                value,
                not_measured(m, window),
            ));
        }
    };
    max("itse_cm2_s2", t.itse_max_cm2_s2, m.itse_cm2_s2, Window::Run);
    max(
        "max_abs_error_after_transient_cm",
        t.max_abs_error_after_transient_cm,
        m.max_abs_error_after_transient_cm,
        Window::AfterTransient,
    );
    max(
        "rms_error_after_transient_cm",
        t.rms_error_after_transient_cm,
        m.rms_error_after_transient_cm,
        Window::AfterTransient,
    );
    max("tv_u_steps", t.tv_u_max_steps, m.tv_u_steps, Window::Run);
    if t.must_complete.unwrap_or(true) {
        let done = run.outcome == Outcome::Completed;
        v.push(Verdict {
            check: crate::verdict::COMPLETED.into(),
            limit: 1.0,
            value: done as u8 as f64,
            passed: done,
            reason: None,
        });
    }
    v.push(crate::verdict::valid_samples(m));
    v
}

/// A metric of summary.json by name, for `[[compare]]`.
fn metric(run: &ControllerRun, name: &str) -> Option<f64> {
    let v = serde_json::to_value(run.metrics).ok()?;
    v.get(name)?.as_f64()
}

/// Runs every controller of the scenario and writes recordings and summary.json into `out_dir`.
pub fn run_scenario(
    sc: &Scenario,
    out_dir: &Path,
    fidelity: Option<FidelitySpec>,
) -> Result<Summary, BenchError> {
    run_scenario_with(sc, out_dir, fidelity, None, &mut |sc, plant, spec, dir| {
        run_controller(sc, plant, spec, dir)
    })
}

/// How one controller of a scenario is run: in process ([`run_controller`]) or over a transport
/// (the `tidebench` binary's Zenoh runner).
pub type Runner<'r> =
    dyn FnMut(&Scenario, &Plant, &ControllerSpec, &Path) -> Result<ControllerRun, RunError> + 'r;

/// Each controller of `sc` (those `only` names, if given) run by `runner`, in scenario order.
fn run_each<'s>(
    sc: &'s Scenario,
    plant: &Plant,
    out_dir: &Path,
    only: Option<&[String]>,
    runner: &mut Runner<'_>,
) -> Result<Vec<(&'s ControllerSpec, ControllerRun)>, BenchError> {
    let mut runs = Vec::new();
    for spec in &sc.file.controllers {
        if only.is_some_and(|only| !only.iter().any(|n| n == &spec.name)) {
            continue;
        }
        runs.push((spec, runner(sc, plant, spec, out_dir)?));
    }
    Ok(runs)
}

/// [`run_scenario`] with the controllers run by `runner`; `only` keeps the named controllers.
pub fn run_scenario_with(
    sc: &Scenario,
    out_dir: &Path,
    fidelity: Option<FidelitySpec>,
    only: Option<&[String]>,
    runner: &mut Runner<'_>,
) -> Result<Summary, BenchError> {
    crate::recording::check_writable(out_dir).map_err(|source| BenchError::Io {
        path: out_dir.display().to_string(),
        source,
    })?;
    let plant = plant_for(sc, fidelity)?;
    let h = *sc.file.scenario.control_period_s.get_ref();
    let limits = limits_for(sc, &plant);
    let needs_id = sc
        .file
        .controllers
        .iter()
        .any(|c| c.law_kind().is_model_free());
    // The identification behind the design checks runs on a second core while the controllers
    // run: it has its own plant state, so neither changes the other's numbers.
    let (id, runs) = std::thread::scope(|scope| {
        let ident = needs_id.then(|| scope.spawn(|| identify_plant(sc, &plant)));
        let runs = run_each(sc, &plant, out_dir, only, runner);
        let id = match ident.map(|h| h.join()) {
            Some(Ok(r)) => Some(r?),
            Some(Err(_)) => return Err(BenchError::Model("the identification panicked".into())),
            None => None,
        };
        Ok((id, runs?))
    })?;
    let mut controllers = Vec::new();
    for (spec, run) in runs {
        let levant_l = match &spec.derivative {
            Some(DerivativeSpec::Levant { l_cm_per_s2, .. }) => Some(*l_cm_per_s2),
            _ => None,
        };
        let design_check = match (model_free_gains(spec), &id) {
            (Some(g), Some(id)) => Some(design::check(
                id,
                &g,
                levant_l,
                h,
                limits.max_rate_steps_per_s,
            )),
            _ => None,
        };
        let mut verdicts = verdicts(spec, &run);
        if let Some(f) = &run.faults {
            verdicts.extend(crate::faults::verdicts(
                sc,
                &plant,
                f,
                run.true_error_metrics.as_ref().unwrap_or(&run.metrics),
            ));
        }
        let verdict = crate::verdict::word_of(&verdicts);
        controllers.push(ControllerSummary {
            parameters: parameters(spec),
            paper_itse_cm2_s2: spec.paper_itse_cm2_s2,
            design_check,
            verdicts,
            verdict,
            run,
        });
    }
    let mut comparisons = Vec::new();
    for c in &sc.file.comparisons {
        let find = |n: &str| controllers.iter().find(|s| s.run.name == n);
        if find(&c.numerator).is_none() || find(&c.denominator).is_none() {
            continue; // a run of only some controllers (--only) has nothing to compare
        }
        let ratio = match (find(&c.numerator), find(&c.denominator)) {
            (Some(a), Some(b)) => match (metric(&a.run, &c.metric), metric(&b.run, &c.metric)) {
                (Some(x), Some(y)) if y > 0.0 => x / y,
                _ => f64::NAN,
            },
            _ => f64::NAN,
        };
        // A ratio with a side that did not measure its metric passes on nothing: refused.
        let reason = [&c.numerator, &c.denominator].iter().find_map(|n| {
            let r = &find(n)?.run;
            if r.outcome != Outcome::Completed {
                return Some(format!("`{n}` did not complete ({:?})", r.outcome));
            }
            not_measured(&r.metrics, Window::of_metric(&c.metric))
                .map(|why| format!("`{n}`: {why}"))
        });
        comparisons.push(ComparisonResult {
            metric: c.metric.clone(),
            numerator: c.numerator.clone(),
            denominator: c.denominator.clone(),
            ratio,
            min_ratio: c.min_ratio,
            passed: reason.is_none() && ratio >= c.min_ratio,
            reason,
        });
    }
    let words: Vec<Word> = controllers
        .iter()
        .map(|c| c.verdict)
        .chain(comparisons.iter().map(|c| Word::held(c.passed)))
        .collect();
    let summary = Summary {
        tidebench_version: env!("CARGO_PKG_VERSION"),
        scenario: sc.file.scenario.name.clone(),
        scenario_file: sc.path.display().to_string(),
        description: sc.file.scenario.description.clone(),
        model: plant.name().to_string(),
        model_file: sc.model_origin.clone(),
        model_digest: model_digest(&sc.model_text),
        fidelity: match plant.fidelity() {
            Fidelity::Reduced => "reduced",
            Fidelity::Full => "full",
        },
        control_period_s: h,
        run_length_s: *sc.file.scenario.duration_s.get_ref(),
        transient_s: sc.transient_s(),
        seed: sc.file.scenario.seed,
        identification: id,
        controllers,
        comparisons,
        verdict: Word::of_parts(words.iter().copied()),
        counts: Counts::of(words),
    };
    let path = out_dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary)
        .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    std::fs::write(&path, json + "\n").map_err(|source| BenchError::Io {
        path: path.display().to_string(),
        source,
    })?;
    Ok(summary)
}

/// The terminal table of a summary.
pub fn table(s: &Summary) -> String {
    let rows: Vec<reports::table::Row<'_>> = s
        .controllers
        .iter()
        .map(|c| reports::table::Row {
            controller: &c.run.name,
            metrics: &c.run.metrics,
            paper_itse_cm2_s2: c.paper_itse_cm2_s2,
            real_time_factor: c.run.real_time_factor,
            verdict: c.verdict_word(),
        })
        .collect();
    let title = format!(
        "{} ({} fidelity): h = {} s, run length {} s, transient {} s, seed {}",
        s.scenario, s.fidelity, s.control_period_s, s.run_length_s, s.transient_s, s.seed
    );
    let mut out = reports::table::render(&title, &rows);
    for c in &s.controllers {
        if let Outcome::PlantUnhealthy { t_s, detail } | Outcome::LinkFailed { t_s, detail } =
            &c.run.outcome
        {
            out.push_str(&format!(
                "  {}: stopped at t = {t_s} s: {detail}\n",
                c.run.name
            ));
        }
        if let Some(d) = &c.design_check {
            out.push_str(&format!(
                "  {}: b/alpha = {:.3e} (bound {:.3} at d = {}), b/(alpha h) = {:.3e} rad/s vs 1/TI = {:.3e}, noise jitter {:.0} of {:.0} steps/period: {}\n",
                c.run.name, d.gain_ratio, d.gain_ratio_bound, d.delay_samples, d.cancellation_rad_s, d.routh_min_cancellation_rad_s,
                d.noise_jitter_steps, d.rate_limit_steps_per_period, d.verdict
            ));
        }
    }
    for c in &s.comparisons {
        out.push_str(&format!("  {}\n", c.line()));
    }
    out.push_str(&verdict_line(s));
    out
}

/// `  verdict: pass (3 pass, 1 ungated: <names>)`: the run's word and what it rests on.
fn verdict_line(s: &Summary) -> String {
    let ungated: Vec<&str> = s
        .controllers
        .iter()
        .filter(|c| c.verdict == Word::Ungated)
        .map(|c| c.run.name.as_str())
        .collect();
    let names = if ungated.is_empty() {
        String::new()
    } else {
        format!("; ungated, no threshold set: {}", ungated.join(", "))
    };
    format!("  verdict: {} ({}{names})\n", s.verdict, s.counts.line())
}

/// Lines naming each failed check and by how much, for `tidebench check`.
pub fn failures(s: &Summary) -> Vec<String> {
    let mut out = Vec::new();
    for c in &s.controllers {
        for v in c.verdicts.iter().filter(|v| !v.passed) {
            if let Some(why) = &v.reason {
                out.push(format!(
                    "{} / {}: {}: {why}",
                    s.scenario, c.run.name, v.check
                ));
            } else if v.check == "completed" {
                out.push(format!(
                    "{} / {}: the run did not complete ({:?})",
                    s.scenario, c.run.name, c.run.outcome
                ));
            } else if v.limit == 0.0 {
                out.push(format!(
                    "{} / {}: {} = {} (must be 0)",
                    s.scenario, c.run.name, v.check, v.value
                ));
            } else {
                out.push(format!(
                    "{} / {}: {} = {:.6} exceeds the limit {} by {:.6} ({:+.1} %)",
                    s.scenario,
                    c.run.name,
                    v.check,
                    v.value,
                    v.limit,
                    v.value - v.limit,
                    100.0 * (v.value / v.limit - 1.0)
                ));
            }
        }
    }
    for c in s.comparisons.iter().filter(|c| !c.passed) {
        if let Some(why) = &c.reason {
            out.push(format!(
                "{}: {} {} / {}: {why}",
                s.scenario, c.metric, c.numerator, c.denominator
            ));
            continue;
        }
        out.push(format!(
            "{}: {} {} / {} = {:.3} is below the required {} by {:.3}",
            s.scenario,
            c.metric,
            c.numerator,
            c.denominator,
            c.ratio,
            c.min_ratio,
            c.min_ratio - c.ratio
        ));
    }
    out
}
