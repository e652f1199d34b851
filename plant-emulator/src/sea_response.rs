//! Offline crest-forced runs of either sea-basin model (the two volumes or the Saint-Venant
//! channel) from a plant's equilibrium, and the harmonic fit of their response: the
//! cross-check of docs/physics-cross-check.md. Not in the loop.

use crate::hydraulics::Scratch;
use crate::saint_venant::{SaintVenantBasin, SaintVenantConfig, SeaModelError};
use crate::Plant;

/// Which sea-basin model a forced-response run uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SeaModel {
    /// The default two control volumes (eqs 2-5), the plant's own network and RK4.
    TwoVolume,
    /// The channel of this module.
    SaintVenant(SaintVenantConfig),
}

/// Levels sampled from a crest-forced run.
#[derive(Clone, Debug, PartialEq)]
pub struct ForcedRun {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// Level at the weir (Vc1 / first cell), m.
    pub weir_level_m: Vec<f64>,
    /// Level in front of the inlet (Vc2 / the inlet cell), m.
    pub inlet_level_m: Vec<f64>,
}

/// Run `model` from the plant's equilibrium at `mean_level_cm` with the crest travel forced as
/// `x0 + a r(t) sin(2 pi t / T)`, `r` a raised-cosine ramp from 0 to 1 over `ramp_s` (a slow
/// start excites the lightly damped seiches of the channel little), sampled every
/// `sample_dt_s` for `duration_s`. The crest is forced directly (no drive), so the two models
/// see the same boundary condition.
#[allow(clippy::too_many_arguments)]
pub fn crest_forced_run(
    plant: &Plant,
    model: SeaModel,
    mean_level_cm: f64,
    amplitude_m: f64,
    period_s: f64,
    ramp_s: f64,
    duration_s: f64,
    sample_dt_s: f64,
) -> Result<ForcedRun, SeaModelError> {
    if !(period_s > 0.0
        && sample_dt_s > 0.0
        && duration_s > 0.0
        && ramp_s >= 0.0
        && amplitude_m.is_finite())
    {
        return Err(SeaModelError::Config(
            "period, sample dt and duration must be positive",
        ));
    }
    let (eq, steps) = plant
        .equilibrium(mean_level_cm, 0)
        .map_err(|_| SeaModelError::Config("the mean level has no equilibrium"))?;
    let x0 = steps.0 as f64 / plant.steps_per_mm() * 1e-3;
    let h0 = eq.level_m()[1];
    let crest = |t: f64| {
        let r = if t < ramp_s {
            0.5 - 0.5 * (core::f64::consts::PI * t / ramp_s).cos()
        } else {
            1.0
        };
        x0 + amplitude_m * r * (2.0 * core::f64::consts::PI * t / period_s).sin()
    };
    let n = (duration_s / sample_dt_s).round() as usize;
    let mut out = ForcedRun {
        time_s: Vec::with_capacity(n + 1),
        weir_level_m: Vec::with_capacity(n + 1),
        inlet_level_m: Vec::with_capacity(n + 1),
    };
    match model {
        SeaModel::TwoVolume => {
            let net = &plant.net;
            let mut lv = eq.level_m().to_vec();
            let mut res: Vec<f64> = net.reservoirs.iter().map(|r| r.volume_m3).collect();
            let mut cum = vec![0.0; net.elements.len()];
            let mut fl = vec![0.0; net.elements.len()];
            let mut sc = Scratch::new(net);
            let sub = (sample_dt_s / plant.solver.max_substep_s).ceil().max(1.0);
            let h = sample_dt_s / sub;
            for k in 0..=n {
                let t = k as f64 * sample_dt_s;
                out.time_s.push(t);
                out.weir_level_m.push(lv[0]);
                out.inlet_level_m.push(lv[1]);
                for j in 0..(sub as u64) {
                    let ta = t + j as f64 * h;
                    net.rk4_step(
                        &mut lv,
                        &mut res,
                        &mut cum,
                        &mut fl,
                        &mut sc,
                        crest(ta),
                        crest(ta + h),
                        h,
                    );
                }
            }
        }
        SeaModel::SaintVenant(cfg) => {
            let sv = SaintVenantBasin::from_plant(plant, cfg)?;
            let mut s = sv.state_at_rest(h0, x0);
            for k in 0..=n {
                let t = k as f64 * sample_dt_s;
                out.time_s.push(t);
                out.weir_level_m.push(s.level_m[sv.weir_cell()]);
                out.inlet_level_m.push(s.level_m[sv.inlet_cell()]);
                if !sv.step(&mut s, crest(t + sample_dt_s), sample_dt_s) {
                    return Err(SeaModelError::Config("the channel state became invalid"));
                }
            }
        }
    }
    Ok(out)
}

/// Amplitude and phase of one sinusoidal component, from a least-squares fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Harmonic {
    /// Amplitude, same unit as the signal.
    pub amplitude: f64,
    /// Phase of `sin(w t + phase)`, rad.
    pub phase_rad: f64,
}

/// Least-squares fit of `m + a sin(w t) + b cos(w t)` to the samples with `t >= from_s`.
pub fn fit_harmonic(t: &[f64], y: &[f64], period_s: f64, from_s: f64) -> Harmonic {
    let w = 2.0 * core::f64::consts::PI / period_s;
    // Normal equations of the 3-parameter fit, solved by Cramer's rule.
    let mut m = [[0.0_f64; 3]; 3];
    let mut r = [0.0_f64; 3];
    for (&ti, &yi) in t.iter().zip(y) {
        if ti < from_s {
            continue;
        }
        let v = [1.0, (w * ti).sin(), (w * ti).cos()];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += v[i] * v[j];
            }
            r[i] += v[i] * yi;
        }
    }
    let det = |a: &[[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(&m);
    let col = |c: usize| {
        let mut a = m;
        for (row, rv) in a.iter_mut().zip(r) {
            row[c] = rv;
        }
        det(&a) / d
    };
    let (a, b) = (col(1), col(2));
    Harmonic {
        amplitude: (a * a + b * b).sqrt(),
        phase_rad: b.atan2(a),
    }
}

/// Transfer from the weir level to the inlet level at one forcing period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InletResponse {
    /// Forcing period, s.
    pub period_s: f64,
    /// Weir-level amplitude, m.
    pub weir_amplitude_m: f64,
    /// Inlet-level amplitude, m.
    pub inlet_amplitude_m: f64,
    /// Inlet amplitude / weir amplitude.
    pub amplitude_ratio: f64,
    /// Delay of the inlet behind the weir, s (phase lag over `w`, in `(-T/2, T/2]`).
    pub lag_s: f64,
}

/// Force the crest at `period_s` around the 33.5 cm equilibrium for `periods` periods (the first
/// third a ramp) and fit the last half of them.
pub fn inlet_response(
    plant: &Plant,
    model: SeaModel,
    amplitude_m: f64,
    period_s: f64,
    periods: u32,
) -> Result<InletResponse, SeaModelError> {
    let periods = periods.max(4);
    let duration = period_s * f64::from(periods);
    let ramp = period_s * f64::from(periods / 3);
    let sample = (period_s / 200.0).min(0.5);
    let run = crest_forced_run(
        plant,
        model,
        33.5,
        amplitude_m,
        period_s,
        ramp,
        duration,
        sample,
    )?;
    let from = duration - period_s * f64::from(periods / 2);
    let hw = fit_harmonic(&run.time_s, &run.weir_level_m, period_s, from);
    let hi = fit_harmonic(&run.time_s, &run.inlet_level_m, period_s, from);
    let tau = 2.0 * core::f64::consts::PI;
    let mut lag_rad = (hw.phase_rad - hi.phase_rad).rem_euclid(tau);
    if lag_rad > 0.5 * tau {
        lag_rad -= tau;
    }
    Ok(InletResponse {
        period_s,
        weir_amplitude_m: hw.amplitude,
        inlet_amplitude_m: hi.amplitude,
        amplitude_ratio: hi.amplitude / hw.amplitude,
        lag_s: lag_rad / tau * period_s,
    })
}
