//! The cases of the independent suite: one hidden effect each (or none, or a model-form
//! nuisance), each with its own drift of the calibratable constants and of the drive's pulse
//! generator, its own sensor colouring and sampling jitter, and its own seed.
//!
//! Sizes: every hidden effect was sized once from its footprint (footprint.rs: the RMS
//! difference to the same case with nothing hidden, same seeds, in noise units), aiming at 3-10
//! noise units on its most affected channel, before any diagnosis was run on it
//! (docs/diagnosis.md, "An independent concealed suite").

use super::drivetrain::{CommandEffects, WeirEffects};
use super::hydraulics::{HydraulicEffects, UnevenRim};
use super::sensors::ProbeEffects;

/// Which basin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Basin {
    /// The sea basin (between weir and deflector panels, Vc1).
    Sea,
    /// The lagoon (Vc2).
    Lagoon,
}

/// Which probe.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProbeAt {
    /// The inlet probe (the controlled level).
    Inlet,
    /// The sea probe.
    Sea,
}

/// One hidden effect, in physical units (module docs of drivetrain.rs, hydraulics.rs,
/// sensors.rs and seiche.rs give each one's equation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Hidden {
    /// Nothing hidden.
    None,
    /// Backlash screw -> weir, total play \[mm\].
    Backlash {
        /// Total play between screw and weir \[mm\]: the crest follows only once the screw
        /// has taken it up.
        play_mm: f64,
    },
    /// Transport delay command -> drive \[s\].
    TransportDelay {
        /// Pure dead time from the controller's command to the drive's target \[s\].
        delay_s: f64,
    },
    /// Dead band of the drive's positioner \[steps\].
    DeadBand {
        /// The positioner takes a new target only when it differs from the held one by more
        /// than this \[steps\].
        band_steps: f64,
    },
    /// The stepper slips above this crest speed \[mm/s\].
    MissedSteps {
        /// Crest speed above which commanded travel is lost in whole electrical cycles
        /// \[mm/s\].
        above_mm_s: f64,
    },
    /// A probe's offset \[cm\].
    ProbeOffset {
        /// Which probe.
        at: ProbeAt,
        /// Added to its reading \[cm\].
        offset_cm: f64,
    },
    /// A probe read through a stilling well of this time constant \[s\].
    ProbeLag {
        /// Which probe.
        at: ProbeAt,
        /// The well's first-order time constant \[s\].
        tau_s: f64,
    },
    /// The inlet probe clips its reading at this level \[cm\].
    InletSaturation {
        /// The largest reading it gives \[cm\].
        max_cm: f64,
    },
    /// The potentiometer's offset \[mm\].
    PotOffset {
        /// Added to the weir potentiometer's reading \[mm\].
        offset_mm: f64,
    },
    /// A basin spills over an uneven margin (low point \[m\], slope \[m/m\]).
    Spill {
        /// Which basin.
        at: Basin,
        /// Height of the margin's low point above the floor \[m\].
        rim_m: f64,
        /// Rise of the margin per metre along it \[m/m\].
        slope_m_per_m: f64,
    },
    /// A basin leaks through its floor (effective area \[m^2\]).
    Leak {
        /// Which basin.
        at: Basin,
        /// Effective area of the leak (Torricelli outflow) \[m^2\].
        area_m2: f64,
    },
    /// The pump's head margin at its rating point \[m\].
    PumpCurve {
        /// Rise of the sea level above the rating point at which the pump's flow falls to 0
        /// (flow `Q0 sqrt(1 - dh / margin)`) \[m\].
        margin_m: f64,
    },
    /// Rehbock's coefficient of the weir's head dependence \[-\].
    HeadDependentCq {
        /// r in `Cq (1 + r H / P)`, normalised to 1 at the rating point (Rehbock's own is
        /// about 0.13) \[-\].
        rehbock: f64,
    },
    /// Length of the inlet's accelerated water column \[m\].
    InletInertia {
        /// Length of the water column the exchange flow accelerates through the inlet \[m\].
        column_m: f64,
    },
    /// A basin's seiche mode: basin length \[m\] (Merian's period at the run's depth), damping
    /// ratio \[-\], the probe's distance from the forcing end \[m\]. Sea: forced by the weir,
    /// seen by the sea probe; lagoon: forced by the inlet, seen by the inlet probe.
    Seiche {
        /// Which basin.
        at: Basin,
        /// Basin length L \[m\]; Merian's period is 2 L / sqrt(g d) at the run's depth d.
        length_m: f64,
        /// Damping ratio of the mode \[-\].
        zeta: f64,
        /// The probe's distance x_p from the forcing end \[m\] (it sees cos(pi x_p / L) of the
        /// mode).
        probe_x_m: f64,
    },
    /// Under the floor: the whole plant is `plant_emulator::Plant` on the Saint-Venant model
    /// file (its travel time and channel modes; at this flume's tide they leave the noise once
    /// the marked fields are recalibrated, docs/diagnosis.md).
    SaintVenant,
    /// Nuisance: the potentiometer's scale is off by this fraction, `reading = (1 + e) travel +
    /// offset` (a one-point calibration, at the lower end stop, as the model file's comment
    /// says, leaves the gain unchecked); the library's potentiometer has an offset and no gain.
    PotScale {
        /// Relative scale error e \[-\].
        error: f64,
    },
    /// Nuisance: the weir follows the screw through a compliant coupling (period \[s\], damping).
    CompliantCoupling {
        /// Natural period of the weir on the coupling \[s\].
        period_s: f64,
        /// Its damping ratio \[-\].
        zeta: f64,
    },
}

/// What a case is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// One of the 14 main hidden effects (at the place the diagnosis's library has it).
    Effect,
    /// The physics of a main effect at another place.
    OtherPlace,
    /// Drift only.
    Null,
    /// A model-form difference outside the diagnosis's library that leaves a channel above the
    /// noise: the right answer is "a mismatch the library does not explain".
    Nuisance,
    /// A model-form difference outside the library whose footprint the recalibration of the
    /// marked fields takes under the noise floor: the right answer is nothing named (a
    /// mismatch reported there would be a false alarm).
    UnderTheFloor,
}

/// The pulse generator's acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ramp {
    /// The model file's acceleration times this factor.
    Times(f64),
    /// No ramp to speak of: full rate within [`NO_RAMP_S`] of starting (see there).
    None,
}

/// "No ramp": the pulse generator reaches its full rate in this time \[s\]. A truly unlimited
/// acceleration makes the full-fidelity stepper lose synchronism: after 144 s of PI-sized
/// moves its rotor ends 19 328 steps off its target at 1e12 step/s^2, 64 at 5e6, 0.15 at 3e6,
/// at this no ramp and at the model file's 2e5
/// (`cargo test --release -p tidebench --test it an_unlimited -- --nocapture`; the test is in
/// cli/tests/it/concealed_independent.rs).
/// That would be a missed-steps effect, not a drift. 8 ms at 20 000 step/s is 2.5e6 step/s^2,
/// 12.5 times the model file's, 1/12 of a control period: no ramp as far as 10 Hz samples can
/// tell.
pub const NO_RAMP_S: f64 = 0.008;

/// The drive's pulse generator as it is on this flume (against the model file's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveDrift {
    /// Relative drift of the maximum step rate \[-\].
    pub rate: f64,
    /// Acceleration.
    pub ramp: Ramp,
    /// Pulse generator tick \[s\].
    pub tick_s: f64,
}

/// The sensors' colour and timing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Acquisition {
    /// Correlation of neighbouring probe-noise samples \[-\].
    pub ar1_phi: f64,
    /// Largest lateness of a sample \[s\].
    pub jitter_max_s: f64,
}

/// One case.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Unique name (kebab case), e.g. `backlash`.
    pub name: String,
    /// What it is for.
    pub role: Role,
    /// The hidden effect.
    pub hidden: Hidden,
    /// Relative drift of (discharge coefficient Cq, inlet area Af, pump flow Q0) \[-\].
    pub drift: [f64; 3],
    /// The drive's pulse generator.
    pub drive: DriveDrift,
    /// Noise colour and jitter.
    pub acquisition: Acquisition,
    /// Seed of every noise source.
    pub seed: u64,
    /// Length \[s\].
    pub duration_s: f64,
}

/// The effects a case's hidden entry sets, split by where they act.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Effects {
    /// Before the drive.
    pub command: CommandEffects,
    /// After the drive.
    pub weir: WeirEffects,
    /// Hydraulics (the seiche modes are built by the closed loop from `seiche`).
    pub hydraulics: HydraulicEffects,
    /// Seiche: (basin, length \[m\], damping, probe distance \[m\]).
    pub seiche: Option<(Basin, f64, f64, f64)>,
    /// Inlet probe.
    pub inlet_probe: ProbeEffects,
    /// Sea probe.
    pub sea_probe: ProbeEffects,
    /// Potentiometer offset \[mm\].
    pub pot_offset_mm: f64,
    /// Potentiometer scale error \[-\] (0 = none).
    pub pot_scale_error: f64,
}

impl Effects {
    fn probe_mut(&mut self, at: ProbeAt) -> &mut ProbeEffects {
        match at {
            ProbeAt::Inlet => &mut self.inlet_probe,
            ProbeAt::Sea => &mut self.sea_probe,
        }
    }
}

impl Hidden {
    /// The effects this entry sets (all others null).
    pub fn effects(&self) -> Effects {
        let mut e = Effects::default();
        match *self {
            Hidden::None | Hidden::SaintVenant => {}
            Hidden::Backlash { play_mm } => e.weir.backlash_mm = play_mm,
            Hidden::TransportDelay { delay_s } => e.command.delay_s = delay_s,
            Hidden::DeadBand { band_steps } => e.command.dead_band_steps = band_steps,
            Hidden::MissedSteps { above_mm_s } => e.weir.slip_above_mm_s = above_mm_s,
            Hidden::ProbeOffset { at, offset_cm } => e.probe_mut(at).offset_cm = offset_cm,
            Hidden::ProbeLag { at, tau_s } => e.probe_mut(at).lag_s = tau_s,
            Hidden::InletSaturation { max_cm } => e.inlet_probe.max_cm = Some(max_cm),
            Hidden::PotOffset { offset_mm } => e.pot_offset_mm = offset_mm,
            Hidden::Spill {
                at,
                rim_m,
                slope_m_per_m,
            } => {
                let r = Some(UnevenRim {
                    rim_m,
                    slope_m_per_m,
                });
                match at {
                    Basin::Sea => e.hydraulics.sea_spill = r,
                    Basin::Lagoon => e.hydraulics.lagoon_spill = r,
                }
            }
            Hidden::Leak { at, area_m2 } => match at {
                Basin::Sea => e.hydraulics.sea_leak_m2 = area_m2,
                Basin::Lagoon => e.hydraulics.lagoon_leak_m2 = area_m2,
            },
            Hidden::PumpCurve { margin_m } => e.hydraulics.pump_head_margin_m = Some(margin_m),
            Hidden::HeadDependentCq { rehbock } => e.hydraulics.rehbock = rehbock,
            Hidden::InletInertia { column_m } => e.hydraulics.inlet_column_m = column_m,
            Hidden::Seiche {
                at,
                length_m,
                zeta,
                probe_x_m,
            } => e.seiche = Some((at, length_m, zeta, probe_x_m)),
            Hidden::CompliantCoupling { period_s, zeta } => {
                e.weir.coupling = Some((period_s, zeta))
            }
            Hidden::PotScale { error } => e.pot_scale_error = error,
        }
        e
    }
}

/// One line describing a case: name, role, seed, drift, drive, acquisition, hidden effect.
pub fn describe(c: &Case) -> String {
    let ramp = match c.drive.ramp {
        Ramp::Times(f) => format!("accel x{f}"),
        Ramp::None => "no ramp".to_string(),
    };
    format!(
        "{:<22} {:<11} seed {:<5} drift Cq {:+.0} %, Af {:+.0} %, Q0 {:+.0} %; rate {:+.0} %, {ramp}, tick {} ms; AR(1) {}, jitter < {} ms; hidden {:?}",
        c.name,
        role_name(c.role),
        c.seed,
        100.0 * c.drift[0],
        100.0 * c.drift[1],
        100.0 * c.drift[2],
        100.0 * c.drive.rate,
        1e3 * c.drive.tick_s,
        c.acquisition.ar1_phi,
        1e3 * c.acquisition.jitter_max_s,
        c.hidden
    )
}

/// A role's name in tables.
pub fn role_name(r: Role) -> &'static str {
    match r {
        Role::Effect => "effect",
        Role::OtherPlace => "other place",
        Role::Null => "null",
        Role::Nuisance => "nuisance",
        Role::UnderTheFloor => "under the floor",
    }
}
