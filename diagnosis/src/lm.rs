//! Box-bounded Levenberg-Marquardt on a residual function, with a forward-difference Jacobian
//! and the normal equations solved by nalgebra's Cholesky factorisation.
//!
//! Method: Marquardt (1963), "An algorithm for least-squares estimation of nonlinear parameters",
//! SIAM J. Appl. Math. 11(2) 431-441: step `(J'J + lambda diag(J'J)) d = -J'r`, lambda divided
//! by 3 on an accepted step and multiplied by 4 on a rejected one; the step is projected onto
//! the parameter box. Parameters are scaled by their box width so one relative difference step
//! serves all of them. Confidence intervals: the covariance `s^2 (J'J)^-1` at the optimum
//! (`s^2` = residual variance), inflated by the caller for correlated residuals.

use nalgebra::{DMatrix, DVector};

use crate::error::SimError;

/// Settings of one fit.
#[derive(Clone, Copy, Debug)]
pub struct LmOptions {
    /// Largest number of Jacobian evaluations.
    pub max_iterations: usize,
    /// Stop when the relative decrease of the cost falls below this.
    pub rel_tol: f64,
    /// Most residual evaluations (Jacobian columns and trial steps together): a fit far from
    /// any minimum, where the damping keeps rejecting steps, stops here instead of grinding.
    pub max_evaluations: usize,
    /// Threads for a Jacobian's columns (1: in the caller's thread; more where the caller is
    /// not itself one of several fits in parallel). The columns are independent evaluations,
    /// so the result does not depend on it.
    pub threads: usize,
    /// Evaluate the next damping's trial step alongside each trial, on a second thread (for a
    /// fit that runs alone, whose second core would otherwise idle while a trial runs: half
    /// the trials are rejected and retried with more damping). The fit takes the same steps
    /// and counts the same evaluations either way: a speculative trial it does not need is
    /// dropped uncounted.
    pub speculate: bool,
}

impl Default for LmOptions {
    fn default() -> Self {
        Self {
            max_iterations: 30,
            rel_tol: 1e-6,
            max_evaluations: 400,
            threads: 1,
            speculate: false,
        }
    }
}

/// Result of a fit.
#[derive(Clone, Debug)]
pub struct LmFit {
    /// Parameters at the optimum.
    pub theta: Vec<f64>,
    /// Sum of squared residuals at the optimum.
    pub cost: f64,
    /// Number of residuals.
    pub n: usize,
    /// Standard errors (same order as theta; NaN where not identifiable, fixed, or on a bound).
    pub std_err: Vec<f64>,
    /// Correlation of the estimates, `corr[i][j]` over all of theta (NaN where either is not
    /// estimated: fixed, on a bound, or not identifiable).
    pub corr: Vec<Vec<f64>>,
    /// Number of residual evaluations the fit took.
    pub evaluations: usize,
}

/// The parameter box and what the fit may do with each parameter.
#[derive(Clone, Copy, Debug)]
pub struct Bounds<'a> {
    /// Lower bounds.
    pub lo: &'a [f64],
    /// Upper bounds.
    pub hi: &'a [f64],
    /// `free[i] = false` keeps `theta[i]` fixed.
    pub free: &'a [bool],
    /// Forward-difference step of each Jacobian column, relative to the box width.
    pub fd_step: &'a [f64],
}

/// A residual function: it fills its output vector (same length every call) for a parameter
/// vector, or for several at once (a Jacobian's columns).
pub trait Residual: Sync {
    /// The residuals at `theta`.
    fn eval(&self, theta: &[f64], out: &mut Vec<f64>) -> Result<(), SimError>;
    /// The residuals at each of `thetas`, `outs[i]` for `thetas[i]`, each as [`Residual::eval`]
    /// gives it (an implementation may compute them together for speed). Default: one by one.
    fn eval_many(&self, thetas: &[&[f64]], outs: &mut [Vec<f64>]) -> Vec<Result<(), SimError>> {
        thetas
            .iter()
            .zip(outs.iter_mut())
            .map(|(th, out)| self.eval(th, out))
            .collect()
    }
}

impl<F> Residual for F
where
    F: Fn(&[f64], &mut Vec<f64>) -> Result<(), SimError> + Sync,
{
    fn eval(&self, theta: &[f64], out: &mut Vec<f64>) -> Result<(), SimError> {
        self(theta, out)
    }
}

/// A residual that counts its evaluations.
struct Counted<'a, R> {
    inner: &'a R,
    evals: std::sync::atomic::AtomicUsize,
}

impl<R: Residual> Residual for Counted<'_, R> {
    fn eval(&self, theta: &[f64], out: &mut Vec<f64>) -> Result<(), SimError> {
        self.evals
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.inner.eval(theta, out)
    }
    fn eval_many(&self, thetas: &[&[f64]], outs: &mut [Vec<f64>]) -> Vec<Result<(), SimError>> {
        self.evals
            .fetch_add(thetas.len(), std::sync::atomic::Ordering::Relaxed);
        self.inner.eval_many(thetas, outs)
    }
}

/// Minimise `sum r(theta)^2` over the box `b`.
pub fn fit<F: Residual>(
    residual: F,
    theta0: &[f64],
    b: Bounds<'_>,
    opts: LmOptions,
) -> Result<LmFit, SimError> {
    use std::sync::atomic::Ordering::Relaxed;
    let residual = Counted {
        inner: &residual,
        evals: std::sync::atomic::AtomicUsize::new(0),
    };
    let evals = &residual.evals;
    let Bounds { lo, hi, free, .. } = b;
    let idx: Vec<usize> = (0..theta0.len()).filter(|&i| free[i]).collect();
    let k = idx.len();
    let mut theta: Vec<f64> = theta0
        .iter()
        .zip(lo.iter().zip(hi))
        .map(|(&v, (&l, &h))| v.clamp(l, h))
        .collect();
    let mut r = Vec::new();
    residual.eval(&theta, &mut r)?;
    let n = r.len();
    let mut cost: f64 = r.iter().map(|x| x * x).sum();
    let mut lambda = 1e-3;
    let mut jac = DMatrix::<f64>::zeros(n, k);
    for _ in 0..opts.max_iterations {
        if k == 0 || evals.load(Relaxed) + k > opts.max_evaluations {
            break;
        }
        jacobian(&residual, &theta, &r, &idx, b, &mut jac, opts.threads)?;
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * DVector::from_column_slice(&r);
        let ahead = if opts.speculate { 2 } else { 1 };
        let d = Damping {
            jtj: &jtj,
            jtr: &jtr,
            theta: &theta,
            idx: &idx,
            b,
        };
        let mut improved = false;
        let mut tries = 0;
        'damp: while tries < 12 {
            // the next trials of the damping loop, each with its lambda and try number (a try
            // whose matrix is not positive definite only raises lambda)
            let mut batch: Vec<(f64, Vec<f64>, usize)> = Vec::new();
            let (mut l, mut t) = (lambda, tries);
            while t < 12 && batch.len() < ahead {
                t += 1;
                if let Some(th) = d.trial(l) {
                    batch.push((l, th, t));
                }
                l *= 4.0;
            }
            let results = evaluate(&residual, &batch, n);
            for ((lam, trial, _), res) in batch.into_iter().zip(results) {
                evals.fetch_add(1, Relaxed);
                if let Ok(rt) = res {
                    let c: f64 = rt.iter().map(|x| x * x).sum();
                    if c.is_finite() && c < cost {
                        let rel = (cost - c) / cost.max(1e-300);
                        theta = trial;
                        r = rt;
                        cost = c;
                        lambda = (lam / 3.0).max(1e-9);
                        improved = rel > opts.rel_tol;
                        break 'damp;
                    }
                }
            }
            (lambda, tries) = (l, t);
        }
        if !improved {
            break;
        }
    }
    let (std_err, corr) = if k > 0 && n > k {
        jacobian(&residual, &theta, &r, &idx, b, &mut jac, opts.threads)?;
        covariance(&jac, &theta, &idx, lo, hi, cost / (n - k) as f64)
    } else {
        let nt = theta.len();
        (vec![f64::NAN; nt], vec![vec![f64::NAN; nt]; nt])
    };
    Ok(LmFit {
        theta,
        cost,
        n,
        std_err,
        corr,
        evaluations: evals.load(Relaxed),
    })
}

/// One damping round's linear system: `(J'J + lambda diag(J'J)) d = -J'r` at `theta`.
struct Damping<'a> {
    jtj: &'a DMatrix<f64>,
    jtr: &'a DVector<f64>,
    theta: &'a [f64],
    idx: &'a [usize],
    b: Bounds<'a>,
}

impl Damping<'_> {
    /// The trial point at damping `lambda`, projected onto the box; `None` when the damped
    /// matrix is not positive definite.
    fn trial(&self, lambda: f64) -> Option<Vec<f64>> {
        let (lo, hi) = (self.b.lo, self.b.hi);
        let width = |i: usize| (hi[i] - lo[i]).abs().max(1e-12);
        let mut a = self.jtj.clone();
        for (d, &i) in self.idx.iter().enumerate() {
            a[(d, d)] += lambda * self.jtj[(d, d)].max(1e-12 * width(i).powi(-2));
        }
        let step = a.cholesky()?.solve(&(-self.jtr));
        let mut trial = self.theta.to_vec();
        for (d, &i) in self.idx.iter().enumerate() {
            trial[i] = (self.theta[i] + step[d]).clamp(lo[i], hi[i]);
        }
        Some(trial)
    }
}

/// The residuals at each trial of `batch`, uncounted (the caller counts those it uses): one
/// trial in the caller's thread, two on two threads.
fn evaluate<F: Residual>(
    residual: &Counted<'_, F>,
    batch: &[(f64, Vec<f64>, usize)],
    n: usize,
) -> Vec<Result<Vec<f64>, SimError>> {
    let one = |(_, th, _): &(f64, Vec<f64>, usize)| {
        let mut out = Vec::with_capacity(n);
        residual.inner.eval(th, &mut out).map(|()| out)
    };
    if batch.len() > 1 {
        crate::par::par_map(batch, batch.len(), one)
    } else {
        batch.iter().map(one).collect()
    }
}

/// Standard errors and correlations from `s2 (J'J)^-1` over the free parameters that are not on
/// a bound (a parameter the box holds is not estimated: it is reported without an interval,
/// and including it would make the matrix singular whenever another parameter could take its
/// place).
fn covariance(
    jac: &DMatrix<f64>,
    theta: &[f64],
    idx: &[usize],
    lo: &[f64],
    hi: &[f64],
    s2: f64,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let nt = theta.len();
    let mut std_err = vec![f64::NAN; nt];
    let mut corr = vec![vec![f64::NAN; nt]; nt];
    let inside: Vec<usize> = (0..idx.len())
        .filter(|&d| {
            let i = idx[d];
            let tol = 1e-9 * (hi[i] - lo[i]).abs();
            theta[i] > lo[i] + tol && theta[i] < hi[i] - tol
        })
        .collect();
    if inside.is_empty() {
        return (std_err, corr);
    }
    let sub = jac.select_columns(inside.iter());
    let Some(inv) = (sub.transpose() * &sub).try_inverse() else {
        return (std_err, corr);
    };
    for (a, &da) in inside.iter().enumerate() {
        let v = inv[(a, a)] * s2;
        if v.is_finite() && v >= 0.0 {
            std_err[idx[da]] = v.sqrt();
        }
    }
    for (a, &da) in inside.iter().enumerate() {
        for (b, &db) in inside.iter().enumerate() {
            let d = (inv[(a, a)] * inv[(b, b)]).sqrt();
            if d > 0.0 && d.is_finite() {
                corr[idx[da]][idx[db]] = inv[(a, b)] / d;
            }
        }
    }
    (std_err, corr)
}

/// Most columns of a Jacobian evaluated together ([`Residual::eval_many`]).
const BATCH: usize = 4;

/// Forward-difference Jacobian of `residual` at `theta` (residual `r` there) over the free
/// parameters `idx`, a column per parameter (step: `fd_step` of the box width, or of the value
/// for the default 1e-6; inward at the upper bound). The columns go to up to `threads` threads
/// in batches of up to [`BATCH`], each batch one [`Residual::eval_many`].
fn jacobian<F: Residual>(
    residual: &F,
    theta: &[f64],
    r: &[f64],
    idx: &[usize],
    b: Bounds<'_>,
    jac: &mut DMatrix<f64>,
    threads: usize,
) -> Result<(), SimError> {
    let Bounds {
        lo, hi, fd_step, ..
    } = b;
    let step = |i: usize| {
        let w = (hi[i] - lo[i]).abs().max(1e-12);
        let rel = fd_step.get(i).copied().unwrap_or(1e-6);
        let h = if rel > 1e-6 {
            rel * w
        } else {
            rel * w.max(theta[i].abs())
        };
        if theta[i] + h > hi[i] {
            -h
        } else {
            h
        }
    };
    // a whole number of batches per thread, as even as they come
    let t = threads.max(1);
    let n_batches = t * idx.len().div_ceil(t * BATCH).max(1);
    let per = idx.len().div_ceil(n_batches).max(1);
    let batches: Vec<&[usize]> = idx.chunks(per).collect();
    let cols = crate::par::par_map(&batches, threads, |batch: &&[usize]| {
        let hs: Vec<f64> = batch.iter().map(|&i| step(i)).collect();
        let ts: Vec<Vec<f64>> = batch
            .iter()
            .zip(&hs)
            .map(|(&i, &h)| {
                let mut t = theta.to_vec();
                t[i] = theta[i] + h;
                t
            })
            .collect();
        let refs: Vec<&[f64]> = ts.iter().map(|t| t.as_slice()).collect();
        let mut outs: Vec<Vec<f64>> = batch.iter().map(|_| Vec::with_capacity(r.len())).collect();
        let res = residual.eval_many(&refs, &mut outs);
        res.into_iter()
            .zip(hs.into_iter().zip(outs))
            .map(|(ok, col)| ok.map(|()| col))
            .collect::<Vec<_>>()
    });
    for (d, c) in cols.into_iter().flatten().enumerate() {
        let (h, rt) = c?;
        for (row, (a, b)) in rt.iter().zip(r).enumerate() {
            jac[(row, d)] = (a - b) / h;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_exponential_decay_parameters() {
        let ts: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let ys: Vec<f64> = ts.iter().map(|t| 2.0 * (-0.7 * t).exp() + 0.3).collect();
        let res = |th: &[f64], out: &mut Vec<f64>| {
            out.clear();
            out.extend(
                ts.iter()
                    .zip(&ys)
                    .map(|(t, y)| th[0] * (-th[1] * t).exp() + th[2] - y),
            );
            Ok(())
        };
        let b = Bounds {
            lo: &[0.0, 0.0, -1.0],
            hi: &[5.0, 5.0, 1.0],
            free: &[true; 3],
            fd_step: &[1e-6; 3],
        };
        let f = fit(res, &[1.0, 0.1, 0.0], b, LmOptions::default()).unwrap();
        assert!((f.theta[0] - 2.0).abs() < 1e-5, "{:?}", f.theta);
        assert!((f.theta[1] - 0.7).abs() < 1e-5);
        assert!((f.theta[2] - 0.3).abs() < 1e-5);
    }

    #[test]
    fn a_speculative_trial_leaves_the_fits_steps_and_count_as_they_were() {
        // a badly scaled Rosenbrock-like valley: LM rejects about half its trials there
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let res = |th: &[f64], out: &mut Vec<f64>| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            out.clear();
            out.push(10.0 * (th[1] - th[0] * th[0]));
            out.push(1.0 - th[0]);
            out.push(0.1 * (th[2] - 2.0 * th[1]));
            Ok(())
        };
        let b = Bounds {
            lo: &[-5.0; 3],
            hi: &[5.0; 3],
            free: &[true; 3],
            fd_step: &[1e-6; 3],
        };
        let plain = LmOptions {
            max_iterations: 200,
            rel_tol: 1e-14,
            max_evaluations: 2000,
            ..LmOptions::default()
        };
        let a = fit(res, &[-1.2, 1.0, 0.0], b, plain).unwrap();
        let before = calls.swap(0, std::sync::atomic::Ordering::Relaxed);
        let spec = fit(
            res,
            &[-1.2, 1.0, 0.0],
            b,
            LmOptions {
                speculate: true,
                ..plain
            },
        )
        .unwrap();
        let made = calls.load(std::sync::atomic::Ordering::Relaxed);
        // the instruments: the valley is followed to its minimum; the count is every call
        // without speculation, and speculation made calls it then dropped
        assert!((a.theta[0] - 1.0).abs() < 1e-6, "{:?}", a.theta);
        assert_eq!(before, a.evaluations);
        assert!(
            made > spec.evaluations,
            "{made} calls, {} counted",
            spec.evaluations
        );
        let bits = |t: &[f64]| t.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.theta), bits(&spec.theta));
        assert_eq!(a.cost.to_bits(), spec.cost.to_bits());
        assert_eq!(a.evaluations, spec.evaluations);
    }

    #[test]
    fn respects_bounds() {
        let res = |th: &[f64], out: &mut Vec<f64>| {
            out.clear();
            out.push(th[0] - 10.0);
            out.push(0.0);
            Ok(())
        };
        let b = Bounds {
            lo: &[-1.0],
            hi: &[1.0],
            free: &[true],
            fd_step: &[1e-6],
        };
        let f = fit(res, &[0.0], b, LmOptions::default()).unwrap();
        assert!((f.theta[0] - 1.0).abs() < 1e-12);
    }
}
