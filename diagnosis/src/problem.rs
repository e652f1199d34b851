//! The weighted least-squares problem every fit and screen works on: a rig on its data, what
//! each residual compares against, the channel weights, and the weighted residuals of a
//! structure. The fits themselves (recalibration, the ladder) are in [`crate::engine`].

use crate::effects::Effect;
use crate::error::SimError;
use crate::model::{Horizon, Rig};
use crate::normal::MEDIAN_ABS_STANDARD_NORMAL;

/// Per-sample weighted residuals of a structure: `(train, heldout)` as flat vectors, plus per
/// channel (train, heldout) residuals.
pub struct Residuals {
    /// Weighted training residuals.
    pub train_w: Vec<f64>,
    /// Weighted squared held-out residual per held-out sample (summed over channels).
    pub heldout_w2: Vec<f64>,
    /// Raw residual `sim - meas` per experiment, channel, sample (NaN where no measurement).
    pub raw: Vec<Vec<Vec<f64>>>,
}

/// The problem: a rig, its measurements and channel weights.
pub struct Problem<'a> {
    /// The family on its data.
    pub rig: &'a dyn Rig,
    /// What each residual compares against.
    pub meas: Vec<Vec<Vec<f64>>>,
    /// Weight per channel (1 / noise scale).
    pub weights: Vec<f64>,
}

impl<'a> Problem<'a> {
    /// Set up with channel weights from a robust noise estimate of each channel
    /// (median absolute second difference / 0.6745 / sqrt 6, floored at 1e-6 of the range).
    pub fn new(rig: &'a dyn Rig) -> Self {
        let meas = rig.measured();
        let nc = rig.channels().len();
        let weights = (0..nc)
            .map(|c| {
                let mut d2 = Vec::new();
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for ex in &meas {
                    let y = &ex[c];
                    for k in 2..y.len() {
                        let v = y[k] - 2.0 * y[k - 1] + y[k - 2];
                        if v.is_finite() {
                            d2.push(v.abs());
                        }
                        lo = lo.min(y[k]);
                        hi = hi.max(y[k]);
                    }
                }
                d2.sort_by(|a, b| a.total_cmp(b));
                let med = d2.get(d2.len() / 2).copied().unwrap_or(1.0);
                let s = (med / MEDIAN_ABS_STANDARD_NORMAL / 6f64.sqrt())
                    .max(1e-6 * (hi - lo).abs())
                    .max(1e-12);
                1.0 / s
            })
            .collect();
        Self { rig, meas, weights }
    }

    /// Weight each channel by the inverse of its noise `sigma` (estimated from the data).
    pub fn reweight(&mut self, sigma: &[f64]) {
        for (w, s) in self.weights.iter_mut().zip(sigma) {
            if s.is_finite() && *s > 0.0 {
                *w = 1.0 / s;
            }
        }
    }

    /// Simulate and form residuals.
    pub fn residuals(&self, effects: &[Effect], theta: &[f64]) -> Result<Residuals, SimError> {
        let mut sim = Vec::new();
        self.rig.simulate(effects, theta, &mut sim)?;
        let mut train_w = Vec::new();
        let mut heldout_w2 = Vec::new();
        let mut raw = Vec::new();
        for (e, ex) in self.rig.experiments().iter().enumerate() {
            let re: Vec<Vec<f64>> = sim[e]
                .iter()
                .zip(&self.meas[e])
                .take(self.weights.len())
                .map(|(sc, mc)| sc.iter().zip(mc).map(|(s, m)| s - m).collect())
                .collect();
            for (k, &is_train) in ex.train.iter().enumerate() {
                let mut acc = 0.0;
                for (rc, w) in re.iter().zip(&self.weights) {
                    let v = rc[k];
                    if v.is_finite() {
                        if is_train {
                            train_w.push(v * w);
                        } else {
                            acc += (v * w).powi(2);
                        }
                    }
                }
                if !is_train {
                    heldout_w2.push(acc);
                }
            }
            raw.push(re);
        }
        Ok(Residuals {
            train_w,
            heldout_w2,
            raw,
        })
    }

    /// The weighted training residuals of a structure alone ([`Residuals::train_w`], the same
    /// to the bit): the simulation runs to [`Horizon::Train`] only, which is all a fit reads.
    pub fn train_residuals(&self, effects: &[Effect], theta: &[f64]) -> Result<Vec<f64>, SimError> {
        let mut sim = Vec::new();
        self.rig
            .simulate_to(effects, theta, Horizon::Train, &mut sim)?;
        Ok(self.weighted_train(&sim))
    }

    /// [`Problem::train_residuals`] for several parameter vectors of one structure at once
    /// ([`Rig::simulate_many`]: a family may run them together).
    pub fn train_residuals_many(
        &self,
        effects: &[Effect],
        thetas: &[&[f64]],
    ) -> Vec<Result<Vec<f64>, SimError>> {
        let mut sims: Vec<Vec<Vec<Vec<f64>>>> = thetas.iter().map(|_| Vec::new()).collect();
        let r = self
            .rig
            .simulate_many(effects, thetas, Horizon::Train, &mut sims);
        r.into_iter()
            .zip(&sims)
            .map(|(r, sim)| r.map(|()| self.weighted_train(sim)))
            .collect()
    }

    /// The weighted training residuals of simulated outputs `sim` (the order and arithmetic of
    /// [`Problem::residuals`]: by experiment, sample, channel; non-finite ones left out).
    fn weighted_train(&self, sim: &[Vec<Vec<f64>>]) -> Vec<f64> {
        let exps = self.rig.experiments();
        let cap: usize = exps
            .iter()
            .map(|ex| ex.train_end() * self.weights.len())
            .sum();
        let mut train_w = Vec::with_capacity(cap);
        for (e, ex) in exps.iter().enumerate() {
            let end = ex.train_end();
            let chans: Vec<(&[f64], &[f64], f64)> = sim[e]
                .iter()
                .zip(&self.meas[e])
                .zip(&self.weights)
                .map(|((sc, mc), &w)| (&sc[..end], &mc[..end], w))
                .collect();
            for k in (0..end).filter(|&k| ex.train[k]) {
                for &(sc, mc, w) in &chans {
                    let v = sc[k] - mc[k];
                    if v.is_finite() {
                        train_w.push(v * w);
                    }
                }
            }
        }
        train_w
    }

    /// Per-channel (train, held-out) RMS of the raw residual.
    pub fn channel_rms(&self, r: &Residuals) -> (Vec<f64>, Vec<f64>) {
        let nc = self.weights.len();
        let mut acc = vec![[0.0f64; 4]; nc];
        for (e, ex) in self.rig.experiments().iter().enumerate() {
            for (c, a) in acc.iter_mut().enumerate() {
                for k in 0..ex.len() {
                    let v = r.raw[e][c][k];
                    if v.is_finite() {
                        let i = if ex.train[k] { 0 } else { 2 };
                        a[i] += v * v;
                        a[i + 1] += 1.0;
                    }
                }
            }
        }
        let f = |s: f64, n: f64| if n > 0.0 { (s / n).sqrt() } else { f64::NAN };
        (
            acc.iter().map(|a| f(a[0], a[1])).collect(),
            acc.iter().map(|a| f(a[2], a[3])).collect(),
        )
    }
}
