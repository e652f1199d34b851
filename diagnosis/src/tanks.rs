//! The cascaded-tanks family (Schoukens, Mattsson, Wigren, Noel 2016 benchmark rig): a pump
//! (input u, V) fills an upper tank that drains through an orifice into a lower tank that drains
//! into a reservoir; the output is the lower tank's level in sensor volts.
//!
//! Nominal equations (Torricelli outflows, levels in sensor volts, time in s):
//! `dx1/dt = -k1 sqrt(x1) + k4 u`, `dx2/dt = k2 sqrt(x1) - k3 sqrt(x2)`, `y = x2`.
//! Valid for levels inside the tanks (no overflow) and a linear sensor; levels below 0 are
//! clamped to 0 inside the square root. Integrated by RK4 with `substeps` per sample, zero-order
//! hold on u. State effects: overflow of the upper tank (level capped at `x1_max`, a fraction of
//! the excess reaching the lower tank; Schoukens et al. 2016 describe exactly this hidden
//! physics), linear leakage from the lower tank (`-k_leak x2`).

use crate::effects::{self, Effect, EffectKind};
use crate::error::{DiagnoseError, SimError};
use crate::localise;
use crate::model::{ChannelSpec, Experiment, Rig};
use crate::param::Param;

/// Nominal parameter values of a tanks model file.
#[derive(Clone, Debug)]
pub struct TanksNominal {
    /// k1, k2, k3 [sqrt(V)/s], k4 [1/s].
    pub k: [f64; 4],
    /// RK4 sub-steps per sample.
    pub substeps: usize,
}

/// Units of the family's ports: the pump input `u` and the lower-tank level `y`, both in sensor
/// volts.
const VOLTS: &[(&str, f64)] = &[("V", 1.0), ("mV", 1e-3)];

/// The family's ports with their units, input first (the table a column mapping is read with).
pub const PORTS: &[(&str, &[(&str, f64)])] = &[("u", VOLTS), ("y", VOLTS)];

impl TanksNominal {
    /// The nominal values of a model file's `[parameters]` table (`k1_sqrt_v_per_s`,
    /// `k2_sqrt_v_per_s`, `k3_sqrt_v_per_s`, `k4_per_s`, `substeps`, clamped to 1-1000); an
    /// error names the missing or non-finite key and the file.
    pub fn from_model(v: &toml::Value, path: &str) -> Result<Self, DiagnoseError> {
        let k = [
            crate::num(v, "k1_sqrt_v_per_s", path)?,
            crate::num(v, "k2_sqrt_v_per_s", path)?,
            crate::num(v, "k3_sqrt_v_per_s", path)?,
            crate::num(v, "k4_per_s", path)?,
        ];
        let substeps = crate::num(v, "substeps", path)?.clamp(1.0, 1000.0) as usize;
        Ok(Self { k, substeps })
    }
}

/// The assembled family on its experiments.
pub struct Tanks {
    nominal: TanksNominal,
    exps: Vec<Experiment>,
}

const N_BASE: usize = 6;

/// Reference head of the head-dependent discharge coefficient [V of level]: the middle of the
/// sensor's 0-10 V range, so `k` keeps its Torricelli meaning at mid level.
const X_REF_V: f64 = 5.0;

/// Width of the smooth latch of the hysteretic sensor offset [V]: about the level's change in
/// one 4 s sample when it drains, so the surrogate switches within a sample or two.
const HYSTERESIS_WIDTH_V: f64 = 0.05;

impl Tanks {
    /// The family on recorded experiments (first = estimation; the rest held out or, on the
    /// test rig of [`crate::untouched`], the untouched test experiment). Every experiment after
    /// the first starts with its lower level at the first reading and its upper level shared
    /// with the first experiment's initial estimate, the benchmark's convention that both
    /// records start from the same unknown state.
    pub fn new(nominal: TanksNominal, exps: Vec<Experiment>) -> Self {
        Self { nominal, exps }
    }

    fn run(&self, effects: &[Effect], th: &[f64], e: usize, y: &mut [f64]) -> Result<(), SimError> {
        let ex = &self.exps[e];
        let (k1, k2, k3, k4) = (th[0], th[0] * th[1], th[2], th[3]);
        let mut u = ex.u.clone();
        let mut x1_max = f64::INFINITY;
        let mut frac = 0.0;
        let mut leak = 0.0;
        let mut lam1 = 0.0;
        let mut x2_max = f64::INFINITY;
        let (mut beta1, mut beta2) = (0.0, 0.0);
        for (i, eff) in effects.iter().enumerate() {
            let o = effects::effect_offset(N_BASE, effects, i);
            match eff.kind {
                EffectKind::Overflow if eff.params.len() == 2 => {
                    x1_max = th[o];
                    frac = th[o + 1];
                }
                EffectKind::Overflow => x2_max = th[o],
                EffectKind::Leakage if eff.place.starts_with("upper") => lam1 = th[o],
                EffectKind::Leakage => leak = th[o],
                EffectKind::HeadDependentCd if eff.place.starts_with("upper") => beta1 = th[o],
                EffectKind::HeadDependentCd => beta2 = th[o],
                EffectKind::TransportDelay => effects::delay(&mut u, th[o], ex.dt_s(0)),
                EffectKind::DeadZone => {
                    for v in u.iter_mut() {
                        *v = if v.abs() <= th[o] {
                            0.0
                        } else {
                            *v - th[o] * v.signum()
                        };
                    }
                }
                _ => {}
            }
        }
        // Torricelli outflow with a head-dependent discharge coefficient
        // Cd(x) = Cd0 (x / X_REF)^beta: q = k sqrt(x) (x / X_REF)^beta (beta = 0: Torricelli).
        // one power per outflow, k x^(1/2 + beta) X_REF^-beta, with the reference factor once
        let (ref1, ref2) = (X_REF_V.powf(-beta1), X_REF_V.powf(-beta2));
        let outflow = |k: f64, x: f64, beta: f64, c: f64| {
            let x = x.max(0.0);
            if beta == 0.0 {
                k * x.sqrt()
            } else {
                k * c * x.powf(0.5 + beta)
            }
        };
        let f = |x1: f64, x2: f64, u: f64| {
            let q1 = outflow(1.0, x1, beta1, ref1);
            (
                -k1 * q1 - lam1 * x1 + k4 * u,
                k2 * q1 + th[1] * lam1 * x1 - outflow(k3, x2, beta2, ref2) - leak * x2,
            )
        };
        for s in 0..ex.segment_starts.len() {
            let r = ex.segment(s);
            let (mut x1, mut x2) = if e == 0 && s == 0 {
                (th[4], th[5])
            } else {
                (th[4], ex.y[0][r.start])
            };
            for k in r {
                y[k] = x2;
                let h = ex.dt_s(k) / self.nominal.substeps as f64;
                let uk = u[k];
                for _ in 0..self.nominal.substeps {
                    let (a1, a2) = f(x1, x2, uk);
                    let (b1, b2) = f(x1 + 0.5 * h * a1, x2 + 0.5 * h * a2, uk);
                    let (c1, c2) = f(x1 + 0.5 * h * b1, x2 + 0.5 * h * b2, uk);
                    let (d1, d2) = f(x1 + h * c1, x2 + h * c2, uk);
                    x1 += h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1);
                    x2 += h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + d2);
                    if x1 > x1_max {
                        x2 += frac * (x1 - x1_max);
                        x1 = x1_max;
                    }
                    x2 = x2.min(x2_max);
                }
                if !(x1.is_finite() && x2.is_finite()) {
                    return Err(SimError::NonFinite {
                        quantity: "tank level",
                        sample: k,
                    });
                }
            }
        }
        // the probe's own offset acts on the true level, before its output saturates
        for (i, eff) in effects.iter().enumerate() {
            let o = effects::effect_offset(N_BASE, effects, i);
            if eff.kind == EffectKind::SensorHysteresis {
                effects::hysteretic_offset(y, th[o], th[o + 1], th[o + 2], HYSTERESIS_WIDTH_V);
            }
        }
        for (i, eff) in effects.iter().enumerate() {
            let o = effects::effect_offset(N_BASE, effects, i);
            match eff.kind {
                EffectKind::SensorSaturation => effects::saturate(y, th[o]),
                EffectKind::SensorOffset => y.iter_mut().for_each(|v| *v += th[o]),
                EffectKind::SensorLag => effects::lag(y, th[o], ex.dt_s(0)),
                EffectKind::SampleTiming => {
                    for s in 0..ex.segment_starts.len() {
                        effects::sample_later(&mut y[ex.segment(s)], th[o]);
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }
}

fn grid2(a: &[f64], b: &[f64]) -> Vec<Vec<f64>> {
    a.iter()
        .flat_map(|&x| b.iter().map(move |&y| vec![x, y]))
        .collect()
}

impl Rig for Tanks {
    fn family(&self) -> &'static str {
        "cascaded-tanks"
    }
    fn base_params(&self) -> Vec<Param> {
        let k = self.nominal.k;
        let y0 = self.exps.first().map(|e| e.y[0][0]).unwrap_or(5.0);
        vec![
            Param::free("k1_sqrt_v_per_s", "sqrt(V)/s", k[0], 1e-4, 1.0),
            // The upper level is not measured, so its scale is a gauge (x1 -> c x1 with
            // k1 -> k1 sqrt(c), k4 -> c k4, k2 -> k2 / sqrt(c) leaves y unchanged). Fixed by
            // the area ratio A1/A2 = 1 (two identical tanks): x1 is then in lower-sensor volts
            // and k2 = k1 A1/A2.
            Param::fixed("area_ratio_upper_over_lower", "-", 1.0),
            Param::free("k3_sqrt_v_per_s", "sqrt(V)/s", k[2], 1e-4, 1.0),
            Param::free("k4_per_s", "1/s", k[3], 1e-4, 1.0),
            Param::free("x1_initial_v", "V", y0, 0.0, 40.0),
            Param::free("x2_initial_v", "V", y0, 0.0, 15.0),
        ]
    }
    fn library(&self) -> Vec<Effect> {
        let lvl = |n: &str, v: f64, lo: f64, hi: f64| Param::free(n, "V", v, lo, hi);
        vec![
            Effect::new(
                EffectKind::Overflow,
                "upper tank (x1), excess into the lower tank",
                "state",
                vec![
                    lvl("x1_max_v", 40.0, 3.0, 40.0),
                    Param::free("fraction_to_lower", "-", 0.0, 0.0, 1.0),
                ],
            )
            .with_starts(grid2(&[5.0, 7.0, 9.0, 11.0, 14.0], &[0.2, 0.5, 0.8])),
            Effect::new(
                EffectKind::Overflow,
                "lower tank (x2), over its rim",
                "state",
                vec![lvl("x2_max_v", 30.0, 5.0, 30.0)],
            )
            .with_starts(vec![vec![9.5], vec![10.0]]),
            Effect::new(
                EffectKind::SensorSaturation,
                "lower-tank level sensor (y)",
                "output",
                vec![lvl("y_max_v", 30.0, 5.0, 30.0)],
            )
            .with_starts(vec![vec![9.5], vec![10.0]]),
            Effect::new(
                EffectKind::SensorOffset,
                "lower-tank level sensor (y)",
                "output",
                vec![lvl("offset_v", 0.0, -3.0, 3.0)],
            ),
            Effect::new(
                EffectKind::Leakage,
                "lower tank (x2)",
                "state",
                vec![Param::free("k_leak_per_s", "1/s", 0.0, 0.0, 0.1)],
            ),
            Effect::new(
                EffectKind::Leakage,
                "upper tank orifice (linear, laminar part of the outflow into the lower tank)",
                "state",
                vec![Param::free("k_lin_per_s", "1/s", 0.0, 0.0, 0.1)],
            ),
            Effect::new(
                EffectKind::HeadDependentCd,
                "upper tank orifice (discharge coefficient varying with head)",
                "state",
                vec![Param::free("beta_upper", "-", 0.0, -0.45, 1.0)],
            ),
            Effect::new(
                EffectKind::HeadDependentCd,
                "lower tank orifice (discharge coefficient varying with head)",
                "state",
                vec![Param::free("beta_lower", "-", 0.0, -0.45, 1.0)],
            ),
            Effect::new(
                EffectKind::SensorHysteresis,
                "lower-tank level sensor (y), reads high after a high level",
                "output",
                vec![
                    Param::free("offset_v", "V", 0.0, -2.0, 2.0),
                    lvl("set_level_v", 7.0, 3.0, 10.0),
                    lvl("reset_level_v", 5.0, 1.0, 10.0),
                ],
            )
            .with_starts(vec![
                vec![0.3, 6.0, 4.0],
                vec![0.3, 7.0, 5.0],
                vec![0.3, 8.0, 6.0],
                vec![-0.3, 6.0, 4.0],
                vec![-0.3, 8.0, 6.0],
            ]),
            Effect::new(
                EffectKind::SensorLag,
                "lower-tank level sensor (y)",
                "output",
                vec![Param::free("tau_s", "s", 0.0, 0.0, 60.0)],
            )
            .with_starts(vec![vec![4.0], vec![20.0]]),
            Effect::new(
                EffectKind::SampleTiming,
                "lower-tank level sensor (y), instant of reading within the sample interval",
                "output",
                vec![Param::free("reading_delay_fraction", "-", 0.0, 0.0, 1.0)],
            )
            .with_starts(vec![vec![0.5], vec![0.9]]),
            Effect::new(
                EffectKind::TransportDelay,
                "pump input (u)",
                "input",
                vec![Param::free("delay_s", "s", 0.0, 0.0, 40.0)],
            )
            .with_starts(vec![vec![4.0], vec![12.0]]),
            Effect::new(
                EffectKind::DeadZone,
                "pump input (u)",
                "input",
                vec![lvl("dead_zone_v", 0.0, 0.0, 3.0)],
            )
            .with_starts(vec![vec![0.5]]),
        ]
    }
    fn channels(&self) -> Vec<ChannelSpec> {
        vec![ChannelSpec {
            name: "y".into(),
            unit: "V",
        }]
    }
    fn experiments(&self) -> &[Experiment] {
        &self.exps
    }
    fn simulate(
        &self,
        effects: &[Effect],
        th: &[f64],
        out: &mut Vec<Vec<Vec<f64>>>,
    ) -> Result<(), SimError> {
        out.resize(self.exps.len(), Vec::new());
        for (e, ex) in self.exps.iter().enumerate() {
            out[e].resize(1, Vec::new());
            out[e][0].resize(ex.len(), 0.0);
            let (head, _) = out[e].split_at_mut(1);
            self.run(effects, th, e, &mut head[0])?;
        }
        Ok(())
    }
    fn regimes(&self, y: &[Vec<f64>], u: &[f64]) -> Vec<(String, Vec<bool>)> {
        let mut r = localise::level_bands(&y[0], "lower-tank level y", "V");
        r.extend(localise::input_regimes(u, "pump input u", 3));
        r
    }
    fn discriminating_experiment(&self, a: &Effect, b: &Effect) -> String {
        format!(
            "hold the pump at a high constant voltage until the upper tank is full and watch the lower level: {} and {} then predict different steady levels",
            a.name(),
            b.name()
        )
    }
}
