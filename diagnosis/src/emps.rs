//! The EMPS force family (Janot, Gautier, Brunot 2019 benchmark): a carriage of mass M driven by
//! the drive force `tau = gtau * vir` in a known closed loop. Judged on the force (input-side)
//! residual, IDIM-LS style (Gautier, Janot, Vandanjon 2013, "A new closed-loop output error
//! method for parameter identification of robot dynamics", IEEE TCST; the benchmark's own
//! method): the recorded position is low-pass filtered forward and backward (2nd-order
//! Butterworth, `fc_q` Hz) and differentiated by central differences to give q', q''; the force
//! and the regressors then pass the same parallel low-pass (`fc_p` Hz) and are decimated.
//!
//! Nominal model: `tau = M q''` [N, kg, m/s^2]. Effects (state port: the carriage's friction):
//! viscous `Fv q'`, Coulomb `Fc sign(q')`, force offset `off`, asymmetric friction (extra
//! `dFv q'` and `dFc sign(q')` for q' < 0, so Fv- = Fv + dFv, Fc- = Fc + dFc). Valid for a rigid
//! carriage (the benchmark notes unmodelled flexibility excited by force pulses).

use crate::effects::{self, Effect, EffectKind};
use crate::error::{DiagnoseError, SimError};
use crate::localise;
use crate::model::{ChannelSpec, Experiment, Rig};
use crate::param::Param;

/// Units of the drive voltage `u` (`vir`, V).
const VOLTS: &[(&str, f64)] = &[("V", 1.0)];
/// Units of the position `q`.
const METRES: &[(&str, f64)] = &[("m", 1.0), ("mm", 1e-3), ("um", 1e-6)];

/// The family's ports with their units, input first (the table a column mapping is read with).
pub const PORTS: &[(&str, &[(&str, f64)])] = &[("u", VOLTS), ("q", METRES)];

/// Length of the alternate training / held-out blocks \[s\].
pub const BLOCK_S: f64 = 2.0;

/// Preprocessed EMPS data.
pub struct Emps {
    exps: Vec<Experiment>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    mass_nominal_kg: f64,
}

/// Zero-phase 2nd-order Butterworth low-pass (bilinear transform, forward then backward pass,
/// both started at steady state on the end sample). `fc_hz < fs_hz / 2`.
pub fn filtfilt(x: &[f64], fc_hz: f64, fs_hz: f64) -> Vec<f64> {
    let k = (std::f64::consts::PI * fc_hz / fs_hz).tan();
    let s2 = std::f64::consts::SQRT_2;
    let norm = 1.0 / (1.0 + s2 * k + k * k);
    let b0 = k * k * norm;
    let (b1, b2) = (2.0 * b0, b0);
    let a1 = 2.0 * (k * k - 1.0) * norm;
    let a2 = (1.0 - s2 * k + k * k) * norm;
    let pass = |v: &mut Vec<f64>| {
        if v.is_empty() {
            return;
        }
        let (mut x1, mut x2, mut y1, mut y2) = (v[0], v[0], v[0], v[0]);
        for s in v.iter_mut() {
            let x0 = *s;
            let y0 = b0 * x0 + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            x2 = x1;
            x1 = x0;
            y2 = y1;
            y1 = y0;
            *s = y0;
        }
    };
    let mut v = x.to_vec();
    pass(&mut v);
    v.reverse();
    pass(&mut v);
    v.reverse();
    v
}

impl Emps {
    /// Preprocess a record: `t_s`, position `q_m` \[m\], drive force `force_n` \[N\] (= gtau vir).
    /// `fc_q_hz`, `fc_p_hz` as in the module doc; `decimate` keeps every n-th sample.
    /// Training/held-out: alternate blocks of `block_s` seconds (even blocks train).
    pub fn new(
        t_s: &[f64],
        q_m: &[f64],
        force_n: &[f64],
        mass_nominal_kg: f64,
        block_s: f64,
    ) -> Result<Self, SimError> {
        let n = t_s.len();
        let dt = if n > 1 {
            (t_s[n - 1] - t_s[0]) / (n - 1) as f64
        } else {
            1e-3
        };
        let fs = 1.0 / dt;
        let (fc_q, fc_p, dec) = (40.0f64.min(0.2 * fs), 20.0f64.min(0.1 * fs), 10usize);
        let qf = filtfilt(q_m, fc_q, fs);
        let mut qd = vec![0.0; n];
        let mut qdd = vec![0.0; n];
        for k in 1..n.saturating_sub(1) {
            qd[k] = (qf[k + 1] - qf[k - 1]) / (2.0 * dt);
            qdd[k] = (qf[k + 1] - 2.0 * qf[k] + qf[k - 1]) / (dt * dt);
        }
        let qd = filtfilt(&qd, fc_p, fs);
        let qdd = filtfilt(&qdd, fc_p, fs);
        let ff = filtfilt(force_n, fc_p, fs);
        let edge = (0.2 * fs) as usize;
        let idx: Vec<usize> = (edge..n.saturating_sub(edge)).step_by(dec).collect();
        if idx.len() < 20 {
            return Err(SimError::NonFinite {
                quantity: "too short a record",
                sample: n,
            });
        }
        let pick = |v: &[f64]| idx.iter().map(|&k| v[k]).collect::<Vec<f64>>();
        let t: Vec<f64> = pick(t_s);
        let train = t
            .iter()
            .map(|&x| ((x / block_s).floor() as i64) % 2 == 0)
            .collect();
        let exp = Experiment {
            name: "record".into(),
            u: pick(&qf),
            y: vec![pick(&ff)],
            t_s: t,
            train,
            segment_starts: vec![0],
        };
        Ok(Self {
            qd: pick(&qd),
            qdd: pick(&qdd),
            exps: vec![exp],
            mass_nominal_kg,
        })
    }

    /// Preprocess a recorded experiment (`u` = drive voltage vir \[V\], `y[0]` = position \[m\]) with
    /// the model file's `gtau_n_per_v` (force = gtau vir \[N\]) and nominal `mass_kg`; an error
    /// names a missing key, or a record too short to preprocess.
    pub fn from_model(e: &Experiment, v: &toml::Value, path: &str) -> Result<Self, DiagnoseError> {
        let gtau = crate::num(v, "gtau_n_per_v", path)?;
        let mass = crate::num(v, "mass_kg", path)?;
        let force: Vec<f64> = e.u.iter().map(|x| gtau * x).collect();
        match e.y.first() {
            Some(q) if q.len() == e.t_s.len() && force.len() == q.len() => {
                Ok(Self::new(&e.t_s, q, &force, mass, BLOCK_S)?)
            }
            _ => Err(DiagnoseError::Columns(format!(
                "experiment `{}`: the EMPS family needs t, u and q of equal length",
                e.name
            ))),
        }
    }
}

impl Rig for Emps {
    fn family(&self) -> &'static str {
        "emps-force"
    }
    fn base_params(&self) -> Vec<Param> {
        vec![Param::free(
            "mass_kg",
            "kg",
            self.mass_nominal_kg,
            1.0,
            1000.0,
        )]
    }
    fn library(&self) -> Vec<Effect> {
        let place = "carriage on the ball screw (friction at the guide)";
        vec![
            Effect::new(
                EffectKind::ViscousFriction,
                place,
                "state",
                vec![Param::free("fv_n_s_per_m", "N s/m", 0.0, 0.0, 2000.0)],
            ),
            Effect::new(
                EffectKind::CoulombFriction,
                place,
                "state",
                vec![Param::free("fc_n", "N", 0.0, 0.0, 200.0)],
            ),
            Effect::new(
                EffectKind::ForceOffset,
                "drive force (input port)",
                "input",
                vec![Param::free("offset_n", "N", 0.0, -100.0, 100.0)],
            ),
            Effect::new(
                EffectKind::AsymmetricFriction,
                place,
                "state",
                vec![
                    Param::free("dfv_negative_n_s_per_m", "N s/m", 0.0, -1000.0, 1000.0),
                    Param::free("dfc_negative_n", "N", 0.0, -100.0, 100.0),
                ],
            ),
        ]
    }
    fn channels(&self) -> Vec<ChannelSpec> {
        vec![ChannelSpec {
            name: "force".into(),
            unit: "N",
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
        let want = 1 + effects.iter().map(|e| e.params.len()).sum::<usize>();
        if th.len() != want {
            return Err(SimError::Arity {
                got: th.len(),
                want,
            });
        }
        out.resize(1, Vec::new());
        out[0].resize(1, Vec::new());
        let f = &mut out[0][0];
        f.clear();
        f.extend(self.qdd.iter().map(|a| th[0] * a));
        for (i, e) in effects.iter().enumerate() {
            let o = effects::effect_offset(1, effects, i);
            for (fk, &v) in f.iter_mut().zip(&self.qd) {
                let s = if v > 0.0 {
                    1.0
                } else if v < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                *fk += match e.kind {
                    EffectKind::ViscousFriction => th[o] * v,
                    EffectKind::CoulombFriction => th[o] * s,
                    EffectKind::ForceOffset => th[o],
                    EffectKind::AsymmetricFriction if v < 0.0 => th[o] * v + th[o + 1] * s,
                    _ => 0.0,
                };
            }
        }
        Ok(())
    }
    fn regimes(&self, _y: &[Vec<f64>], _u: &[f64]) -> Vec<(String, Vec<bool>)> {
        let mut r = vec![
            (
                "velocity near zero (|q'| < 5 mm/s)".to_string(),
                self.qd.iter().map(|v| v.abs() < 5e-3).collect(),
            ),
            (
                "moving forward (q' > 5 mm/s)".to_string(),
                self.qd.iter().map(|&v| v > 5e-3).collect(),
            ),
            (
                "moving backward (q' < -5 mm/s)".to_string(),
                self.qd.iter().map(|&v| v < -5e-3).collect(),
            ),
        ];
        r.extend(localise::input_regimes(&self.qd, "velocity q'", 5));
        r
    }
}
