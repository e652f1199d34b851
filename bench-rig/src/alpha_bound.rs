//! The alpha stability bound on the emulated flume (issue 7; docs/delay.md, "The stability
//! bound").
//!
//! [`controller::tuning::alpha_ratio_bound`] says the plain i-PI's F-cancellation loop with `d`
//! samples of delay is stable iff `b/alpha < 2 sin(pi/(4d+2))`, and that at the edge it
//! oscillates with a period of `(4d+2) h` (the roots of `z^{d+1} - z^d + rho` cross the unit
//! circle at `pi/(2d+1)` rad per sample). This module runs that experiment on the flume model
//! (models/padova-flume.toml) instead of on a delayed integrator:
//!
//! * the plant: the nominal flume, its level probe delayed by `probe_delay_s` (the scenario's
//!   `[plant] sensor_delay_s`), the probe's noise sigma and quantisation step scaled by
//!   `probe_noise_factor` (`[[plant.scale]]`, a documented plant variation; the hydraulics and
//!   the drive, its 20 000 step/s top speed included, are the nominal ones);
//! * `b` measured, not assumed: the step test of [`crate::identify`] on that plant, `b = K/tau`;
//! * `d` = the probe's delay in control periods, `round(probe_delay_s / h)`. The bound already
//!   counts the sampled loop's own period and the backward difference; what the flume adds
//!   (most likely the drive reaching each command within its period and the sea-to-lagoon
//!   exchange) is not counted, and shows as the edge a little below the bound at d = 10. The
//!   step test's FOPDT dead time is not used for `d`: it holds the time the drive needs to
//!   travel the test's 1 mm step at its top speed (about 0.5 s of apparent dead time), which
//!   the loop's small commands never pay;
//! * the law: the plain i-PI with a backward-difference derivative (the bound's own setting),
//!   `alpha = b / (ratio x bound)`, slow error dynamics `alpha KP = 0.002 s^-1`, `TI = 2000 s`,
//!   so the only loop fast enough to break is the F-cancellation; the controller's limits are
//!   the drive's (the scenario's), the reference is the paper's sinusoid.
//!
//! What "breaks down" means, measured over the last third of the run ([`BoundRun::verdict`]):
//! unstable, the cancellation loop's oscillation grows until the drive's rate limit caps it, a
//! limit cycle with the weir running at its top speed much of the time. So the loop *breaks
//! down* when the rate limit acts in more than a quarter of the periods and the largest
//! spectral peak of the command's period-to-period change (periods up to 60 s) lies within
//! `[0.8, 1.6] x (4d+2) h`: the predicted oscillation, not noise chatter (the rate limiter's
//! phase lag lengthens the cycle a little). It *holds* when the rate limit acts in fewer than
//! 1 % of the periods (following the paper tide needs about a tenth of the top speed) and the
//! true level tracks within 0.1 cm (the paper's "error <= ~0.1 cm"). Between the two (near the
//! edge, where the loop is marginal and the flume's dynamics vary over the tide) neither holds.

use crate::laws::AnyController;
use crate::run::{limits_for, prepare, run_loop, Lockstep, Outcome, Row, RowSink};
use crate::scenario::{self, Scenario};
use crate::summary::{plant_for, BenchError};
use crate::transport::{InProcessController, InProcessPlant};
use controller::derivative::{Algebraic, Estimator};
use controller::model_free::{Kind, ModelFree, ModelFreeGains};
use controller::tuning::alpha_ratio_bound;
use diagnosis::localise::periodogram;
use plant_emulator::Plant;
use std::path::Path;

/// Control period of the experiment \[s\] (the bench's nominal h).
pub const H_S: f64 = 0.1;
/// Error dynamics `alpha KP` \[1/s\]: a 500 s time constant, far below the cancellation loop.
pub const ERROR_BANDWIDTH_PER_S: f64 = 0.002;
/// Integral time `TI` \[s\] of the slow error dynamics.
pub const TI_S: f64 = 2000.0;
/// "Breaks down": the rate limit acts in more than this fraction of the scored periods.
pub const BREAKS_RATE_LIMITED_FRACTION: f64 = 0.25;
/// "Holds": the rate limit acts in fewer than this fraction of the scored periods.
pub const HOLDS_RATE_LIMITED_FRACTION: f64 = 0.01;
/// Longest period the oscillation search considers \[s\] (the tide's is 480 s).
pub const LONGEST_PERIOD_S: f64 = 60.0;
/// "Holds": largest |true level - reference| in the scored window \[cm\].
pub const HOLDS_MAX_ERROR_CM: f64 = 0.1;
/// "Breaks down": the oscillation's period over the predicted `(4d+2) h`, this band.
pub const PERIOD_BAND: (f64, f64) = (0.8, 1.6);

/// The flume of one experiment.
#[derive(Clone, Copy, Debug)]
pub struct Setup {
    /// The level probe's pure transport delay \[s\].
    pub probe_delay_s: f64,
    /// Factor on the probe's noise sigma and quantisation step (1 = the nominal probe).
    pub probe_noise_factor: f64,
    /// Run length \[s\] of each closed-loop run.
    pub duration_s: f64,
    /// Noise seed (the step test's and the runs').
    pub seed: u64,
}

/// The flume with its measured input gain and the bound it predicts.
pub struct BoundPlant {
    /// The experiment's flume.
    pub setup: Setup,
    /// The scenario the runs use: the paper's sinusoid at h = [`H_S`], its `[plant]` table
    /// delaying the probe and scaling its noise as `setup` says.
    pub scenario: Scenario,
    /// That scenario's plant (fidelity `reduced`).
    pub plant: Plant,
    /// `b = K/tau` from the step test [cm s^-1 step^-1].
    pub input_gain_cm_per_s_step: f64,
    /// The step test's FOPDT dead time \[s\] (reported, not used for `d`; module doc).
    pub fopdt_delay_s: f64,
    /// `d = round(probe_delay_s / h)`.
    pub delay_samples: u32,
    /// `2 sin(pi/(4d+2))`.
    pub bound: f64,
}

impl BoundPlant {
    /// Builds the scenario and the plant of `setup` on model file `model`, and measures `b`.
    pub fn new(model: &Path, setup: Setup) -> Result<BoundPlant, BenchError> {
        let f = setup.probe_noise_factor;
        let text = format!(
            "[scenario]\nname = \"alpha-bound\"\nmodel = {model:?}\nduration_s = {dur:?}\n\
             control_period_s = {H_S:?}\nseed = {seed}\ninitial_level_cm = 33.5\ntransient_s = 60.0\n\
             controlled_sensor = \"probe_inlet\"\n\n\
             [plant]\nsensor_delay_s = {{ probe_inlet = {delay:?} }}\n\
             [[plant.scale]]\ncomponent = \"probe_inlet\"\nfield = \"noise_sigma_cm\"\nfactor = {f:?}\n\
             [[plant.scale]]\ncomponent = \"probe_inlet\"\nfield = \"resolution_mm\"\nfactor = {f:?}\n\n\
             [reference]\nkind = \"sinusoid\"\nmean_cm = 33.5\namplitude_cm = 0.75\nperiod_s = 480.0\n\n\
             [[controller]]\nname = \"unused\"\nkind = \"pi\"\nkp_steps_per_cm = 1.0\nti_s = 1.0\n",
            model = model.display().to_string(),
            dur = setup.duration_s,
            seed = setup.seed,
            delay = setup.probe_delay_s,
        );
        let at = model
            .parent()
            .unwrap_or(Path::new("."))
            .join("alpha-bound.toml");
        let scenario = scenario::parse(&text, &at)?;
        let plant = plant_for(&scenario, None)?;
        let (est, _) = crate::tune::identify_repeated(&scenario, &plant, 1)?;
        let d = (setup.probe_delay_s / H_S).round().max(0.0) as u32;
        Ok(BoundPlant {
            setup,
            input_gain_cm_per_s_step: est.input_gain_cm_per_s_step.mean,
            fopdt_delay_s: est.delay_s.mean,
            delay_samples: d,
            bound: alpha_ratio_bound(d),
            scenario,
            plant,
        })
    }

    /// The period the bound predicts for the oscillation at the edge, `(4d+2) h` \[s\].
    pub fn predicted_period_s(&self) -> f64 {
        (4 * self.delay_samples + 2) as f64 * H_S
    }

    /// Runs the plain i-PI with `b/alpha = ratio_over_bound x bound`.
    pub fn run_at(&self, ratio_over_bound: f64) -> Result<BoundRun, BenchError> {
        let alpha = self.input_gain_cm_per_s_step / (ratio_over_bound * self.bound);
        let p = prepare(&self.scenario, &self.plant)?;
        let limits = limits_for(&self.scenario, &self.plant);
        let gains = ModelFreeGains {
            alpha_cm_per_s_step: alpha,
            kp_steps_per_cm: ERROR_BANDWIDTH_PER_S / alpha,
            ti_s: TI_S,
            td_s: 0.0,
        };
        let backward_difference: Estimator = Algebraic::new(2)
            .map_err(|e| BenchError::Model(e.to_string()))?
            .into();
        let c = ModelFree::new(Kind::IPI, gains, backward_difference, limits)
            .map_err(|e| BenchError::Model(format!("alpha {alpha:e}: {e}")))?;
        let truth_index = self
            .plant
            .truth_index_of_sensor("probe_inlet")
            .ok_or_else(|| BenchError::Model("no true level of probe_inlet".into()))?;
        let mut sink = Columns {
            u: Vec::with_capacity(p.spec.periods as usize),
            e_true: Vec::with_capacity(p.spec.periods as usize),
            saturated: Vec::with_capacity(p.spec.periods as usize),
            truth_index,
        };
        let mut plant_link = InProcessPlant {
            plant: &self.plant,
            state: p.state,
        };
        let mut ctrl_link = InProcessController {
            controller: AnyController::ModelFree(c),
        };
        let mut sensors = vec![0.0; self.plant.sensors().len()];
        let mut truth = vec![0.0; self.plant.truth_channels().len()];
        let end = match run_loop(
            &p.spec,
            &p.reference,
            &mut plant_link,
            &mut ctrl_link,
            &mut sink,
            &mut Lockstep,
            &mut sensors,
            &mut truth,
        ) {
            Ok(end) => end,
            Err(never) => match never {},
        };
        let n = sink.u.len();
        let from = (2 * n / 3).max(1);
        let du: Vec<f64> = (from..n).map(|k| sink.u[k] - sink.u[k - 1]).collect();
        let m = du.len().max(1) as f64;
        let rms_du = (du.iter().map(|v| v * v).sum::<f64>() / m).sqrt();
        let oscillation_period_s = dominant_period_s(&du, H_S, LONGEST_PERIOD_S);
        let max_abs_true_error_cm = sink.e_true[from.min(n)..]
            .iter()
            .fold(0.0f64, |a, e| a.max(e.abs()));
        let saturated = sink.saturated[from.min(n)..].iter().filter(|s| **s).count();
        Ok(BoundRun {
            ratio_over_bound,
            alpha_cm_per_s_step: alpha,
            outcome: end.outcome,
            rms_du_steps: rms_du,
            top_speed_steps_per_period: limits.max_rate_steps_per_s * H_S,
            rate_limited_fraction: saturated as f64 / (n - from.min(n)).max(1) as f64,
            oscillation_period_s,
            predicted_period_s: self.predicted_period_s(),
            max_abs_true_error_cm,
        })
    }
}

/// One closed-loop run, scored over its last third.
#[derive(Clone, Debug)]
pub struct BoundRun {
    /// b/alpha over the bound: below 1 the theory says stable, above 1 unstable.
    pub ratio_over_bound: f64,
    /// The alpha that gives it, b / (ratio_over_bound x bound) [cm s^-1 step^-1].
    pub alpha_cm_per_s_step: f64,
    /// How the run ended (a run that did not complete is neither verdict).
    pub outcome: Outcome,
    /// RMS of `u_k - u_{k-1}` \[steps\].
    pub rms_du_steps: f64,
    /// The drive's top speed times h \[steps\].
    pub top_speed_steps_per_period: f64,
    /// Fraction of periods whose command the rate or position limit changed.
    pub rate_limited_fraction: f64,
    /// Period of the largest spectral peak of `du` (periods up to [`LONGEST_PERIOD_S`]) \[s\].
    pub oscillation_period_s: f64,
    /// `(4d+2) h` \[s\].
    pub predicted_period_s: f64,
    /// Largest |true level - reference| \[cm\].
    pub max_abs_true_error_cm: f64,
}

/// [`BoundRun::verdict`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The loop holds: the rate limit acts in fewer than [`HOLDS_RATE_LIMITED_FRACTION`] of the
    /// scored periods and the true level stays within [`HOLDS_MAX_ERROR_CM`].
    Holds,
    /// The loop breaks down: the rate limit acts in more than
    /// [`BREAKS_RATE_LIMITED_FRACTION`] of the scored periods and the command oscillates at the
    /// predicted period (within [`PERIOD_BAND`]).
    BreaksDown,
    /// Neither criterion (e.g. noise chatter, or a marginal loop).
    Neither,
}

impl BoundRun {
    /// The module doc's criteria.
    pub fn verdict(&self) -> Verdict {
        let limited = self.rate_limited_fraction;
        let period = self.oscillation_period_s / self.predicted_period_s;
        if self.outcome != Outcome::Completed {
            Verdict::Neither
        } else if limited > BREAKS_RATE_LIMITED_FRACTION
            && period >= PERIOD_BAND.0
            && period <= PERIOD_BAND.1
        {
            Verdict::BreaksDown
        } else if limited < HOLDS_RATE_LIMITED_FRACTION
            && self.max_abs_true_error_cm < HOLDS_MAX_ERROR_CM
        {
            Verdict::Holds
        } else {
            Verdict::Neither
        }
    }
}

/// The period \[s\] of the largest DFT bin of `x` (sampled every `h_s`) among the bins with
/// periods up to `longest_s` (the tide's own slow motion of the weir is longer): bin
/// `j = ceil(n h / longest)..=n/2` of the periodogram of `x - mean(x)`
/// ([`diagnosis::localise::periodogram`], an FFT), period `n h / j`; the first of equal bins.
/// Infinite for fewer than 4 samples. The FFT replaced a direct DFT (a rotating phasor per
/// bin, O(n^2)); it picks the same bin (test
/// `dominant_period_picks_the_bin_the_direct_dft_picks`).
pub fn dominant_period_s(x: &[f64], h_s: f64, longest_s: f64) -> f64 {
    let n = x.len();
    if n < 4 {
        return f64::INFINITY;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let p = periodogram(&centred);
    let first = ((n as f64 * h_s / longest_s).ceil() as usize).max(1);
    let mut best = (0.0f64, f64::INFINITY);
    for (j, &pj) in p.iter().enumerate().skip(first) {
        if pj > best.0 {
            best = (pj, n as f64 * h_s / j as f64);
        }
    }
    best.1
}

struct Columns {
    u: Vec<f64>,
    e_true: Vec<f64>,
    saturated: Vec<bool>,
    truth_index: usize,
}

impl RowSink for Columns {
    type Error = std::convert::Infallible;
    fn row(&mut self, row: &Row<'_>) -> Result<(), Self::Error> {
        self.u.push(row.out.u.0 as f64);
        self.e_true
            .push(row.truth[self.truth_index] - row.reference.y_cm);
        self.saturated.push(row.out.saturated);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::dominant_period_s;

    /// The direct DFT the FFT replaced, as it was: the largest bin's (power, period), each
    /// bin's phasor by rotation.
    fn direct(x: &[f64], h_s: f64, longest_s: f64) -> (f64, f64) {
        let n = x.len();
        let mean = x.iter().sum::<f64>() / n as f64;
        let first = ((n as f64 * h_s / longest_s).ceil() as usize).max(1);
        let mut best = (0.0f64, f64::INFINITY);
        for j in first..=n / 2 {
            let (sw, cw) = (2.0 * std::f64::consts::PI * j as f64 / n as f64).sin_cos();
            let (mut cs, mut sn) = (1.0f64, 0.0f64);
            let (mut re, mut im) = (0.0, 0.0);
            for v in x {
                re += (v - mean) * cs;
                im += (v - mean) * sn;
                (cs, sn) = (cs * cw - sn * sw, sn * cw + cs * sw);
            }
            let p = re * re + im * im;
            if p > best.0 {
                best = (p, n as f64 * h_s / j as f64);
            }
        }
        best
    }

    #[test]
    fn dominant_period_picks_the_bin_the_direct_dft_picks() {
        // a rate-limited command's period-to-period change: a clipped oscillation of 4.6 s
        // (46 periods at h = 0.1 s) on noise, a white noise alone and a pure 0.2 s chatter
        // (the Nyquist bin), at the lengths of the last third of 600 s, 1200 s and odd runs
        let mut seed: u64 = 99;
        let mut noise = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for n in [2000, 4000, 4001, 997] {
            let tau = 2.0 * std::f64::consts::PI;
            let signals: [Vec<f64>; 3] = [
                (0..n)
                    .map(|k| (3.0 * (tau * k as f64 / 46.0).sin()).clamp(-1.0, 1.0) + 0.3 * noise())
                    .collect(),
                (0..n).map(|_| noise()).collect(),
                (0..n)
                    .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
                    .collect(),
            ];
            for x in &signals {
                let (power, period) = direct(x, 0.1, 60.0);
                assert_eq!(
                    dominant_period_s(x, 0.1, 60.0),
                    period,
                    "n = {n}, power {power}"
                );
            }
        }
    }

    #[test]
    fn dominant_period_finds_a_sinusoid_under_a_slow_drift() {
        // 4.2 s oscillation on a 480 s tide-like drift, h = 0.1 s, 4800 samples.
        let x: Vec<f64> = (0..4800)
            .map(|k| {
                let t = k as f64 * 0.1;
                (2.0 * std::f64::consts::PI * t / 4.2).sin()
                    + 5.0 * (2.0 * std::f64::consts::PI * t / 480.0).sin()
            })
            .collect();
        let p = dominant_period_s(&x, 0.1, 60.0);
        assert!((p / 4.2 - 1.0).abs() < 0.01, "{p}");
        assert_eq!(dominant_period_s(&x[..3], 0.1, 60.0), f64::INFINITY);
    }
}
