//! Tuning rules: SIMC and AMIGO for the PI, the documented rule for the i-PI, and the i-PI's
//! equivalent PI + double integrator.

use crate::error::{positive, GainError};
use crate::model_free::ModelFreeGains;
use crate::pi::PiGains;
use core::f64::consts::PI;
use wire::Seconds;

/// First-order plus dead time model `y(s)/u(s) = K e^{-theta s} / (tau s + 1)`, as identified
/// from a step test of the plant (the controller crate never holds a plant model; this is only
/// the input of the PI tuning rules).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fopdt {
    /// Static gain K [cm/step].
    pub gain_cm_per_step: f64,
    /// Time constant tau \[s\].
    pub tau_s: f64,
    /// Dead time theta \[s\].
    pub delay_s: f64,
}

/// SIMC PI rule (Skogestad 2003, "Simple analytic rules for model reduction and PID
/// controller tuning", J. Process Control 13):
///
/// `kp = tau / (K (tau_c + theta))` [steps/cm], `ti = min(tau, 4 (tau_c + theta))` \[s\].
///
/// `tau_c_s` is the desired closed-loop time constant; Skogestad's "tight" default is
/// `tau_c = theta`. No validation here: non-positive or non-finite inputs give gains that
/// [`crate::pi::Pi::new`] rejects.
pub fn simc_pi(m: &Fopdt, tau_c_s: f64) -> PiGains {
    let s = tau_c_s + m.delay_s;
    PiGains {
        kp_steps_per_cm: m.tau_s / (m.gain_cm_per_step * s),
        ti_s: m.tau_s.min(4.0 * s),
    }
}

/// AMIGO PI rule (Åström & Hägglund 2006, "Advanced PID Control", ISA, section 7.6; first in
/// "Revisiting the Ziegler-Nichols step response method for PID control", J. Process Control
/// 14, 2004), with `T = tau`, `L = theta`:
///
/// ```text
/// K kp = 0.15 + (0.35 - L T / (L + T)^2) T / L
/// ti   = 0.35 L + 13 L T^2 / (T^2 + 12 L T + 7 L^2)
/// ```
///
/// Needs `L > 0` (the rule is undefined for a delay-free model: `kp` is infinite).
pub fn amigo_pi(m: &Fopdt) -> PiGains {
    let (k, t, l) = (m.gain_cm_per_step, m.tau_s, m.delay_s);
    let kkp = 0.15 + (0.35 - l * t / ((l + t) * (l + t))) * t / l;
    PiGains {
        kp_steps_per_cm: kkp / k,
        ti_s: 0.35 * l + 13.0 * l * t * t / (t * t + 12.0 * l * t + 7.0 * l * l),
    }
}

/// Stability bound on `b / alpha` (true input gain over the model-free alpha) with `d`
/// samples of input delay in addition to the one-period delay of the sampled loop:
/// `2 sin(pi / (4 d + 2))`.
///
/// Why: with a backward-difference derivative, the F-cancellation error of the i-P/i-PI
/// obeys `u_k - u_{k-1} + (b/alpha) u_{k-1-d} = (terms in the reference)`, whose
/// characteristic polynomial `z^{d+1} - z^d + rho` has all roots in the unit circle iff
/// `0 < rho < 2 sin(pi / (2 (2 d + 1)))`. Values: d = 0: 2 (the familiar `0 < b/alpha < 2`),
/// d = 1: 1, d = 2: 0.618.
pub fn alpha_ratio_bound(delay_samples: u32) -> f64 {
    2.0 * libm::sin(PI / (4.0 * delay_samples as f64 + 2.0))
}

/// The documented, repeatable rule for i-PI parameters, from what a step test measures.
///
/// Unsaturated, the discrete i-PI is a PI plus a double integrator (see [`ipi_equivalent`]):
/// `C(s) = (1/(alpha h)) (s^2 + alpha KP s + alpha KP/TI) / s^2`. On a plant whose fast
/// behaviour is `dy/dt = b u`, the closed loop is
/// `s^3 + w_h s^2 + w_h alpha KP s + w_h alpha KP / TI = 0` with the *cancellation pole*
/// `w_h = b / (alpha h)`. The designed error dynamics `s^2 + alpha KP s + alpha KP/TI` appear
/// only when `w_h` sits above them (Routh: stable iff `w_h > 1/TI`), and the derivative
/// estimator has to be faster still. The rule puts three bands a factor 3 apart:
/// error dynamics `w_n` (critically damped, `alpha KP = 2 w_n`, `TI = 2/w_n`),
/// cancellation `w_h = 3 w_n`, differentiator `w_d = 3 w_h`, with Levant's gain from the
/// small-signal bandwidth of the super-twisting differentiator on noise sigma,
/// `w_d^2 = lambda1 L / sigma`. With `w_n` normalised away the loop polynomial is
/// `p^3 + 3 p^2 + 6 p + 3`, which Routh passes (18 > 3).
///
/// `w_n` is the largest value inside two limits:
/// * **noise**: the command jitter from the differentiator's noise, about `sqrt(L sigma)/alpha`
///   per period, fits the drive's rate limit `r_max h` with a factor 1.2 to spare:
///   `27 sigma w_n^2 / (sqrt(lambda1) b) <= r_max / 1.2`;
/// * **lag**: `w_d (theta + h) <= 1/3`, theta the identified dead time and h the sampling
///   delay (so also `w_d h <= 1/3`: the differentiator is resolved by the sampling).
///
/// Then `alpha = b/(h w_h)`, so `b/alpha = 3 h w_n`, far inside
/// [`alpha_ratio_bound`] for any delay the lag limit admits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IpiRule {
    /// Measured input gain b of the plant, `dy/dt` per step [cm s^-1 step^-1], `> 0`.
    pub input_gain_cm_per_s_step: f64,
    /// Standard deviation of the measured level at rest \[cm\], `> 0`.
    pub noise_sigma_cm: f64,
    /// Identified dead time theta \[s\], `>= 0`.
    pub delay_s: f64,
    /// Control period h.
    pub h: Seconds,
    /// Drive rate limit [steps/s], `> 0`.
    pub max_rate_steps_per_s: f64,
}

/// Which limit set `w_n` in [`IpiRule`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RuleLimit {
    /// The differentiator's noise through 1/alpha would exceed the drive's rate limit.
    Noise,
    /// The differentiator would not be slower than the dead time plus the sampling delay.
    Lag,
}

/// The rule's output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IpiDesign {
    /// alpha, KP, TI (TD = 0).
    pub gains: ModelFreeGains,
    /// Levant gain L [cm/s^2] (with lambda1 = [`crate::derivative::Levant::LAMBDA1`]).
    pub levant_l_cm_per_s2: f64,
    /// Error-dynamics natural frequency [rad/s].
    pub omega_n_rad_s: f64,
    /// Which limit set omega_n.
    pub limited_by: RuleLimit,
}

/// Applies [`IpiRule`]; rejects non-finite or non-positive inputs.
pub fn ipi_from_rule(rule: &IpiRule) -> Result<IpiDesign, GainError> {
    positive(rule.input_gain_cm_per_s_step, "input_gain_cm_per_s_step")?;
    positive(rule.noise_sigma_cm, "noise_sigma_cm")?;
    positive(rule.h.s(), "h")?;
    positive(rule.max_rate_steps_per_s, "max_rate_steps_per_s")?;
    if !rule.delay_s.is_finite() {
        return Err(GainError::NonFinite("delay_s"));
    }
    if rule.delay_s < 0.0 {
        return Err(GainError::Negative("delay_s"));
    }
    let lambda1 = crate::derivative::Levant::LAMBDA1;
    let (b, sigma, h) = (
        rule.input_gain_cm_per_s_step,
        rule.noise_sigma_cm,
        rule.h.s(),
    );
    let noise =
        libm::sqrt(libm::sqrt(lambda1) * b * rule.max_rate_steps_per_s / (1.2 * 27.0 * sigma));
    let lag = 1.0 / (27.0 * (rule.delay_s + h));
    let mut omega_n = noise;
    let mut limited_by = RuleLimit::Noise;
    if lag < omega_n {
        omega_n = lag;
        limited_by = RuleLimit::Lag;
    }
    let omega_h = 3.0 * omega_n;
    let omega_d = 3.0 * omega_h;
    let alpha = b / (h * omega_h);
    let gains = ModelFreeGains {
        alpha_cm_per_s_step: alpha,
        kp_steps_per_cm: 2.0 * omega_n / alpha,
        ti_s: 2.0 / omega_n,
        td_s: 0.0,
    };
    // Extreme but finite inputs can still overflow.
    gains.validate(crate::model_free::Kind::IPI)?;
    Ok(IpiDesign {
        gains,
        levant_l_cm_per_s2: sigma * omega_d * omega_d / lambda1,
        omega_n_rad_s: omega_n,
        limited_by,
    })
}

/// The i-PI written as a PI plus a double integrator (gains in the actuator units, scaling
/// with `1/(alpha h)` and `1/h`).
///
/// Derivation from the discrete law, unsaturated, with `u_{k-1}` the previous command and a
/// backward-difference derivative (`dy_hat_k = (y_k - y_{k-1})/h`, and the reference
/// derivative taken the same way, so `dyr_k - dy_hat_k = (e_k - e_{k-1})/h`):
///
/// ```text
/// u_k - u_{k-1} = (dyr_k - dy_hat_k)/alpha + KP e_k + KP I_k / TI,   I_k = I_{k-1} + h e_k
///              = kp_eq (e_k - e_{k-1}) + ki_eq h e_k + kii_eq h I_k
/// kp_eq  = 1 / (alpha h)  [steps/cm]
/// ki_eq  = KP / h         [steps/(cm s)]
/// kii_eq = KP / (TI h)    [steps/(cm s^2)]
/// ```
///
/// Summed over k this is `u = u0 + kp_eq e + ki_eq integral e dt + kii_eq double-integral e`
/// (up to the constant `-kp_eq e_0`). It shows why the paper's published `alpha`, `KP`, `TI`
/// only mean something at its actuator scale and control period. Tested numerically against
/// [`crate::model_free::ModelFree`] (tests/it/properties.rs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquivalentPi {
    /// Proportional gain on e [steps/cm].
    pub kp_steps_per_cm: f64,
    /// Gain on the integral of e [steps/(cm s)].
    pub ki_steps_per_cm_s: f64,
    /// Gain on the double integral of e [steps/(cm s^2)].
    pub kii_steps_per_cm_s2: f64,
}

/// The [`EquivalentPi`] of i-PI gains `g` at control period `h`.
pub fn ipi_equivalent(g: &ModelFreeGains, h: Seconds) -> EquivalentPi {
    EquivalentPi {
        kp_steps_per_cm: 1.0 / (g.alpha_cm_per_s_step * h.0),
        ki_steps_per_cm_s: g.kp_steps_per_cm / h.0,
        kii_steps_per_cm_s2: g.kp_steps_per_cm / (g.ti_s * h.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simc_values() {
        let m = Fopdt {
            gain_cm_per_step: 1e-4,
            tau_s: 20.0,
            delay_s: 2.0,
        };
        let g = simc_pi(&m, 2.0);
        assert!((g.kp_steps_per_cm - 20.0 / (1e-4 * 4.0)).abs() < 1e-6);
        assert_eq!(g.ti_s, 16.0);
        // Slow lag: ti = tau.
        let g = simc_pi(&Fopdt { tau_s: 5.0, ..m }, 2.0);
        assert_eq!(g.ti_s, 5.0);
    }

    #[test]
    fn amigo_values() {
        let m = Fopdt {
            gain_cm_per_step: 1.0,
            tau_s: 1.0,
            delay_s: 1.0,
        };
        let g = amigo_pi(&m);
        assert!((g.kp_steps_per_cm - 0.25).abs() < 1e-12);
        assert!((g.ti_s - 1.0).abs() < 1e-12);
        // Lag dominated T = 10, L = 1, K = 2: K kp = 0.15 + (0.35 - 10/121) * 10.
        let g = amigo_pi(&Fopdt {
            gain_cm_per_step: 2.0,
            tau_s: 10.0,
            delay_s: 1.0,
        });
        let kkp = 0.15 + (0.35 - 10.0 / 121.0) * 10.0;
        assert!((g.kp_steps_per_cm - kkp / 2.0).abs() < 1e-12);
        assert!((g.ti_s - (0.35 + 1300.0 / (100.0 + 120.0 + 7.0))).abs() < 1e-12);
    }

    /// Simulates `u_k = u_{k-1} - rho u_{k-1-d}` from an impulse; returns the final |u|.
    fn loop_response(rho: f64, d: usize) -> f64 {
        let mut hist = [0.0f64; 16];
        hist[0] = 1.0;
        let mut last = 0.0;
        for k in 1..20_000 {
            let prev = hist[(k - 1) % 16];
            let delayed = if k > d { hist[(k - 1 - d) % 16] } else { 0.0 };
            last = prev - rho * delayed;
            hist[k % 16] = last;
            if last.abs() > 1e6 {
                break;
            }
        }
        last.abs()
    }

    #[test]
    fn alpha_ratio_bound_is_the_stability_edge() {
        assert!((alpha_ratio_bound(0) - 2.0).abs() < 1e-15);
        assert!((alpha_ratio_bound(1) - 1.0).abs() < 1e-15);
        for d in 0..5u32 {
            let b = alpha_ratio_bound(d);
            assert!(loop_response(0.97 * b, d as usize) < 1e-6, "d={d} inside");
            assert!(loop_response(1.03 * b, d as usize) > 1e3, "d={d} outside");
        }
    }

    fn nominal_rule() -> IpiRule {
        // Roughly the Padova flume: b ~ 4.7e-8 cm/(s step), 0.01 cm probe noise, h = 0.1 s.
        IpiRule {
            input_gain_cm_per_s_step: 4.7e-8,
            noise_sigma_cm: 0.01,
            delay_s: 0.1,
            h: Seconds(0.1),
            max_rate_steps_per_s: 20_000.0,
        }
    }

    #[test]
    fn ipi_rule_gives_critically_damped_error_dynamics_and_separated_bands() {
        let d = ipi_from_rule(&nominal_rule()).unwrap();
        let g = d.gains;
        let a1 = g.alpha_cm_per_s_step * g.kp_steps_per_cm;
        let a0 = a1 / g.ti_s;
        assert!((a1 - 2.0 * d.omega_n_rad_s).abs() < 1e-12);
        // Critically damped: discriminant a1^2 - 4 a0 = 0.
        assert!((a1 * a1 - 4.0 * a0).abs() < 1e-12);
        assert_eq!(g.td_s, 0.0);
        // Cancellation pole b/(alpha h) three times the error dynamics, above 1/TI (Routh).
        let wh = 4.7e-8 / (g.alpha_cm_per_s_step * 0.1);
        assert!((wh / d.omega_n_rad_s - 3.0).abs() < 1e-9);
        assert!(wh > 1.0 / g.ti_s);
        // Differentiator bandwidth sqrt(lambda1 L / sigma) three times the cancellation.
        let wd = libm::sqrt(crate::derivative::Levant::LAMBDA1 * d.levant_l_cm_per_s2 / 0.01);
        assert!((wd / wh - 3.0).abs() < 1e-9);
        assert_eq!(d.limited_by, RuleLimit::Noise);
    }

    #[test]
    fn ipi_rule_noise_limit_fits_the_jitter_into_the_rate_limit() {
        let r = nominal_rule();
        let d = ipi_from_rule(&r).unwrap();
        let jitter =
            libm::sqrt(d.levant_l_cm_per_s2 * r.noise_sigma_cm) / d.gains.alpha_cm_per_s_step;
        let per_period = r.max_rate_steps_per_s * r.h.s();
        // sqrt(L sigma)/alpha = 27 sigma w_n^2 h / (sqrt(lambda1) b) = per_period / 1.2.
        assert!(
            (jitter * 1.2 / per_period - 1.0).abs() < 1e-9,
            "{jitter} vs {per_period}"
        );
    }

    #[test]
    fn ipi_rule_slows_down_for_delay_and_short_periods() {
        let r = nominal_rule();
        let base = ipi_from_rule(&r).unwrap();
        let delayed = ipi_from_rule(&IpiRule { delay_s: 4.0, ..r }).unwrap();
        assert_eq!(delayed.limited_by, RuleLimit::Lag);
        assert!(delayed.omega_n_rad_s < base.omega_n_rad_s);
        let quiet = ipi_from_rule(&IpiRule {
            noise_sigma_cm: 1e-9,
            delay_s: 0.0,
            ..r
        })
        .unwrap();
        assert_eq!(quiet.limited_by, RuleLimit::Lag);
        // w_d h = 9 w_n h = 1/3 at zero dead time.
        assert!((9.0 * quiet.omega_n_rad_s * 0.1 - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn ipi_rule_rejects_bad_inputs() {
        let ok = nominal_rule();
        assert_eq!(
            ipi_from_rule(&IpiRule {
                noise_sigma_cm: 0.0,
                ..ok
            }),
            Err(GainError::NonPositive("noise_sigma_cm"))
        );
        assert_eq!(
            ipi_from_rule(&IpiRule {
                delay_s: -1.0,
                ..ok
            }),
            Err(GainError::Negative("delay_s"))
        );
        assert_eq!(
            ipi_from_rule(&IpiRule {
                input_gain_cm_per_s_step: f64::NAN,
                ..ok
            }),
            Err(GainError::NonFinite("input_gain_cm_per_s_step"))
        );
        assert_eq!(
            ipi_from_rule(&IpiRule {
                delay_s: f64::INFINITY,
                ..ok
            }),
            Err(GainError::NonFinite("delay_s"))
        );
    }

    #[test]
    fn equivalent_gains_of_the_paper_ipi() {
        let e = ipi_equivalent(&crate::paper::IPI, Seconds(0.1));
        assert!((e.kp_steps_per_cm - 2000.0).abs() < 1e-9);
        assert!((e.ki_steps_per_cm_s - 1750.0).abs() < 1e-9);
        assert!((e.kii_steps_per_cm_s2 - 1750.0).abs() < 1e-9);
    }
}
