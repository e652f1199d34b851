//! The ladder's screen: which candidate effects are worth a full fit. For each candidate and
//! each of its starting points, one Gauss-Newton step from that point in which the effect's
//! parameters and every free parameter of the current model move together predicts the cost the
//! candidate can reach; the ladder fully fits only the most promising few.
//!
//! Method (a linearised score test, Rao 1948; the Lagrange-multiplier form of Silvey 1959): with
//! `r_s` the weighted training residual at the current model plus the effect at start `s`,
//! `J_b` the Jacobian of the current model's free parameters (evaluated once per rung at the
//! current optimum) and `J_e` the effect's columns at `s` (forward differences), the predicted
//! cost is `|r_s|^2 - g' (A'A)^-1 g` with `A = [J_b J_e]`, `g = A' r_s`. Co-adjustment of the
//! recalibrated fields is what makes it fair to an effect that mostly looks like a field (a
//! leak and the pump flow): screening with the fields held would rank it last. Cost: `1 + k_e`
//! simulations per start instead of a fit.

use nalgebra::{DMatrix, DVector};

use crate::effects::Effect;
use crate::par::par_map;
use crate::param::Param;
use crate::problem::Problem;

/// A candidate's best starting point and the cost the screen predicts from it.
#[derive(Clone, Debug)]
pub struct Screened {
    /// Parameter vector at the best start (current model ++ the effect at that start).
    pub theta: Vec<f64>,
    /// Predicted training cost (sum of squared weighted residuals).
    pub predicted_cost: f64,
}

fn train(p: &Problem, effects: &[Effect], th: &[f64]) -> Option<Vec<f64>> {
    let r = p.train_residuals(effects, th).ok()?;
    r.iter().all(|v| v.is_finite()).then_some(r)
}

/// Forward-difference columns of the parameters `cols` (index into `th`, with its box) at one
/// point `th` with residual `r` there; step 1e-6 of each box (or its `fd_step`), inward at a
/// bound. `None` for a column whose simulation failed.
fn columns(
    p: &Problem,
    effects: &[Effect],
    th: &[f64],
    r: &[f64],
    cols: &[(usize, &Param)],
) -> Vec<Option<Vec<f64>>> {
    columns_at(p, effects, &[(th, r)], cols)
        .pop()
        .unwrap_or_default()
}

/// [`columns`] at each of the points `at` (parameter vector, residual there), every column of
/// every point simulated in one batch ([`Problem::train_residuals_many`]).
fn columns_at(
    p: &Problem,
    effects: &[Effect],
    at: &[(&[f64], &[f64])],
    cols: &[(usize, &Param)],
) -> Vec<Vec<Option<Vec<f64>>>> {
    let mut hs: Vec<f64> = Vec::new();
    let mut ts: Vec<Vec<f64>> = Vec::new();
    for &(th, _) in at {
        for &(i, q) in cols {
            let h = fd_step(th[i], q);
            let mut t = th.to_vec();
            t[i] += h;
            hs.push(h);
            ts.push(t);
        }
    }
    let refs: Vec<&[f64]> = ts.iter().map(|t| t.as_slice()).collect();
    let mut rts = p.train_residuals_many(effects, &refs).into_iter().zip(hs);
    at.iter()
        .map(|&(_, r)| {
            (0..cols.len())
                .map(|_| {
                    let (rt, h) = rts.next()?;
                    let rt = rt.ok().filter(|v| v.iter().all(|x| x.is_finite()))?;
                    Some(rt.iter().zip(r).map(|(a, b)| (a - b) / h).collect())
                })
                .collect()
        })
        .collect()
}

/// The forward-difference step of a parameter at value `v` with box and step of `q`: `fd_step`
/// of the box width (of the value for the default 1e-6), inward at the upper bound.
fn fd_step(v: f64, q: &Param) -> f64 {
    let w = (q.hi - q.lo).abs().max(1e-12);
    let h = if q.fd_step > 1e-6 {
        q.fd_step * w
    } else {
        q.fd_step * w.max(v.abs())
    };
    if v + h > q.hi {
        -h
    } else {
        h
    }
}

/// Whether `v` sits on one of `q`'s bounds (within 1e-6 of its box).
fn on_bound(v: f64, q: &Param) -> bool {
    let tol = 1e-6 * (q.hi - q.lo).abs();
    v <= q.lo + tol || v >= q.hi - tol
}

/// The current model's Jacobian over its free parameters `params` (base ++ effects) at `theta`,
/// without the columns of the parameters that sit on a bound: those are held, as in an
/// active-set step. With them in, the linear step would move a recalibrated field past its
/// bound and credit that gain to every candidate alike, so the one effect that may go there
/// (a sensor offset beyond the model file's bound) would screen no better than nothing.
pub fn current_jacobian(
    p: &Problem,
    effects: &[Effect],
    params: &[Param],
    theta: &[f64],
    threads: usize,
) -> Option<DMatrix<f64>> {
    let r = train(p, effects, theta)?;
    let free: Vec<usize> = (0..params.len())
        .filter(|&i| params[i].free && !on_bound(theta[i], &params[i]))
        .collect();
    // batches of up to four columns run together, a whole number of batches per thread
    let t = threads.max(1);
    let per = free
        .len()
        .div_ceil(t * free.len().div_ceil(4 * t).max(1))
        .max(1);
    let batches: Vec<&[usize]> = free.chunks(per).collect();
    let cols = par_map(&batches, threads, |b: &&[usize]| {
        let cs: Vec<(usize, &Param)> = b.iter().map(|&i| (i, &params[i])).collect();
        columns(p, effects, theta, &r, &cs)
    });
    let n = r.len();
    let mut j = DMatrix::zeros(n, free.len());
    for (c, col) in cols.into_iter().flatten().enumerate() {
        j.set_column(c, &DVector::from_vec(col?));
    }
    Some(j)
}

/// Screen `effect` on top of the current structure `effects` at `theta` with the current
/// Jacobian `jb`: the best of its starts (the null value and its extra starting points), each
/// tried from `theta` and, when `reset` is not empty, also from `theta` with the parameters
/// `reset` names set back to the given values (the model file's drive for an input-side effect:
/// a recalibrated drive may already have bent towards it).
pub fn screen(
    p: &Problem,
    effects: &[Effect],
    theta: &[f64],
    jb: &DMatrix<f64>,
    effect: &Effect,
    reset: &[(usize, f64)],
) -> Option<Screened> {
    let mut effs = effects.to_vec();
    effs.push(effect.clone());
    let null: Vec<f64> = effect.params.iter().map(|q| q.value).collect();
    let mut reset_theta = theta.to_vec();
    for &(i, v) in reset {
        reset_theta[i] = v;
    }
    let bases: Vec<&[f64]> = if reset.is_empty() {
        vec![theta]
    } else {
        vec![theta, &reset_theta]
    };
    // every start's residual, then every start's effect columns, each as one batch
    let starts = std::iter::once(&null).chain(effect.starts.iter());
    let trials: Vec<Vec<f64>> = starts
        .flat_map(|s| bases.iter().map(move |b| (*b, s)))
        .map(|(b, s)| b.iter().chain(s.iter()).copied().collect())
        .collect();
    let refs: Vec<&[f64]> = trials.iter().map(|t| t.as_slice()).collect();
    let rs: Vec<Option<Vec<f64>>> = p
        .train_residuals_many(&effs, &refs)
        .into_iter()
        .map(|r| r.ok().filter(|v| v.iter().all(|x| x.is_finite())))
        .collect();
    let o = theta.len();
    let cs: Vec<(usize, &Param)> = effect
        .params
        .iter()
        .enumerate()
        .map(|(k, q)| (o + k, q))
        .collect();
    let at: Vec<(&[f64], &[f64])> = trials
        .iter()
        .zip(&rs)
        .filter_map(|(t, r)| Some((t.as_slice(), r.as_deref()?)))
        .collect();
    let mut cols = columns_at(p, &effs, &at, &cs).into_iter();
    let mut best: Option<Screened> = None;
    for (th, r) in at {
        let Some(je) = cols
            .next()
            .and_then(|c| c.into_iter().collect::<Option<Vec<_>>>())
        else {
            continue;
        };
        let (th, r) = (th.to_vec(), r.to_vec());
        let n = r.len();
        let kb = jb.ncols();
        let mut a = DMatrix::zeros(n, kb + je.len());
        a.view_mut((0, 0), (n, kb)).copy_from(jb);
        for (k, c) in je.into_iter().enumerate() {
            a.set_column(kb + k, &DVector::from_vec(c));
        }
        let rv = DVector::from_vec(r);
        let g = a.transpose() * &rv;
        let mut ata = a.transpose() * &a;
        for d in 0..ata.nrows() {
            ata[(d, d)] += 1e-9 * ata[(d, d)].max(1e-300);
        }
        let Some(ch) = ata.cholesky() else { continue };
        let cost = rv.norm_squared() - g.dot(&ch.solve(&g));
        if best.as_ref().is_none_or(|b| cost < b.predicted_cost) {
            best = Some(Screened {
                theta: th,
                predicted_cost: cost.max(0.0),
            });
        }
    }
    best
}
