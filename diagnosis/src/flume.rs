//! The Padova flume family: the two-volume hydraulics of Rampazzo et al. (2019) eqs (2)-(5),
//! reimplemented for fitting speed (the crest trajectory comes from replaying the recorded
//! command through `plant_emulator`'s own drive), with the effect library at its ports. The
//! test `flume_agrees_with_plant_emulator` pins the reimplementation to `plant_emulator::Plant`.
//!
//! Equations (SI): `Ac dhc/dt = Qin - Qf - Qw - Qs`, `At dhm/dt = Qf - Ql`,
//! `Qf = Af sqrt(2 g |hc - hm|) sign(hc - hm)` (laminar below `laminar_head_m`, as the
//! emulator), `Qw = Cq B sqrt(2 g) (hc - hp)^1.5`, `hp = crest_at_zero + travel`; effects:
//! pump curve `Qin = Q0 (1 - beta (hc - 0.335 m))`, head-dependent `Cq (1 + gamma (H - 0.035 m)
//! / 0.035 m)`, spill `Qs = 0.42 w sqrt(2 g) (hc - hs)^1.5` above `hs`, lagoon leakage
//! `Ql = k hm`, inlet water inertia `tau dQf/dt = Qf,static - Qf`. Valid while the crest is
//! below the sea level's range and levels stay inside the basins.

use plant_emulator::hydraulics::{orifice_flow_m3_s, weir_flow_m3_s, G_M_S2};

use crate::effects::{self, Effect, EffectKind};
use crate::error::SimError;
use crate::localise;
use crate::model::{ChannelSpec, Experiment, Param, Rig};

/// Nominal hydraulic constants (read from a plant-emulator model file).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlumeConsts {
    /// Sea control volume area Ac [m^2].
    pub sea_area_m2: f64,
    /// Lagoon area At [m^2].
    pub lagoon_area_m2: f64,
    /// Effective inlet area Af [m^2].
    pub inlet_area_m2: f64,
    /// Laminar transition head [m].
    pub laminar_head_m: f64,
    /// Weir width B [m].
    pub weir_width_m: f64,
    /// Discharge coefficient Cq [-].
    pub discharge_coefficient: f64,
    /// Crest height at zero travel [m].
    pub crest_at_zero_m: f64,
    /// Pump flow Q0 [m^3/s].
    pub pump_flow_m3_s: f64,
}

/// Effect parameters in physical units; every field at its null value by default.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FlumeEffects {
    /// Backlash between lead screw and weir [mm].
    pub backlash_mm: f64,
    /// Transport delay between command and drive [s].
    pub delay_s: f64,
    /// Inlet probe offset [cm].
    pub probe_offset_cm: f64,
    /// Inlet probe lag [s].
    pub probe_lag_s: f64,
    /// Inlet probe saturation [cm] (0 = none).
    pub probe_max_cm: f64,
    /// Spill level of the sea basin [m] and spill width [m] (0 = none).
    pub spill: (f64, f64),
    /// Lagoon leakage coefficient [m^2/s].
    pub leak_m2_per_s: f64,
    /// Pump curve slope [1/m].
    pub pump_beta_per_m: f64,
    /// Relative discharge-coefficient slope with head [-].
    pub cd_gamma: f64,
    /// Inlet water inertia time constant [s].
    pub inlet_tau_s: f64,
    /// Dead zone of the drive [mm]: the weir stays put until the screw is this far from where it
    /// last stopped (0 = none).
    pub dead_zone_mm: f64,
    /// Crest speed above which the stepper loses steps [mm/s] (0 = none): the motion above the
    /// rate is lost for good.
    pub missed_above_mm_s: f64,
    /// Seiche mode of the sea basin at the sea probe (kappa 0 = none).
    pub seiche: Seiche,
}

/// Hydraulic state: sea level, lagoon level [m], inlet flow [m^3/s] (used with inertia).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlumeState {
    /// hc [m].
    pub sea_m: f64,
    /// hm [m].
    pub lagoon_m: f64,
    /// Qf [m^3/s].
    pub inlet_m3_s: f64,
}

/// Weir discharge [m^3/s] at sea level `sea_m` over a crest at `crest_m` (eq. 4 of the paper
/// with the head-dependent coefficient of [`FlumeEffects::cd_gamma`]).
pub fn weir_q(c: &FlumeConsts, e: &FlumeEffects, sea_m: f64, crest_m: f64) -> f64 {
    let head = sea_m - crest_m;
    let cq = (c.discharge_coefficient * (1.0 + e.cd_gamma * (head - 0.035) / 0.035)).max(0.0);
    weir_flow_m3_s(cq, c.weir_width_m, sea_m, crest_m)
}

/// A seiche mode of the sea basin seen by the sea probe: the surface displacement `z` [m] at the
/// probe obeys `z'' + 2 zeta w z' + w^2 z = kappa dQw/dt` (w = 2 pi / period), a damped
/// oscillator forced by changes of the weir discharge `Qw` [m^3/s] (the weir draws water at one
/// end of the basin). Lumped single-mode model; the fundamental period of a closed rectangular
/// basin is Merian's `T = 2 L / sqrt(g h)` (4.4 s across the 4.0 m sea basin at 0.335 m).
/// Valid for small displacements (linear waves). `kappa` [1/m^2] null 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Seiche {
    /// Forcing gain kappa [1/m^2] (0 = none).
    pub kappa_per_m2: f64,
    /// Period [s].
    pub period_s: f64,
    /// Damping ratio [-].
    pub zeta: f64,
    /// Displacement [m] and its rate [m/s].
    pub z_m: f64,
    /// dz/dt [m/s].
    pub dz_m_s: f64,
}

impl Seiche {
    /// Advance by `dt_s` with forcing `dq_dt` [m^3/s^2] (semi-implicit Euler; stable for
    /// `dt_s` well below `period_s / (2 pi)`; callers sub-step to 10 ms).
    pub fn step(&mut self, dq_dt: f64, dt_s: f64) {
        if self.kappa_per_m2 == 0.0 || self.period_s <= 0.0 {
            return;
        }
        let w = 2.0 * std::f64::consts::PI / self.period_s;
        let acc = self.kappa_per_m2 * dq_dt - 2.0 * self.zeta * w * self.dz_m_s - w * w * self.z_m;
        self.dz_m_s += acc * dt_s;
        self.z_m += self.dz_m_s * dt_s;
    }
}

fn deriv(c: &FlumeConsts, e: &FlumeEffects, s: &FlumeState, crest_m: f64) -> [f64; 3] {
    let qin = c.pump_flow_m3_s * (1.0 - e.pump_beta_per_m * (s.sea_m - 0.335));
    let qf_static = orifice_flow_m3_s(c.inlet_area_m2, s.sea_m - s.lagoon_m, c.laminar_head_m);
    let qf = if e.inlet_tau_s > 0.0 {
        s.inlet_m3_s
    } else {
        qf_static
    };
    let qw = weir_q(c, e, s.sea_m, crest_m);
    let (hs, ws) = e.spill;
    let qs = if ws > 0.0 && s.sea_m > hs {
        0.42 * ws * (2.0 * G_M_S2).sqrt() * (s.sea_m - hs).powf(1.5)
    } else {
        0.0
    };
    let ql = e.leak_m2_per_s * s.lagoon_m.max(0.0);
    let dq = if e.inlet_tau_s > 0.0 {
        (qf_static - s.inlet_m3_s) / e.inlet_tau_s
    } else {
        0.0
    };
    [
        (qin - qf - qw - qs) / c.sea_area_m2,
        (qf - ql) / c.lagoon_area_m2,
        dq,
    ]
}

/// One RK4 step of length `h_s` with the crest moving linearly from `crest0_m` to `crest1_m`.
pub fn step(
    c: &FlumeConsts,
    e: &FlumeEffects,
    s: &mut FlumeState,
    crest0_m: f64,
    crest1_m: f64,
    h_s: f64,
) {
    let mid = 0.5 * (crest0_m + crest1_m);
    let add = |s: &FlumeState, k: &[f64; 3], f: f64| FlumeState {
        sea_m: s.sea_m + f * k[0],
        lagoon_m: s.lagoon_m + f * k[1],
        inlet_m3_s: s.inlet_m3_s + f * k[2],
    };
    let k1 = deriv(c, e, s, crest0_m);
    let k2 = deriv(c, e, &add(s, &k1, 0.5 * h_s), mid);
    let k3 = deriv(c, e, &add(s, &k2, 0.5 * h_s), mid);
    let k4 = deriv(c, e, &add(s, &k3, h_s), crest1_m);
    let w = |i: usize| (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) * h_s / 6.0;
    s.sea_m += w(0);
    s.lagoon_m += w(1);
    s.inlet_m3_s += w(2);
}

/// Read the hydraulic constants from a plant-emulator model file's text.
pub fn consts_from_model(text: &str) -> Option<FlumeConsts> {
    let v: toml::Value = toml::from_str(text).ok()?;
    let f = |t: &toml::Value, k: &str| t.get(k).and_then(|x| x.as_float());
    let vol = |name: &str| {
        v.get("volume")?
            .as_array()?
            .iter()
            .find(|t| t.get("name").and_then(|n| n.as_str()) == Some(name))
            .cloned()
    };
    let first = |k: &str| v.get(k)?.as_array()?.first().cloned();
    let (sea, lag, ori, weir, pump) = (
        vol("sea")?,
        vol("lagoon")?,
        first("orifice")?,
        first("weir")?,
        first("pump")?,
    );
    Some(FlumeConsts {
        sea_area_m2: f(&sea, "area_m2")?,
        lagoon_area_m2: f(&lag, "area_m2")?,
        inlet_area_m2: f(&ori, "area_m2")?,
        laminar_head_m: f(&ori, "laminar_head_m")?,
        weir_width_m: f(&weir, "width_m")?,
        discharge_coefficient: f(&weir, "discharge_coefficient")?,
        crest_at_zero_m: f(&weir, "crest_at_zero_m")?,
        pump_flow_m3_s: f(&pump, "flow_m3_s")?,
    })
}

/// Crest travel [mm] at each sample time `t_k` from replaying the commands `u` (sample times
/// `t_s`) through the emulator's drive, after a pre-roll that brings the drive to `u[0]`.
pub fn replay_crest(
    plant: &plant_emulator::Plant,
    t_s: &[f64],
    u: &[f64],
) -> Result<Vec<f64>, SimError> {
    let bad = |k: usize| SimError::NonFinite {
        quantity: "emulator drive replay",
        sample: k,
    };
    let (mut st, _) = plant.equilibrium(33.5, 0).map_err(|_| bad(0))?;
    let target = |v: f64| plant_emulator::Steps(v.round() as i64);
    let mut last = f64::NAN;
    for _ in 0..600 {
        plant.step(&mut st, target(u[0]), plant_emulator::Seconds(0.5));
        let now = st.crest_travel_mm();
        if now == last {
            break;
        }
        last = now;
    }
    let mut out = Vec::with_capacity(u.len());
    for k in 0..u.len() {
        out.push(st.crest_travel_mm());
        let dt = if k + 1 < t_s.len() {
            t_s[k + 1] - t_s[k]
        } else {
            0.0
        };
        if dt > 0.0 {
            let rep = plant.step(&mut st, target(u[k]), plant_emulator::Seconds(dt));
            if rep.health != plant_emulator::Health::Ok {
                return Err(bad(k));
            }
        }
    }
    Ok(out)
}

/// The flume family on recorded experiments. Channels: `probe_inlet` [cm], `weir_pot` [mm],
/// `probe_sea` [cm].
pub struct Flume {
    consts: FlumeConsts,
    exps: Vec<Experiment>,
    /// Crest travel from replaying each experiment's command through the emulator drive [mm].
    crest_mm: Vec<Vec<f64>>,
    substeps: usize,
}

const N_BASE: usize = 5;

impl Flume {
    /// `crest_mm[e][k]`: the drive's crest travel at the end of sample k of experiment e.
    pub fn new(
        consts: FlumeConsts,
        exps: Vec<Experiment>,
        crest_mm: Vec<Vec<f64>>,
        substeps: usize,
    ) -> Self {
        Self {
            consts,
            exps,
            crest_mm,
            substeps: substeps.max(1),
        }
    }

    fn unpack(&self, effects: &[Effect], th: &[f64]) -> (FlumeConsts, FlumeEffects, f64) {
        let mut c = self.consts;
        c.discharge_coefficient = th[0];
        c.inlet_area_m2 = th[1];
        c.pump_flow_m3_s = th[2] * 1e-3;
        let mut e = FlumeEffects::default();
        let mut pot_offset = 0.0;
        for (i, eff) in effects.iter().enumerate() {
            let o = effects::effect_offset(N_BASE, effects, i);
            match eff.kind {
                EffectKind::Backlash => e.backlash_mm = th[o],
                EffectKind::TransportDelay => e.delay_s = th[o],
                EffectKind::SensorOffset if eff.place.contains("pot") => pot_offset = th[o],
                EffectKind::SensorOffset => e.probe_offset_cm = th[o],
                EffectKind::SensorLag => e.probe_lag_s = th[o],
                EffectKind::SensorSaturation => e.probe_max_cm = th[o],
                EffectKind::Overflow => e.spill = (th[o], th[o + 1]),
                EffectKind::Leakage => e.leak_m2_per_s = th[o] * 1e-4,
                EffectKind::PumpCurve => e.pump_beta_per_m = th[o],
                EffectKind::HeadDependentCd => e.cd_gamma = th[o],
                EffectKind::InletInertia => e.inlet_tau_s = th[o],
                EffectKind::DeadZone => e.dead_zone_mm = th[o],
                EffectKind::MissedSteps => e.missed_above_mm_s = th[o],
                EffectKind::SeicheMode => {
                    e.seiche = Seiche {
                        kappa_per_m2: th[o],
                        period_s: th[o + 1],
                        zeta: th[o + 2],
                        ..Seiche::default()
                    }
                }
                _ => {}
            }
        }
        (c, e, pot_offset)
    }
}

/// Apply the input-port effects to a crest trajectory sampled every `dt_s` (in place), in the
/// order of the drive train: delay (command), missed steps (motor), dead zone and backlash
/// (screw to weir).
pub fn crest_effects(crest_mm: &mut [f64], e: &FlumeEffects, dt_s: f64) {
    effects::delay(crest_mm, e.delay_s, dt_s);
    if e.missed_above_mm_s > 0.0 {
        effects::missed_steps(crest_mm, e.missed_above_mm_s * dt_s);
    }
    effects::dead_zone(crest_mm, e.dead_zone_mm);
    effects::backlash(crest_mm, e.backlash_mm);
}

/// Apply the sensor effects to the inlet probe reading [cm] (in place).
pub fn probe_effects(y_cm: &mut [f64], e: &FlumeEffects, dt_s: f64) {
    effects::lag(y_cm, e.probe_lag_s, dt_s);
    y_cm.iter_mut().for_each(|v| *v += e.probe_offset_cm);
    if e.probe_max_cm > 0.0 {
        effects::saturate(y_cm, e.probe_max_cm);
    }
}

impl Rig for Flume {
    fn family(&self) -> &'static str {
        "padova-flume"
    }
    fn base_params(&self) -> Vec<Param> {
        let c = &self.consts;
        let (h0, s0) = self
            .exps
            .first()
            .map(|e| (e.y[0][0] * 0.01, e.y[0][0] * 0.01))
            .unwrap_or((0.335, 0.335));
        vec![
            Param::free(
                "discharge_coefficient",
                "-",
                c.discharge_coefficient,
                0.2,
                0.8,
            ),
            Param::free("inlet_area_m2", "m^2", c.inlet_area_m2, 0.01, 0.2),
            Param::free(
                "pump_flow_l_per_s",
                "L/s",
                c.pump_flow_m3_s * 1e3,
                2.0,
                12.0,
            ),
            Param::free("sea_level_initial_m", "m", s0, 0.1, 0.6),
            Param::free("lagoon_level_initial_m", "m", h0, 0.1, 0.6),
        ]
    }
    fn library(&self) -> Vec<Effect> {
        let p = Param::free;
        let probe = "inlet level probe (probe_inlet)";
        let ymax = self
            .exps
            .iter()
            .flat_map(|e| e.y[0].iter().copied())
            .fold(f64::NEG_INFINITY, f64::max);
        // crest speeds the replayed drive reaches (for the missed-steps threshold's starts)
        let mut speeds: Vec<f64> = self
            .crest_mm
            .iter()
            .zip(&self.exps)
            .flat_map(|(c, e)| {
                let dt = e.dt_s(0);
                c.windows(2).map(move |w| (w[1] - w[0]).abs() / dt)
            })
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        speeds.sort_by(|a, b| a.total_cmp(b));
        let q = |f: f64| {
            speeds
                .get(((speeds.len() as f64 - 1.0) * f) as usize)
                .copied()
                .unwrap_or(1.0)
        };
        let vmax = q(1.0).max(1e-3);
        vec![
            Effect::new(
                EffectKind::Backlash,
                "between lead screw and weir",
                "input",
                vec![p("backlash_mm", "mm", 0.0, 0.0, 1.0)],
            )
            .with_starts(vec![vec![0.05], vec![0.2]]),
            Effect::new(
                EffectKind::TransportDelay,
                "command -> drive",
                "input",
                vec![p("delay_s", "s", 0.0, 0.0, 3.0)],
            )
            .with_starts(vec![vec![0.3], vec![1.0]]),
            Effect::new(
                EffectKind::SensorOffset,
                probe,
                "output",
                vec![p("offset_cm", "cm", 0.0, -1.0, 1.0)],
            ),
            Effect::new(
                EffectKind::SensorLag,
                probe,
                "output",
                vec![p("lag_s", "s", 0.0, 0.0, 30.0)],
            )
            .with_starts(vec![vec![1.0], vec![5.0]]),
            Effect::new(
                EffectKind::SensorSaturation,
                probe,
                "output",
                vec![p("probe_max_cm", "cm", 60.0, 20.0, 60.0)],
            )
            .with_starts(vec![vec![ymax - 0.05], vec![ymax - 0.2]]),
            Effect::new(
                EffectKind::Overflow,
                "sea basin spill (Vc1)",
                "state",
                vec![
                    p("spill_level_m", "m", 0.6, 0.2, 0.6),
                    p("spill_width_m", "m", 0.0, 0.0, 0.5),
                ],
            )
            .with_starts(vec![
                vec![ymax * 0.01 - 0.002, 0.02],
                vec![ymax * 0.01 - 0.006, 0.02],
            ]),
            Effect::new(
                EffectKind::Leakage,
                "lagoon (Vc2) to the reservoir",
                "state",
                vec![p("leak_1e4_m2_per_s", "1e-4 m^2/s", 0.0, 0.0, 200.0)],
            ),
            Effect::new(
                EffectKind::PumpCurve,
                "pump (flow falling with sea level)",
                "state",
                vec![p("pump_beta_per_m", "1/m", 0.0, -10.0, 10.0)],
            ),
            Effect::new(
                EffectKind::HeadDependentCd,
                "weir (discharge coefficient with head)",
                "state",
                vec![p("cd_gamma", "-", 0.0, -1.0, 1.0)],
            ),
            Effect::new(
                EffectKind::InletInertia,
                "inlet (exchange flow)",
                "state",
                vec![p("inlet_tau_s", "s", 0.0, 0.0, 30.0)],
            )
            .with_starts(vec![vec![2.0], vec![8.0]]),
            Effect::new(
                EffectKind::DeadZone,
                "drive (screw to weir, from rest)",
                "input",
                vec![p("dead_zone_mm", "mm", 0.0, 0.0, 1.0)],
            )
            .with_starts(vec![vec![0.02], vec![0.1]]),
            Effect::new(
                EffectKind::MissedSteps,
                "stepper (steps lost above a crest speed)",
                "input",
                // null: above every speed the drive reaches
                vec![p("missed_above_mm_s", "mm/s", 2.0 * vmax, 1e-3, 2.0 * vmax)],
            )
            .with_starts(vec![vec![q(0.99)], vec![q(0.9)], vec![q(0.7)]]),
            Effect::new(
                EffectKind::SeicheMode,
                "sea basin (seen by the sea probe, forced by the weir discharge)",
                "state",
                vec![
                    p("seiche_kappa_per_m2", "1/m^2", 0.0, -100.0, 100.0),
                    p("seiche_period_s", "s", 4.4, 0.5, 30.0),
                    p("seiche_zeta", "-", 0.1, 0.005, 1.0),
                ],
            )
            .with_starts(
                [1.8, 4.4, 9.0]
                    .iter()
                    .flat_map(|&t| [vec![2.0, t, 0.1], vec![-2.0, t, 0.1]])
                    .collect(),
            ),
            Effect::new(
                EffectKind::SensorOffset,
                "weir potentiometer (weir_pot)",
                "output",
                vec![p("pot_offset_mm", "mm", 0.0, -2.0, 2.0)],
            ),
        ]
    }
    fn channels(&self) -> Vec<ChannelSpec> {
        vec![
            ChannelSpec {
                name: "probe_inlet".into(),
                unit: "cm",
            },
            ChannelSpec {
                name: "weir_pot".into(),
                unit: "mm",
            },
            ChannelSpec {
                name: "probe_sea".into(),
                unit: "cm",
            },
        ]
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
        let (c, e, pot_offset) = self.unpack(effects, th);
        out.resize(self.exps.len(), Vec::new());
        for (x, ex) in self.exps.iter().enumerate() {
            let dt = ex.dt_s(0);
            let mut crest = self.crest_mm[x].clone();
            crest_effects(&mut crest, &e, dt);
            let o = &mut out[x];
            o.resize(3, Vec::new());
            o[0].resize(ex.len(), 0.0);
            o[2].resize(ex.len(), 0.0);
            o[1].clear();
            o[1].extend(crest.iter().map(|v| v + pot_offset));
            for s in 0..ex.segment_starts.len() {
                let r = ex.segment(s);
                let (sea, lag) = if x == 0 && s == 0 {
                    (th[3], th[4])
                } else {
                    (ex.y[2][r.start] * 0.01, ex.y[0][r.start] * 0.01)
                };
                let mut st = FlumeState {
                    sea_m: sea,
                    lagoon_m: lag,
                    inlet_m3_s: orifice_flow_m3_s(c.inlet_area_m2, sea - lag, c.laminar_head_m),
                };
                let mut prev = crest[r.start];
                for k in r {
                    o[0][k] = st.lagoon_m * 100.0;
                    o[2][k] = st.sea_m * 100.0;
                    let next = crest[(k + 1).min(ex.len() - 1)];
                    let h = ex.dt_s(k) / self.substeps as f64;
                    for j in 0..self.substeps {
                        let a = prev + (next - prev) * j as f64 / self.substeps as f64;
                        let b = prev + (next - prev) * (j + 1) as f64 / self.substeps as f64;
                        step(
                            &c,
                            &e,
                            &mut st,
                            c.crest_at_zero_m + a * 1e-3,
                            c.crest_at_zero_m + b * 1e-3,
                            h,
                        );
                    }
                    prev = next;
                    if !(st.sea_m.is_finite() && st.lagoon_m.is_finite()) || st.sea_m < 0.0 {
                        return Err(SimError::NonFinite {
                            quantity: "flume level",
                            sample: k,
                        });
                    }
                }
            }
            if e.seiche.kappa_per_m2 != 0.0 {
                for s in 0..ex.segment_starts.len() {
                    let mut m = e.seiche;
                    let r = ex.segment(s);
                    let qw: Vec<f64> = r
                        .clone()
                        .map(|k| {
                            weir_q(&c, &e, o[2][k] * 0.01, c.crest_at_zero_m + crest[k] * 1e-3)
                        })
                        .collect();
                    let mut q_prev = qw[0];
                    for (k, &q) in r.zip(&qw) {
                        let h = ex.dt_s(k) / 10.0;
                        let f = (q - q_prev) / ex.dt_s(k).max(1e-9);
                        q_prev = q;
                        for _ in 0..10 {
                            m.step(f, h);
                        }
                        o[2][k] += m.z_m * 100.0;
                    }
                }
            }
            probe_effects(&mut o[0], &e, dt);
        }
        Ok(())
    }
    fn regimes(&self, y: &[Vec<f64>], u: &[f64]) -> Vec<(String, Vec<bool>)> {
        let mut r = localise::level_bands(&y[0], "inlet level", "cm");
        r.extend(localise::input_regimes(u, "weir command u", 10));
        r
    }
    fn discriminating_experiment(&self, a: &Effect, b: &Effect) -> String {
        format!(
            "hold the weir still, then step it by 1 mm up and down at a constant level: {} ({}) and {} ({}) respond differently on the weir potentiometer and the inlet probe",
            a.name(),
            a.port(),
            b.name(),
            b.port()
        )
    }
}
