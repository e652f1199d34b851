//! An independent concealed-effect suite for the flume diagnosis (issue 11, item 4): closed-loop
//! recordings that the diagnosis's own equations (`diagnosis::flume`) did not make.
//!
//! How a recording is made (docs/diagnosis.md, "An independent concealed suite"):
//! - the controller is the PI of the scenario (scenarios/paper-sinusoid.toml), built through
//!   [`crate::laws`] with the limits of the nominal model file, tracking the scenario's
//!   reference at its control period; the recorded command is what it sent;
//! - the drive is `plant_emulator::Plant` at `Fidelity::Full` (eq. 1: motor currents, detent)
//!   on the model file with the case's pulse generator (rate drift, acceleration, tick);
//!   the crest travel is read after every drive step (the model's `max_substep_s`, cut at the
//!   sampling instants and the commands' arrivals) and passed through the hidden drive-train
//!   effects ([`drivetrain`]);
//! - the water is this module's own two volumes ([`hydraulics`], Heun at 2 ms, the crest
//!   interpolated inside each drive step) with the case's drift of Cq, Af and the pump flow and
//!   the hidden hydraulic effects; the Plant's own hydraulics are ignored, except in the
//!   Saint-Venant case, whose water is the Plant's channel;
//! - the sensors ([`sensors`], [`noise`]): AR(1) probe noise, white potentiometer noise, the
//!   model file's quantisation, each sample taken `delta_k` (uniform, a few ms) after its
//!   nominal time `t_k` and logged at `t_k`.
//!
//! Same case and seed: the same recording, byte for byte.
//!
//! [`own`] is the other suite: recordings made by the diagnosis's own flume equations with a
//! PI in the loop (consistency, not correctness; it lives here because the diagnosis knows no
//! controller).

pub mod cases;
pub mod detect;
pub mod drivetrain;
pub mod footprint;
pub mod hydraulics;
pub mod model;
pub mod noise;
pub mod own;
pub mod recording;
pub mod score;
pub mod seiche;
pub mod sensors;
pub mod sizes;
pub mod suite;

pub use recording::Recording;

use controller::reference::Reference as _;
use controller::{ActuatorLimits, Controller as _};
use plant_emulator::{Health, Plant, PlantState};
use wire::{Seconds, Steps};

use crate::laws::{build_controller, build_reference, AnyController, AnyReference};
use crate::scenario::{ControllerSpec, LawKind, Scenario};
use cases::{Basin, Case, Hidden};
use drivetrain::{CommandPath, WeirLink};
use hydraulics::{Flume, Reference, Water};
use model::ModelConstants;
use noise::{rng, Ar1, Jitter, Stream, White};
use seiche::BasinMode;
use sensors::{Pot, Probe};

/// Why a recording could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ConcealError {
    /// A model file the suite cannot use (names the file and the field).
    #[error("{origin}: {detail}")]
    Model {
        /// File (or `embedded:...`).
        origin: String,
        /// What is wrong, naming the field.
        detail: String,
    },
    /// The scenario has no PI controller or no usable reference.
    #[error("{0}")]
    Setup(String),
    /// The drive or the water left its valid range.
    #[error("case `{case}`: unhealthy at t = {t_s:.3} s: {detail}")]
    Unhealthy {
        /// Case name.
        case: String,
        /// When.
        t_s: f64,
        /// What.
        detail: String,
    },
}

/// What every recording of the suite is made with: the scenario (controller, reference,
/// control period, initial level), the two-volume model file (drive, constants, sensors) and
/// the Saint-Venant model file (the nuisance case's plant).
#[derive(Clone, Debug)]
pub struct Bench {
    scenario: Scenario,
    pi: ControllerSpec,
    model: (String, String),
    sv_model: (String, String),
    constants: ModelConstants,
    limits: ActuatorLimits,
}

const SV_MODEL: &str = include_str!("../../../models/padova-flume-sv.toml");

impl Bench {
    /// The scenario's PI on its own model file, with `sv_text` (from `sv_origin`) as the
    /// Saint-Venant plant.
    pub fn new(scenario: Scenario, sv_text: &str, sv_origin: &str) -> Result<Bench, ConcealError> {
        let pi = scenario
            .file
            .controllers
            .iter()
            .find(|c| c.law_kind() == LawKind::Pi)
            .cloned()
            .ok_or_else(|| {
                ConcealError::Setup(format!(
                    "{}: the independent suite needs a controller of kind `pi`",
                    scenario.path.display()
                ))
            })?;
        let text = scenario.model_text.clone();
        let origin = scenario.model_origin.clone();
        model::require_sea_model(&text, &origin, false)?;
        model::require_sea_model(sv_text, sv_origin, true)?;
        Ok(Bench {
            constants: model::constants(&text, &origin)?,
            limits: nominal_limits(&scenario, &text, &origin)?,
            scenario,
            pi,
            model: (text, origin),
            sv_model: (sv_text.to_string(), sv_origin.to_string()),
        })
    }

    /// scenarios/paper-sinusoid.toml with models/padova-flume.toml and
    /// models/padova-flume-sv.toml, as compiled into the binary.
    pub fn embedded() -> Result<Bench, ConcealError> {
        let sc =
            crate::scenario::embedded_default().map_err(|e| ConcealError::Setup(e.to_string()))?;
        Bench::new(sc, SV_MODEL, "embedded:models/padova-flume-sv.toml")
    }

    /// The same bench on another two-volume model file.
    pub fn with_model(mut self, text: &str, origin: &str) -> Result<Bench, ConcealError> {
        model::require_sea_model(text, origin, false)?;
        self.constants = model::constants(text, origin)?;
        self.limits = nominal_limits(&self.scenario, text, origin)?;
        self.model = (text.to_string(), origin.to_string());
        Ok(self)
    }

    /// The constants read from the two-volume model file.
    pub fn constants(&self) -> &ModelConstants {
        &self.constants
    }

    /// The model file the recordings are made on (its origin).
    pub fn model_origin(&self) -> &str {
        &self.model.1
    }

    /// The scenario's control period \[s\].
    pub fn control_period_s(&self) -> f64 {
        *self.scenario.file.scenario.control_period_s.get_ref()
    }
}

/// The controller's limits: the nominal drive's (the lab configures its controller from the
/// model file; the drive's true rate drifts per case).
fn nominal_limits(sc: &Scenario, text: &str, origin: &str) -> Result<ActuatorLimits, ConcealError> {
    let nominal = plant_emulator::parse_model(text, origin).map_err(|e| ConcealError::Model {
        origin: origin.to_string(),
        detail: e.to_string(),
    })?;
    Ok(crate::run::limits_for(sc, &nominal))
}

/// Noise-free quantities at the sampling instants, for tests.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Sampling instant t_k + delta_k \[s\].
    pub sampled_at_s: Vec<f64>,
    /// Water level at the inlet probe \[cm\] (this module's, or the channel's).
    pub inlet_cm: Vec<f64>,
    /// Water level at the sea probe \[cm\].
    pub sea_cm: Vec<f64>,
    /// Weir crest travel \[mm\].
    pub weir_mm: Vec<f64>,
    /// The Plant's own levels (its two volumes fed by the drive's crest) \[cm\]: inlet, sea.
    pub plant_cm: Vec<[f64; 2]>,
    /// After the run, held 1 s on its last target: how far the rotor is from it \[steps\]
    /// (a drive that lost synchronism ends far from it).
    pub drive_off_target_steps: f64,
}

/// The closed loop's moving parts.
struct Loop {
    plant: Plant,
    ps: PlantState,
    /// Own hydraulics, or None for the Saint-Venant case (the Plant's water).
    water: Option<(Flume, Water)>,
    cmd: CommandPath,
    link: WeirLink,
    inlet: Probe,
    sea: Probe,
    pot: Pot,
    t_s: f64,
    max_dt_s: f64,
    crest_at_zero_m: f64,
    probe_volume: [usize; 2],
    case: String,
}

impl Loop {
    /// Water level at (inlet probe, sea probe) \[cm\].
    fn levels_cm(&self) -> (f64, f64) {
        match &self.water {
            Some((f, w)) => {
                let (i, s) = f.probe_levels_m(w);
                (100.0 * i, 100.0 * s)
            }
            None => self.plant_levels_cm(),
        }
    }

    fn plant_levels_cm(&self) -> (f64, f64) {
        let l = self.ps.level_m();
        let at = |i: usize| 100.0 * l.get(i).copied().unwrap_or(f64::NAN);
        (at(self.probe_volume[0]), at(self.probe_volume[1]))
    }

    fn unhealthy(&self, detail: String) -> ConcealError {
        ConcealError::Unhealthy {
            case: self.case.clone(),
            t_s: self.t_s,
            detail,
        }
    }

    /// One drive step of `dt_s`: the drive, the drive train, then the water.
    fn drive_step(&mut self, dt_s: f64) -> Result<(), ConcealError> {
        let target = self.cmd.target_at(self.t_s);
        let crest0 = self.link.weir_mm();
        let rep = self.plant.step(&mut self.ps, Steps(target), Seconds(dt_s));
        if rep.health != Health::Ok {
            return Err(self.unhealthy(format!("drive: {:?}", rep.health)));
        }
        let crest1 = self.link.advance(self.ps.crest_travel_mm(), dt_s);
        let z0 = self.crest_at_zero_m;
        match self.water.as_mut() {
            Some((f, w)) => {
                let (inlet, sea) = (&mut self.inlet, &mut self.sea);
                f.advance(w, z0 + crest0 * 1e-3, z0 + crest1 * 1e-3, dt_s, |w, h| {
                    let (i, s) = f.probe_levels_m(w);
                    inlet.track(100.0 * i, h);
                    sea.track(100.0 * s, h);
                });
                if !w.is_sane() {
                    let detail = format!("water state {w:?}");
                    return Err(self.unhealthy(detail));
                }
            }
            None => {
                let (i, s) = self.plant_levels_cm();
                self.inlet.track(i, dt_s);
                self.sea.track(s, dt_s);
            }
        }
        Ok(())
    }

    /// Advance to `t_end_s`, cutting at the commands' arrivals.
    fn advance_to(&mut self, t_end_s: f64) -> Result<(), ConcealError> {
        while t_end_s - self.t_s > 1e-12 {
            let mut next = t_end_s.min(self.t_s + self.max_dt_s);
            if let Some(a) = self.cmd.next_arrival_after(self.t_s) {
                next = next.min(a);
            }
            self.drive_step(next - self.t_s)?;
            self.t_s = next;
        }
        Ok(())
    }
}

/// Build the loop of a case at rest at the scenario's initial level; returns it with the
/// command that holds it.
fn build_loop(b: &Bench, case: &Case, level0_cm: f64) -> Result<(Loop, i64), ConcealError> {
    let k = &b.constants;
    let sv = case.hidden == Hidden::SaintVenant;
    let (text, origin) = if sv { &b.sv_model } else { &b.model };
    let plant = model::drive_plant(text, origin, k, case)?;
    let (ps, hold) = plant
        .equilibrium(level0_cm, case.seed)
        .map_err(|e| ConcealError::Setup(format!("case `{}`: {e}", case.name)))?;
    let e = case.hidden.effects();
    let mut c = k.flume;
    c.discharge_coefficient *= 1.0 + case.drift[0];
    c.inlet_area_m2 *= 1.0 + case.drift[1];
    c.pump_flow_m3_s *= 1.0 + case.drift[2];
    let mut he = e.hydraulics;
    if let Some((at, length_m, zeta, x_m)) = e.seiche {
        let area = match at {
            Basin::Sea => c.sea_area_m2,
            Basin::Lagoon => c.lagoon_area_m2,
        };
        let m = BasinMode::merian(length_m, 0.01 * level0_cm, area, zeta, x_m);
        match at {
            Basin::Sea => he.sea_mode = Some(m),
            Basin::Lagoon => he.lagoon_mode = Some(m),
        }
    }
    let flume = Flume {
        c,
        e: he,
        at: Reference::at(&c, 0.01 * level0_cm),
    };
    let screw_mm = ps.crest_travel_mm();
    let water = (!sv).then(|| (flume, flume.at_rest(c.crest_at_zero_m + screw_mm * 1e-3)));
    let cycle_mm = 4.0 * k.microsteps_per_step / plant.steps_per_mm();
    let (i0, s0) = match &water {
        Some((f, w)) => {
            let (i, s) = f.probe_levels_m(w);
            (100.0 * i, 100.0 * s)
        }
        None => {
            let l = ps.level_m();
            let at = |i: usize| 100.0 * l.get(i).copied().unwrap_or(f64::NAN);
            (at(k.probe_volume[0]), at(k.probe_volume[1]))
        }
    };
    let probe = |fx: sensors::ProbeEffects, n: &model::ChannelNoise, s: Stream, l0: f64| {
        let noise = Ar1::new(case.acquisition.ar1_phi, n.sigma, rng(case.seed, s));
        Probe::new(fx, noise, n.resolution, l0)
    };
    let lp = Loop {
        max_dt_s: k.max_substep_s,
        crest_at_zero_m: c.crest_at_zero_m,
        probe_volume: k.probe_volume,
        case: case.name.clone(),
        cmd: CommandPath::new(e.command, hold.0),
        link: WeirLink::new(e.weir, cycle_mm, screw_mm),
        inlet: probe(e.inlet_probe, &k.probe_inlet, Stream::InletProbe, i0),
        sea: probe(e.sea_probe, &k.probe_sea, Stream::SeaProbe, s0),
        pot: Pot::new(
            e.pot_offset_mm,
            e.pot_scale_error,
            White::new(k.weir_pot.sigma, rng(case.seed, Stream::Pot)),
            k.weir_pot.resolution,
        ),
        water,
        plant,
        ps,
        t_s: 0.0,
    };
    Ok((lp, hold.0))
}

/// The scenario's PI and reference.
fn controller(b: &Bench) -> Result<(AnyController, AnyReference), ConcealError> {
    let ctrl = build_controller(&b.pi, b.limits).map_err(ConcealError::Setup)?;
    let reference = build_reference(&b.scenario.file.reference).map_err(ConcealError::Setup)?;
    Ok((ctrl, reference))
}

/// The closed-loop recording of `case`, with the noise-free trace.
pub fn generate_traced(b: &Bench, case: &Case) -> Result<(Recording, Trace), ConcealError> {
    let level0 = crate::laws::initial_level_cm(&b.scenario).map_err(ConcealError::Setup)?;
    let (mut lp, hold) = build_loop(b, case, level0)?;
    let (mut ctrl, reference) = controller(b)?;
    let h = b.control_period_s();
    let n = crate::scenario::periods_of_duration(case.duration_s, h)
        .map_err(|e| ConcealError::Setup(format!("case `{}`: {e}", case.name)))?
        as usize;
    let mut jitter = Jitter::new(
        case.acquisition.jitter_max_s,
        rng(case.seed, Stream::Jitter),
    );
    let mut rec = Recording::default();
    let mut tr = Trace::default();
    for k in 0..n {
        let t = k as f64 * h;
        let at = t + jitter.next_delay_s();
        lp.advance_to(at)?;
        let (inlet_cm, sea_cm) = lp.levels_cm();
        let weir_mm = lp.link.weir_mm();
        let y = lp.inlet.read(inlet_cm);
        let pot = lp.pot.read(weir_mm);
        let sea = lp.sea.read(sea_cm);
        if k == 0 {
            ctrl.reset(Steps(hold), y);
        }
        let out = ctrl.update(y, reference.sample(Seconds(t)), Seconds(h));
        lp.cmd.send(at, out.u.0);
        rec.t_s.push(t);
        rec.u_steps.push(out.u.0 as f64);
        rec.probe_inlet_cm.push(y);
        rec.weir_pot_mm.push(pot);
        rec.probe_sea_cm.push(sea);
        tr.sampled_at_s.push(at);
        tr.inlet_cm.push(inlet_cm);
        tr.sea_cm.push(sea_cm);
        tr.weir_mm.push(weir_mm);
        let (pi, ps) = lp.plant_levels_cm();
        tr.plant_cm.push([pi, ps]);
    }
    tr.drive_off_target_steps = off_target_steps(&mut lp);
    Ok((rec, tr))
}

/// Hold the drive's last target for 1 s and measure how far the rotor is from it \[steps\].
fn off_target_steps(lp: &mut Loop) -> f64 {
    let target = lp.cmd.target_at(f64::INFINITY);
    let mut s = lp.ps.clone();
    lp.plant.step(&mut s, Steps(target), Seconds(1.0));
    (s.crest_travel_mm() * lp.plant.steps_per_mm() - target as f64).abs()
}

/// The closed-loop recording of `case`.
pub fn generate(b: &Bench, case: &Case) -> Result<Recording, ConcealError> {
    generate_traced(b, case).map(|(r, _)| r)
}
