//! The effect library: components a modeller inserts at a port of the nominal model, each with
//! bounded physical parameters and a null value where it vanishes. The port-generic ones (input
//! and sensor side) are implemented here as sequence transforms; the state-side ones (flows,
//! friction) are implemented by each family inside its equations.

use serde::Serialize;

use crate::param::Param;

/// Which effect.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EffectKind {
    /// Backlash (lost motion) of width b between an input and the element it moves.
    Backlash,
    /// Dead zone of half-width d on an input.
    DeadZone,
    /// Pure transport delay on an input.
    TransportDelay,
    /// Steps lost when the commanded rate exceeds a threshold.
    MissedSteps,
    /// Additive sensor offset.
    SensorOffset,
    /// First-order sensor lag.
    SensorLag,
    /// Sensor saturation at an upper value.
    SensorSaturation,
    /// Overflow of a tank / spill of a basin above a level.
    Overflow,
    /// Linear leakage out of a volume.
    Leakage,
    /// Pump flow falling with head.
    PumpCurve,
    /// Weir discharge coefficient varying with head.
    HeadDependentCd,
    /// Water inertia in the inlet (first-order lag of the exchange flow).
    InletInertia,
    /// Viscous friction.
    ViscousFriction,
    /// Coulomb friction.
    CoulombFriction,
    /// Constant force offset.
    ForceOffset,
    /// Direction-dependent (asymmetric) friction.
    AsymmetricFriction,
    /// The output is sampled later in the hold interval than the model assumes (acquisition
    /// timing: the ADC reads after the DAC updates).
    SampleTiming,
    /// A standing-wave (seiche) mode of a basin.
    SeicheMode,
    /// A sensor offset that switches on above one level and off below a lower one (a wetted
    /// probe that reads high until its film drains).
    SensorHysteresis,
}

/// An effect at a named place in a model, with its parameters at their null value.
#[derive(Clone, Debug, Serialize)]
pub struct Effect {
    /// Which effect.
    pub kind: EffectKind,
    /// Where in the model it acts, e.g. `lead screw -> weir crest`.
    pub place: String,
    /// Port class: `input`, `state` or `output`.
    pub port_class: &'static str,
    /// Short id of the place, for the family's own bookkeeping (e.g. `sea_probe`; empty when
    /// the family has one place per kind).
    pub site: &'static str,
    /// Index of the component it acts on, for a family whose places are its model's
    /// components (the component-model family: a volume, an orifice, a sensor); 0 otherwise.
    #[serde(skip)]
    pub at: usize,
    /// Its parameters (value = null value).
    pub params: Vec<Param>,
    /// Extra starting points for the effect's parameters (multi-start for thresholds and
    /// delays, where the cost is flat at the null value).
    #[serde(skip)]
    pub starts: Vec<Vec<f64>>,
    /// The base parameter (index) this effect continues past the bound it was recalibrated
    /// onto, e.g. an offset beyond the model file's range: in any fit that holds the effect the
    /// field stays on its bound, since the two sum to one quantity and, both free, neither is
    /// identifiable (a NaN interval, so the effect could never be accepted).
    #[serde(skip)]
    pub extends: Option<usize>,
}

impl Effect {
    /// An effect with parameters.
    pub fn new(
        kind: EffectKind,
        place: &str,
        port_class: &'static str,
        params: Vec<Param>,
    ) -> Self {
        Self {
            kind,
            place: place.to_string(),
            port_class,
            site: "",
            at: 0,
            params,
            starts: Vec::new(),
            extends: None,
        }
    }
    /// The same effect, continuing base parameter `i` past its bound ([`Effect::extends`]).
    pub fn extending(mut self, i: usize) -> Self {
        self.extends = Some(i);
        self
    }
    /// The same effect on component `i` of the family's model ([`Effect::at`]).
    pub fn on(mut self, i: usize) -> Self {
        self.at = i;
        self
    }
    /// The same effect at the site `site` (the family's id of the place).
    pub fn at_site(mut self, site: &'static str) -> Self {
        self.site = site;
        self
    }
    /// The same effect with extra starting points.
    pub fn with_starts(mut self, starts: Vec<Vec<f64>>) -> Self {
        self.starts = starts;
        self
    }
    /// Human name, e.g. `backlash`.
    pub fn name(&self) -> &'static str {
        match self.kind {
            EffectKind::Backlash => "backlash",
            EffectKind::DeadZone => "dead zone",
            EffectKind::TransportDelay => "transport delay",
            EffectKind::MissedSteps => "missed steps above a rate",
            EffectKind::SensorOffset => "sensor offset",
            EffectKind::SensorLag => "sensor lag",
            EffectKind::SensorSaturation => "sensor saturation",
            EffectKind::Overflow => "overflow",
            EffectKind::Leakage => "leakage",
            EffectKind::PumpCurve => "pump curve (flow falling with head)",
            EffectKind::HeadDependentCd => "head-dependent discharge coefficient",
            EffectKind::InletInertia => "inlet water inertia",
            EffectKind::ViscousFriction => "viscous friction",
            EffectKind::CoulombFriction => "Coulomb friction",
            EffectKind::ForceOffset => "force offset",
            EffectKind::AsymmetricFriction => "asymmetric friction",
            EffectKind::SampleTiming => "sampling instant offset",
            EffectKind::SeicheMode => "basin seiche mode",
            EffectKind::SensorHysteresis => "sensor offset with hysteresis",
        }
    }
    /// Port class.
    pub fn port(&self) -> &'static str {
        self.port_class
    }
}

/// Offset of parameter block `i` of `effects` inside a theta laid out as base ++ effects.
pub fn effect_offset(n_base: usize, effects: &[Effect], i: usize) -> usize {
    n_base + effects[..i].iter().map(|e| e.params.len()).sum::<usize>()
}

/// Backlash (play) operator of total width `width` (same unit as `x`), Tao & Kokotovic (1996),
/// "Adaptive control of systems with backlash", Automatica: the output stays put until the input
/// has moved `width` since the last reversal, then follows at an offset of `width/2`. Null:
/// `width = 0` (identity). Valid for any input sequence; the output starts at `x[0]`.
pub fn backlash(x: &mut [f64], width: f64) {
    if width <= 0.0 || x.is_empty() {
        return;
    }
    let half = 0.5 * width;
    let mut y = x[0];
    for v in x.iter_mut() {
        if *v > y + half {
            y = *v - half;
        } else if *v < y - half {
            y = *v + half;
        }
        *v = y;
    }
}

/// Dead zone on the increments of `x` around a rest point (a drive that ignores moves smaller
/// than `d` from where it last stopped): output moves only once `|x - rest| > d`, then jumps to
/// follow. Null `d = 0`. Unit: that of `x`.
pub fn dead_zone(x: &mut [f64], d: f64) {
    if d <= 0.0 || x.is_empty() {
        return;
    }
    let mut rest = x[0];
    for v in x.iter_mut() {
        if (*v - rest).abs() > d {
            rest = *v;
        }
        *v = rest;
    }
}

/// Missed steps above a rate: each increment of `x` larger than `max_step` in magnitude moves
/// the output by `max_step` only, and the excess is lost for good (a stepper that slips when
/// driven faster than its pull-out rate keeps counting the steps it did not make). `max_step`
/// is the rate threshold times the sample time. Null: `max_step` above every increment.
/// Unit: that of `x`.
pub fn missed_steps(x: &mut [f64], max_step: f64) {
    if x.is_empty() || max_step.is_nan() || max_step <= 0.0 {
        return;
    }
    let mut prev_in = x[0];
    let mut out = x[0];
    for v in x.iter_mut() {
        let d = *v - prev_in;
        prev_in = *v;
        out += d.clamp(-max_step, max_step);
        *v = out;
    }
}

/// Transport delay by `delay_s` on a uniformly sampled sequence (sample time `dt_s`), with linear
/// interpolation between samples and the first sample held before the start. Null `delay = 0`.
pub fn delay(x: &mut [f64], delay_s: f64, dt_s: f64) {
    if delay_s <= 0.0 || x.is_empty() {
        return;
    }
    let src = x.to_vec();
    let d = delay_s / dt_s;
    let n = src.len();
    for (k, v) in x.iter_mut().enumerate() {
        let p = k as f64 - d;
        if p <= 0.0 {
            *v = src[0];
        } else {
            let i = p.floor() as usize;
            let f = p - i as f64;
            let a = src[i.min(n - 1)];
            let b = src[(i + 1).min(n - 1)];
            *v = a + f * (b - a);
        }
    }
}

/// First-order sensor lag `tau dy_m/dt = y - y_m` discretised exactly for a piecewise-linear
/// input over sample time `dt_s` (first-order hold). Null `tau = 0`. Starts at `y[0]`.
pub fn lag(y: &mut [f64], tau_s: f64, dt_s: f64) {
    if tau_s <= 0.0 || y.is_empty() {
        return;
    }
    let a = (-dt_s / tau_s).exp();
    let b = 1.0 - tau_s / dt_s * (1.0 - a);
    let mut m = y[0];
    let mut prev = y[0];
    for v in y.iter_mut() {
        let cur = *v;
        m = a * m + (1.0 - a) * prev + b * (cur - prev);
        prev = cur;
        *v = m;
    }
}

/// Sampling instant offset: a reading taken a fraction `f` (0..1) of the sample interval after
/// the instant the model samples, `y_m[k] = (1 - f) y[k] + f y[k + 1]` with `y` the model's
/// output at the sample instants (linear interpolation; the last sample is kept). Null `f = 0`.
/// Valid when the output changes little within one sample interval. Unit: fraction of a sample.
pub fn sample_later(y: &mut [f64], f: f64) {
    if f <= 0.0 {
        return;
    }
    for k in 0..y.len().saturating_sub(1) {
        y[k] = (1.0 - f) * y[k] + f * y[k + 1];
    }
}

/// Sensor offset with hysteresis: `y_m[k] = y[k] + offset s[k]`, with a latch `s` in [0, 1]
/// switched on when the true level `y` rises above `set` and off when it falls below `reset`:
/// `s[k] = min(max(s[k-1], S((y[k] - set)/w)), S((y[k] - reset)/w))`, `S` the logistic
/// function and `w = width` (the smooth surrogate of the relay, so the thresholds have a
/// gradient; as `w -> 0` it is the relay). `s[0] = 0` (a record starting below `set`).
/// Null: `offset = 0`. Units: those of `y` (offset, set, reset, width). Valid for `set > reset`
/// (otherwise the latch is the plain level step `S((y - max)/w)`).
/// Physics: a level probe whose reading stays high after a high level until the wetted film on
/// it drains (a capacitive or float probe); hypothesis for rigs where the residual steps at
/// falling level crossings only after high levels.
pub fn hysteretic_offset(y: &mut [f64], offset: f64, set: f64, reset: f64, width: f64) {
    if offset == 0.0 {
        return;
    }
    let sig = |x: f64| 1.0 / (1.0 + (-x / width).exp());
    let mut s: f64 = 0.0;
    for v in y.iter_mut() {
        s = s.max(sig(*v - set)).min(sig(*v - reset));
        *v += offset * s;
    }
}

/// Dead band of half-width `d` around zero on an input (a pump that does not turn until its
/// voltage exceeds `d`): `u_m = 0` for `|u| <= d`, else `u - d sign(u)`. Null `d = 0`. Unit: that
/// of `u`. Valid for an input whose rest is zero.
pub fn dead_band(u: &mut [f64], d: f64) {
    if d <= 0.0 {
        return;
    }
    for v in u.iter_mut() {
        *v = if v.abs() <= d {
            0.0
        } else {
            *v - d * v.signum()
        };
    }
}

/// Sensor saturation: `y_m = min(y, y_max)`. Null: `y_max` at its upper bound (above every
/// reading).
pub fn saturate(y: &mut [f64], y_max: f64) {
    for v in y.iter_mut() {
        *v = v.min(y_max);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backlash_loses_motion_on_reversal() {
        let mut x = vec![0.0, 1.0, 2.0, 1.5, 1.0, 0.0];
        backlash(&mut x, 1.0);
        assert_eq!(x, vec![0.0, 0.5, 1.5, 1.5, 1.5, 0.5]);
    }

    #[test]
    fn missed_steps_lose_the_motion_above_the_rate_for_good() {
        let mut x = vec![0.0, 1.0, 3.0, 3.0, 2.0];
        missed_steps(&mut x, 1.5);
        assert_eq!(x, vec![0.0, 1.0, 2.5, 2.5, 1.5]);
    }

    #[test]
    fn delay_shifts_by_whole_samples() {
        let mut x = vec![0.0, 1.0, 2.0, 3.0];
        delay(&mut x, 0.2, 0.1);
        assert_eq!(x, vec![0.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn hysteretic_offset_switches_on_high_and_off_low_only() {
        // up to 8 (above set 7): on; down to 6 (above reset 5): still on; down to 4: off;
        // back up to 6 (below set): stays off.
        let mut y = vec![4.0, 6.0, 8.0, 6.0, 4.0, 6.0];
        hysteretic_offset(&mut y, 0.5, 7.0, 5.0, 0.01);
        let want = [4.0, 6.0, 8.5, 6.5, 4.0, 6.0];
        for (a, b) in y.iter().zip(want) {
            assert!((a - b).abs() < 1e-9, "{y:?}");
        }
    }

    #[test]
    fn lag_tracks_ramp_with_tau_delay() {
        let mut y: Vec<f64> = (0..2000).map(|k| k as f64 * 0.01).collect();
        lag(&mut y, 0.5, 0.01);
        let last = *y.last().unwrap();
        assert!((19.99 - last - 0.5).abs() < 1e-6, "{last}");
    }
}
