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
    let r = p.residuals(effects, th).ok()?.train_w;
    r.iter().all(|v| v.is_finite()).then_some(r)
}

/// Forward-difference column of parameter `i` (step 1e-6 of its box, inward at a bound).
fn column(
    p: &Problem,
    effects: &[Effect],
    th: &[f64],
    r: &[f64],
    q: &Param,
    i: usize,
) -> Option<Vec<f64>> {
    let w = (q.hi - q.lo).abs().max(1e-12);
    let mut h = if q.fd_step > 1e-6 {
        q.fd_step * w
    } else {
        q.fd_step * w.max(th[i].abs())
    };
    if th[i] + h > q.hi {
        h = -h;
    }
    let mut t = th.to_vec();
    t[i] += h;
    let rt = train(p, effects, &t)?;
    Some(rt.iter().zip(r).map(|(a, b)| (a - b) / h).collect())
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
    let cols = par_map(&free, threads, |&i| {
        column(p, effects, theta, &r, &params[i], i)
    });
    let n = r.len();
    let mut j = DMatrix::zeros(n, free.len());
    for (c, col) in cols.into_iter().enumerate() {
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
    let mut best: Option<Screened> = None;
    let starts = std::iter::once(&null).chain(effect.starts.iter());
    for (b, s) in starts.flat_map(|s| bases.iter().map(move |b| (*b, s))) {
        let mut th = b.to_vec();
        th.extend(s.iter().copied());
        let Some(r) = train(p, &effs, &th) else {
            continue;
        };
        let o = theta.len();
        let mut je = Vec::new();
        for (k, q) in effect.params.iter().enumerate() {
            match column(p, &effs, &th, &r, q, o + k) {
                Some(c) => je.push(c),
                None => break,
            }
        }
        if je.len() != effect.params.len() {
            continue;
        }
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
