//! The delay-aware i-PI: the ultra-local model with a delayed input, and the ultra-local model
//! itself as the internal model of a Smith-style predictor.
//!
//! # The model
//! With `d` samples of delay in the loop (a slow level probe, a transport lag) beyond the one
//! period of the sampled loop, the measured output obeys the ultra-local model with a delayed
//! input, `dy/dt (t) = F(t) + b u(t - D)`, `D = d h` (Fliess & Join 2013, "Model-free
//! control", Int. J. Control 86(12), discuss delays in the ultra-local model this way; the
//! prediction below is Smith's, O. J. M. Smith 1957, "Closer control of loops with dead time",
//! Chem. Eng. Prog. 53, with the ultra-local model as the internal model). The increment
//! measured over period k reflects `u_{k-1-d}`, so the drift is estimated against the command
//! applied `d` samples earlier:
//!
//! ```text
//! F_del_k = dy_hat_k - b_p u_{k-1-d}
//! ```
//!
//! # The predictor
//! Integrating the ultra-local model over the `d` periods whose commands are sent but not yet
//! seen, with `F` held at `F_del_k`:
//!
//! ```text
//! y_pred_k  = y_k + h sum_{i=1..d} (F_del_k + b_p u_{k-i})
//!           = y_k + h (d dy_hat_k + b_p sum_{i=1..d} (u_{k-i} - u_{k-1-d}))
//! dy_pred_k = F_del_k + b_p u_{k-1} = dy_hat_k + b_p (u_{k-1} - u_{k-1-d})
//! ```
//!
//! is what the measurement will show `d` periods from now (for a probe delay: the level now),
//! and its slope. With `b_p = b`, `y_pred_{k+1} - y_pred_k = h (F + b u_k)`: the predicted
//! output has no delay, and the plain i-PI runs on it:
//!
//! ```text
//! F_k = dy_pred_k - alpha u_{k-1}            (= F_del_k + (b_p - alpha) u_{k-1})
//! e_k = yr_k - y_pred_k,   I_k = I_{k-1} + e_k h
//! u_k = (dyr_k - F_k)/alpha + KP (e_k + I_k/TI)
//!     = u_{k-1} + (dyr_k - dy_pred_k)/alpha + KP (e_k + I_k/TI)
//! ```
//!
//! with the anti-windup of [`crate::model_free::ModelFree`]. For `d = 0` it *is* that i-PI
//! (tested bit for bit), so the i-PI rule's gains for a delay-free plant apply.
//!
//! `b_p` is the internal model's input gain. `b_p = alpha` is the ultra-local model literally
//! (then `F_k = dy_hat_k - alpha u_{k-1-d}`, the brief form); but the i-PI rule makes
//! `alpha >> b` on purpose (noise), and a predictor with `alpha` in place of `b` announces
//! `alpha/b` times the response the plant will give: measured on the flume at 2 s of probe
//! delay, that loop is unstable (docs/delay.md). `tidebench tune` therefore sets `b_p` to the
//! step test's measured input gain `b = K/tau`.
//!
//! Why the law keeps `u_{k-1}` as its base and not `u_{k-1-d}`: writing `F` against the
//! delayed command directly (`u_k = u_{k-1-d} + ...`) splits the command into `d + 1`
//! interleaved sequences that only the slow cancellation `(1 - b/alpha)` couples; on the
//! flume, with `alpha >> b`, that form is unstable too.
//!
//! # Memory
//! Fixed capacity, no allocation: `d <=` [`MAX_DELAY_SAMPLES`] (25.4 s at h = 0.1 s), the
//! command ring holds the last `d + 1` commands.

use crate::derivative::{DerivativeEstimator, Estimator};
use crate::error::{positive, GainError};
use crate::limits::ActuatorLimits;
use crate::model_free::{Kind, ModelFreeGains};
use crate::{inputs_valid, ControlOutput, Controller, RefSample, Seconds, Steps};

const CAP: usize = 256;

/// Largest delay \[samples\] the predictor holds.
pub const MAX_DELAY_SAMPLES: u32 = (CAP - 2) as u32;

/// The delay-aware i-PI (module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct DelayAwareIpi {
    gains: ModelFreeGains,
    delay_samples: u32,
    predictor_gain_cm_per_s_step: f64,
    estimator: Estimator,
    limits: ActuatorLimits,
    integral_cm_s: f64,
    /// u_k at `head` once update k has committed it; u_{k-i} at `(head + CAP - i) % CAP`.
    u_ring: [i64; CAP],
    head: usize,
    u_prev: Steps,
    invalid: u64,
}

impl DelayAwareIpi {
    /// Validates the i-PI gains (alpha, KP, TI; TD unused), the delay, the predictor's input
    /// gain `b_p` [cm s^-1 step^-1] (module doc; `None`: alpha) and the limits.
    pub fn new(
        gains: ModelFreeGains,
        delay_samples: u32,
        predictor_gain_cm_per_s_step: Option<f64>,
        estimator: Estimator,
        limits: ActuatorLimits,
    ) -> Result<Self, GainError> {
        gains.validate(Kind::IPI)?;
        positive(gains.ti_s, "ti_s")?;
        let bp = predictor_gain_cm_per_s_step.unwrap_or(gains.alpha_cm_per_s_step);
        positive(bp, "predictor_gain_cm_per_s_step")?;
        if delay_samples > MAX_DELAY_SAMPLES {
            return Err(GainError::OutOfRange("delay_samples"));
        }
        limits.validate()?;
        let mut c = Self {
            gains,
            delay_samples,
            predictor_gain_cm_per_s_step: bp,
            estimator,
            limits,
            integral_cm_s: 0.0,
            u_ring: [0; CAP],
            head: 0,
            u_prev: Steps(0),
            invalid: 0,
        };
        c.reset(Steps(0.clamp(limits.min.0, limits.max.0)), 0.0);
        Ok(c)
    }

    /// The predictor's input gain b_p [cm s^-1 step^-1].
    pub fn predictor_gain_cm_per_s_step(&self) -> f64 {
        self.predictor_gain_cm_per_s_step
    }

    /// The delay d the predictor assumes \[samples\].
    pub fn delay_samples(&self) -> u32 {
        self.delay_samples
    }

    /// The gains.
    pub fn gains(&self) -> ModelFreeGains {
        self.gains
    }

    /// The error integral I [cm s] (of the predicted error).
    pub fn integral_cm_s(&self) -> f64 {
        self.integral_cm_s
    }

    /// During update k (head already advanced): u_{k-i}, `1 <= i < CAP`. After it: u_{k-i}
    /// with u_k at i = 0.
    #[inline]
    fn u_back(&self, i: usize) -> f64 {
        self.u_ring[(self.head + CAP - i) % CAP] as f64
    }

    #[inline]
    fn law(&self, base: f64, ff: f64, e: f64, integral: f64) -> f64 {
        let g = &self.gains;
        base + ff + g.kp_steps_per_cm * (e + integral / g.ti_s)
    }

    /// Records the command applied this period.
    #[inline]
    fn commit(&mut self, u: Steps) {
        self.u_ring[self.head] = u.0;
        self.u_prev = u;
    }
}

impl Controller for DelayAwareIpi {
    fn update(&mut self, y_cm: f64, r: RefSample, dt: Seconds) -> ControlOutput {
        let d = self.delay_samples as usize;
        let alpha = self.gains.alpha_cm_per_s_step;
        let bp = self.predictor_gain_cm_per_s_step;
        if !inputs_valid(y_cm, &r, dt) {
            // The held command is applied: the history records it, so the delay stays aligned
            // with the plant.
            self.invalid = self.invalid.saturating_add(1);
            let dy_hat = self.estimator.value();
            self.head = (self.head + 1) % CAP;
            let dy_pred = dy_hat + bp * (self.u_back(1) - self.u_back(1 + d));
            let u = self.u_prev;
            self.commit(u);
            return ControlOutput {
                u,
                u_unlimited: u.0 as f64,
                saturated: false,
                sample_valid: false,
                f_hat_cm_per_s: dy_pred - alpha * u.0 as f64,
                dy_hat_cm_per_s: dy_hat,
            };
        }
        let dy_hat = self.estimator.update(y_cm, dt);
        self.head = (self.head + 1) % CAP;
        let u_del = self.u_back(1 + d);
        let mut pending = 0.0;
        for i in 1..=d {
            pending += self.u_back(i) - u_del;
        }
        let y_pred = y_cm + dt.0 * (d as f64 * dy_hat + bp * pending);
        let dy_pred = dy_hat + bp * (self.u_back(1) - u_del);
        let f_hat = dy_pred - alpha * self.u_prev.0 as f64;
        let e = r.y_cm - y_pred;
        let ff = (r.dy_cm_per_s - dy_pred) / alpha;
        let integral = self.integral_cm_s + e * dt.0;
        let base = self.u_prev.0 as f64;
        let mut raw = self.law(base, ff, e, integral);
        let mut lim = self.limits.apply(self.u_prev, raw, dt);
        let deepening = f64::from(lim.direction) * e > 0.0;
        if deepening {
            raw = self.law(base, ff, e, self.integral_cm_s);
            lim = self.limits.apply(self.u_prev, raw, dt);
        } else if integral.is_finite() {
            self.integral_cm_s = integral;
        }
        self.commit(lim.u);
        ControlOutput {
            u: lim.u,
            u_unlimited: raw,
            saturated: lim.saturated(),
            sample_valid: true,
            f_hat_cm_per_s: f_hat,
            dy_hat_cm_per_s: dy_hat,
        }
    }

    fn reset(&mut self, u0: Steps, y0_cm: f64) {
        self.u_ring = [u0.0; CAP];
        self.head = 0;
        self.u_prev = u0;
        self.integral_cm_s = 0.0;
        self.estimator.reset(y0_cm);
        self.invalid = 0;
    }

    fn invalid_samples(&self) -> u64 {
        self.invalid
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::derivative::{Algebraic, Discretisation, Levant};
    use crate::model_free::ModelFree;

    const LIM: ActuatorLimits = ActuatorLimits {
        min: Steps(0),
        max: Steps(2_000_000),
        max_rate_steps_per_s: 20_000.0,
    };
    const G: ModelFreeGains = ModelFreeGains {
        alpha_cm_per_s_step: 1e-5,
        kp_steps_per_cm: 2000.0,
        ti_s: 40.0,
        td_s: 0.0,
    };
    const H: Seconds = Seconds(0.1);

    fn r(y: f64, dy: f64) -> RefSample {
        RefSample {
            y_cm: y,
            dy_cm_per_s: dy,
        }
    }

    fn levant() -> Estimator {
        Levant::new(2e-3, Discretisation::Implicit).unwrap().into()
    }

    /// A delayed integrator `y_{k+1} = y_k + h (F + b u_{k-d})` closed by `c` (y is what a
    /// probe with d samples of delay reads of a level x with `x_{k+1} = x_k + h (F + b u_k)`,
    /// `y_k = x_{k-d}`); returns the largest true-level error |yr_k - x_k| = |yr_k - y_{k+d}|
    /// over the last half of `n` periods.
    fn closed_loop<C: Controller>(c: &mut C, b: f64, d: usize, n: usize) -> f64 {
        let f = -b * 1e6; // the plant holds its level at u = 1e6
        let mut y = 33.5;
        let mut hist = [1_000_000i64; 512];
        c.reset(Steps(1_000_000), y);
        let mut worst: f64 = 0.0;
        let w = core::f64::consts::TAU / 480.0;
        let yr = |k: usize| 33.5 + 0.75 * libm::sin(w * k as f64 * H.0);
        for k in 0..n {
            let t = k as f64 * H.0;
            let rr = r(yr(k), 0.75 * w * libm::cos(w * t));
            if k > n / 2 + d {
                worst = worst.max((yr(k - d) - y).abs());
            }
            let o = c.update(y, rr, H);
            hist[k % 512] = o.u.0;
            let delayed = if k >= d {
                hist[(k - d) % 512]
            } else {
                1_000_000
            };
            y += H.0 * (f + b * delayed as f64);
            if !y.is_finite() || y.abs() > 1e6 {
                return f64::INFINITY;
            }
        }
        worst
    }

    #[test]
    fn zero_delay_is_the_plain_ipi_bit_for_bit() {
        for est in [
            levant(),
            Algebraic::new(2).unwrap().into(),
            Levant::new(1.0, Discretisation::Explicit).unwrap().into(),
        ] {
            let mut a = DelayAwareIpi::new(G, 0, None, est.clone(), LIM).unwrap();
            let mut b = ModelFree::new(Kind::IPI, G, est, LIM).unwrap();
            a.reset(Steps(1_000_000), 33.5);
            b.reset(Steps(1_000_000), 33.5);
            for k in 0..3000 {
                let t = k as f64 * 0.1;
                let y = 33.5 + 0.3 * libm::sin(t / 40.0) + 0.01 * libm::sin(7.0 * t);
                let rr = r(
                    33.5 + 0.75 * libm::sin(t / 76.0),
                    0.75 / 76.0 * libm::cos(t / 76.0),
                );
                let dt = if k == 1500 { Seconds(f64::NAN) } else { H };
                assert_eq!(a.update(y, rr, dt), b.update(y, rr, dt), "k = {k}");
            }
        }
    }

    fn backward_difference() -> Estimator {
        Algebraic::new(2).unwrap().into()
    }

    #[test]
    fn predictor_removes_the_delay_the_plain_ipi_breaks_down_on() {
        // The i-PI rule's regime alpha >> b: here alpha = 20 b, so b/alpha = 0.05 is three
        // times the plain i-PI's bound 2 sin(pi/(4d+2)) = 0.0156 at d = 100 (10 s).
        let d = 100;
        let b = G.alpha_cm_per_s_step / 20.0;
        assert!(b / G.alpha_cm_per_s_step > crate::tuning::alpha_ratio_bound(d as u32));
        let g = ModelFreeGains {
            kp_steps_per_cm: 0.04 / G.alpha_cm_per_s_step,
            ti_s: 100.0,
            ..G
        };
        let mut plain = ModelFree::new(Kind::IPI, g, backward_difference(), LIM).unwrap();
        let plain_err = closed_loop(&mut plain, b, d, 40_000);
        let mut aware =
            DelayAwareIpi::new(g, d as u32, Some(b), backward_difference(), LIM).unwrap();
        let aware_err = closed_loop(&mut aware, b, d, 40_000);
        // Broken down: a limit cycle (held by the rate limit) larger than the tide's 0.75 cm.
        assert!(plain_err > 0.75, "plain {plain_err}");
        assert!(aware_err < 0.02, "delay-aware {aware_err}");
    }

    #[test]
    fn alpha_bound_predicts_where_the_plain_ipi_breaks_down() {
        // The bound's own setting: a delayed integrator, backward-difference derivative, no
        // rate limit in the way, error dynamics slow (alpha KP = 0.002 s^-1) so the
        // cancellation loop is what can break. Band: holds at 0.8 x the bound, breaks at
        // 1.25 x (the bound is exact for the cancellation loop alone; the PI terms shift it).
        let lim = ActuatorLimits {
            min: Steps(-1_000_000_000),
            max: Steps(1_000_000_000),
            max_rate_steps_per_s: 1e12,
        };
        for d in [10usize, 20, 40] {
            let bound = crate::tuning::alpha_ratio_bound(d as u32);
            for (f, holds) in [(0.5, true), (0.8, true), (1.25, false), (2.0, false)] {
                let b = f * bound * G.alpha_cm_per_s_step;
                let g = ModelFreeGains {
                    kp_steps_per_cm: 0.002 / G.alpha_cm_per_s_step,
                    ti_s: 1000.0,
                    ..G
                };
                let mut c = ModelFree::new(Kind::IPI, g, backward_difference(), lim).unwrap();
                let err = closed_loop(&mut c, b, d, 40_000);
                if holds {
                    assert!(err < 0.1, "d = {d}, b/alpha = {f} x bound: {err}");
                } else {
                    assert!(err > 0.75, "d = {d}, b/alpha = {f} x bound: {err}");
                }
            }
        }
    }

    #[test]
    fn predictor_tolerates_a_predictor_gain_error() {
        let d = 20;
        let b = G.alpha_cm_per_s_step / 40.0;
        let g = ModelFreeGains {
            kp_steps_per_cm: 0.04 / G.alpha_cm_per_s_step,
            ti_s: 100.0,
            ..G
        };
        for bp_over_b in [0.7, 1.0, 1.3] {
            let mut c = DelayAwareIpi::new(g, d, Some(bp_over_b * b), levant(), LIM).unwrap();
            let err = closed_loop(&mut c, b, d as usize, 40_000);
            assert!(err < 0.02, "b_p/b = {bp_over_b}: {err}");
        }
    }

    #[test]
    fn rejects_a_delay_beyond_the_ring() {
        assert_eq!(
            DelayAwareIpi::new(G, MAX_DELAY_SAMPLES + 1, None, levant(), LIM),
            Err(GainError::OutOfRange("delay_samples"))
        );
        assert!(DelayAwareIpi::new(G, MAX_DELAY_SAMPLES, None, levant(), LIM).is_ok());
        assert_eq!(
            DelayAwareIpi::new(ModelFreeGains { ti_s: 0.0, ..G }, 1, None, levant(), LIM),
            Err(GainError::NonPositive("ti_s"))
        );
    }

    #[test]
    fn invalid_sample_holds_the_command_and_keeps_the_history_aligned() {
        let mut c = DelayAwareIpi::new(G, 3, None, levant(), LIM).unwrap();
        c.reset(Steps(1000), 1.0);
        let o1 = c.update(1.0, r(1.2, 0.0), H);
        let o2 = c.update(f64::NAN, r(1.2, 0.0), H);
        assert!(!o2.sample_valid);
        assert_eq!(o2.u, o1.u);
        assert_eq!(c.invalid_samples(), 1);
        // The held command is u_k in the history, u_{k-1} the same command, then the reset's.
        assert_eq!(c.u_back(0), o1.u.0 as f64);
        assert_eq!(c.u_back(1), o1.u.0 as f64);
        assert_eq!(c.u_back(2), 1000.0);
    }
}
