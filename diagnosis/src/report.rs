//! The report: what disagrees where, which effect explains it, the ladder, the proof; the
//! terminal summary; the improved model file and the residual plots written next to the report.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::effects::Effect;
use crate::engine::{self, EngineOptions, FittedModel, Rung};
use crate::error::DiagnoseError;
use crate::lm::LmOptions;
use crate::localise::{self, ChannelLocalisation};
use crate::model::Rig;
use crate::noise::{self, NoiseEstimate};
use crate::problem::{Problem, Residuals};
use crate::untouched::TestReport;
use crate::verdict::{self, ChannelFit, Mismatch, Verdict, CONSISTENT_NOISE_UNITS};

/// Correlation of an effect's leading estimate with a recalibrated field's above which the
/// report says the two explain the same residual (they stand in for each other).
pub const STAND_IN_CORRELATION: f64 = 0.9;

/// A recalibrated field of the model file, before and after.
#[derive(Clone, Debug, Serialize)]
pub struct Recalibrated {
    /// Name (the model file's path of the field, or an initial state).
    pub name: String,
    /// Unit.
    pub unit: String,
    /// The model file's value; for an initial state (a volume's initial level, the flume's
    /// start), where the fit started it: the level the recording's first reading gives.
    pub file_value: f64,
    /// Its bounds (the model file's `[uncertain]` entry; the initial states' plausible range).
    pub bounds: [f64; 2],
    /// Recalibrated value (in the final model) and its 95 % interval.
    pub value: f64,
    /// 95 % interval (NaN on a bound or not identifiable).
    pub ci95: [f64; 2],
    /// Left on a bound: the bound, not the data, sets the value.
    pub on_bound: bool,
}

/// An effect and a recalibrated field whose estimates are correlated above
/// [`STAND_IN_CORRELATION`]: the data cannot tell which of the two explains the residual.
#[derive(Clone, Debug, Serialize)]
pub struct StandIn {
    /// The effect (`name at place`).
    pub effect: String,
    /// The field.
    pub field: String,
    /// Correlation of their estimates.
    pub correlation: f64,
}

/// Threshold of the change-point scan of the baseline residual, in robust sigmas of its
/// sample-to-sample change.
const STEP_SIGMAS: f64 = 6.0;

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
    /// The model's sensors the recording does not map: not fitted.
    pub unmapped_sensors: Vec<String>,
    /// Each channel's noise, estimated from the data (the verdicts' yardstick).
    pub noise: Vec<NoiseEstimate>,
    /// Per channel: held-out RMS in noise units after the ladder, against the floor.
    pub channel_fit: Vec<ChannelFit>,
    /// The same before the ladder (the recalibrated nominal model).
    pub channel_fit_baseline: Vec<ChannelFit>,
    /// The floor [noise units].
    pub consistent_noise_units: f64,
    /// The recalibrated fields and initial states.
    pub recalibrated: Vec<Recalibrated>,
    /// Named effects that stand in for a recalibrated field.
    pub stand_ins: Vec<StandIn>,
    /// Recalibrated nominal model (the baseline every claim is measured against).
    pub baseline: FittedModel,
    /// Where the baseline's free-run residual lives, per channel (all experiments joined).
    pub localisation: Vec<ChannelLocalisation>,
    /// The ladder of accepted rungs.
    pub ladder: Vec<Rung>,
    /// The candidates of the round in which none passed, the one that stopped the ladder:
    /// (effect, held-out weighted MSE, z against the previous rung); the screen fits the most
    /// promising few fully, the others are not listed.
    pub last_round: Vec<(String, f64, f64)>,
    /// The verdict.
    pub verdict: Verdict,
    /// Held-out free-run RMS per channel, before (baseline) and after (last rung).
    pub heldout_rms_before: Vec<f64>,
    /// After.
    pub heldout_rms_after: Vec<f64>,
    /// The improved model file's text.
    pub improved_model_toml: String,
    /// Wall time of the diagnosis \[s\].
    pub wall_time_s: f64,
    /// The untouched test experiment's scores, when the request names one.
    pub test: Option<TestReport>,
    /// What the recording's rows were, per mapping (estimation, then held-out): samples, and
    /// gaps by why (`--gaps-allowed` counts damaged rows as gaps; `crate::recording`).
    pub recording_rows: Vec<crate::recording::RowCounts>,
    /// Held-out residuals before/after per channel (for the plots), `(t_s, before, after)`.
    #[serde(skip)]
    pub plot: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)>,
    /// Per channel: the localisation's flagged windows on the held-out time \[s\] (shaded in
    /// the plots).
    #[serde(skip)]
    pub flagged_s: Vec<Vec<(f64, f64)>>,
}

/// A fitted value with four decimals, or four significant digits when it is smaller than 1e-3
/// (a conductance in m^2/s would read 0.0000).
fn four(x: f64) -> String {
    if x == 0.0 || x.abs() >= 1e-3 || !x.is_finite() {
        format!("{x:.4}")
    } else {
        format!("{x:.3e}")
    }
}

fn describe(m: &FittedModel, n_base: usize) -> Vec<String> {
    let mut out = Vec::new();
    let mut o = n_base;
    for e in &m.effects {
        let ps: Vec<String> = m.params[o..o + e.params.len()]
            .iter()
            .map(|p| {
                format!(
                    "{} = {} {} [{}, {}]",
                    p.name,
                    four(p.value),
                    p.unit,
                    four(p.ci95[0]),
                    four(p.ci95[1])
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

/// Each channel's noise from the residual `res` of the recalibrated model (module
/// [`crate::noise`]); channel 0, the controlled output, is not cleaned of the input.
fn estimate_noise(rig: &dyn Rig, res: &Residuals) -> Vec<NoiseEstimate> {
    (0..rig.channels().len())
        .map(|c| {
            let mut segs: Vec<(&[f64], &[f64])> = Vec::new();
            for (e, ex) in rig.experiments().iter().enumerate() {
                for s in 0..ex.segment_starts.len() {
                    let r = ex.segment(s);
                    let u: &[f64] = if ex.u.len() == ex.len() {
                        &ex.u[r.clone()]
                    } else {
                        &[]
                    };
                    segs.push((&res.raw[e][c][r], u));
                }
            }
            noise::estimate(&segs, c > 0)
        })
        .collect()
}

/// Localise the residual `res` on every channel (all experiments joined).
fn localise_all(rig: &dyn Rig, p: &Problem, res: &Residuals) -> Vec<ChannelLocalisation> {
    let chans = rig.channels();
    let mut out = Vec::new();
    for (c, ch) in chans.iter().enumerate() {
        let mut r = Vec::new();
        let mut u = Vec::new();
        let mut y: Vec<Vec<f64>> = vec![Vec::new(); chans.len()];
        for (e, ex) in rig.experiments().iter().enumerate() {
            r.extend(
                res.raw[e][c]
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
                    &res.raw[e][c][rg.clone()],
                    &p.meas[e][c][rg.clone()],
                    STEP_SIGMAS,
                );
                loc.steps.extend(steps.into_iter().map(|mut s| {
                    s.sample += rg.start;
                    s
                }));
            }
        }
        out.push(loc);
    }
    out
}

fn recalibrated(rig: &dyn Rig, last: &FittedModel) -> Vec<Recalibrated> {
    rig.base_params()
        .iter()
        .zip(&last.params)
        .filter(|(p, _)| p.free)
        .map(|(p, f)| Recalibrated {
            name: p.name.clone(),
            unit: p.unit.to_string(),
            file_value: p.value,
            bounds: [p.lo, p.hi],
            value: f.value,
            ci95: if f.on_bound { [f64::NAN; 2] } else { f.ci95 },
            on_bound: f.on_bound,
        })
        .collect()
}

/// Named effects whose leading estimate correlates with a recalibrated field's above
/// [`STAND_IN_CORRELATION`] in the final model.
fn stand_ins(rig: &dyn Rig, last: &FittedModel) -> Vec<StandIn> {
    let base = rig.base_params();
    let mut out = Vec::new();
    let mut o = base.len();
    for e in &last.effects {
        for (j, b) in base.iter().enumerate().filter(|(_, b)| b.free) {
            let c = last
                .corr
                .get(o)
                .and_then(|r| r.get(j))
                .copied()
                .unwrap_or(f64::NAN);
            if c.abs() > STAND_IN_CORRELATION {
                out.push(StandIn {
                    effect: format!("{} at {}", e.name(), e.place),
                    field: b.name.clone(),
                    correlation: c,
                });
            }
        }
        o += e.params.len();
    }
    out
}

/// The experiment that tells the first rung's effect `ea` from its runner-up `b` (a label,
/// "name at place"). The runner-up is looked up in the library the engine offered, the one
/// after recalibration (`Rig::library_at` the baseline: an offset beyond a bound exists only
/// there); a runner-up it cannot find still gets a stated, generic experiment, so a declared
/// ambiguity is never dropped.
fn ambiguity_experiment(rig: &dyn Rig, baseline: &FittedModel, ea: &Effect, b: &str) -> String {
    rig.library_at(&baseline.theta)
        .iter()
        .find(|e| format!("{} at {}", e.name(), e.place) == b)
        .map(|eb| rig.discriminating_experiment(ea, eb))
        .unwrap_or_else(|| {
            format!(
                "an experiment that excites {} at {} and not {b}",
                ea.name(),
                ea.place
            )
        })
}

/// The first rung whose effect the final model `last` still holds: a rung that a later one
/// explained (dropped on the backward re-check) is not an answer the report gives, nor is the
/// ambiguity it declared.
fn first_kept<'a>(ladder: &'a [Rung], last: &FittedModel) -> Option<&'a Rung> {
    ladder.iter().find(|r| {
        last.effects
            .iter()
            .any(|e| format!("{} at {}", e.name(), e.place) == r.added)
    })
}

/// The verdict from the ladder and the channels' fit after it.
fn decide(
    rig: &dyn Rig,
    p: &Problem,
    baseline: &FittedModel,
    ladder: &[Rung],
    last: &FittedModel,
    fits: &[ChannelFit],
) -> Result<Verdict, DiagnoseError> {
    let n_base = rig.base_params().len();
    let named = describe(last, n_base);
    let above: Vec<&ChannelFit> = fits.iter().filter(|f| f.above_noise).collect();
    if above.is_empty() {
        if ladder.is_empty() {
            return Ok(Verdict::Consistent);
        }
        let ambiguous_with = first_kept(ladder, last).and_then(|r| {
            let b = r.ambiguous_with.clone()?;
            let ea = r.model.effects.last()?;
            Some((b.clone(), ambiguity_experiment(rig, baseline, ea, &b)))
        });
        return Ok(Verdict::Named {
            effects: named,
            ambiguous_with,
        });
    }
    let res = p.residuals(&last.effects, &last.theta)?;
    let loc = localise_all(rig, p, &res);
    let names: Vec<&str> = above.iter().map(|f| f.channel.as_str()).collect();
    let mismatches = above
        .iter()
        .map(|f| {
            let l = loc.iter().find(|l| l.channel == f.channel);
            Mismatch {
                channel: f.channel.clone(),
                noise_units: f.noise_units,
                lives: l.map(verdict::lives).unwrap_or_default(),
                missing_component: rig.component_of(&names, &f.channel),
            }
        })
        .collect();
    Ok(Verdict::Unexplained {
        mismatches,
        partial: named,
    })
}

/// Run the engine on a rig and assemble the report.
pub fn build(
    rig: &dyn Rig,
    model_file: &str,
    recording: &str,
    model_text: &str,
    t0: std::time::Instant,
) -> Result<Report, DiagnoseError> {
    let mut p = Problem::new(rig);
    let opts = EngineOptions::default();
    // recalibrate, measure each channel's noise on what is left, weight by it, recalibrate again
    // the recalibrations are one fit at a time: their Jacobians take the threads
    let lm = LmOptions {
        threads: opts.threads,
        speculate: true,
        ..opts.lm
    };
    let first = engine::recalibrate(&p, lm)?;
    let noise = estimate_noise(rig, &p.residuals(&[], &first.theta)?);
    p.reweight(&noise.iter().map(|n| n.sigma).collect::<Vec<_>>());
    let base = rig.base_params();
    let baseline = p.fit(&[], &base, &first.theta, lm)?;
    let base_res = p.residuals(&[], &baseline.theta)?;
    let localisation = localise_all(rig, &p, &base_res);
    let (ladder, last_round) = engine::ladder(&p, &baseline, opts)?;
    let last = ladder
        .last()
        .map(|r| r.model.clone())
        .unwrap_or_else(|| baseline.clone());
    let channels: Vec<(String, String)> = rig
        .channels()
        .iter()
        .map(|c| (c.name.clone(), c.unit.to_string()))
        .collect();
    // the verdicts' yardstick: the noise as the final model's residual shows it (what the
    // ladder explained no longer inflates it), never above the recalibrated model's estimate
    let after_noise = estimate_noise(rig, &p.residuals(&last.effects, &last.theta)?);
    let noise: Vec<NoiseEstimate> = noise
        .into_iter()
        .zip(after_noise)
        .map(|(b, a)| if a.sigma < b.sigma { a } else { b })
        .collect();
    let channel_fit_baseline = verdict::channel_fits(&channels, &baseline.heldout_rms, &noise);
    let channel_fit = verdict::channel_fits(&channels, &last.heldout_rms, &noise);
    let verdict = decide(rig, &p, &baseline, &ladder, &last, &channel_fit)?;
    let after_res = p.residuals(&last.effects, &last.theta)?;
    let mut plot = Vec::new();
    for c in 0..channels.len() {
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
    let flagged_s = localisation
        .iter()
        .map(|l| crate::residual_plot::flagged_windows_s(rig, l))
        .collect();
    Ok(Report {
        family: rig.family().into(),
        model_file: model_file.into(),
        recording: recording.into(),
        unmapped_sensors: rig.unmapped(),
        noise,
        recalibrated: recalibrated(rig, &last),
        stand_ins: stand_ins(rig, &last),
        channel_fit,
        channel_fit_baseline,
        consistent_noise_units: CONSISTENT_NOISE_UNITS,
        channels,
        heldout_rms_before: baseline.heldout_rms.clone(),
        heldout_rms_after: last.heldout_rms.clone(),
        improved_model_toml: crate::improved::improved_model(rig, model_text, recording, &last),
        baseline,
        localisation,
        ladder,
        last_round,
        verdict,
        wall_time_s: t0.elapsed().as_secs_f64(),
        test: None,
        recording_rows: Vec::new(),
        plot,
        flagged_s,
    })
}

impl Report {
    /// The first rung whose effect the final model keeps (the diagnosis's first answer), if any:
    /// a rung dropped on a later backward re-check is not one.
    pub fn first_named(&self) -> Option<&Rung> {
        first_kept(&self.ladder, self.final_model())
    }

    /// The final model: the ladder's last rung, or the recalibrated baseline when the ladder is
    /// empty (the structure and values of the improved model file).
    pub fn final_model(&self) -> &FittedModel {
        self.ladder
            .last()
            .map(|r| &r.model)
            .unwrap_or(&self.baseline)
    }

    /// A few lines for the terminal.
    pub fn terminal_summary(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "diagnosis of {} against {} ({}), {:.1} s",
            self.recording, self.model_file, self.family, self.wall_time_s
        );
        for r in self.recording_rows.iter().filter(|r| r.damaged() > 0) {
            let _ = writeln!(
                s,
                "  recording: {} of {} rows counted as gaps because damaged (--gaps-allowed): {} not a number, {} ragged, {} absurd; {} gaps marked empty or non-finite",
                r.damaged(), r.rows, r.gap_non_numeric, r.gap_ragged, r.gap_absurd, r.gap_empty_or_non_finite
            );
        }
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
        if !self.last_round.is_empty() {
            let _ = writeln!(s, "    no further rung: the best candidates of the last round (held-out z against the rung below, 1.645 needed):");
            for (c, _, z) in self.last_round.iter().take(4) {
                let _ = writeln!(s, "      {c:<60} z {z:.2}");
            }
        }
        self.summary_fit(&mut s);
        self.summary_verdict(&mut s);
        if let Some(t) = &self.test {
            s.push_str(&t.summary_line(&self.channels));
        }
        s
    }

    /// The channels against their noise, the recalibrated fields, the stand-ins.
    fn summary_fit(&self, s: &mut String) {
        for u in &self.unmapped_sensors {
            let _ = writeln!(s, "  not mapped, not fitted: {u}");
        }
        let _ = writeln!(
            s,
            "  recalibrated (model file, or an initial state's first reading -> fitted [95 %]):"
        );
        for r in &self.recalibrated {
            let bound = if r.on_bound {
                "  ON ITS BOUND: the data want it beyond the model file's range"
            } else {
                ""
            };
            let _ = writeln!(
                s,
                "    {:<52} {:.5e} -> {:.5e} [{:.4e}, {:.4e}] {}{bound}",
                r.name, r.file_value, r.value, r.ci95[0], r.ci95[1], r.unit
            );
        }
        for x in &self.stand_ins {
            let _ = writeln!(
                s,
                "  stands in: {} and the recalibrated {} explain the same residual (correlation {:+.2})",
                x.effect, x.field, x.correlation
            );
        }
        let _ = writeln!(s, "  held-out residual against the noise (estimated from the data; floor {} noise units):", self.consistent_noise_units);
        for (b, a) in self.channel_fit_baseline.iter().zip(&self.channel_fit) {
            let _ = writeln!(
                s,
                "    {:<12} noise {:.4} {} (lag-1 corr {:.2}{}): {:.1} noise units recalibrated, {:.1} after the ladder{}",
                a.channel,
                a.noise_sigma,
                a.unit,
                a.noise_phi,
                if a.noise_beyond_validity {
                    ", too slow for noise: read as white"
                } else {
                    ""
                },
                b.noise_units,
                a.noise_units,
                if a.above_noise { "  ABOVE THE NOISE" } else { "" }
            );
        }
    }

    fn summary_verdict(&self, s: &mut String) {
        match &self.verdict {
            Verdict::Consistent => {
                let _ = writeln!(s, "  verdict: consistent: the recalibrated model explains the recording to the noise on every channel; nothing named");
            }
            Verdict::Named {
                effects,
                ambiguous_with,
            } => {
                let _ = writeln!(
                    s,
                    "  verdict: named: with these effects every channel is at the noise:"
                );
                for e in effects {
                    let _ = writeln!(s, "    {e}");
                }
                if let Some((b, experiment)) = ambiguous_with {
                    let _ = writeln!(
                        s,
                        "  the first rung is ambiguous with {b}; to tell them apart: {experiment}"
                    );
                }
            }
            Verdict::Unexplained {
                mismatches,
                partial,
            } => {
                let _ = writeln!(
                    s,
                    "  verdict: unexplained: a mismatch the library does not explain"
                );
                for m in mismatches {
                    let _ = writeln!(
                        s,
                        "    {}: {:.1} noise units; missing: {}",
                        m.channel, m.noise_units, m.missing_component
                    );
                    for l in &m.lives {
                        let _ = writeln!(s, "      lives in {l}");
                    }
                }
                if !partial.is_empty() {
                    let _ = writeln!(s, "    named on the way, without reaching the noise:");
                    for e in partial {
                        let _ = writeln!(s, "      {e}");
                    }
                }
            }
        }
    }
}

fn round(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| (x * 1e4).round() / 1e4).collect()
}

/// Write `report.json`, `improved-model.toml`, `residual-<channel>.svg` and `.png`, and
/// `report.html` into `dir`; returns the paths written.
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
    let mut inline = Vec::new();
    for (k, ((name, unit), (t, b, a))) in report.channels.iter().zip(&report.plot).enumerate() {
        let fig = crate::residual_plot::ResidualFigure {
            channel: name,
            unit,
            t_s: t,
            before: b,
            after: a,
            flagged_s: report.flagged_s.get(k).cloned().unwrap_or_default(),
        };
        let r = crate::residual_plot::write(dir, &fig).map_err(|e| DiagnoseError::Io {
            path: dir
                .join(format!("residual-{name}.svg"))
                .display()
                .to_string(),
            detail: e.to_string(),
        })?;
        inline.push((format!("residual-{name}"), r.svg_text));
        out.push(r.svg);
        out.push(r.png);
    }
    let title = format!(
        "Diagnosis of {} against {}",
        report.recording, report.model_file
    );
    let html = crate::report_page::page(&title, &report.terminal_summary(), &inline);
    let p = dir.join("report.html");
    std::fs::write(&p, html).map_err(|e| io(&p, e))?;
    out.push(p);
    Ok(out)
}
