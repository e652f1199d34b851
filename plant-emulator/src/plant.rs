//! The assembled plant and its state: stepping, equilibrium, sensing and truth.
//!
//! Solver: the caller's `dt` is cut into `n = ceil(dt / max_substep_s)` equal hydraulic
//! sub-steps. In each, the drive is advanced first over the whole sub-step (reduced: pulse
//! bookkeeping; full: the motor RK4 at `motor_substep_s`), then the hydraulics take one RK4 step
//! with the crest travel linearly interpolated between its values at the start and the end of the
//! sub-step (stage times 0, h/2, h/2, h use travel at 0, midpoint, midpoint, end). With
//! `[sea] model = "saint-venant"` the hydraulics of each sub-step are the channel's instead
//! (src/sea.rs), which sub-steps again as its CFL needs.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::drive::{self, Drive, Pulses};
use crate::error::{ModelError, ModelErrorKind as K, PlantError};
use crate::hydraulics::{weir_flow_m3_s, ElementKind, Network, Scratch};
use crate::saint_venant::{
    BasinFault, SaintVenantBasin, SaintVenantConfig, SaintVenantState, SeaModelError,
};
use crate::sea::{Sea, SeaSpec};
use crate::sensors::{quantise, DelayLine, Sensor, SensorKind};
use crate::stepper::MotorState;
use crate::{Seconds, Steps};

/// Which drive model the plant uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fidelity {
    /// Rotor = pulse count (trapezoidal profile at the step-rate and acceleration limits).
    Reduced,
    /// Hybrid stepper + microstepping driver, eq (1).
    Full,
}

/// What a rig's command is (`[input]` in its model file).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputUnit {
    /// Stepper steps, the target of the `[drive]` (the flume).
    Steps,
    /// Volts, driving the rig's voltage pumps (`flow_m3_s_per_v`, `flow_curve_v_m3_s`).
    Volts,
    /// A flow into the rig's `[[inflow]]`, m^3/s.
    CubicMetresPerSecond,
    /// A flow into the rig's `[[inflow]]`, L/s.
    LitresPerSecond,
}

impl InputUnit {
    /// The unit as written in model files and column mappings.
    pub fn symbol(self) -> &'static str {
        match self {
            InputUnit::Steps => "steps",
            InputUnit::Volts => "V",
            InputUnit::CubicMetresPerSecond => "m3/s",
            InputUnit::LitresPerSecond => "L/s",
        }
    }
    /// The input in the network's unit (V stay V; flows in m^3/s).
    fn to_network(self, u: f64) -> f64 {
        match self {
            InputUnit::LitresPerSecond => u * 1e-3,
            _ => u,
        }
    }
}

/// A rig's input: its port name, unit and range (a command outside is clamped to it).
#[derive(Clone, Debug, PartialEq)]
pub struct InputSpec {
    /// Port name, e.g. `u` (the column mapping's name).
    pub name: String,
    /// Unit.
    pub unit: InputUnit,
    /// Lowest command, in `unit`.
    pub min: f64,
    /// Highest command, in `unit`.
    pub max: f64,
}

/// Name and unit of one output channel.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelInfo {
    /// Channel name, e.g. `probe_inlet` or `sea.level`.
    pub name: String,
    /// Unit, e.g. `cm`, `mm`, `steps`, `L/s`, `A`.
    pub unit: &'static str,
}

/// Numerical health of a state. Sticky: once not `Ok`, `step` leaves the state unchanged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Health {
    /// All quantities finite and in range.
    Ok,
    /// A quantity became NaN or infinite.
    NonFinite {
        /// Which.
        quantity: &'static str,
    },
    /// A quantity left its valid range.
    OutOfRange {
        /// Which.
        quantity: &'static str,
        /// Its value.
        value: f64,
    },
}

/// What one `step` reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// Health after the step.
    pub health: Health,
    /// The drive hit an end stop during the step, or rests on the end stop beyond which the
    /// target lies.
    pub at_end_stop: bool,
}

#[derive(Clone, Debug)]
pub(crate) struct Solver {
    pub max_substep_s: f64,
    pub motor_substep_s: f64,
    pub max_dt_s: f64,
}

impl Solver {
    /// The steps [`crate::bounds::counts`] counts, with the drive ticking every `tick_s`.
    pub(crate) fn steps(&self, tick_s: f64) -> crate::bounds::Steps {
        crate::bounds::Steps {
            max_dt_s: self.max_dt_s,
            max_substep_s: self.max_substep_s,
            motor_substep_s: self.motor_substep_s,
            tick_s,
        }
    }
}

/// The immutable assembled model.
#[derive(Clone, Debug)]
pub struct Plant {
    pub(crate) name: String,
    pub(crate) fidelity: Fidelity,
    pub(crate) net: Network,
    /// The stepper drive, for a rig commanded in steps (the flume); `None` otherwise.
    pub(crate) drive: Option<Drive>,
    /// The rig's input; `None` for a rig without one (a draining tank).
    pub(crate) input: Option<InputSpec>,
    pub(crate) sensors: Vec<Sensor>,
    pub(crate) sensor_info: Vec<ChannelInfo>,
    pub(crate) truth_reduced: Vec<ChannelInfo>,
    pub(crate) truth_full: Vec<ChannelInfo>,
    pub(crate) solver: Solver,
    /// All parameters finite (false after scaling by a non-finite factor).
    pub(crate) finite: bool,
    /// The Saint-Venant channel in place of the two volumes (`[sea]`), `None` for the default.
    pub(crate) sea: Option<Sea>,
    /// The fields the model file marks uncertain (`[uncertain]`, src/uncertain.rs).
    pub(crate) uncertain: Vec<crate::uncertain::UncertainField>,
}

/// The evolving state (owned by the caller).
#[derive(Clone, Debug)]
pub struct PlantState {
    time_s: f64,
    health: Health,
    fidelity: Fidelity,
    level_m: Vec<f64>,
    reservoir_m3: Vec<f64>,
    transferred_m3: Vec<f64>,
    flow_m3_s: Vec<f64>,
    pulses: Pulses,
    motor: MotorState,
    travel_mm: f64,
    rng: ChaCha8Rng,
    scratch: Scratch,
    /// One transport-delay history per sensor (sensors.rs).
    delays: Vec<DelayLine>,
    /// The channel's cells when the plant runs the Saint-Venant sea basin.
    cells: Option<SaintVenantState>,
}

impl PlantState {
    /// Time since the state was created.
    pub fn time(&self) -> Seconds {
        Seconds(self.time_s)
    }
    /// Health (sticky).
    pub fn health(&self) -> Health {
        self.health
    }
    /// Level of every volume, m, in model order. With the Saint-Venant sea basin: the level
    /// of the cell each volume's probe reads (`SaintVenantBasin::cell_of_volume`).
    pub fn level_m(&self) -> &[f64] {
        &self.level_m
    }
    /// The Saint-Venant channel's state (cell depths, face discharges), `None` for the two
    /// volumes.
    pub fn cells(&self) -> Option<&SaintVenantState> {
        self.cells.as_ref()
    }
    /// Depth of every Saint-Venant cell, m, weir wall first; empty for the two volumes.
    pub fn cell_level_m(&self) -> &[f64] {
        self.cells.as_ref().map_or(&[], |c| &c.level_m)
    }
    /// Stored volume of every reservoir, m^3.
    pub fn reservoir_volume_m3(&self) -> &[f64] {
        &self.reservoir_m3
    }
    /// Volume each flow element has moved since the state was created (m^3, signed, in model
    /// order: orifices, weirs, pumps), integrated with the same RK4 weights as the levels.
    pub fn transferred_m3(&self) -> &[f64] {
        &self.transferred_m3
    }
    /// Crest travel above the lower end of the screw, mm.
    pub fn crest_travel_mm(&self) -> f64 {
        self.travel_mm
    }
    /// Actuator fault hook: every pump delivers `factor` times its rated `flow_m3_s` from the
    /// next `step` on (1 nominal, 0 a tripped pump, values in between a pump spinning back up
    /// after a restart). The caller owns the fault's timing; the factor stays until set again.
    /// Non-finite or negative factors are stored as 0 (a pump never runs backwards).
    /// Units: dimensionless. Validity: any `dt`; the pump model stays Q = factor * Q_rated
    /// (a constant-flow pump, crate docs), no inertia beyond what the caller ramps.
    pub fn set_pump_flow_factor(&mut self, factor: f64) {
        self.scratch.pump_flow_factor = if factor.is_finite() && factor > 0.0 {
            factor
        } else {
            0.0
        };
    }
    /// The pump flow factor set by [`PlantState::set_pump_flow_factor`] (1 by default).
    pub fn pump_flow_factor(&self) -> f64 {
        self.scratch.pump_flow_factor
    }
}

fn health_of(h: Health) -> StepReport {
    StepReport {
        health: h,
        at_end_stop: false,
    }
}

impl Plant {
    /// Model name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The Saint-Venant channel the plant integrates in place of the two volumes, when its model
    /// file says `[sea] model = "saint-venant"`; `None` for the two volumes.
    pub fn saint_venant(&self) -> Option<&SaintVenantBasin> {
        self.sea.as_ref().map(|s| &s.basin)
    }

    /// Build the Saint-Venant channel that `spec` asks for from this plant's current areas,
    /// orifice, weir and pumps (at load, and again after a parameter is scaled).
    pub(crate) fn sea_channel(&self, spec: SeaSpec) -> Result<Sea, SeaModelError> {
        let base = SaintVenantConfig {
            manning_n_s_m13: spec.manning_n_s_m13,
            cfl: spec.cfl,
            ..SaintVenantConfig::default()
        };
        let cfg = SaintVenantConfig::with_total_cells(self, spec.cells, base)?;
        Ok(Sea {
            spec,
            basin: SaintVenantBasin::from_plant(self, cfg)?,
        })
    }
    /// Drive fidelity.
    pub fn fidelity(&self) -> Fidelity {
        self.fidelity
    }
    /// The same model at another drive fidelity.
    pub fn with_fidelity(&self, f: Fidelity) -> Plant {
        let mut p = self.clone();
        p.fidelity = f;
        p
    }
    /// The fields the model file marks uncertain, with their bounds (`[uncertain]`).
    pub fn uncertain(&self) -> &[crate::uncertain::UncertainField] {
        &self.uncertain
    }
    /// The rig's input (`[input]`, or the drive's steps for a model with a `[drive]`), `None`
    /// for a rig without one.
    pub fn input(&self) -> Option<&InputSpec> {
        self.input.as_ref()
    }
    /// Whether the rig is commanded in stepper steps through a `[drive]` (the flume). The drive
    /// getters below ([`Plant::steps_per_mm`], [`Plant::travel_limits`],
    /// [`Plant::max_step_rate_steps_per_s`]) describe that drive; a rig without one has no
    /// travel: they give 0 there, and the bench refuses such a rig where it needs a drive.
    pub fn has_drive(&self) -> bool {
        self.drive.is_some()
    }
    /// The reduced drive's pulse-generator profile (for replaying commands without the
    /// hydraulics: [`crate::replay_reduced`]); `None` without a drive.
    pub fn pulse_profile(&self) -> Option<crate::PulseProfile> {
        self.drive.as_ref().map(Drive::profile)
    }
    /// Microsteps per mm of crest travel (0 without a drive).
    pub fn steps_per_mm(&self) -> f64 {
        self.drive.as_ref().map_or(0.0, |d| d.steps_per_mm)
    }
    /// End stops in steps ((0, 0) without a drive).
    pub fn travel_limits(&self) -> (Steps, Steps) {
        self.drive.as_ref().map_or((Steps(0), Steps(0)), |d| {
            (Steps(d.min_steps), Steps(d.max_steps))
        })
    }
    /// Pulse-generator rate limit (0 without a drive).
    pub fn max_step_rate_steps_per_s(&self) -> f64 {
        self.drive
            .as_ref()
            .map_or(0.0, |d| d.spec.max_rate_steps_per_s)
    }
    /// The drive's pulse-generator tick, or `max_dt_s` (one tick a step) without a drive.
    pub(crate) fn tick_s(&self) -> f64 {
        self.drive
            .as_ref()
            .map_or(self.solver.max_dt_s, |d| d.spec.tick_s)
    }
    /// The most sub-steps of one kind (hydraulic, motor, pulse-generator tick) that one step of
    /// [`Plant::max_dt_s`] takes: at most [`crate::bounds::MAX_SUBSTEPS_PER_STEP`] for every
    /// plant that loaded, so a step's work is bounded.
    pub fn max_substeps_per_step(&self) -> f64 {
        crate::bounds::counts(self.solver.steps(self.tick_s()))
            .iter()
            .map(|c| c.count)
            .fold(0.0, f64::max)
    }
    /// The longest `dt` one [`Plant::step`] accepts \[s\] (`[solver] max_dt_s`); a longer one
    /// is reported as out-of-range health.
    pub fn max_dt_s(&self) -> f64 {
        self.solver.max_dt_s
    }
    /// Motor, driver and load parameters of the full-fidelity drive (`None` without a drive).
    pub fn motor(&self) -> Option<&crate::stepper::MotorParams> {
        self.drive.as_ref().map(|d| &d.motor)
    }
    /// Measured channels, in `sense` order.
    pub fn sensors(&self) -> &[ChannelInfo] {
        &self.sensor_info
    }
    /// Noise-free channels, in `truth` order: level of every volume (cm), crest travel (mm),
    /// rotor position (steps), signed flow of every element (L/s), and for full fidelity the phase
    /// currents iA, iB (A).
    pub fn truth_channels(&self) -> &[ChannelInfo] {
        match self.fidelity {
            Fidelity::Reduced => &self.truth_reduced,
            Fidelity::Full => &self.truth_full,
        }
    }

    /// Index into [`Plant::truth_channels`] of the noise-free quantity that sensor `name`
    /// measures (a probe: its volume's level; the potentiometer: the crest travel), or `None`
    /// when there is no such sensor.
    pub fn truth_index_of_sensor(&self, name: &str) -> Option<usize> {
        let s = self.sensors.iter().find(|s| s.name == name)?;
        Some(match s.kind {
            SensorKind::Probe { volume, .. } | SensorKind::Level { volume, .. } => volume,
            SensorKind::Potentiometer { .. } => self.net.volumes.len(),
        })
    }

    /// The orifice that feeds the volume sensor `name` measures (the inlet in front of which
    /// the level is controlled): its index into [`Plant::truth_channels`] (signed flow, positive
    /// into that volume when the volume is the orifice's `to`) and its area in m^2.
    pub fn inlet_orifice_of_sensor(&self, name: &str) -> Option<(usize, f64)> {
        let s = self.sensors.iter().find(|s| s.name == name)?;
        let (SensorKind::Probe { volume, .. } | SensorKind::Level { volume, .. }) = s.kind else {
            return None;
        };
        let nv = self.net.volumes.len();
        // crest travel and rotor position come before the flows when there is a drive
        let drive_channels = if self.drive.is_some() { 2 } else { 0 };
        self.net
            .elements
            .iter()
            .enumerate()
            .find_map(|(i, e)| match e.kind {
                ElementKind::Orifice { area_m2, .. } if e.dst == volume => {
                    Some((nv + drive_channels + i, area_m2))
                }
                _ => None,
            })
    }

    /// The plant with sensor `name`'s transport delay set to `delay_s` \[s\] (the delay model:
    /// src/sensors.rs). Errors on an unknown sensor or a delay that is negative, not finite or
    /// longer than its history holds ([`crate::bounds::max_delay_s`]).
    pub fn with_sensor_delay(&self, name: &str, delay_s: f64) -> Result<Plant, ModelError> {
        let mut p = self.clone();
        let Some(s) = p.sensors.iter_mut().find(|s| s.name == name) else {
            return Err(ModelError::new(
                K::UnknownParameter,
                "with_sensor_delay",
                None,
                format!("{name}.delay_s"),
                "the name of a sensor of the model",
                "no such sensor",
            ));
        };
        let max_s = crate::bounds::max_delay_s(self.solver.max_substep_s);
        if !(delay_s.is_finite() && delay_s >= 0.0 && delay_s <= max_s) {
            return Err(ModelError::new(
                K::InvalidValue,
                "with_sensor_delay",
                None,
                format!("{name}.delay_s"),
                format!("a transport delay >= 0 in s, at most {max_s} s (what the delay line holds at max_substep_s = {} s)", self.solver.max_substep_s),
                format!("{delay_s:?}"),
            ));
        }
        s.delay_s = delay_s;
        Ok(p)
    }

    /// The transport delay of sensor `name` \[s\], if there is such a sensor.
    pub fn sensor_delay_s(&self, name: &str) -> Option<f64> {
        self.sensors
            .iter()
            .find(|s| s.name == name)
            .map(|s| s.delay_s)
    }

    fn state_with(&self, level_m: f64, steps: i64, seed: u64, from_model: bool) -> PlantState {
        let common_level_m = level_m;
        let level_m = self
            .net
            .volumes
            .iter()
            .map(|v| {
                if from_model {
                    v.initial_level_m
                } else {
                    level_m
                }
            })
            .collect();
        let ne = self.net.elements.len();
        let cells = self.sea.as_ref().map(|s| {
            let per_volume = |v: usize| {
                if from_model {
                    self.net.volumes.get(v).map_or(0.0, |v| v.initial_level_m)
                } else {
                    common_level_m
                }
            };
            let travel_m = steps as f64 / self.steps_per_mm() * 1e-3;
            s.basin
                .state_at_rest_per_volume([per_volume(0), per_volume(1)], travel_m)
        });
        PlantState {
            time_s: 0.0,
            health: Health::Ok,
            fidelity: self.fidelity,
            level_m,
            reservoir_m3: self.net.reservoirs.iter().map(|r| r.volume_m3).collect(),
            transferred_m3: vec![0.0; ne],
            flow_m3_s: vec![0.0; ne],
            pulses: Pulses::at_rest(steps, self.tick_s()),
            motor: self.drive.as_ref().map_or_else(MotorState::default, |d| {
                d.motor.rest(steps, d.cos_sin(steps))
            }),
            travel_mm: self
                .drive
                .as_ref()
                .map_or(0.0, |d| steps as f64 / d.steps_per_mm),
            rng: ChaCha8Rng::seed_from_u64(seed),
            scratch: Scratch::new(&self.net),
            delays: self
                .sensors
                .iter()
                .map(|s| DelayLine::new(s.delay_s, self.solver.max_substep_s))
                .collect(),
            cells,
        }
    }

    /// The model's initial state: every volume at its `initial_level_m`, reservoirs full, the
    /// drive at rest at the lower end stop.
    pub fn initial_state(&self, seed: u64) -> PlantState {
        self.state_with(0.0, self.travel_limits().0 .0, seed, true)
    }

    /// The model's initial state with every volume at `level_m[i]` (m, model order) instead of
    /// its `initial_level_m`: where a fit starts a simulation. Errors when the count differs
    /// from the volumes' or a level is negative, not finite or above its volume's
    /// `max_level_m`, and for a plant with the Saint-Venant sea basin, whose cells would not
    /// follow the levels.
    pub fn state_at_levels(&self, level_m: &[f64], seed: u64) -> Result<PlantState, PlantError> {
        if self.sea.is_some() {
            return Err(PlantError::NoEquilibrium {
                reason: "the Saint-Venant channel starts from its cells, not from volume levels",
            });
        }
        if level_m.len() != self.net.volumes.len() {
            return Err(PlantError::NoEquilibrium {
                reason: "one level per volume is needed",
            });
        }
        for (h, v) in level_m.iter().zip(&self.net.volumes) {
            if !h.is_finite() {
                return Err(PlantError::NonFinite {
                    quantity: "level_m",
                });
            }
            if *h < 0.0 || *h > v.max_level_m {
                return Err(PlantError::NoEquilibrium {
                    reason: "a level below 0 or above its volume's max_level_m",
                });
            }
        }
        let mut st = self.initial_state(seed);
        st.level_m.copy_from_slice(level_m);
        Ok(st)
    }

    /// Total weir flow (m^3/s) with every volume at `level_m` and the crest at `travel_m`.
    fn weir_total(&self, level_m: f64, travel_m: f64) -> f64 {
        self.net
            .elements
            .iter()
            .map(|e| match e.kind {
                ElementKind::Weir {
                    width_m,
                    discharge_coefficient,
                    crest_at_zero_m,
                } => weir_flow_m3_s(
                    discharge_coefficient,
                    width_m,
                    level_m,
                    crest_at_zero_m + travel_m,
                ),
                _ => 0.0,
            })
            .sum()
    }

    /// State at rest with the controlled (lagoon) level at `level_cm`, see the crate docs.
    ///
    /// All volumes are level (no orifice flow); the crest travel is found so that the weirs pass
    /// the pumps' net inflow (eq 5 inverted, by bisection over the travel), rounded to the nearest
    /// whole step; then the common level is re-solved for that exact crest, so the returned state
    /// is an exact steady state whose level differs from the request by less than the head change
    /// of half a step (~2e-8 m nominal).
    pub fn equilibrium(&self, level_cm: f64, seed: u64) -> Result<(PlantState, Steps), PlantError> {
        if !level_cm.is_finite() {
            return Err(PlantError::NonFinite {
                quantity: "level_cm",
            });
        }
        if !self.finite {
            return Err(PlantError::NonFinite {
                quantity: "model parameter",
            });
        }
        let nv = self.net.volumes.len();
        let mut q_in = 0.0;
        for e in &self.net.elements {
            if let ElementKind::Pump { flow_m3_s } = e.kind {
                q_in +=
                    flow_m3_s * (f64::from(u8::from(e.dst < nv)) - f64::from(u8::from(e.src < nv)));
            }
        }
        if q_in <= 0.0 {
            return Err(PlantError::NoEquilibrium {
                reason: "the pumps give no net inflow",
            });
        }
        let h = level_cm / 100.0;
        let Some(d) = &self.drive else {
            return Err(PlantError::NoEquilibrium {
                reason: "the rig has no drive (its equilibrium is set by its input)",
            });
        };
        let (lo_m, hi_m) = (
            d.min_steps as f64 / d.steps_per_mm * 1e-3,
            d.max_steps as f64 / d.steps_per_mm * 1e-3,
        );
        let unreachable = |x_m: f64| PlantError::Unreachable {
            level_cm,
            travel_mm: x_m * 1e3,
            min_mm: lo_m * 1e3,
            max_mm: hi_m * 1e3,
        };
        if self.weir_total(h, lo_m) < q_in {
            return Err(unreachable(lo_m));
        }
        if self.weir_total(h, hi_m) > q_in {
            return Err(unreachable(hi_m));
        }
        let (mut a, mut b) = (lo_m, hi_m);
        for _ in 0..100 {
            let m = 0.5 * (a + b);
            if self.weir_total(h, m) > q_in {
                a = m;
            } else {
                b = m;
            }
        }
        let steps = d.clamp_target((0.5 * (a + b) * 1e3 * d.steps_per_mm).round() as i64);
        let x_m = steps as f64 / d.steps_per_mm * 1e-3;
        let (mut a, mut b) = (h - 0.01, h + 0.01);
        for _ in 0..100 {
            let m = 0.5 * (a + b);
            if self.weir_total(m, x_m) < q_in {
                a = m;
            } else {
                b = m;
            }
        }
        let level_m = 0.5 * (a + b);
        let state = self.state_with(level_m, steps, seed, false);
        // Every volume must balance on its own at equal levels.
        let mut net = vec![0.0; nv + self.net.reservoirs.len()];
        for e in &self.net.elements {
            let q = self.net.flow(e, &state.level_m, x_m, 0.0);
            if let Some(s) = net.get_mut(e.src) {
                *s -= q;
            }
            if let Some(t) = net.get_mut(e.dst) {
                *t += q;
            }
        }
        if net.iter().take(nv).any(|n| n.abs() > 1e-9 * q_in) {
            return Err(PlantError::NoEquilibrium {
                reason: "a volume does not balance with all volumes level",
            });
        }
        if let Some(v) = self
            .net
            .volumes
            .iter()
            .find(|v| level_m > v.max_level_m || level_m < 0.0)
        {
            let _ = v;
            return Err(unreachable(x_m));
        }
        Ok((state, Steps(steps)))
    }

    /// Advance by `dt` toward the commanded step position `target`. Never panics; problems are
    /// reported in the returned (and stored, sticky) health. A rig without a drive holds the
    /// input it was last given ([`Plant::step_input`]) and ignores `target`.
    pub fn step(&self, state: &mut PlantState, target: Steps, dt: Seconds) -> StepReport {
        self.advance(state, Some(target.0), dt)
    }

    /// Advance by `dt` with the rig's input held at `u` (in [`Plant::input`]'s unit, clamped to
    /// its range): steps for a rig with a drive (rounded to the nearest step), volts for a
    /// voltage-driven pump, a flow for an inflow; ignored by a rig without an input. A
    /// non-finite `u` is reported as `Health::NonFinite { quantity: "input" }` (sticky).
    pub fn step_input(&self, state: &mut PlantState, u: f64, dt: Seconds) -> StepReport {
        if state.health != Health::Ok {
            return health_of(state.health);
        }
        let Some(spec) = &self.input else {
            return self.advance(state, None, dt);
        };
        if !u.is_finite() {
            state.health = Health::NonFinite { quantity: "input" };
            return health_of(state.health);
        }
        let u = u.clamp(spec.min, spec.max);
        if spec.unit == InputUnit::Steps {
            return self.advance(state, Some(u.round() as i64), dt);
        }
        state.scratch.input = spec.unit.to_network(u);
        self.advance(state, None, dt)
    }

    /// The step itself: the drive (when there is one) toward `target`, then the hydraulics.
    fn advance(&self, state: &mut PlantState, target: Option<i64>, dt: Seconds) -> StepReport {
        if state.health != Health::Ok {
            return health_of(state.health);
        }
        if let Some(h) = self.precheck(state, dt.0) {
            state.health = h;
            return health_of(h);
        }
        let dt_s = dt.0;
        if dt_s == 0.0 {
            return health_of(Health::Ok);
        }
        let n = (dt_s / self.solver.max_substep_s).ceil().max(1.0);
        let h = dt_s / n;
        let drive = self.drive.as_ref().zip(target);
        let clamped = drive.map(|(d, t)| d.clamp_target(t));
        let mut hit = false;
        for _ in 0..(n as u64) {
            let x0_m = state.travel_mm * 1e-3;
            if let (Some((d, _)), Some(c)) = (drive, clamped) {
                hit |= self.advance_drive(d, state, c, h);
            }
            if !self.hydraulic_substep(state, x0_m, h) {
                break;
            }
        }
        state.time_s += dt_s;
        if state.health == Health::Ok {
            state.health = self.postcheck(state);
        }
        let Some(((d, target), clamped)) = drive.zip(clamped) else {
            return health_of(state.health);
        };
        let commanded = state.pulses.at(state.pulses.elapsed_s, d.spec.tick_s);
        let at_limit = commanded <= d.min_steps || commanded >= d.max_steps;
        StepReport {
            health: state.health,
            at_end_stop: hit || (at_limit && clamped != target),
        }
    }

    /// The drive over one hydraulic sub-step `h_s`; the crest travel follows the rotor.
    /// Returns whether it hit an end stop.
    fn advance_drive(&self, d: &Drive, state: &mut PlantState, clamped: i64, h_s: f64) -> bool {
        let full = self.fidelity == Fidelity::Full;
        let motor = if full { Some(&mut state.motor) } else { None };
        let hit = drive::advance(
            d,
            &mut state.pulses,
            motor,
            clamped,
            h_s,
            self.solver.motor_substep_s,
        );
        let rotor = if full {
            d.motor.microsteps(state.motor.x[2])
        } else {
            state.pulses.at(state.pulses.elapsed_s, d.spec.tick_s) as f64
        };
        state.travel_mm = rotor / d.steps_per_mm;
        hit
    }

    /// One hydraulic sub-step `h_s` (the two volumes' RK4, or the Saint-Venant channel), the
    /// crest moving from `x0_m` to the state's travel. Returns false once health is lost.
    fn hydraulic_substep(&self, state: &mut PlantState, x0_m: f64, h_s: f64) -> bool {
        if let (Some(sea), Some(cells)) = (&self.sea, &mut state.cells) {
            if let Err(f) = crate::sea::substep(
                &self.net,
                &sea.basin,
                cells,
                &mut state.level_m,
                &mut state.reservoir_m3,
                &mut state.transferred_m3,
                &mut state.flow_m3_s,
                state.scratch.pump_flow_factor,
                x0_m,
                state.travel_mm * 1e-3,
                h_s,
            ) {
                state.health = match f {
                    BasinFault::Negative(value) => Health::OutOfRange {
                        quantity: "sea cell level_m",
                        value,
                    },
                    BasinFault::TooManySubsteps(value) => Health::OutOfRange {
                        quantity: "sea sub-steps per step",
                        value,
                    },
                    BasinFault::NonFinite | BasinFault::BadInput => Health::NonFinite {
                        quantity: "sea cell level_m",
                    },
                };
                return false;
            }
            return true;
        }
        self.net.rk4_step(
            &mut state.level_m,
            &mut state.reservoir_m3,
            &mut state.transferred_m3,
            &mut state.flow_m3_s,
            &mut state.scratch,
            x0_m,
            state.travel_mm * 1e-3,
            h_s,
        );
        if !state.flow_m3_s.iter().sum::<f64>().is_finite() {
            state.health = Health::NonFinite {
                quantity: "flow_m3_s",
            };
            return false;
        }
        true
    }

    fn precheck(&self, state: &PlantState, dt_s: f64) -> Option<Health> {
        let cells_match = match (&self.sea, &state.cells) {
            (None, None) => true,
            (Some(s), Some(c)) => c.level_m.len() == s.basin.cells(),
            _ => false,
        };
        if state.level_m.len() != self.net.volumes.len()
            || state.transferred_m3.len() != self.net.elements.len()
            || state.reservoir_m3.len() != self.net.reservoirs.len()
            || !cells_match
        {
            return Some(Health::OutOfRange {
                quantity: "state shape (built by another plant)",
                value: state.level_m.len() as f64,
            });
        }
        if state.fidelity != self.fidelity {
            return Some(Health::OutOfRange {
                quantity: "state fidelity (built by another plant)",
                value: f64::from(u8::from(state.fidelity == Fidelity::Full)),
            });
        }
        if !self.finite {
            return Some(Health::NonFinite {
                quantity: "model parameter",
            });
        }
        if !dt_s.is_finite() {
            return Some(Health::NonFinite { quantity: "dt_s" });
        }
        if !(0.0..=self.solver.max_dt_s).contains(&dt_s) {
            return Some(Health::OutOfRange {
                quantity: "dt_s",
                value: dt_s,
            });
        }
        None
    }

    fn postcheck(&self, state: &PlantState) -> Health {
        if let (Some(sea), Some(cells)) = (&self.sea, &state.cells) {
            for (i, h) in cells.level_m.iter().enumerate() {
                let max = self
                    .net
                    .volumes
                    .get(sea.basin.volume_of_cell(i))
                    .map_or(f64::INFINITY, |v| v.max_level_m);
                if !h.is_finite() {
                    return Health::NonFinite {
                        quantity: "sea cell level_m",
                    };
                }
                if *h > max {
                    return Health::OutOfRange {
                        quantity: "sea cell level_m",
                        value: *h,
                    };
                }
            }
        }
        for (h, v) in state.level_m.iter().zip(&self.net.volumes) {
            if !h.is_finite() {
                return Health::NonFinite {
                    quantity: "level_m",
                };
            }
            if *h > v.max_level_m {
                return Health::OutOfRange {
                    quantity: "level_m",
                    value: *h,
                };
            }
        }
        if state.motor.x.iter().any(|x| !x.is_finite()) {
            return Health::NonFinite {
                quantity: "motor state",
            };
        }
        let i_lim = self
            .drive
            .as_ref()
            .map_or(f64::INFINITY, |d| 10.0 * d.motor.peak_current_a);
        for i in [state.motor.x[0], state.motor.x[1]] {
            if i.abs() > i_lim {
                return Health::OutOfRange {
                    quantity: "phase current_a",
                    value: i,
                };
            }
        }
        if !state.travel_mm.is_finite() {
            return Health::NonFinite {
                quantity: "crest travel_mm",
            };
        }
        Health::Ok
    }

    fn rotor_steps(&self, state: &PlantState) -> f64 {
        let Some(d) = &self.drive else {
            return 0.0;
        };
        match self.fidelity {
            Fidelity::Full => d.motor.microsteps(state.motor.x[2]),
            Fidelity::Reduced => state.pulses.at(state.pulses.elapsed_s, d.spec.tick_s) as f64,
        }
    }

    /// One measurement per sensor, in `sensors()` order (extra `out` entries are left alone).
    /// Draws one standard-normal sample per sensor from the state's generator.
    /// A sensor with a transport delay reports its quantity `delay_s` earlier (sensors.rs).
    pub fn sense(&self, state: &mut PlantState, out: &mut [f64]) {
        self.read(state, out, true);
    }

    /// The sensors' readings without noise or quantisation (gain, offset and transport delay
    /// kept), in `sensors()` order: what a fit of the model compares with a recording. Draws
    /// nothing from the state's generator.
    pub fn sense_noise_free(&self, state: &mut PlantState, out: &mut [f64]) {
        self.read(state, out, false);
    }

    fn read(&self, state: &mut PlantState, out: &mut [f64], noisy: bool) {
        let t = state.time_s;
        for (i, (s, o)) in self.sensors.iter().zip(out.iter_mut()).enumerate() {
            let z: f64 = if noisy {
                StandardNormal.sample(&mut state.rng)
            } else {
                0.0
            };
            let level = |v: usize| state.level_m.get(v).copied().unwrap_or(f64::NAN);
            let now = match s.kind {
                SensorKind::Probe { volume, .. } => level(volume) * 100.0,
                SensorKind::Potentiometer { .. } => state.travel_mm,
                SensorKind::Level {
                    volume, gain_per_m, ..
                } => gain_per_m * level(volume),
            };
            let x = match state.delays.get_mut(i) {
                Some(line) => line.push_and_read(t, now),
                None => now,
            };
            let (offset, sigma, resolution) = match s.kind {
                SensorKind::Probe {
                    noise_sigma_cm,
                    resolution_cm,
                    offset_cm,
                    ..
                } => (offset_cm, noise_sigma_cm, resolution_cm),
                SensorKind::Potentiometer {
                    noise_sigma_mm,
                    resolution_mm,
                    offset_mm,
                } => (offset_mm, noise_sigma_mm, resolution_mm),
                SensorKind::Level {
                    offset,
                    noise_sigma,
                    resolution,
                    ..
                } => (offset, noise_sigma, resolution),
            };
            *o = if noisy {
                quantise(x + offset + sigma * z, resolution)
            } else {
                x + offset
            };
        }
    }

    /// Noise-free values in `truth_channels()` order (extra `out` entries are left alone).
    pub fn truth(&self, state: &PlantState, out: &mut [f64]) {
        let travel_m = state.travel_mm * 1e-3;
        let levels = state.level_m.iter().map(|h| h * 100.0);
        let drive = [state.travel_mm, self.rotor_steps(state)]
            .into_iter()
            .take(if self.drive.is_some() { 2 } else { 0 });
        let pf = state.scratch.pump_flow_factor;
        let u = state.scratch.input;
        let panel_m3_s = match (&self.sea, &state.cells) {
            (Some(s), Some(c)) => Some(s.basin.panel_flow_m3_s(c)),
            _ => None,
        };
        let flows = self.net.elements.iter().map(|e| {
            let f = if e.kind.is_pump() { pf } else { 1.0 };
            match (panel_m3_s, &e.kind) {
                // The channel's orifice flow is its panel face's, not a function of the two
                // probe cells' levels.
                (Some(q), ElementKind::Orifice { .. }) => q * 1e3,
                _ => self.net.flow(e, &state.level_m, travel_m, u) * f * 1e3,
            }
        });
        let currents = [state.motor.x[0], state.motor.x[1]].into_iter().take(
            if self.fidelity == Fidelity::Full {
                2
            } else {
                0
            },
        );
        for (o, v) in out
            .iter_mut()
            .zip(levels.chain(drive).chain(flows).chain(currents))
        {
            *o = v;
        }
    }
}

impl SaintVenantBasin {
    /// Build the channel for `plant`'s hydraulics (see `from_network`). The plant must be the
    /// two-volume flume: two volumes (sea first, the one with the weir), one orifice between
    /// them, one weir on the sea, pumps into the sea.
    pub fn from_plant(plant: &Plant, cfg: SaintVenantConfig) -> Result<Self, SeaModelError> {
        Self::from_network(&plant.net, plant.solver.max_substep_s, cfg)
    }
}

impl SaintVenantConfig {
    /// `base` with `total` cells split over the plant's three sections by
    /// [`crate::saint_venant::split_cells`] (what a model file's `[sea] cells = N` means).
    pub fn with_total_cells(
        plant: &Plant,
        total: usize,
        base: SaintVenantConfig,
    ) -> Result<SaintVenantConfig, SeaModelError> {
        Self::with_total_cells_on(&plant.net, total, base)
    }
}
