//! The diagnosis engine: recalibrate the nominal model by free-run simulation error, then fit
//! every effect of the library jointly with the nominal parameters, select by held-out error
//! and AIC, and climb a greedy ladder while the held-out error improves by more than the noise.
//!
//! Selection rule for a rung (all on held-out samples unless said), fixed on the synthetic
//! concealed-effect suite and then run unchanged on the real records: with `d_k` the per-sample
//! decrease of the weighted squared error against the previous rung, the candidate must have
//! `z = mean(d) / (sd(d) sqrt(tau_d / n)) > 1.645` (one-sided 5 %; tau_d the integrated
//! autocorrelation time of `d`), the same z of the cumulative model against the recalibrated
//! baseline above 1.645, a relative decrease of the held-out mean squared error above
//! `min_rel_gain` (2 %), a lower training AIC `n ln(SSE/n) + 2k` (Akaike 1974), and a 95 %
//! interval of its leading parameter that excludes the parameter's null value (an effect whose
//! size the data cannot tell from zero is not named). Among the passing candidates the rung
//! takes the one with the largest significance per added parameter, `z / sqrt(k)`. After each rung every earlier effect is
//! re-checked (backward step of a stepwise search): refitted without it, the model must lose
//! held-out accuracy at z > 1.645, or the effect is dropped from the ladder as explained by the
//! later ones. Two passing candidates whose held-out errors differ by z < 2 are reported as
//! ambiguous.

use serde::Serialize;

use crate::effects::{self, Effect};
use crate::error::SimError;
use crate::lm::{self, LmOptions};
use crate::localise::autocorr_time;
use crate::normal::{Z_ONE_SIDED_5_PERCENT, Z_TWO_SIDED_95_PERCENT};
use crate::par::par_map;
use crate::param::Param;
use crate::problem::Problem;

/// A fitted parameter with its 95 % confidence interval.
#[derive(Clone, Debug, Serialize)]
pub struct Fitted {
    /// Name (unit suffix).
    pub name: String,
    /// Unit.
    pub unit: &'static str,
    /// Value.
    pub value: f64,
    /// 95 % interval (NaN when not identifiable or on a bound).
    pub ci95: [f64; 2],
    /// The fit left it on a bound of its box (the data want it further: the bound, not the
    /// data, sets its value).
    pub on_bound: bool,
}

/// A fitted structure: nominal + effects.
#[derive(Clone, Debug, Serialize)]
pub struct FittedModel {
    /// Effects in the order added.
    pub effects: Vec<Effect>,
    /// All parameters (base then effects).
    #[serde(skip)]
    pub theta: Vec<f64>,
    /// Named parameters with intervals.
    pub params: Vec<Fitted>,
    /// Training RMS per channel.
    pub train_rms: Vec<f64>,
    /// Held-out RMS per channel (free run).
    pub heldout_rms: Vec<f64>,
    /// Weighted held-out mean squared error.
    pub heldout_wmse: f64,
    /// Training AIC.
    pub aic: f64,
    /// Correlation of the parameter estimates (all parameters; NaN where not estimated).
    #[serde(skip)]
    pub corr: Vec<Vec<f64>>,
}

/// One rung of the ladder.
#[derive(Clone, Debug, Serialize)]
pub struct Rung {
    /// Effect added on this rung (name and place).
    pub added: String,
    /// The model after adding it.
    pub model: FittedModel,
    /// Significance of the held-out improvement over the previous rung.
    pub z_heldout: f64,
    /// Relative decrease of the held-out weighted MSE.
    pub rel_gain: f64,
    /// Other candidates tried on this rung: (effect, held-out weighted MSE, z).
    pub candidates: Vec<(String, f64, f64)>,
    /// Runner-up that the held-out data cannot tell apart from the winner, if any.
    pub ambiguous_with: Option<String>,
    /// Earlier effects dropped on the backward re-check after this rung (explained by the
    /// later ones): (effect, z of the loss of held-out accuracy without it).
    pub dropped: Vec<(String, f64)>,
}

/// Settings.
#[derive(Clone, Copy, Debug)]
pub struct EngineOptions {
    /// Minimum relative held-out gain to accept a rung.
    pub min_rel_gain: f64,
    /// Minimum z of the cumulative model against the recalibrated baseline (1.645, the one-sided
    /// 5 % level [`Z_ONE_SIDED_5_PERCENT`]).
    pub min_z: f64,
    /// Minimum z of a rung against the previous rung (1.645, [`Z_ONE_SIDED_5_PERCENT`]), and of the loss
    /// without an earlier effect on the backward re-check.
    pub min_z_step: f64,
    /// Most rungs.
    pub max_rungs: usize,
    /// LM settings.
    pub lm: LmOptions,
    /// Worker threads.
    pub threads: usize,
    /// Candidates polished per rung (the best by training cost after the quick screen).
    pub polish: usize,
}

impl Default for EngineOptions {
    fn default() -> Self {
        Self {
            min_rel_gain: 0.02,
            min_z: Z_ONE_SIDED_5_PERCENT,
            min_z_step: Z_ONE_SIDED_5_PERCENT,
            max_rungs: 6,
            lm: LmOptions::default(),
            threads: 2,
            polish: 4,
        }
    }
}

/// The fits of a structure on the problem: quick screened starts, then the polish to
/// convergence, with the intervals and scores of the fitted model.
impl Problem<'_> {
    /// Fit the structure starting from `theta0` (multi-start over the last effect's starts):
    /// [`Problem::screen`], then [`Problem::polish`].
    pub fn fit(
        &self,
        effects: &[Effect],
        base: &[Param],
        theta0: &[f64],
        opts: LmOptions,
    ) -> Result<FittedModel, SimError> {
        let screened = self.screen(effects, base, theta0, opts, false);
        self.polish(effects, base, &screened, opts, 2)
    }

    /// Box, free flags and the weighted training residual of a structure.
    #[allow(clippy::type_complexity)]
    fn setup<'s>(
        &'s self,
        effects: &'s [Effect],
        base: &[Param],
    ) -> (Vec<f64>, Vec<f64>, Vec<bool>, Vec<f64>, TrainResidual<'s>) {
        let mut lo = Vec::new();
        let mut hi = Vec::new();
        let mut free = Vec::new();
        let mut step = Vec::new();
        for p in base
            .iter()
            .chain(effects.iter().flat_map(|e| e.params.iter()))
        {
            lo.push(p.lo);
            hi.push(p.hi);
            free.push(p.free);
            step.push(p.fd_step);
        }
        let res = TrainResidual { p: self, effects };
        (lo, hi, free, step, res)
    }

    /// Quick fits (4 LM iterations) from `theta0` and from each of the last effect's extra
    /// starting points, cheapest first. With `hold_base` only the effects' parameters move (the
    /// ladder's screen: how far each candidate alone lowers the cost from the current model;
    /// its polish then refits jointly).
    pub fn screen(
        &self,
        effects: &[Effect],
        base: &[Param],
        theta0: &[f64],
        opts: LmOptions,
        hold_base: bool,
    ) -> Vec<lm::LmFit> {
        let (lo, hi, mut free, step, res) = self.setup(effects, base);
        if hold_base {
            free[..base.len()].iter_mut().for_each(|f| *f = false);
        }
        let mut starts = vec![theta0.to_vec()];
        if let Some(last) = effects.last() {
            let o = theta0.len() - last.params.len();
            for s in &last.starts {
                let mut t = theta0.to_vec();
                t[o..].copy_from_slice(s);
                starts.push(t);
            }
        }
        let quick = LmOptions {
            max_iterations: 4,
            ..opts
        };
        let mut screened: Vec<lm::LmFit> = starts
            .iter()
            .filter_map(|s| lm::fit(res, s, bounds(&lo, &hi, &free, &step), quick).ok())
            .collect();
        screened.sort_by(|a, b| a.cost.total_cmp(&b.cost));
        screened
    }

    /// Fit the structure from the single starting point `theta0` to convergence.
    pub fn fit_from(
        &self,
        effects: &[Effect],
        base: &[Param],
        theta0: &[f64],
        opts: LmOptions,
    ) -> Result<FittedModel, SimError> {
        let start = lm::LmFit {
            theta: theta0.to_vec(),
            cost: f64::NAN,
            n: 0,
            std_err: Vec::new(),
            corr: Vec::new(),
            evaluations: 0,
        };
        self.polish(effects, base, &[start], opts, 1)
    }

    /// Polish the best `starts` screened fits to convergence and assemble the fitted model.
    pub fn polish(
        &self,
        effects: &[Effect],
        base: &[Param],
        screened: &[lm::LmFit],
        opts: LmOptions,
        starts: usize,
    ) -> Result<FittedModel, SimError> {
        let (lo, hi, free, step, res) = self.setup(effects, base);
        let f = screened
            .iter()
            .take(starts)
            .filter_map(|s| lm::fit(res, &s.theta, bounds(&lo, &hi, &free, &step), opts).ok())
            .min_by(|a, b| a.cost.total_cmp(&b.cost))
            .ok_or(SimError::NonFinite {
                quantity: "every start",
                sample: 0,
            })?;
        let r = self.residuals(effects, &f.theta)?;
        let tau = autocorr_time(&r.train_w);
        let names: Vec<&Param> = base
            .iter()
            .chain(effects.iter().flat_map(|e| e.params.iter()))
            .collect();
        let params = names
            .iter()
            .zip(f.theta.iter().zip(&f.std_err))
            .map(|(p, (&v, &se))| {
                let h = Z_TWO_SIDED_95_PERCENT * se * tau.sqrt();
                let tol = 1e-6 * (p.hi - p.lo).abs();
                Fitted {
                    name: p.name.clone(),
                    unit: p.unit,
                    value: v,
                    ci95: [v - h, v + h],
                    on_bound: p.free && (v <= p.lo + tol || v >= p.hi - tol),
                }
            })
            .collect();
        let k = free.iter().filter(|&&b| b).count() as f64;
        let n = r.train_w.len() as f64;
        let sse: f64 = r.train_w.iter().map(|v| v * v).sum();
        let (train_rms, heldout_rms) = self.channel_rms(&r);
        Ok(FittedModel {
            effects: effects.to_vec(),
            theta: f.theta,
            params,
            train_rms,
            heldout_rms,
            heldout_wmse: mean(&r.heldout_w2),
            aic: n * (sse / n).max(1e-300).ln() + 2.0 * k,
            corr: f.corr,
        })
    }
}

/// The weighted training residual of a structure ([`Problem::train_residuals`]), a Jacobian's
/// columns together ([`Problem::train_residuals_many`]).
#[derive(Clone, Copy)]
struct TrainResidual<'s> {
    p: &'s Problem<'s>,
    effects: &'s [Effect],
}

impl lm::Residual for TrainResidual<'_> {
    fn eval(&self, th: &[f64], out: &mut Vec<f64>) -> Result<(), SimError> {
        *out = self.p.train_residuals(self.effects, th)?;
        finite(out)
    }
    fn eval_many(&self, ths: &[&[f64]], outs: &mut [Vec<f64>]) -> Vec<Result<(), SimError>> {
        let rs = self.p.train_residuals_many(self.effects, ths);
        rs.into_iter()
            .zip(outs.iter_mut())
            .map(|(r, out)| {
                *out = r?;
                finite(out)
            })
            .collect()
    }
}

fn finite(r: &[f64]) -> Result<(), SimError> {
    if r.iter().any(|v| !v.is_finite()) {
        return Err(SimError::NonFinite {
            quantity: "residual",
            sample: 0,
        });
    }
    Ok(())
}

fn bounds<'a>(
    lo: &'a [f64],
    hi: &'a [f64],
    free: &'a [bool],
    fd_step: &'a [f64],
) -> lm::Bounds<'a> {
    lm::Bounds {
        lo,
        hi,
        free,
        fd_step,
    }
}

fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        f64::NAN
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

/// z of the mean per-sample decrease `a - b` of two held-out squared-error series.
pub fn paired_z(a: &[f64], b: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let n = d.len() as f64;
    if n < 4.0 {
        return 0.0;
    }
    let m = mean(&d);
    let sd = (d.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt();
    if sd == 0.0 {
        return if m > 0.0 { f64::INFINITY } else { 0.0 };
    }
    m / (sd * (autocorr_time(&d) / n).sqrt())
}

/// Recalibrate the nominal model (free parameters and initial states) by simulation error.
pub fn recalibrate(p: &Problem, opts: LmOptions) -> Result<FittedModel, SimError> {
    let base = p.rig.base_params();
    let theta0: Vec<f64> = base.iter().map(|q| q.value).collect();
    p.fit(&[], &base, &theta0, opts)
}

fn label(e: &Effect) -> String {
    format!("{} at {}", e.name(), e.place)
}

/// Whether the 95 % interval of the leading parameter of `m`'s last effect excludes that
/// parameter's null value (where the effect vanishes). A NaN interval (not identifiable) does not.
pub fn null_excluded(m: &FittedModel) -> bool {
    let Some(e) = m.effects.last() else {
        return false;
    };
    let Some(lead) = e.params.first() else {
        return false;
    };
    let Some(f) = m.params.get(m.params.len() - e.params.len()) else {
        return false;
    };
    let [lo, hi] = f.ci95;
    lo.is_finite() && hi.is_finite() && (lead.value < lo || lead.value > hi)
}

/// `base` with every field that an effect of `effects` continues past its bound
/// ([`Effect::extends`]) held at its value (the bound it was recalibrated onto).
fn holding(base: &[Param], effects: &[Effect]) -> Vec<Param> {
    let mut b = base.to_vec();
    for i in effects.iter().filter_map(|e| e.extends) {
        if let Some(q) = b.get_mut(i) {
            q.free = false;
        }
    }
    b
}

/// Fit `effects` to convergence from `theta0` alone (a fitted model's values, with one effect
/// more freed or one removed: a warm start, so the last effect's grid of starts, which the
/// candidate's own fit already tried, is not searched again), returning the model and its
/// held-out squared errors.
fn refit(
    p: &Problem,
    base: &[Param],
    effects: &[Effect],
    theta0: Vec<f64>,
    lm: LmOptions,
) -> Option<(FittedModel, Vec<f64>)> {
    let m = p
        .fit_from(effects, &holding(base, effects), &theta0, lm)
        .ok()?;
    let r = p.residuals(effects, &m.theta).ok()?;
    Some((m, r.heldout_w2))
}

/// The rungs climbed, and the candidates of the round in which none passed (the one that
/// stopped the ladder: `(effect, held-out weighted MSE, z)`, empty if the ladder stopped for
/// another reason).
pub type Climb = (Vec<Rung>, Vec<(String, f64, f64)>);

/// Climb the ladder from the recalibrated baseline (selection rule: module docs).
pub fn ladder(p: &Problem, baseline: &FittedModel, o: EngineOptions) -> Result<Climb, SimError> {
    let full = p.rig.base_params();
    // candidates and re-checks are fitted with the slow parameters held (module docs of
    // `Rig::slow_params`); each rung's winner is refitted with them free
    let mut base = full.clone();
    for i in p.rig.slow_params() {
        if let Some(q) = base.get_mut(i) {
            q.free = false;
        }
    }
    let n_base = base.len();
    let library = p.rig.library_at(&baseline.theta);
    let mut current = baseline.clone();
    let mut cur_h2 = p.residuals(&[], &baseline.theta)?.heldout_w2;
    let base_h2 = cur_h2.clone();
    let mut rungs: Vec<Rung> = Vec::new();
    let mut dropped_ever: Vec<String> = Vec::new();
    while rungs.len() < o.max_rungs {
        let todo: Vec<&Effect> = library
            .iter()
            .filter(|e| {
                current
                    .effects
                    .iter()
                    .all(|c| c.kind != e.kind || c.place != e.place)
                    && !dropped_ever.contains(&label(e))
            })
            .collect();
        if todo.is_empty() {
            break;
        }
        // screen every candidate (one joint Gauss-Newton step from each start, `screen`),
        // then fit the most promising few fully
        // the screen's Jacobian includes the slow parameters (once per rung): a candidate that
        // the recalibrated drive stood in for is seen with the drive free to give it back
        let params: Vec<Param> = full
            .iter()
            .cloned()
            .chain(
                current
                    .effects
                    .iter()
                    .flat_map(|e| e.params.iter().cloned()),
            )
            .collect();
        let jb = crate::screen::current_jacobian(
            p,
            &current.effects,
            &params,
            &current.theta,
            o.threads,
        )
        .ok_or(SimError::NonFinite {
            quantity: "current model's Jacobian",
            sample: 0,
        })?;
        let reset: Vec<(usize, f64)> = p
            .rig
            .slow_params()
            .iter()
            .map(|&i| (i, full[i].value))
            .collect();
        let screened: Vec<Option<crate::screen::Screened>> = par_map(&todo, o.threads, |eff| {
            let r: &[(usize, f64)] = if eff.port_class == "input" {
                &reset
            } else {
                &[]
            };
            crate::screen::screen(p, &current.effects, &current.theta, &jb, eff, r)
        });
        let mut order: Vec<usize> = (0..todo.len()).filter(|&i| screened[i].is_some()).collect();
        let cost = |i: usize| {
            screened[i]
                .as_ref()
                .map(|s| s.predicted_cost)
                .unwrap_or(f64::INFINITY)
        };
        order.sort_by(|&a, &b| cost(a).total_cmp(&cost(b)));
        order.truncate(o.polish);
        // the polishes run `threads` at a time and their Jacobians on `threads` threads each:
        // fits differ tenfold in cost, and the last one would otherwise run alone on one core
        let nested = LmOptions {
            threads: o.threads,
            ..o.lm
        };
        let polished = par_map(&order, o.threads, |&i| {
            let mut effs = current.effects.clone();
            effs.push(todo[i].clone());
            let start = screened[i].as_ref()?.theta.clone();
            // an effect on the input side acts through the drive: fitted with the drive's slow
            // parameters free, so the two cannot stand in for each other unseen
            let b = if todo[i].port_class == "input" {
                &full
            } else {
                &base
            };
            let m = p.fit_from(&effs, &holding(b, &effs), &start, nested).ok()?;
            let r = p.residuals(&effs, &m.theta).ok()?;
            Some((m, r.heldout_w2))
        });
        let mut fits: Vec<Option<(FittedModel, Vec<f64>)>> =
            (0..todo.len()).map(|_| None).collect();
        for (&i, f) in order.iter().zip(polished) {
            fits[i] = f;
        }
        let mut cands = Vec::new();
        let mut passing = Vec::new();
        for (eff, f) in todo.iter().zip(fits) {
            let Some((m, h2)) = f else { continue };
            let z = paired_z(&cur_h2, &h2);
            let gain = 1.0 - m.heldout_wmse / current.heldout_wmse;
            cands.push((label(eff), m.heldout_wmse, z));
            let z_base = paired_z(&base_h2, &h2);
            if z > o.min_z_step
                && z_base > o.min_z
                && gain > o.min_rel_gain
                && m.aic < current.aic - 2.0
                && null_excluded(&m)
            {
                passing.push((m, h2, z, gain));
            }
        }
        if passing.is_empty() {
            return Ok((rungs, cands));
        }
        // rank by held-out significance per added parameter, z / sqrt(k) (parsimony: a
        // two-parameter effect must be sqrt(2) times as significant as a one-parameter one)
        let per_param = |m: &FittedModel, z: f64| {
            let k = m.effects.last().map(|e| e.params.len()).unwrap_or(1).max(1) as f64;
            z / k.sqrt()
        };
        passing.sort_by(|a, b| per_param(&b.0, b.2).total_cmp(&per_param(&a.0, a.2)));
        let ambiguous_with = passing.get(1).and_then(|second| {
            let zd = paired_z(&second.1, &passing[0].1);
            (zd < 2.0).then(|| second.0.effects.last().map(label).unwrap_or_default())
        });
        let (mut m, mut h2, z, gain) = passing.swap_remove(0);
        // one fit at a time from here (a single re-check included): its Jacobian takes the
        // threads
        let alone = LmOptions {
            threads: o.threads,
            speculate: true,
            ..o.lm
        };
        if base != full {
            if let Some((jm, jh2)) = refit(p, &full, &m.effects, m.theta.clone(), alone) {
                if jm.heldout_wmse.is_finite() {
                    (m, h2) = (jm, jh2);
                }
            }
        }
        let added = m.effects.last().map(label).unwrap_or_default();
        // backward re-check of the earlier effects, most recent first; restart after a drop
        let mut dropped = Vec::new();
        'recheck: loop {
            let n = m.effects.len();
            if n < 2 {
                break;
            }
            let idx: Vec<usize> = (0..n - 1).rev().collect();
            let lm = if idx.len() == 1 { alone } else { o.lm };
            let without = par_map(&idx, o.threads, |&i| {
                let off = effects::effect_offset(n_base, &m.effects, i);
                let len = m.effects[i].params.len();
                let mut effs = m.effects.clone();
                effs.remove(i);
                let mut th = m.theta.clone();
                th.drain(off..off + len);
                refit(p, &base, &effs, th, lm)
            });
            for (&i, w) in idx.iter().zip(without) {
                let Some((wm, wh2)) = w else { continue };
                let z_loss = paired_z(&wh2, &h2);
                if z_loss < o.min_z_step && wm.aic < m.aic + 2.0 {
                    let l = label(&m.effects[i]);
                    dropped.push((l.clone(), z_loss));
                    dropped_ever.push(l);
                    m = wm;
                    h2 = wh2;
                    continue 'recheck;
                }
            }
            break;
        }
        cur_h2 = h2;
        current = m.clone();
        rungs.push(Rung {
            added,
            model: m,
            z_heldout: z,
            rel_gain: gain,
            candidates: cands,
            ambiguous_with,
            dropped,
        });
    }
    Ok((rungs, Vec::new()))
}
