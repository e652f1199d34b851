//! Open-loop identification on the plant, the way a lab would do it on the real flume.
//!
//! The experiment ([`run_step_test`], one driver for every rig, over the small [`StepRig`]
//! trait as `crate::run::run_loop` is over the transports): optionally bring the level to the
//! operating level in closed loop until it settles ([`Settle`], the criterion), take the
//! settled command as u0; hold u0 for `hold_s` (the spread of the level then is the probe noise
//! sigma), step the command by `step_steps`, and record the probe for `record_s`. A rig already
//! at rest at the operating level (the emulator's `Plant::equilibrium`, [`PlantRig`]) skips the
//! approach and holds the command it applies. A first order plus dead time model
//! y(t) = y0 + K du (1 - exp(-(t - theta)/tau)) for t > theta is fitted to the response by least
//! squares (theta on a grid of half control periods, tau by golden-section search in log tau, K in
//! closed form). The ultra-local model's input gain is the initial slope b = K / tau.
//!
//! Time comes from the rig's sequence numbers (one sample per control period h, as on the
//! wire, docs/wire-format.md): a sample that never arrives leaves a hole in the record, counted
//! in [`Identification::lost_samples`], and the fit uses the samples that did arrive.

use controller::tuning::Fopdt;
use controller::{Controller, RefSample};
use plant_emulator::{Health, Plant, PlantState};
use serde::Serialize;
use wire::{Seconds, Steps};

/// The step experiment.
#[derive(Clone, Copy, Debug)]
pub struct StepTest {
    /// The operating level the test is made at \[cm\]: [`PlantRig`] starts at rest there, a
    /// rig behind a link is brought there by the closed-loop [`Approach`].
    pub level_cm: f64,
    /// Noise seed of the emulated plant ([`PlantRig`]).
    pub seed: u64,
    /// Control period: one sample and one command per period.
    pub h: Seconds,
    /// How long u0 is held before the step \[s\] (at least one period); the level's spread
    /// over it is the noise sigma, its mean the y0 of the fit.
    pub hold_s: f64,
    /// The step of the command, du \[steps\].
    pub step_steps: i64,
    /// How long the response is recorded after the step \[s\] (at least one period).
    pub record_s: f64,
}

impl StepTest {
    /// The default experiment at a level: 60 s hold, +1 mm of crest (20 000 steps on the nominal
    /// drive, scaled by the model's drive ratio), 900 s record.
    pub fn at(plant: &Plant, level_cm: f64, seed: u64, h: Seconds) -> StepTest {
        StepTest {
            level_cm,
            seed,
            h,
            hold_s: 60.0,
            step_steps: plant.steps_per_mm().round() as i64,
            record_s: 900.0,
        }
    }
}

/// What the experiment found.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Identification {
    /// FOPDT static gain K: steady-state level change per step of command \[cm/step\].
    pub gain_cm_per_step: f64,
    /// FOPDT time constant tau \[s\].
    pub tau_s: f64,
    /// FOPDT dead time theta \[s\] (it includes the time the drive needs to travel the step).
    pub delay_s: f64,
    /// b = K / tau: the ultra-local model's true input gain.
    pub input_gain_cm_per_s_step: f64,
    /// Standard deviation of the probe over the hold.
    pub noise_sigma_cm: f64,
    /// RMS of the fit residual (close to the noise sigma when the model fits).
    pub fit_rms_cm: f64,
    /// The command held before the step (the settled or equilibrium command) \[steps\].
    pub u0_steps: i64,
    /// The step of the command \[steps\].
    pub step_steps: i64,
    /// Samples of the hold and the record that never arrived (holes in the sequence numbers)
    /// or arrived unusable (a non-finite level).
    pub lost_samples: u64,
    /// Closed loop before the hold until the level settled \[s\] (0: the rig started at rest).
    pub settle_s: f64,
}

impl Identification {
    /// The fitted first order plus dead time model K e^(-theta s) / (tau s + 1), for the PI
    /// tuning rules.
    pub fn fopdt(&self) -> Fopdt {
        Fopdt {
            gain_cm_per_step: self.gain_cm_per_step,
            tau_s: self.tau_s,
            delay_s: self.delay_s,
        }
    }
}

/// Why an experiment stopped without a result.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    /// The rig's own failure (a link gone silent, a plant that restarted), in its words.
    #[error("{0}")]
    Rig(String),
    /// The emulated plant left its valid range (the payload: its health report).
    #[error("plant unhealthy during the step test: {0}")]
    Unhealthy(String),
    #[error(
        "the level did not settle at {level_cm} cm within {max_s} s of closed loop (last \
         {window_s} s in thirds: worst mean level {mean_cm:.4} cm, allowed +-{band_cm} cm; \
         spread of the mean commands {drift_steps:.0} steps, allowed {max_drift_steps:.0})"
    )]
    /// The closed-loop approach did not meet the [`Settle`] criterion within `max_s`.
    NotSettled {
        /// The operating level \[cm\].
        level_cm: f64,
        /// The closed-loop time allowed \[s\].
        max_s: f64,
        /// The settle window \[s\].
        window_s: f64,
        /// At the last check, the mean level of the window's third farthest from the operating
        /// level \[cm\] (NaN if the window never filled).
        mean_cm: f64,
        /// The allowed distance of each third's mean level \[cm\].
        band_cm: f64,
        /// At the last check, the spread (max - min) of the thirds' mean commands \[steps\].
        drift_steps: f64,
        /// The allowed spread \[steps\].
        max_drift_steps: f64,
    },
    /// Fewer than half of a phase's samples arrived usable (lost, or a non-finite level).
    #[error("{phase}: {got} of {expected} samples arrived, fewer than half; no fit")]
    TooFewSamples {
        /// `hold` or `record`.
        phase: &'static str,
        /// Usable samples.
        got: usize,
        /// Samples the phase has (its length in periods).
        expected: usize,
    },
    /// The experiment cannot be made as asked: a control period that is not positive, a hold
    /// or record shorter than one period, an invalid settle criterion (window under two
    /// periods, `max_s` under the window, band not positive), no such sensor, no equilibrium
    /// at the level.
    #[error("bad experiment: {0}")]
    Bad(String),
}

/// One sample of the controlled level, as the rig delivers it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigSample {
    /// The rig's sequence number: one per control period, consecutive when nothing is lost.
    pub seq: u64,
    /// Measured controlled level \[cm\] (non-finite: unusable).
    pub y_cm: f64,
    /// The command the rig applied over the period that ended with this sample.
    pub applied: Steps,
}

/// A plant the step test can be run on: in process ([`PlantRig`]) or through a link (the
/// `tidebench` binary's Zenoh rig). Every sample handed out must be answered by exactly one
/// `apply` before the next `sample`.
pub trait StepRig {
    /// The next sample of the controlled level (waits for it on a link).
    fn sample(&mut self) -> Result<RigSample, StepError>;
    /// Answers the last sample: hold `target` for the coming period.
    fn apply(&mut self, target: Steps) -> Result<(), StepError>;
}

impl<R: StepRig + ?Sized> StepRig for &mut R {
    fn sample(&mut self) -> Result<RigSample, StepError> {
        (**self).sample()
    }
    fn apply(&mut self, target: Steps) -> Result<(), StepError> {
        (**self).apply(target)
    }
}

/// The emulated plant stepped directly, started at rest (`Plant::equilibrium`) at the test's
/// level with the test's seed.
pub struct PlantRig<'a> {
    plant: &'a Plant,
    state: PlantState,
    sensor_index: usize,
    h: Seconds,
    k: u64,
    applied: Steps,
    buf: Vec<f64>,
}

impl<'a> PlantRig<'a> {
    /// The plant at rest at `test.level_cm` (`Plant::equilibrium` with `test.seed`), its first
    /// sample reporting the equilibrium command as applied; `sensor_index` is the controlled
    /// sensor in the model's order.
    pub fn at_rest(
        plant: &'a Plant,
        sensor_index: usize,
        test: &StepTest,
    ) -> Result<PlantRig<'a>, StepError> {
        if sensor_index >= plant.sensors().len() {
            return Err(StepError::Bad(format!("no sensor {sensor_index}")));
        }
        let (state, u0) = plant
            .equilibrium(test.level_cm, test.seed)
            .map_err(|e| StepError::Bad(e.to_string()))?;
        Ok(PlantRig {
            plant,
            state,
            sensor_index,
            h: test.h,
            k: 0,
            applied: u0,
            buf: vec![0.0; plant.sensors().len()],
        })
    }
}

impl StepRig for PlantRig<'_> {
    fn sample(&mut self) -> Result<RigSample, StepError> {
        self.plant.sense(&mut self.state, &mut self.buf);
        Ok(RigSample {
            seq: self.k,
            y_cm: self.buf[self.sensor_index],
            applied: self.applied,
        })
    }

    fn apply(&mut self, target: Steps) -> Result<(), StepError> {
        let rep = self.plant.step(&mut self.state, target, self.h);
        self.k += 1;
        self.applied = target;
        if rep.health != Health::Ok {
            return Err(StepError::Unhealthy(format!("{:?}", rep.health)));
        }
        Ok(())
    }
}

/// When the closed-loop approach counts as settled. The last `window_s` of closed loop is cut
/// in three equal thirds: the mean level of every third is within `band_cm` of the operating
/// level AND the mean commands of the thirds differ by at most `drift_steps` (the command has
/// stopped moving: a slow oscillation shows as thirds that differ, even when the window is
/// centred on one of its peaks). u0 is then the mean command over the window, rounded.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Settle {
    /// Length of the closed-loop window looked at \[s\] (at least two periods).
    pub window_s: f64,
    /// Largest distance of each third's mean level from the operating level \[cm\] (> 0).
    pub band_cm: f64,
    /// Largest spread (max - min) of the thirds' mean commands \[steps\].
    pub drift_steps: f64,
    /// Give up (an error) after this much closed loop \[s\].
    pub max_s: f64,
}

impl Settle {
    /// The default criterion for a test: a 240 s window (longer than the slow closed-loop mode
    /// of the Padova PI of Table 3 on this flume, period 2 pi / sqrt(kp b / ti) ~ 200 s with
    /// b = K/tau from `tidebench tune`), thirds within 0.005 cm (half the model's 0.01 cm probe
    /// sigma), mean commands within 0.25 % of the step (a u0 off by that biases K by about as
    /// much, less than the 0.3 % spread of K over in-process repeats), at most 3600 s.
    pub fn default_for(test: &StepTest) -> Settle {
        Settle {
            window_s: 240.0,
            band_cm: 0.005,
            drift_steps: 0.0025 * test.step_steps.unsigned_abs() as f64,
            max_s: 3600.0,
        }
    }
}

/// The closed-loop approach: the controller that brings the level to the test's level, and
/// when it has.
pub struct Approach<'c, C: Controller> {
    /// The controller run in closed loop at the test's level (reset bumplessly to the rig's
    /// first sample; the reference is the constant level).
    pub controller: &'c mut C,
    /// When the level counts as settled.
    pub settle: Settle,
}

fn periods(s: f64, h: Seconds) -> u64 {
    (s / h.s()).round().max(0.0) as u64
}

/// The experiment on any rig (module doc): the approach if given, the hold, the step, the
/// record, the fit. A rig at rest is held at the command its first sample says it applies.
pub fn run_step_test<R: StepRig, C: Controller>(
    rig: &mut R,
    test: &StepTest,
    approach: Option<Approach<'_, C>>,
) -> Result<Identification, StepError> {
    let h = test.h;
    if !(h.s() > 0.0 && h.s().is_finite()) {
        return Err(StepError::Bad(format!("control period {} s", h.s())));
    }
    for (what, v) in [("hold", test.hold_s), ("record", test.record_s)] {
        if !(v.is_finite() && v >= h.s()) {
            return Err(StepError::Bad(format!(
                "{what} time {v} s: needs at least one period"
            )));
        }
    }
    let n_hold = periods(test.hold_s, h);
    let n_rec = periods(test.record_s, h);
    let mut first = rig.sample()?;
    let mut u0 = first.applied;
    let mut settle_s = 0.0;
    if let Some(a) = approach {
        let (u, last, t) = approach_level(rig, test, first, a)?;
        u0 = u;
        settle_s = t;
        // The settled sample is answered with u0; the hold starts with the next one.
        rig.apply(u0)?;
        first = rig.sample()?;
        if first.seq <= last {
            return Err(StepError::Rig(format!(
                "sample {} after sample {last}: the rig restarted",
                first.seq
            )));
        }
    }
    // Hold: seq in [hold0, hold0 + n_hold).
    let hold0 = first.seq;
    let mut hold = Vec::with_capacity(n_hold as usize);
    let mut lost = 0u64;
    let mut s = first;
    let mut prev: Option<u64> = None;
    let step_sample = loop {
        check_order(prev, s.seq)?;
        if s.seq >= hold0 + n_hold {
            break s;
        }
        if s.y_cm.is_finite() {
            hold.push(s.y_cm);
        }
        prev = Some(s.seq);
        rig.apply(u0)?;
        s = rig.sample()?;
    };
    lost += n_hold - hold.len() as u64;
    enough("hold", hold.len(), n_hold)?;
    // Step and record: seq in [step0, step0 + n_rec), t = (seq - step0) h.
    let step0 = step_sample.seq;
    let target = Steps(u0.0 + test.step_steps);
    let mut t = Vec::with_capacity(n_rec as usize);
    let mut y = Vec::with_capacity(n_rec as usize);
    let mut s = step_sample;
    loop {
        check_order(prev, s.seq)?;
        if s.seq >= step0 + n_rec {
            // A hole at the very end: this sample is past the record; answer it and stop.
            rig.apply(target)?;
            break;
        }
        if s.y_cm.is_finite() {
            t.push((s.seq - step0) as f64 * h.s());
            y.push(s.y_cm);
        }
        prev = Some(s.seq);
        rig.apply(target)?;
        if s.seq + 1 >= step0 + n_rec {
            break;
        }
        s = rig.sample()?;
    }
    lost += n_rec - t.len() as u64;
    enough("record", t.len(), n_rec)?;
    let y0 = mean(&hold);
    let sigma = (hold.iter().map(|v| (v - y0).powi(2)).sum::<f64>()
        / (hold.len().max(2) - 1) as f64)
        .sqrt();
    let du = test.step_steps as f64;
    let (k, tau, theta, rms) = fit_fopdt(&t, &y, y0, du, h.s());
    Ok(Identification {
        gain_cm_per_step: k,
        tau_s: tau,
        delay_s: theta,
        input_gain_cm_per_s_step: k / tau,
        noise_sigma_cm: sigma,
        fit_rms_cm: rms,
        u0_steps: u0.0,
        step_steps: test.step_steps,
        lost_samples: lost,
        settle_s,
    })
}

fn check_order(prev: Option<u64>, seq: u64) -> Result<(), StepError> {
    match prev {
        Some(p) if seq <= p => Err(StepError::Rig(format!(
            "sample {seq} after sample {p}: the rig restarted or replays old samples"
        ))),
        _ => Ok(()),
    }
}

fn enough(phase: &'static str, got: usize, expected: u64) -> Result<(), StepError> {
    if (got as u64) * 2 < expected {
        Err(StepError::TooFewSamples {
            phase,
            got,
            expected: expected as usize,
        })
    } else {
        Ok(())
    }
}

/// Closed loop at the test's level until [`Settle`] holds: returns (u0, seq of the settled
/// sample, closed-loop time). The settled sample is not yet answered.
fn approach_level<R: StepRig, C: Controller>(
    rig: &mut R,
    test: &StepTest,
    first: RigSample,
    a: Approach<'_, C>,
) -> Result<(Steps, u64, f64), StepError> {
    let h = test.h;
    let st = a.settle;
    if !(st.window_s >= 2.0 * h.s() && st.max_s >= st.window_s && st.band_cm > 0.0) {
        return Err(StepError::Bad(format!(
            "settle criterion {st:?}: needs window >= 2 periods, max >= window, band > 0"
        )));
    }
    let n_win = periods(st.window_s, h) as usize;
    let n_max = periods(st.max_s, h);
    let r = RefSample {
        y_cm: test.level_cm,
        dy_cm_per_s: 0.0,
    };
    // Ring of the last n_win (level, command) pairs; allocated once.
    let mut ring: Vec<(f64, f64)> = Vec::with_capacity(n_win);
    let mut at = 0usize;
    a.controller.reset(first.applied, first.y_cm);
    let mut s = first;
    let mut prev = first.seq;
    let mut last = (f64::NAN, 0.0);
    loop {
        let dt = Seconds(s.seq.saturating_sub(prev).max(1) as f64 * h.s());
        let out = a.controller.update(s.y_cm, r, dt);
        if s.y_cm.is_finite() {
            let e = (s.y_cm, out.u.0 as f64);
            if ring.len() < n_win {
                ring.push(e);
            } else {
                ring[at] = e;
            }
            at = (at + 1) % n_win;
        }
        let elapsed = s.seq - first.seq;
        if ring.len() == n_win {
            // Oldest first: ring[at..] then ring[..at], cut in thirds.
            let (mut ys, mut us) = ([0.0f64; 3], [0.0f64; 3]);
            let mut ns = [0usize; 3];
            for i in 0..n_win {
                let (yv, uv) = ring[(at + i) % n_win];
                let j = (3 * i / n_win).min(2);
                ys[j] += yv;
                us[j] += uv;
                ns[j] += 1;
            }
            let mut worst_cm: f64 = 0.0;
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for j in 0..3 {
                let n = ns[j].max(1) as f64;
                let e = ys[j] / n - test.level_cm;
                if e.abs() > worst_cm.abs() {
                    worst_cm = e;
                }
                lo = lo.min(us[j] / n);
                hi = hi.max(us[j] / n);
            }
            last = (test.level_cm + worst_cm, hi - lo);
            if worst_cm.abs() <= st.band_cm && hi - lo <= st.drift_steps {
                let u_mean = us.iter().sum::<f64>() / n_win as f64;
                return Ok((Steps(u_mean.round() as i64), s.seq, elapsed as f64 * h.s()));
            }
        }
        if elapsed >= n_max {
            return Err(StepError::NotSettled {
                level_cm: test.level_cm,
                max_s: st.max_s,
                window_s: st.window_s,
                mean_cm: last.0,
                band_cm: st.band_cm,
                drift_steps: last.1,
                max_drift_steps: st.drift_steps,
            });
        }
        prev = s.seq;
        rig.apply(out.u)?;
        s = rig.sample()?;
        check_order(Some(prev), s.seq)?;
    }
}

/// Runs the experiment on the emulated `plant` at rest, reading sensor `sensor_index`.
pub fn step_test(
    plant: &Plant,
    sensor_index: usize,
    test: &StepTest,
) -> Result<Identification, String> {
    let mut rig = PlantRig::at_rest(plant, sensor_index, test).map_err(|e| e.to_string())?;
    run_step_test::<_, controller::pi::Pi>(&mut rig, test, None).map_err(|e| e.to_string())
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Samples between two exact `exp` in [`step_sse`]: the recurrence's rounding (one ulp a step)
/// stays below 1e-13 relative.
const EXP_REANCHOR_EVERY: usize = 256;

/// For a delay `theta` s and a time constant `tau` s, the unit FOPDT step response
/// g(t) = 1 - exp(-(t - theta)/tau) for t > theta (0 before), fitted to `dy` (the response less
/// its level before the step, cm; `yy` = <dy,dy>) by its best gain K du = <dy,g>/<g,g>:
/// returns (residual sum of squares <dy,dy> - <dy,g>^2/<g,g>, cm^2; K du, cm), in one pass.
///
/// The decay exp(-(t_i - theta)/tau) is stepped by the recurrence e_(i+1) = e_i r,
/// r = exp(-(t_(i+1) - t_i)/tau), while the spacing repeats (the step test's samples are a grid
/// of the control period), with a fresh `exp` at a gap in the samples and every
/// [`EXP_REANCHOR_EVERY`]: the fit's golden-section search calls this ~2 600 times, and an
/// `exp` per sample was most of the main job's identification.
fn step_sse(t: &[f64], dy: &[f64], yy: f64, theta: f64, tau: f64) -> (f64, f64) {
    let (mut gg, mut gy) = (0.0, 0.0);
    let (mut e, mut r, mut dt_r, mut since) = (0.0, 0.0, f64::NAN, EXP_REANCHOR_EVERY);
    let mut t_prev = f64::NAN;
    for (ti, di) in t.iter().zip(dy) {
        if *ti <= theta {
            continue;
        }
        let dt = ti - t_prev;
        let same_spacing = (dt - dt_r).abs() <= 1e-9 * dt_r; // false while dt_r is NaN
        if same_spacing && since < EXP_REANCHOR_EVERY {
            e *= r;
            since += 1;
        } else {
            e = (-(ti - theta) / tau).exp();
            since = 0;
            if !same_spacing && dt.is_finite() && dt > 0.0 {
                dt_r = dt;
                r = (-dt / tau).exp();
            }
        }
        t_prev = *ti;
        let g = 1.0 - e;
        gg += g * g;
        gy += g * di;
    }
    if gg > 0.0 {
        ((yy - gy * gy / gg).max(0.0), gy / gg)
    } else {
        (yy, 0.0)
    }
}

/// Least-squares FOPDT fit of a step response: returns (K, tau, theta, rms residual).
/// `t` starts at the step; `y0` is the level before it; `du` the step size.
pub fn fit_fopdt(t: &[f64], y: &[f64], y0: f64, du: f64, h: f64) -> (f64, f64, f64, f64) {
    let dy: Vec<f64> = y.iter().map(|v| v - y0).collect();
    let t_end = t.last().copied().unwrap_or(1.0).max(h);
    let yy: f64 = dy.iter().map(|d| d * d).sum();
    let sse = |theta: f64, tau: f64| step_sse(t, &dy, yy, theta, tau);
    let best_tau = |theta: f64| -> (f64, f64, f64) {
        // Golden-section search on ln tau in [ln h, ln 10 t_end].
        let (mut a, mut b) = (h.ln(), (10.0 * t_end).ln());
        let gr = 0.618_033_988_749_894_9;
        let mut c = b - gr * (b - a);
        let mut d = a + gr * (b - a);
        let mut fc = sse(theta, c.exp()).0;
        let mut fd = sse(theta, d.exp()).0;
        for _ in 0..48 {
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - gr * (b - a);
                fc = sse(theta, c.exp()).0;
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + gr * (b - a);
                fd = sse(theta, d.exp()).0;
            }
        }
        let tau = (0.5 * (a + b)).exp();
        let (s, kdu) = sse(theta, tau);
        (s, tau, kdu)
    };
    // theta: a coarse grid of 10 h over [0, 10 s], then half periods around the best.
    let mut best = (f64::INFINITY, h, 0.0, 0.0);
    let try_theta = |theta: f64, best: &mut (f64, f64, f64, f64)| {
        let (s, tau, kdu) = best_tau(theta);
        if s < best.0 {
            *best = (s, tau, kdu, theta);
        }
    };
    let coarse = 10.0 * h;
    let n_coarse = (10.0 / coarse).ceil() as usize;
    for i in 0..=n_coarse {
        try_theta(i as f64 * coarse, &mut best);
    }
    let centre = best.3;
    for i in 0..=40 {
        let theta = centre - coarse + i as f64 * 0.05 * coarse;
        if theta >= 0.0 {
            try_theta(theta, &mut best);
        }
    }
    let (s, tau, kdu, theta) = best;
    let rms = (s / t.len().max(1) as f64).sqrt();
    (kdu / du, tau, theta, rms)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The per-sample `exp` that [`step_sse`]'s recurrence replaces: the instrument.
    fn step_sse_by_exp(t: &[f64], dy: &[f64], yy: f64, theta: f64, tau: f64) -> (f64, f64) {
        let (mut gg, mut gy) = (0.0, 0.0);
        for (ti, di) in t.iter().zip(dy).filter(|(ti, _)| **ti > theta) {
            let g = 1.0 - (-(ti - theta) / tau).exp();
            gg += g * g;
            gy += g * di;
        }
        ((yy - gy * gy / gg).max(0.0), gy / gg)
    }

    #[test]
    fn the_step_fits_recurrence_gives_the_per_sample_exp_within_1e_12_across_gaps_and_long_runs() {
        let h = 0.1;
        // 3000 samples of a grid with lost samples (a gap of 7 and one of 1) and noise-free data
        let t: Vec<f64> = (0..3010u32)
            .filter(|k| !(1200..1207).contains(k) && *k != 2500)
            .map(|k| f64::from(k) * h)
            .collect();
        let dy: Vec<f64> = t
            .iter()
            .map(|t| 0.1 * (1.0 - (-(t - 0.6) / 104.9).exp()).max(0.0))
            .collect();
        let yy: f64 = dy.iter().map(|d| d * d).sum();
        for (theta, tau) in [(0.0, 0.1), (0.6, 104.9), (3.35, 12.0), (0.65, 5000.0)] {
            let (s, k) = step_sse(&t, &dy, yy, theta, tau);
            let (s0, k0) = step_sse_by_exp(&t, &dy, yy, theta, tau);
            assert!(
                (k - k0).abs() <= 1e-12 * k0.abs(),
                "K du at ({theta}, {tau}): {k} vs {k0}"
            );
            assert!(
                (s - s0).abs() <= 1e-12 * yy,
                "SSE at ({theta}, {tau}): {s} vs {s0}"
            );
        }
        // the instrument sees a wrong decay: a 1e-9 change of tau moves K du by more than 1e-12
        let (_, k1) = step_sse_by_exp(&t, &dy, yy, 0.6, 104.9 * (1.0 + 1e-6));
        let (_, k0) = step_sse_by_exp(&t, &dy, yy, 0.6, 104.9);
        assert!((k1 - k0).abs() > 1e-12 * k0.abs());
    }

    /// The embedded paper scenario's plant (reduced fidelity), its probe index and its PI.
    fn flume() -> (Plant, usize, controller::pi::Pi, StepTest) {
        let sc = crate::scenario::embedded_default().unwrap();
        let plant = crate::summary::plant_for(&sc, None)
            .unwrap()
            .with_fidelity(plant_emulator::Fidelity::Reduced);
        let idx = plant
            .sensors()
            .iter()
            .position(|c| c.name == "probe_inlet")
            .unwrap();
        let spec = sc
            .file
            .controllers
            .iter()
            .find(|c| c.law_kind() == crate::scenario::LawKind::Pi)
            .unwrap();
        let pi = match crate::laws::build_controller(spec, crate::run::limits_for(&sc, &plant))
            .unwrap()
        {
            crate::laws::AnyController::Pi(p) => p,
            _ => unreachable!("a PI spec builds a PI"),
        };
        let test = StepTest::at(&plant, 33.5, 7, Seconds(0.1));
        (plant, idx, pi, test)
    }

    #[test]
    fn a_rig_started_off_the_operating_level_is_settled_in_closed_loop_first() {
        let (plant, idx, mut pi, test) = flume();
        // At rest 0.7 cm above the operating level (where the paper's tides start).
        let start = StepTest {
            level_cm: 34.2,
            ..test
        };
        let mut rig = PlantRig::at_rest(&plant, idx, &start).unwrap();
        let settle = Settle::default_for(&test);
        let id = run_step_test(
            &mut rig,
            &test,
            Some(Approach {
                controller: &mut pi,
                settle,
            }),
        )
        .unwrap();
        let at_rest = step_test(&plant, idx, &test).unwrap();
        assert!(
            id.settle_s >= settle.window_s,
            "settled in {} s",
            id.settle_s
        );
        // u0 is the equilibrium command at the operating level within the criterion's drift
        // plus the noise of a window mean (the rig at rest starts from the exact one).
        assert!(
            (id.u0_steps - at_rest.u0_steps).abs() as f64 <= 2.0 * settle.drift_steps,
            "u0 {} vs equilibrium {}",
            id.u0_steps,
            at_rest.u0_steps
        );
        assert!(
            (id.gain_cm_per_step / at_rest.gain_cm_per_step - 1.0).abs() < 0.02,
            "K {} vs at rest {}",
            id.gain_cm_per_step,
            at_rest.gain_cm_per_step
        );
        assert_eq!(id.lost_samples, 0);
    }

    #[test]
    fn a_rig_that_never_settles_is_an_error_not_a_hang() {
        let (plant, idx, mut pi, test) = flume();
        let mut rig = PlantRig::at_rest(&plant, idx, &test).unwrap();
        let settle = Settle {
            band_cm: 1e-9,
            max_s: 300.0,
            ..Settle::default_for(&test)
        };
        let e = run_step_test(
            &mut rig,
            &test,
            Some(Approach {
                controller: &mut pi,
                settle,
            }),
        )
        .unwrap_err();
        assert!(matches!(e, StepError::NotSettled { .. }), "{e}");
    }

    /// A link that loses every sample whose seq is 3 mod `every` (the plant then holds its
    /// command, as the wire's plant does).
    struct Lossy<R> {
        inner: R,
        every: u64,
    }

    impl<R: StepRig> StepRig for Lossy<R> {
        fn sample(&mut self) -> Result<RigSample, StepError> {
            loop {
                let s = self.inner.sample()?;
                if s.seq % self.every != 3 {
                    return Ok(s);
                }
                self.inner.apply(s.applied)?;
            }
        }
        fn apply(&mut self, target: Steps) -> Result<(), StepError> {
            self.inner.apply(target)
        }
    }

    #[test]
    fn lost_samples_are_counted_and_the_fit_uses_the_rest() {
        let (plant, idx, _, test) = flume();
        let every = 10;
        let mut rig = Lossy {
            inner: PlantRig::at_rest(&plant, idx, &test).unwrap(),
            every,
        };
        let id = run_step_test::<_, controller::pi::Pi>(&mut rig, &test, None).unwrap();
        let n = ((test.hold_s + test.record_s) / test.h.s()).round() as u64;
        let expected = (0..n).filter(|k| k % every == 3).count() as u64;
        assert_eq!(id.lost_samples, expected);
        let full = step_test(&plant, idx, &test).unwrap();
        assert!(
            (id.gain_cm_per_step / full.gain_cm_per_step - 1.0).abs() < 0.01,
            "K {} vs {}",
            id.gain_cm_per_step,
            full.gain_cm_per_step
        );
    }

    #[test]
    fn fit_recovers_a_noise_free_fopdt() {
        let h = 0.1;
        let (k, tau, theta, du) = (5e-6, 107.0, 0.4, 20_000.0);
        let t: Vec<f64> = (0..9000).map(|i| i as f64 * h).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&ti| {
                33.5 + if ti > theta {
                    k * du * (1.0 - (-(ti - theta) / tau).exp())
                } else {
                    0.0
                }
            })
            .collect();
        let (k2, tau2, theta2, rms) = fit_fopdt(&t, &y, 33.5, du, h);
        assert!((k2 / k - 1.0).abs() < 1e-3, "K {k2}");
        assert!((tau2 / tau - 1.0).abs() < 1e-3, "tau {tau2}");
        assert!((theta2 - theta).abs() < 0.051, "theta {theta2}");
        assert!(rms < 1e-6);
    }
}
