//! Each channel's measurement noise, estimated from the data, not from the model file: the
//! yardstick of the three verdicts ("consistent", "named", "unexplained") and the weights of
//! the fits.
//!
//! Method. The noise is what neither the model nor any function of the recorded input explains,
//! at the shortest time scale. From the residual `r` (simulated minus measured) of the
//! recalibrated model, take first differences `d_k = r_k - r_(k-1)` (slow model error cancels).
//! On a channel whose noise does not reach the input (not the controlled output in closed
//! loop), regress `d_k` on the past input increments `du_(k-1) .. du_(k-4)` and their
//! magnitudes, so that a mismatch that follows every move of the input (a drive profile the
//! model has wrong) counts as mismatch and not as noise; the controlled channel is not cleaned
//! this way, since its own noise drives the input. The noise is modelled as AR(1),
//! `n_k = phi n_(k-1) + w_k` (coloured probe noise): then `var(d) = 2 sigma^2 (1 - phi)` and the
//! lag-1 autocorrelation of `d` is `-(1 - phi) / 2`, so `phi = 1 + 2 rho_1` and
//! `sigma^2 = var(d) / (2 (1 - phi))` (white noise: `rho_1 = -1/2`, `phi = 0`). Robust scales
//! (1.4826 MAD) keep rare spikes from inflating it. Valid when the noise is stationary and
//! short-memory (phi below 0.95) and the model error changes slowly against the sample time or
//! with the input. A channel whose differences reach phi 0.95 is beyond that validity: its
//! noise is read as white from the same differences (`NoiseEstimate::beyond_validity`), since a
//! slow mismatch credited to an AR(1) noise of that memory would hide under a yardstick several
//! times too large (a weir on a compliant coupling ringing at 4 s read 10 times the
//! potentiometer's noise, and the verdict said "named" over it).

use crate::normal::SIGMA_PER_MAD;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// The noise estimate of one channel.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct NoiseEstimate {
    /// Standard deviation of the noise [channel unit].
    pub sigma: f64,
    /// Lag-1 correlation of the noise (AR(1) coefficient; 0 = white), at most [`MAX_PHI`].
    pub phi: f64,
    /// The differences are correlated up to [`MAX_PHI`], beyond the method's validity (no
    /// short-memory noise is that slow: a slow mismatch, such as a ringing the model lacks, is
    /// in them). Then `sigma` is their white-noise reading, `s_d / sqrt(2)`, the smallest noise
    /// they allow, and the report says so.
    pub beyond_validity: bool,
    /// Whether the past input was regressed out (channels that do not feed the input back).
    pub input_cleaned: bool,
    /// Samples used.
    pub samples: usize,
}

/// Largest AR(1) coefficient the estimate believes (beyond it, noise and slow error cannot be
/// told apart at this sample time).
pub const MAX_PHI: f64 = 0.95;

fn mad_scale(x: &[f64]) -> f64 {
    let mut v: Vec<f64> = x.iter().copied().filter(|v| v.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let med = v[v.len() / 2];
    let mut dev: Vec<f64> = v.iter().map(|x| (x - med).abs()).collect();
    dev.sort_by(|a, b| a.total_cmp(b));
    SIGMA_PER_MAD * dev[dev.len() / 2]
}

/// Robust lag-1 autocorrelation: the correlation of the pairs inside 5 robust sigmas.
fn lag1(d: &[f64], scale: f64) -> f64 {
    let ok = |v: f64| v.is_finite() && v.abs() <= 5.0 * scale;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for w in d.windows(2) {
        if ok(w[0]) && ok(w[1]) {
            sxy += w[0] * w[1];
            sxx += w[0] * w[0];
            syy += w[1] * w[1];
        }
    }
    if sxx > 0.0 && syy > 0.0 {
        sxy / (sxx * syy).sqrt()
    } else {
        -0.5
    }
}

/// Remove from `d` its least-squares fit on past input increments (lags 1-4, and their
/// magnitudes). `u` is aligned with `d` (same index = same sample).
fn clean(d: &[f64], u: &[f64]) -> Vec<f64> {
    const LAGS: usize = 4;
    let n = d.len();
    if n < 50 || u.len() != n {
        return d.to_vec();
    }
    let du: Vec<f64> = (0..n)
        .map(|k| if k > 0 { u[k] - u[k - 1] } else { 0.0 })
        .collect();
    let rows: Vec<usize> = (LAGS + 1..n)
        .filter(|&k| d[k].is_finite() && (1..=LAGS).all(|l| du[k - l].is_finite()))
        .collect();
    let p = 2 * LAGS + 1;
    if rows.len() < 10 * p {
        return d.to_vec();
    }
    let x = DMatrix::from_fn(rows.len(), p, |i, j| {
        let k = rows[i];
        match j {
            0 => 1.0,
            j if j <= LAGS => du[k - j],
            j => du[k - (j - LAGS)].abs(),
        }
    });
    let y = DVector::from_iterator(rows.len(), rows.iter().map(|&k| d[k]));
    let xtx = x.transpose() * &x;
    let Some(ch) = xtx.cholesky() else {
        return d.to_vec();
    };
    let beta = ch.solve(&(x.transpose() * &y));
    let fit = &x * beta;
    let mut out = vec![f64::NAN; n];
    for (i, &k) in rows.iter().enumerate() {
        out[k] = d[k] - fit[i];
    }
    out
}

/// Estimate the noise of one channel from its residual segments `r` (simulated minus measured,
/// NaN where unmeasured) and the input over the same samples `u`; `input_clean` as in the
/// module docs.
pub fn estimate(segments: &[(&[f64], &[f64])], input_clean: bool) -> NoiseEstimate {
    let mut all = Vec::new();
    for (r, u) in segments {
        let d: Vec<f64> = (0..r.len())
            .map(|k| if k > 0 { r[k] - r[k - 1] } else { f64::NAN })
            .collect();
        let d = if input_clean { clean(&d, u) } else { d };
        all.extend(d);
        all.push(f64::NAN); // no pair across a segment boundary
    }
    let s_d = mad_scale(&all);
    let rho = lag1(&all, s_d);
    let phi = (1.0 + 2.0 * rho).clamp(0.0, MAX_PHI);
    let beyond_validity = phi >= MAX_PHI;
    // Beyond the method's validity the differences are not noise-like: read them as white
    // noise, the smallest noise they allow, so that a slow mismatch is not credited to noise.
    let sigma = if beyond_validity {
        s_d / 2f64.sqrt()
    } else {
        s_d / (2.0 * (1.0 - phi)).sqrt()
    };
    NoiseEstimate {
        sigma,
        phi,
        beyond_validity,
        input_cleaned: input_clean,
        samples: all.iter().filter(|v| v.is_finite()).count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn ar1(n: usize, phi: f64, sigma: f64, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let w = Normal::new(0.0, sigma * (1.0 - phi * phi).sqrt()).unwrap();
        let mut x = 0.0;
        (0..n)
            .map(|_| {
                x = phi * x + w.sample(&mut rng);
                x
            })
            .collect()
    }

    #[test]
    fn white_and_coloured_noise_are_measured_at_their_sigma() {
        for (phi, seed) in [(0.0, 1), (0.5, 2), (0.8, 3)] {
            let r = ar1(20_000, phi, 0.01, seed);
            let u = vec![0.0; r.len()];
            let e = estimate(&[(&r, &u)], false);
            assert!((e.sigma / 0.01 - 1.0).abs() < 0.08, "phi {phi}: {e:?}");
            assert!((e.phi - phi).abs() < 0.06, "phi {phi}: {e:?}");
            assert!(!e.beyond_validity, "phi {phi}: {e:?}");
        }
    }

    #[test]
    fn a_slow_model_error_is_not_counted_as_noise() {
        let mut r = ar1(20_000, 0.0, 0.01, 4);
        for (k, v) in r.iter_mut().enumerate() {
            *v += 0.1 * (k as f64 / 500.0).sin(); // ten times the noise, slow
        }
        let u = vec![0.0; r.len()];
        let e = estimate(&[(&r, &u)], false);
        assert!((e.sigma / 0.01 - 1.0).abs() < 0.1, "{e:?}");
    }

    #[test]
    fn a_mismatch_that_follows_every_input_move_is_not_counted_as_noise() {
        // the instrument first: without cleaning, a per-move error reads as noise
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let step = Normal::new(0.0, 1.0).unwrap();
        let u: Vec<f64> = (0..20_000).map(|_| step.sample(&mut rng)).collect();
        let mut r = ar1(u.len(), 0.0, 0.01, 6);
        for k in 1..r.len() {
            r[k] += 0.05 * (u[k - 1] - if k > 1 { u[k - 2] } else { 0.0 });
        }
        let raw = estimate(&[(&r, &u)], false);
        assert!(raw.sigma > 0.03, "{raw:?}");
        let cleaned = estimate(&[(&r, &u)], true);
        assert!((cleaned.sigma / 0.01 - 1.0).abs() < 0.15, "{cleaned:?}");
    }

    /// Regression (a weir on a compliant coupling rang at 4 s; the potentiometer's residual was
    /// read as AR(1) noise at the bound phi 0.95, ten times the sensor's noise, and the verdict
    /// said "named" over a mismatch 15 times the true noise): a ringing of 40 samples' period,
    /// fifteen times the white noise, is beyond the method's validity and is not credited to
    /// the noise.
    #[test]
    fn a_ringing_the_model_lacks_is_not_read_as_slow_noise() {
        let mut r = ar1(20_000, 0.0, 0.01, 7);
        for (k, v) in r.iter_mut().enumerate() {
            *v += 0.15 * (2.0 * std::f64::consts::PI * k as f64 / 40.0).sin();
        }
        let u = vec![0.0; r.len()];
        let e = estimate(&[(&r, &u)], false);
        assert!(e.beyond_validity, "{e:?}");
        // the instrument: the AR(1) reading at the bound is several times the noise
        let ar1_reading = e.sigma * 2f64.sqrt() / (2.0 * (1.0 - MAX_PHI)).sqrt();
        assert!(ar1_reading > 0.04, "{ar1_reading}");
        assert!(e.sigma < 0.02, "{e:?}");
    }
}
