//! The report: what disagrees where, which effect explains it, the ladder, the proof; the
//! terminal summary; the improved model file and the residual plots written next to the report.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::engine::{self, EngineOptions, FittedModel, Problem, Rung};
use crate::error::DiagnoseError;
use crate::localise::{self, ChannelLocalisation, Finding};
use crate::model::Rig;

/// Threshold of the change-point scan of the baseline residual, in robust sigmas of its
/// sample-to-sample change.
const STEP_SIGMAS: f64 = 6.0;

/// The answer to "which physics does the model leave out".
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Verdict {
    /// Effects named, in ladder order.
    Named {
        /// `effect at place: param value [lo, hi]` lines.
        effects: Vec<String>,
    },
    /// Two effects the held-out data cannot tell apart.
    Ambiguous {
        /// First.
        a: String,
        /// Second.
        b: String,
        /// The experiment that would tell them apart.
        experiment: String,
    },
    /// Nothing in the library beats the baseline; the residual structure that remains.
    Nothing {
        /// Flagged findings of the baseline residual.
        remaining: Vec<Finding>,
    },
}

/// The diagnosis report (serialisable to JSON).
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// Model family.
    pub family: String,
    /// Model file.
    pub model_file: String,
    /// Recording.
    pub recording: String,
    /// Channel names and units.
    pub channels: Vec<(String, String)>,
    /// Recalibrated nominal model (the baseline every claim is measured against).
    pub baseline: FittedModel,
    /// Where the baseline's free-run residual lives, per channel (all experiments joined).
    pub localisation: Vec<ChannelLocalisation>,
    /// The ladder of accepted rungs.
    pub ladder: Vec<Rung>,
    /// The verdict.
    pub verdict: Verdict,
    /// Held-out free-run RMS per channel, before (baseline) and after (last rung).
    pub heldout_rms_before: Vec<f64>,
    /// After.
    pub heldout_rms_after: Vec<f64>,
    /// The improved model file's text.
    pub improved_model_toml: String,
    /// Wall time of the diagnosis [s].
    pub wall_time_s: f64,
    /// The untouched test experiment's scores, when the request names one.
    pub test: Option<crate::untouched::TestReport>,
    /// Held-out residuals before/after per channel (for the plots), `(t_s, before, after)`.
    #[serde(skip)]
    pub plot: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)>,
}

fn describe(m: &FittedModel, n_base: usize) -> Vec<String> {
    let mut out = Vec::new();
    let mut o = n_base;
    for e in &m.effects {
        let ps: Vec<String> = m.params[o..o + e.params.len()]
            .iter()
            .map(|p| {
                format!(
                    "{} = {:.4} {} [{:.4}, {:.4}]",
                    p.name, p.value, p.unit, p.ci95[0], p.ci95[1]
                )
            })
            .collect();
        // admitted with an interval that excluded the null; later refits can widen it
        let lead = &m.params[o];
        let null = e.params.first().map(|q| q.value).unwrap_or(f64::NAN);
        let note = if null >= lead.ci95[0] && null <= lead.ci95[1] {
            " (after the later rungs its interval reaches the null value: size not identified)"
        } else {
            ""
        };
        out.push(format!(
            "{} at {}: {}{note}",
            e.name(),
            e.place,
            ps.join(", ")
        ));
        o += e.params.len();
    }
    out
}

/// Run the engine on a rig and assemble the report.
pub fn build(
    rig: &dyn Rig,
    model_file: &str,
    recording: &str,
    model_text: &str,
    t0: std::time::Instant,
) -> Result<Report, DiagnoseError> {
    let p = Problem::new(rig);
    let opts = EngineOptions::default();
    let baseline = engine::recalibrate(&p, opts.lm)?;
    let base_res = p.residuals(&[], &baseline.theta)?;
    let chans = rig.channels();
    let mut localisation = Vec::new();
    for (c, ch) in chans.iter().enumerate() {
        let mut r = Vec::new();
        let mut u = Vec::new();
        let mut y: Vec<Vec<f64>> = vec![Vec::new(); chans.len()];
        for (e, ex) in rig.experiments().iter().enumerate() {
            r.extend(
                base_res.raw[e][c]
                    .iter()
                    .map(|v| if v.is_finite() { *v } else { 0.0 }),
            );
            u.extend(ex.u.iter().copied());
            for (yc, m) in y.iter_mut().zip(&p.meas[e]) {
                yc.extend(m.iter().copied());
            }
        }
        let regimes = rig.regimes(&y, &u);
        let dt = rig.experiments()[0].dt_s(0);
        let mut loc = localise::localise(&ch.name, &r, &u, dt, &regimes);
        for (e, ex) in rig.experiments().iter().enumerate() {
            for sg in 0..ex.segment_starts.len() {
                let rg = ex.segment(sg);
                let steps = localise::residual_steps(
                    e,
                    &base_res.raw[e][c][rg.clone()],
                    &p.meas[e][c][rg.clone()],
                    STEP_SIGMAS,
                );
                loc.steps.extend(steps.into_iter().map(|mut s| {
                    s.sample += rg.start;
                    s
                }));
            }
        }
        localisation.push(loc);
    }
    let ladder = engine::ladder(&p, &baseline, opts)?;
    let n_base = rig.base_params().len();
    let last = ladder
        .last()
        .map(|r| r.model.clone())
        .unwrap_or_else(|| baseline.clone());
    let verdict = match ladder.first() {
        None => Verdict::Nothing {
            remaining: localisation
                .iter()
                .flat_map(|l| l.findings.iter().filter(|f| f.flagged).cloned())
                .collect(),
        },
        Some(r) if r.ambiguous_with.is_some() && ladder.len() == 1 => {
            let b = r.ambiguous_with.clone().unwrap_or_default();
            let lib = rig.library();
            let ea = r.model.effects.last();
            let eb = lib.iter().find(|e| b.starts_with(e.name()));
            Verdict::Ambiguous {
                a: r.added.clone(),
                b: b.clone(),
                experiment: match (ea, eb) {
                    (Some(a), Some(b)) => rig.discriminating_experiment(a, b),
                    _ => String::new(),
                },
            }
        }
        Some(_) => Verdict::Named {
            effects: describe(&last, n_base),
        },
    };
    let after_res = p.residuals(&last.effects, &last.theta)?;
    let mut plot = Vec::new();
    for c in 0..chans.len() {
        let (mut t, mut b, mut a) = (Vec::new(), Vec::new(), Vec::new());
        for (e, ex) in rig.experiments().iter().enumerate() {
            for k in (0..ex.len()).filter(|&k| !ex.train[k]) {
                t.push(ex.t_s[k]);
                b.push(base_res.raw[e][c][k]);
                a.push(after_res.raw[e][c][k]);
            }
        }
        plot.push((t, b, a));
    }
    let mut improved = format!("{model_text}\n# ---- improved by `tidebench diagnose` on {recording} ----\n[recalibrated]\n");
    for q in &last.params {
        let _ = writeln!(
            improved,
            "{} = {:e}  # {} [{:e}, {:e}] (95 %)",
            q.name, q.value, q.unit, q.ci95[0], q.ci95[1]
        );
    }
    for e in &last.effects {
        let kind = serde_json::to_value(e.kind)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default();
        let _ = writeln!(
            improved,
            "\n[[effect]]\nkind = \"{kind}\"\nplace = \"{}\"",
            e.place
        );
        for q in &e.params {
            let v = last
                .params
                .iter()
                .find(|f| f.name == q.name)
                .map(|f| f.value)
                .unwrap_or(q.value);
            let _ = writeln!(improved, "{} = {:e}", q.name, v);
        }
    }
    Ok(Report {
        family: rig.family().into(),
        model_file: model_file.into(),
        recording: recording.into(),
        channels: chans
            .iter()
            .map(|c| (c.name.clone(), c.unit.to_string()))
            .collect(),
        heldout_rms_before: baseline.heldout_rms.clone(),
        heldout_rms_after: last.heldout_rms.clone(),
        baseline,
        localisation,
        ladder,
        verdict,
        improved_model_toml: improved,
        wall_time_s: t0.elapsed().as_secs_f64(),
        test: None,
        plot,
    })
}

impl Report {
    /// A few lines for the terminal.
    pub fn terminal_summary(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "diagnosis of {} against {} ({}), {:.1} s",
            self.recording, self.model_file, self.family, self.wall_time_s
        );
        for (l, (name, unit)) in self.localisation.iter().zip(&self.channels) {
            let _ = writeln!(
                s,
                "  baseline residual on {name}: RMS {:.4} {unit}; flagged:",
                l.rms
            );
            for (label, count, median, lo, hi) in localise::step_groups(&l.steps).iter().take(2) {
                if *count >= 3 {
                    let _ = writeln!(
                        s,
                        "    steps   {count} {label} (change points, > {STEP_SIGMAS} robust sigma), median {median:+.3} {unit}, at {name} {lo:.2}-{hi:.2} {unit}"
                    );
                }
            }
            for f in l.findings.iter().filter(|f| f.flagged).take(6) {
                let _ = writeln!(
                    s,
                    "    {:<7} {:<55} {:>5.1} % of the energy in {:>5.1} % of the time, z {:.1}",
                    f.kind,
                    f.what,
                    100.0 * f.energy_share,
                    100.0 * f.time_share,
                    f.z
                );
            }
        }
        let _ = writeln!(s, "  ladder (held-out free-run RMS):");
        let _ = writeln!(
            s,
            "    baseline (recalibrated nominal): {:?}",
            round(&self.heldout_rms_before)
        );
        for r in &self.ladder {
            let _ = writeln!(
                s,
                "    + {:<60} {:?}  z {:.1}, gain {:.1} %",
                r.added,
                round(&r.model.heldout_rms),
                r.z_heldout,
                100.0 * r.rel_gain
            );
            for (d, z) in &r.dropped {
                let _ = writeln!(
                    s,
                    "      - {d} dropped on re-check (z {z:.1} without it: explained by the later rungs)"
                );
            }
        }
        match &self.verdict {
            Verdict::Named { effects } => {
                let _ = writeln!(s, "  named:");
                for e in effects {
                    let _ = writeln!(s, "    {e}");
                }
            }
            Verdict::Ambiguous { a, b, experiment } => {
                let _ = writeln!(
                    s,
                    "  ambiguous: {a} or {b}; to tell them apart: {experiment}"
                );
            }
            Verdict::Nothing { remaining } => {
                let _ = writeln!(
                    s,
                    "  nothing in the library explains it; {} flagged places remain",
                    remaining.len()
                );
            }
        }
        if let Some(t) = &self.test {
            s.push_str(&t.summary_line(&self.channels));
        }
        s
    }
}

fn round(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| (x * 1e4).round() / 1e4).collect()
}

/// Write `report.json`, `improved-model.toml` and `residual-<channel>.svg` into `dir`; returns
/// the paths written.
pub fn write_outputs(report: &Report, dir: &Path) -> Result<Vec<PathBuf>, DiagnoseError> {
    let io = |p: &Path, e: std::io::Error| DiagnoseError::Io {
        path: p.display().to_string(),
        detail: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let mut out = Vec::new();
    let json = serde_json::to_string_pretty(report).map_err(|e| DiagnoseError::Io {
        path: "report.json".into(),
        detail: e.to_string(),
    })?;
    for (name, body) in [
        ("report.json", json),
        ("improved-model.toml", report.improved_model_toml.clone()),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, body).map_err(|e| io(&p, e))?;
        out.push(p);
    }
    for ((name, unit), (t, b, a)) in report.channels.iter().zip(&report.plot) {
        let p = dir.join(format!("residual-{name}.svg"));
        std::fs::write(&p, svg(name, unit, t, b, a)).map_err(|e| io(&p, e))?;
        out.push(p);
    }
    Ok(out)
}

/// A hand-written SVG: held-out residual before (grey) and after (blue) against sample index.
fn svg(name: &str, unit: &str, t: &[f64], b: &[f64], a: &[f64]) -> String {
    let (w, h) = (900.0, 300.0);
    let m = b
        .iter()
        .chain(a)
        .filter(|v| v.is_finite())
        .fold(1e-12f64, |m, v| m.max(v.abs()));
    let n = t.len().max(2);
    let step = (n / 3000).max(1);
    let line = |v: &[f64]| {
        v.iter()
            .enumerate()
            .step_by(step)
            .filter(|(_, y)| y.is_finite())
            .map(|(k, y)| {
                format!(
                    "{:.1},{:.1}",
                    40.0 + (w - 60.0) * k as f64 / (n - 1) as f64,
                    h / 2.0 - (h / 2.0 - 20.0) * y / m
                )
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\">\n<text x=\"40\" y=\"14\" font-size=\"12\">held-out free-run residual on {name} [{unit}], full scale +-{m:.4}: grey before (recalibrated nominal), blue after (with the effects)</text>\n<line x1=\"40\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\"/>\n<polyline fill=\"none\" stroke=\"#999\" points=\"{}\"/>\n<polyline fill=\"none\" stroke=\"#1f5fbf\" points=\"{}\"/>\n</svg>\n",
        h / 2.0,
        w - 20.0,
        h / 2.0,
        line(b),
        line(a)
    )
}
