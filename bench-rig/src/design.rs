//! The i-PI rule applied to an identification, and the design check every model-free run
//! reports: why a parameter set works or fails on this plant.
//!
//! The rule itself is plant-agnostic and lives in `controller::tuning::ipi_from_rule` (its doc
//! derives it); this module feeds it what the step test of [`crate::identify`] measured.

use crate::identify::Identification;
use controller::model_free::ModelFreeGains;
use controller::tuning::{ipi_from_rule, IpiRule, RuleLimit};
use serde::Serialize;
use wire::Seconds;

/// The rule's output, for printing and summary.json.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct IpiDesign {
    /// Natural frequency w_n of the designed (critically damped) error dynamics
    /// s^2 + alpha KP s + alpha KP/TI \[rad/s\].
    pub omega_n_rad_s: f64,
    /// Which limit set omega_n: "noise" (the differentiator's noise through 1/alpha against
    /// the drive's rate limit) or "lag" (the differentiator against dead time plus sampling).
    pub limited_by: &'static str,
    /// alpha = b/(h w_h) with the cancellation pole w_h = 3 w_n [cm s^-1 step^-1].
    pub alpha_cm_per_s_step: f64,
    /// KP = 2 w_n / alpha \[steps/cm\].
    pub kp_steps_per_cm: f64,
    /// TI = 2 / w_n \[s\].
    pub ti_s: f64,
    /// Levant's gain L from w_d^2 = lambda1 L / sigma with w_d = 3 w_h \[cm/s^2\].
    pub levant_l_cm_per_s2: f64,
}

/// Applies the rule to an identification, a control period `h_s` and the drive's rate limit.
pub fn ipi_rule(
    id: &Identification,
    h_s: f64,
    max_rate_steps_per_s: f64,
) -> Result<IpiDesign, String> {
    let d = ipi_from_rule(&IpiRule {
        input_gain_cm_per_s_step: id.input_gain_cm_per_s_step,
        noise_sigma_cm: id.noise_sigma_cm,
        delay_s: id.delay_s,
        h: Seconds(h_s),
        max_rate_steps_per_s,
    })
    .map_err(|e| format!("the i-PI rule cannot use this identification: {e}"))?;
    Ok(IpiDesign {
        omega_n_rad_s: d.omega_n_rad_s,
        limited_by: match d.limited_by {
            RuleLimit::Noise => "noise",
            RuleLimit::Lag => "lag",
        },
        alpha_cm_per_s_step: d.gains.alpha_cm_per_s_step,
        kp_steps_per_cm: d.gains.kp_steps_per_cm,
        ti_s: d.gains.ti_s,
        levant_l_cm_per_s2: d.levant_l_cm_per_s2,
    })
}

/// Why a model-free parameter set works or fails on the identified plant.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct DesignCheck {
    /// The identified input gain b = K/tau [cm s^-1 step^-1].
    pub input_gain_cm_per_s_step: f64,
    /// The controller's alpha [cm s^-1 step^-1].
    pub alpha_cm_per_s_step: f64,
    /// b / alpha.
    pub gain_ratio: f64,
    /// Samples of delay d = ceil(theta/h) beyond the one period of the sampled loop.
    pub delay_samples: u32,
    /// 2 sin(pi/(4d+2)): b/alpha must stay below it (lower bound on alpha).
    pub gain_ratio_bound: f64,
    /// w_h = b/(alpha h), rad/s.
    pub cancellation_rad_s: f64,
    /// 1/TI, rad/s: Routh on s^3 + w_h s^2 + w_h aKP s + w_h aKP/TI is stable iff
    /// w_h > 1/TI (upper bound on alpha); 0 for a law without integral term.
    pub routh_min_cancellation_rad_s: f64,
    /// Command jitter per period from the differentiator's noise, sqrt(L sigma)/alpha, steps.
    pub noise_jitter_steps: f64,
    /// What the drive can move in one period, steps.
    pub rate_limit_steps_per_period: f64,
    /// The first bound broken, in words (checked in this order: b/alpha, Routh, noise), or
    /// "inside all three bounds".
    pub verdict: &'static str,
}

/// Checks model-free gains against the identification.
pub fn check(
    id: &Identification,
    g: &ModelFreeGains,
    levant_l: Option<f64>,
    h_s: f64,
    max_rate_steps_per_s: f64,
) -> DesignCheck {
    let b = id.input_gain_cm_per_s_step;
    let d = (id.delay_s / h_s - 1e-9).ceil().max(0.0) as u32;
    let bound = controller::tuning::alpha_ratio_bound(d);
    let ratio = b / g.alpha_cm_per_s_step;
    let omega_h = b / (g.alpha_cm_per_s_step * h_s);
    let routh = if g.ti_s.is_finite() && g.ti_s > 0.0 {
        1.0 / g.ti_s
    } else {
        0.0
    };
    let jitter = levant_l
        .map(|l| (l * id.noise_sigma_cm).sqrt() / g.alpha_cm_per_s_step)
        .unwrap_or(f64::NAN);
    let rate = max_rate_steps_per_s * h_s;
    let verdict = if ratio >= bound {
        "alpha too small: b/alpha breaks the discrete stability bound"
    } else if omega_h <= routh {
        "alpha too large: the cancellation pole b/(alpha h) is slower than 1/TI, the loop is unstable"
    } else if jitter > rate {
        "differentiator noise through 1/alpha exceeds the drive's rate limit: the command saturates"
    } else {
        "inside all three bounds"
    };
    DesignCheck {
        input_gain_cm_per_s_step: b,
        alpha_cm_per_s_step: g.alpha_cm_per_s_step,
        gain_ratio: ratio,
        delay_samples: d,
        gain_ratio_bound: bound,
        cancellation_rad_s: omega_h,
        routh_min_cancellation_rad_s: routh,
        noise_jitter_steps: jitter,
        rate_limit_steps_per_period: rate,
        verdict,
    }
}
