//! The Padova flume family: the two-volume hydraulics of Rampazzo et al. (2019) eqs (2)-(5)
//! ([`hydraulics`], reimplemented for fitting speed) fed by the crest trajectory that the
//! recorded command gives through plant-emulator's own reduced drive ([`drive`]), with the
//! fields the model file marks uncertain recalibrated ([`calibration`]) and the effect library
//! at every place of the flume ([`library`]). The test `flume_agrees_with_plant_emulator` pins
//! the reimplementation to `plant_emulator::Plant`.
//!
//! Channels: `probe_inlet` \[cm\] (the controlled level, always mapped), `weir_pot` \[mm\] and
//! `probe_sea` \[cm\] when the recording has them. An unmapped sensor is not simulated as a
//! channel and its effects are not offered.

pub mod calibration;
pub mod drive;
pub mod hydraulics;
pub mod levels;
pub mod library;

pub use hydraulics::{
    consts_from_model, inlet_q, step, weir_q, FlumeConsts, FlumeEffects, FlumeState, Seiche, Spill,
};
pub use levels::MAX_BRIDGED_GAP_PERIODS;

use plant_emulator::hydraulics::G_M_S2;

use self::calibration::{CalKind, Calibrated};
use self::drive::DriveReplay;
use self::hydraulics::MAX_LANES;
use self::levels::{LaneIn, Levels};
use self::library::LibraryContext;
use crate::effects::{self, Effect, EffectKind};
use crate::error::{DiagnoseError, SimError};
use crate::localise;
use crate::model::{ChannelSpec, Experiment, Horizon, Rig};
use crate::param::Param;
use std::sync::Arc;

/// Which optional sensors the recording maps (the inlet probe always is).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Present {
    /// Weir potentiometer `weir_pot`.
    pub pot: bool,
    /// Sea probe `probe_sea`.
    pub sea: bool,
}

impl Present {
    /// Every sensor of the flume.
    pub const ALL: Present = Present {
        pot: true,
        sea: true,
    };
}

/// The flume family on recorded experiments.
pub struct Flume {
    consts: FlumeConsts,
    exps: Vec<Experiment>,
    present: Present,
    calib: Vec<Calibrated>,
    drive: DriveReplay,
    substeps: usize,
    /// Free-run levels by the parameters they depend on (every parameter but the sensors'):
    /// a Jacobian column of a sensor parameter re-uses the hydraulics of the current point.
    levels_cache: std::sync::Mutex<Vec<LevelsEntry>>,
    /// The positioner window the potentiometer points at (scanned once: it depends on the data
    /// and the model file's drive only).
    window_start: std::sync::OnceLock<Option<f64>>,
}

/// A cached level run: (parameter key, experiment, how far it ran, levels).
type LevelsEntry = (Vec<u64>, usize, Horizon, Arc<Levels>);

/// Threads of the positioner window's scan (the engine's default).
const SCAN_THREADS: usize = 2;

/// Most cached level runs (a handful per thread, a Jacobian's batch each).
const LEVELS_CACHE: usize = 16;

/// The drive, offsets and hydraulics one parameter vector sets.
struct Unpacked {
    consts: FlumeConsts,
    effects: FlumeEffects,
    rate: f64,
    ramp_s: f64,
}

impl Flume {
    /// The family for `plant` (built from `model_text`, read from `origin`) on `exps`, whose
    /// `y` holds the mapped channels in the order inlet probe, potentiometer, sea probe.
    pub fn new(
        plant: &plant_emulator::Plant,
        model_text: &str,
        origin: &str,
        exps: Vec<Experiment>,
        present: Present,
        substeps: usize,
    ) -> Result<Self, DiagnoseError> {
        let consts = consts_from_model(model_text).ok_or_else(|| DiagnoseError::Model {
            path: origin.into(),
            detail: "no sea/lagoon volume, orifice, weir or pump".into(),
        })?;
        let profile = plant.pulse_profile().ok_or_else(|| DiagnoseError::Model {
            path: origin.into(),
            detail: "no [drive]: the flume family replays the drive's pulse generator".into(),
        })?;
        let calib =
            calibration::from_marks(plant.uncertain(), profile.max_rate_steps_per_s, origin)?;
        Ok(Self {
            consts,
            exps,
            present,
            calib,
            drive: DriveReplay::new(profile, plant.steps_per_mm()),
            substeps: substeps.max(1),
            levels_cache: std::sync::Mutex::new(Vec::with_capacity(LEVELS_CACHE)),
            window_start: std::sync::OnceLock::new(),
        })
    }

    /// The recalibrated fields (in the order of [`Rig::base_params`]).
    pub fn calibrated(&self) -> &[Calibrated] {
        &self.calib
    }

    fn n_base(&self) -> usize {
        self.calib.len() + 2
    }

    fn sea_index(&self) -> Option<usize> {
        self.present
            .sea
            .then_some(1 + usize::from(self.present.pot))
    }

    fn unpack(&self, effects: &[Effect], th: &[f64]) -> Unpacked {
        let mut c = self.consts;
        let mut e = FlumeEffects::default();
        let (mut rate, mut ramp_s) = self.drive.nominal();
        for (cal, &v) in self.calib.iter().zip(th) {
            match cal.kind {
                CalKind::DischargeCoefficient => c.discharge_coefficient = v,
                CalKind::CrestAtZero => c.crest_at_zero_m = v,
                CalKind::InletArea => c.inlet_area_m2 = v,
                CalKind::PumpFlow => c.pump_flow_m3_s = v,
                CalKind::SeaArea => c.sea_area_m2 = v,
                CalKind::LagoonArea => c.lagoon_area_m2 = v,
                CalKind::MaxRate => rate = v,
                CalKind::RampTime => ramp_s = v,
                CalKind::InletProbeOffset => e.probe_offset_cm += v,
                CalKind::SeaProbeOffset => e.sea_probe_offset_cm += v,
                CalKind::PotOffset => e.pot_offset_mm += v,
            }
        }
        let n_base = self.n_base();
        for (i, eff) in effects.iter().enumerate() {
            let o = effects::effect_offset(n_base, effects, i);
            apply(eff, &th[o..], &mut e);
        }
        Unpacked {
            consts: c,
            effects: e,
            rate,
            ramp_s,
        }
    }

    fn library_context(&self, baseline: &[f64]) -> LibraryContext {
        let inlet_max_cm = self.max_of(0);
        let sea_max_cm = self.sea_index().map(|i| self.max_of(i)).unwrap_or(f64::NAN);
        let (rate, ramp) = self.drive.nominal();
        let mut speeds: Vec<f64> = Vec::new();
        for (x, ex) in self.exps.iter().enumerate() {
            let crest = self.drive.crest_mm(x, ex, rate, ramp, 0.0, ex.len());
            let dt = ex.dt_s(0);
            speeds.extend(crest.windows(2).map(|w| (w[1] - w[0]).abs() / dt));
        }
        speeds.retain(|v| v.is_finite() && *v > 0.0);
        speeds.sort_by(|a, b| a.total_cmp(b));
        let q = |f: f64| {
            speeds
                .get(((speeds.len() as f64 - 1.0) * f) as usize)
                .copied()
                .unwrap_or(1.0)
        };
        let at_bound = |kind: CalKind| {
            let i = self.calib.iter().position(|c| c.kind == kind)?;
            let (v, p) = (
                baseline.get(i).copied().unwrap_or(f64::NAN),
                &self.calib[i].param,
            );
            let tol = 1e-6 * (p.hi - p.lo);
            Some((
                i,
                if v >= p.hi - tol {
                    1
                } else if v <= p.lo + tol {
                    -1
                } else {
                    0
                },
            ))
        };
        LibraryContext {
            has_sea: self.present.sea,
            has_pot: self.present.pot,
            inlet_max_cm,
            sea_max_cm,
            speeds_mm_s: [q(1.0).max(1e-3), q(0.99), q(0.9), q(0.7)],
            positioner_start_mm: *self.window_start.get_or_init(|| {
                let ex = self.exps.first().filter(|_| self.present.pot)?;
                self.drive.window_start_mm(ex, &ex.y[1], 1.0, SCAN_THREADS)
            }),
            inlet_stiffness_m_per_s2: G_M_S2
                * self.consts.inlet_area_m2
                * (1.0 / self.consts.sea_area_m2 + 1.0 / self.consts.lagoon_area_m2),
            offset_at_bound: [
                ("inlet_probe", at_bound(CalKind::InletProbeOffset)),
                ("sea_probe", at_bound(CalKind::SeaProbeOffset)),
                ("pot", at_bound(CalKind::PotOffset)),
            ],
        }
    }

    fn max_of(&self, c: usize) -> f64 {
        self.exps
            .iter()
            .flat_map(|e| e.y[c].iter().copied())
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Set effect `eff`'s parameters `th` (its block of the parameter vector) in `e`.
fn apply(eff: &Effect, th: &[f64], e: &mut FlumeEffects) {
    match (eff.kind, eff.site) {
        (EffectKind::Backlash, _) => e.backlash_mm = th[0],
        (EffectKind::TransportDelay, _) => e.delay_s = th[0],
        (EffectKind::DeadZone, "positioner") => e.positioner_band_mm = th[0],
        (EffectKind::DeadZone, _) => e.dead_zone_mm = th[0],
        (EffectKind::MissedSteps, _) => e.missed_above_mm_s = th[0],
        (EffectKind::SensorOffset, "pot") => e.pot_offset_mm += th[0],
        (EffectKind::SensorOffset, "sea_probe") => e.sea_probe_offset_cm += th[0],
        (EffectKind::SensorOffset, _) => e.probe_offset_cm += th[0],
        (EffectKind::SensorLag, "sea_probe") => e.sea_probe_lag_s = th[0],
        (EffectKind::SensorLag, _) => e.probe_lag_s = th[0],
        (EffectKind::SensorSaturation, "sea_probe") => e.sea_probe_max_cm = th[0],
        (EffectKind::SensorSaturation, _) => e.probe_max_cm = th[0],
        (EffectKind::Overflow, "lagoon") => {
            e.lagoon_spill = Spill {
                level_m: th[0],
                width_m: th[1],
            }
        }
        (EffectKind::Overflow, _) => e.spill = (th[0], th[1]),
        (EffectKind::Leakage, _) => e.leak_m2_per_s = th[0] * 1e-4,
        (EffectKind::PumpCurve, _) => e.pump_beta_per_m = th[0],
        (EffectKind::HeadDependentCd, _) => e.cd_gamma = th[0],
        (EffectKind::InletInertia, _) => e.inlet_column_m = th[0],
        (EffectKind::SeicheMode, site) => {
            let m = Seiche {
                kappa_per_m2: th[0],
                period_s: th[1],
                zeta: th[2],
                ..Seiche::default()
            };
            if site == "lagoon" {
                e.lagoon_seiche = m;
            } else {
                e.seiche = m;
            }
        }
        _ => {}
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

/// Apply the sensor effects (lag, offset, saturation) of one probe to its reading \[cm\].
pub fn probe_effects(y_cm: &mut [f64], lag_s: f64, offset_cm: f64, max_cm: f64, dt_s: f64) {
    effects::lag(y_cm, lag_s, dt_s);
    if offset_cm != 0.0 {
        y_cm.iter_mut().for_each(|v| *v += offset_cm);
    }
    if max_cm > 0.0 {
        effects::saturate(y_cm, max_cm);
    }
}

/// Whether an effect acts on a sensor only (its parameters do not change the hydraulics).
fn sensor_only(e: &Effect) -> bool {
    matches!(
        e.kind,
        EffectKind::SensorOffset | EffectKind::SensorLag | EffectKind::SensorSaturation
    )
}

impl Flume {
    /// The parameters the levels of a simulation depend on, with the structure of the effects
    /// that act on them, as a cache key.
    fn levels_key(&self, effects: &[Effect], th: &[f64]) -> Vec<u64> {
        let mut key = Vec::with_capacity(th.len() + effects.len());
        for (c, v) in self.calib.iter().zip(th) {
            if !matches!(
                c.kind,
                CalKind::InletProbeOffset | CalKind::SeaProbeOffset | CalKind::PotOffset
            ) {
                key.push(v.to_bits());
            }
        }
        let nb = self.n_base();
        key.extend(th[nb - 2..nb].iter().map(|v| v.to_bits()));
        for (i, e) in effects.iter().enumerate().filter(|(_, e)| !sensor_only(e)) {
            let o = effects::effect_offset(nb, effects, i);
            key.push(e.kind as u64 ^ ((e.site.len() as u64) << 32));
            key.extend(th[o..o + e.params.len()].iter().map(|v| v.to_bits()));
        }
        key
    }

    /// The channels of one experiment from its levels and crest: the seiche modes on the levels,
    /// each probe's lag, offset and saturation, the potentiometer's offset on the crest.
    /// Each channel is `len` samples long (the experiment's, or the horizon's: the samples after
    /// it are not computed).
    fn outputs(
        &self,
        e: &FlumeEffects,
        lv: &Levels,
        mut crest: Vec<f64>,
        (dt, len): (f64, usize),
        o: &mut Vec<Vec<f64>>,
    ) {
        let (mut lagoon_cm, mut sea_cm) = (lv.lagoon_cm[..len].to_vec(), lv.sea_cm[..len].to_vec());
        crest.truncate(len);
        // (a seiche reads its forcing flow only as far as the levels go)
        e.seiche.add_to(&mut sea_cm, &lv.weir_q, dt);
        e.lagoon_seiche.add_to(&mut lagoon_cm, &lv.inlet_q, dt);
        probe_effects(
            &mut lagoon_cm,
            e.probe_lag_s,
            e.probe_offset_cm,
            e.probe_max_cm,
            dt,
        );
        o.clear();
        o.push(lagoon_cm);
        if self.present.pot {
            crest.iter_mut().for_each(|v| *v += e.pot_offset_mm);
            o.push(crest);
        }
        if self.present.sea {
            probe_effects(
                &mut sea_cm,
                e.sea_probe_lag_s,
                e.sea_probe_offset_cm,
                e.sea_probe_max_cm,
                dt,
            );
            o.push(sea_cm);
        }
    }

    /// The cached levels of experiment `x` under `key` that serve a run to `horizon` (a
    /// whole-record run serves a training-horizon request too).
    fn cached_levels(&self, x: usize, key: &[u64], horizon: Horizon) -> Option<Arc<Levels>> {
        let c = self.levels_cache.lock().ok()?;
        c.iter()
            .find(|e| e.1 == x && e.0 == key && (e.2 == Horizon::All || horizon == Horizon::Train))
            .map(|e| e.3.clone())
    }

    /// [`levels::levels_lanes`] of experiment `x` for every lane, through the cache: the lanes
    /// it does not hold run together, [`MAX_LANES`] at a time, each distinct key once.
    fn levels_many(
        &self,
        x: usize,
        keys: &[Vec<u64>],
        lanes: &[LaneIn],
        horizon: Horizon,
    ) -> Vec<Result<Arc<Levels>, SimError>> {
        let mut out: Vec<Option<Result<Arc<Levels>, SimError>>> = keys
            .iter()
            .map(|k| self.cached_levels(x, k, horizon).map(Ok))
            .collect();
        let mut todo: Vec<usize> = Vec::new();
        for i in 0..keys.len() {
            if out[i].is_none() && !todo.iter().any(|&j| keys[j] == keys[i]) {
                todo.push(i);
            }
        }
        let run = levels::Run {
            ex: &self.exps[x],
            first: x == 0,
            sea_index: self.sea_index(),
            substeps: self.substeps,
            horizon,
        };
        for chunk in todo.chunks(MAX_LANES) {
            let ins: Vec<&LaneIn> = chunk.iter().map(|&i| &lanes[i]).collect();
            let ran = levels::levels_lanes(&run, &ins);
            for (&i, r) in chunk.iter().zip(ran) {
                let r = r.map(Arc::new);
                if let (Ok(lv), Ok(mut c)) = (&r, self.levels_cache.lock()) {
                    if c.len() >= LEVELS_CACHE {
                        c.remove(0);
                    }
                    c.push((keys[i].clone(), x, horizon, lv.clone()));
                }
                out[i] = Some(r);
            }
        }
        (0..keys.len())
            .map(|i| match &out[i] {
                Some(r) => r.clone(),
                // a duplicate key: the lane that ran it
                None => {
                    let j = todo.iter().copied().find(|&j| keys[j] == keys[i]);
                    j.and_then(|j| out[j].clone())
                        .unwrap_or(Err(SimError::NonFinite {
                            quantity: "flume level",
                            sample: 0,
                        }))
                }
            })
            .collect()
    }
}

impl Rig for Flume {
    fn family(&self) -> &'static str {
        "padova-flume"
    }
    fn base_params(&self) -> Vec<Param> {
        let (lag0, sea0) = self
            .exps
            .first()
            .map(|e| {
                let l = e.y[0][0] * 0.01;
                (l, self.sea_index().map(|i| e.y[i][0] * 0.01).unwrap_or(l))
            })
            .unwrap_or((0.335, 0.335));
        let mut v: Vec<Param> = self.calib.iter().map(|c| c.param.clone()).collect();
        v.push(Param::free("sea_level_initial_m", "m", sea0, 0.1, 0.6));
        v.push(Param::free("lagoon_level_initial_m", "m", lag0, 0.1, 0.6));
        v
    }
    fn library(&self) -> Vec<Effect> {
        let th: Vec<f64> = self.base_params().iter().map(|p| p.value).collect();
        self.library_at(&th)
    }
    fn library_at(&self, baseline: &[f64]) -> Vec<Effect> {
        library::library(&self.library_context(baseline))
    }
    fn channels(&self) -> Vec<ChannelSpec> {
        let mut v = vec![ChannelSpec {
            name: "probe_inlet".into(),
            unit: "cm",
        }];
        if self.present.pot {
            v.push(ChannelSpec {
                name: "weir_pot".into(),
                unit: "mm",
            });
        }
        if self.present.sea {
            v.push(ChannelSpec {
                name: "probe_sea".into(),
                unit: "cm",
            });
        }
        v
    }
    fn file_fields(&self, th: &[f64]) -> Vec<(String, f64)> {
        let rate = self
            .calib
            .iter()
            .zip(th)
            .find(|(c, _)| c.kind == CalKind::MaxRate)
            .map(|(_, &v)| v)
            .unwrap_or(self.drive.nominal().0);
        self.calib
            .iter()
            .zip(th)
            .map(|(c, &v)| {
                let v = if c.kind == CalKind::RampTime {
                    rate / v
                } else {
                    v
                };
                (c.path.clone(), v)
            })
            .collect()
    }
    fn slow_params(&self) -> Vec<usize> {
        (0..self.calib.len())
            .filter(|&i| matches!(self.calib[i].kind, CalKind::MaxRate | CalKind::RampTime))
            .collect()
    }
    fn unmapped(&self) -> Vec<String> {
        let mut v = Vec::new();
        if !self.present.pot {
            v.push("weir_pot (weir potentiometer, mm)".into());
        }
        if !self.present.sea {
            v.push("probe_sea (sea level probe, cm)".into());
        }
        v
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
        self.simulate_to(effects, th, Horizon::All, out)
    }
    fn simulate_to(
        &self,
        effects: &[Effect],
        th: &[f64],
        horizon: Horizon,
        out: &mut Vec<Vec<Vec<f64>>>,
    ) -> Result<(), SimError> {
        let mut r = self.simulate_many(effects, &[th], horizon, std::slice::from_mut(out));
        r.pop().unwrap_or(Ok(()))
    }
    fn simulate_many(
        &self,
        effects: &[Effect],
        thetas: &[&[f64]],
        horizon: Horizon,
        outs: &mut [Vec<Vec<Vec<f64>>>],
    ) -> Vec<Result<(), SimError>> {
        let us: Vec<Unpacked> = thetas.iter().map(|th| self.unpack(effects, th)).collect();
        let keys: Vec<Vec<u64>> = thetas
            .iter()
            .map(|th| self.levels_key(effects, th))
            .collect();
        let nb = self.n_base();
        let mut res: Vec<Result<(), SimError>> = thetas.iter().map(|_| Ok(())).collect();
        for o in outs.iter_mut() {
            o.resize(self.exps.len(), Vec::new());
        }
        for (x, ex) in self.exps.iter().enumerate() {
            let dt = ex.dt_s(0);
            let crests: Vec<Vec<f64>> = us
                .iter()
                .map(|u| {
                    let e = &u.effects;
                    // the hydraulics read the crest one sample past their last
                    let need = match horizon {
                        Horizon::All => ex.len(),
                        Horizon::Train => ex.train_end() + 1,
                    };
                    let d =
                        self.drive
                            .crest_mm(x, ex, u.rate, u.ramp_s, e.positioner_band_mm, need);
                    let mut c = Vec::with_capacity(ex.len());
                    c.extend_from_slice(&d);
                    c.resize(ex.len(), f64::NAN);
                    crest_effects(&mut c, e, dt);
                    c
                })
                .collect();
            let lanes: Vec<LaneIn> = us
                .iter()
                .zip(thetas)
                .zip(&crests)
                .map(|((u, th), crest)| LaneIn {
                    consts: &u.consts,
                    effects: &u.effects,
                    initial_m: (th[nb - 2], th[nb - 1]),
                    crest_mm: crest,
                })
                .collect();
            let levels = self.levels_many(x, &keys, &lanes, horizon);
            for (i, (lv, crest)) in levels.into_iter().zip(crests).enumerate() {
                match (lv, &res[i]) {
                    (Ok(lv), Ok(())) => {
                        let len = match horizon {
                            Horizon::All => ex.len(),
                            Horizon::Train => ex.train_end(),
                        };
                        self.outputs(&us[i].effects, &lv, crest, (dt, len), &mut outs[i][x])
                    }
                    (Err(e), Ok(())) => res[i] = Err(e),
                    _ => {}
                }
            }
        }
        res
    }
    fn regimes(&self, y: &[Vec<f64>], u: &[f64]) -> Vec<(String, Vec<bool>)> {
        let mut r = localise::level_bands(&y[0], "inlet level", "cm");
        r.extend(localise::input_regimes(u, "weir command u", 10));
        r
    }
    fn component_of(&self, mismatched: &[&str], channel: &str) -> String {
        let pot = mismatched.contains(&"weir_pot");
        let both = mismatched.contains(&"probe_inlet") && mismatched.contains(&"probe_sea");
        match channel {
            "weir_pot" => "drive or the potentiometer: it reads the crest that the drive makes of the command (a pulse generator, coupling or lost motion unlike the model's), or reads it with a gain or a linearity unlike the model's",
            _ if pot => "drive first: the crest is off, and the levels follow it",
            _ if both => "hydraulics: both probes disagree alike (a flow, a volume or a basin mode the model lacks)",
            "probe_inlet" if self.present.sea => "the inlet probe or the lagoon side (the sea probe agrees with the model)",
            "probe_inlet" => "hydraulics or the inlet probe (no sea probe is mapped to tell them apart)",
            _ => "the sea probe or the sea basin (the inlet probe agrees with the model)",
        }
        .into()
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
