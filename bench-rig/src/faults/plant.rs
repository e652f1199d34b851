//! Sensor and actuator faults: a [`PlantLink`] decorator.
//!
//! Sensor faults change one probe channel (cm) of every reading in their window, after the
//! plant's own noise: `stuck` holds the reading of the window's first period; `bias` adds
//! `bias_cm`; `spike` adds ±`amplitude_cm` with `probability` per period (sign drawn per spike);
//! `noise_burst` adds N(0, `sigma_cm`²); `dropout` makes the reading NaN (missing) with
//! `probability` per period; `out_of_range` reads `value_cm`; `nan` reads NaN.
//!
//! Actuator faults act between the command and the drive. The stepper is open loop: steps the
//! motor misses are lost for good, so the layer keeps `lost_steps` and the drive is sent
//! `target - lost_steps` (the pulse count the bench believes in minus the lost pulses):
//! - `stall`: the rotor stops where it is when the window opens; every step commanded during the
//!   window is lost.
//! - `missed_steps`: while the command moves, up to `missed_steps_per_period` of each period's
//!   commanded steps are lost.
//! - `end_stop`: a spurious end stop at `end_stop_steps`; the crest cannot pass it (from the side
//!   it is on when the window opens); the period is reported at an end stop.
//! - `pump_trip`: the pump delivers nothing in the window, then ramps linearly back to its rated
//!   flow over `restart_ramp_s` (the plant-emulator hook `PlantState::set_pump_flow_factor`).
//!
//! Deterministic (one ChaCha8 stream per fault from the scenario seed, fixed draws per active
//! period), nothing allocates per period.

use crate::scenario::fault_spec::{Fault, FaultKind, Target};
use crate::transport::PlantLink;
use plant_emulator::StepReport;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wire::{Seconds, Steps};

/// What the actuator layer counted over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ActuatorCounters {
    /// Steps lost to stalls and missed steps (signed: positive = the crest is lower than
    /// commanded).
    pub lost_steps: i64,
    /// Periods the spurious end stop held the drive back.
    pub end_stop_periods: u64,
}

/// The sensor- and actuator-fault decorator around any [`PlantLink`].
pub struct FaultyPlant<P: PlantLink> {
    inner: P,
    faults: Vec<Fault>,
    rngs: Vec<ChaCha8Rng>,
    /// Reading held by each stuck fault (NaN until its window opens).
    held: Vec<f64>,
    k: Option<u64>,
    truth: Vec<f64>,
    rotor_index: Option<usize>,
    prev_target: Option<i64>,
    stall_at: Option<i64>,
    end_stop_side: Vec<Option<bool>>,
    pump_hooked: bool,
    has_pump_fault: bool,
    /// The last position sent to the drive (the rotor's best guess without a truth channel).
    last_drive: i64,
    active: u32,
    effect: u32,
    /// What the layer counted so far (copied into the run's `FaultReport::actuator`).
    pub counters: ActuatorCounters,
}

impl<P: PlantLink> FaultyPlant<P> {
    /// `faults`: the scenario's compiled faults (link ones are ignored); `seed`: the scenario
    /// seed; `n_truth` and `rotor_index`: the plant's truth channels and which of them is the
    /// rotor position in steps.
    pub fn new(
        inner: P,
        faults: &[Fault],
        seed: u64,
        n_truth: usize,
        rotor_index: Option<usize>,
    ) -> Self {
        let faults: Vec<Fault> = faults
            .iter()
            .filter(|f| !matches!(f.target, Target::Link(_)))
            .cloned()
            .collect();
        let rngs = faults.iter().map(|f| fault_rng(seed, f)).collect();
        let n = faults.len();
        let has_pump_fault = faults
            .iter()
            .any(|f| matches!(f.kind, FaultKind::PumpTrip { .. }));
        FaultyPlant {
            inner,
            faults,
            rngs,
            held: vec![f64::NAN; n],
            k: None,
            truth: vec![0.0; n_truth],
            rotor_index,
            prev_target: None,
            stall_at: None,
            end_stop_side: vec![None; n],
            pump_hooked: true,
            has_pump_fault,
            last_drive: 0,
            active: 0,
            effect: 0,
            counters: ActuatorCounters::default(),
        }
    }

    /// The wrapped link.
    pub fn inner(&self) -> &P {
        &self.inner
    }

    /// Bits of the sensor and actuator faults whose window is on this period, and of those that
    /// acted.
    pub fn bits(&self) -> (u32, u32) {
        (self.active, self.effect)
    }

    /// Whether the wrapped plant took the pump hook (false: pump faults had no effect).
    pub fn pump_hooked(&self) -> bool {
        self.pump_hooked
    }

    fn rotor_steps(&mut self) -> Option<i64> {
        let i = self.rotor_index?;
        self.inner.truth(&mut self.truth);
        let v = self.truth[i];
        v.is_finite().then(|| v.round() as i64)
    }
}

/// A standard normal draw (Box-Muller, two uniforms), so the layer needs no distribution crate.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.gen::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl<P: PlantLink> PlantLink for FaultyPlant<P> {
    fn begin_period(&mut self, k: u64) {
        self.inner.begin_period(k);
        self.k = Some(k);
        self.active = self
            .faults
            .iter()
            .filter(|f| f.on_or_recovering(k))
            .fold(0, |m, f| m | f.bit());
        self.effect = 0;
    }

    fn sense(&mut self, out: &mut [f64]) {
        self.inner.sense(out);
        let Some(k) = self.k else {
            return;
        };
        for (i, f) in self.faults.iter().enumerate() {
            let Target::Sensor(ch, _) = f.target else {
                continue;
            };
            if !f.active(k) || ch >= out.len() {
                continue;
            }
            let rng = &mut self.rngs[i];
            let (u, v): (f64, f64) = (rng.gen(), rng.gen());
            let x = &mut out[ch];
            let hit = match f.kind {
                FaultKind::Stuck => {
                    if self.held[i].is_nan() || k == f.start_k {
                        self.held[i] = *x;
                    }
                    *x = self.held[i];
                    true
                }
                FaultKind::Bias { bias_cm } => {
                    *x += bias_cm;
                    true
                }
                FaultKind::Spike {
                    probability,
                    amplitude_cm,
                } if u < probability => {
                    *x += if v < 0.5 { -amplitude_cm } else { amplitude_cm };
                    true
                }
                FaultKind::NoiseBurst { sigma_cm } => {
                    *x += sigma_cm * normal(rng);
                    true
                }
                FaultKind::Dropout { probability } if u < probability => {
                    *x = f64::NAN;
                    true
                }
                FaultKind::OutOfRange { value_cm } => {
                    *x = value_cm;
                    true
                }
                FaultKind::Nan => {
                    *x = f64::NAN;
                    true
                }
                _ => false,
            };
            if hit {
                self.effect |= f.bit();
            }
        }
    }

    fn truth(&mut self, out: &mut [f64]) {
        self.inner.truth(out);
    }

    fn apply(&mut self, target: Steps, dt: Seconds) -> StepReport {
        let Some(k) = self.k else {
            return self.inner.apply(target, dt);
        };
        let delta = match self.prev_target {
            Some(p) => target.0 - p,
            None => {
                self.last_drive = target.0;
                0
            }
        };
        self.prev_target = Some(target.0);
        // Where the rotor is, when a stall or an end stop opens its window now.
        let opening = self.faults.iter().enumerate().any(|(i, f)| {
            f.active(k)
                && match f.kind {
                    FaultKind::Stall => self.stall_at.is_none(),
                    FaultKind::EndStop { .. } => self.end_stop_side[i].is_none(),
                    _ => false,
                }
        });
        let rotor = if opening {
            self.rotor_steps().unwrap_or(self.last_drive)
        } else {
            self.last_drive
        };
        let mut pump = 1.0;
        let mut stalled = false;
        let mut clamp: Option<(i64, bool)> = None;
        for (i, f) in self.faults.iter().enumerate() {
            let on = f.active(k);
            match f.kind {
                FaultKind::Stall if on => {
                    stalled = true;
                    self.effect |= f.bit();
                }
                FaultKind::MissedSteps { steps_per_period } if on && delta != 0 => {
                    let miss = delta.signum() * delta.abs().min(steps_per_period);
                    self.counters.lost_steps += miss;
                    self.effect |= f.bit();
                }
                FaultKind::EndStop { steps } if on => {
                    // true: the stop is above the rotor and limits upward travel.
                    let upper = *self.end_stop_side[i].get_or_insert(steps >= rotor);
                    clamp = Some((steps, upper));
                }
                FaultKind::EndStop { .. } => self.end_stop_side[i] = None,
                FaultKind::PumpTrip {
                    restart_ramp_periods,
                } => {
                    let factor = if on {
                        0.0
                    } else if k >= f.end_k && k < f.end_k + restart_ramp_periods {
                        (k - f.end_k + 1) as f64 / (restart_ramp_periods + 1) as f64
                    } else {
                        1.0
                    };
                    if factor < 1.0 {
                        self.effect |= f.bit();
                    }
                    pump = f64::min(pump, factor);
                }
                _ => {}
            }
        }
        if stalled {
            let at = *self.stall_at.get_or_insert(rotor);
            // Everything commanded beyond the stall position is lost.
            self.counters.lost_steps = target.0 - at;
        } else {
            self.stall_at = None;
        }
        let mut drive = target.0 - self.counters.lost_steps;
        let mut held_back = false;
        if let Some((stop, upper)) = clamp {
            let c = if upper {
                drive.min(stop)
            } else {
                drive.max(stop)
            };
            held_back = c != drive;
            drive = c;
        }
        if held_back {
            self.counters.end_stop_periods += 1;
            for f in &self.faults {
                if matches!(f.kind, FaultKind::EndStop { .. }) && f.active(k) {
                    self.effect |= f.bit();
                }
            }
        }
        if self.has_pump_fault {
            self.pump_hooked &= self.inner.set_pump_flow_factor(pump);
        }
        self.last_drive = drive;
        let mut report = self.inner.apply(Steps(drive), dt);
        report.at_end_stop |= held_back;
        report
    }

    fn set_pump_flow_factor(&mut self, factor: f64) -> bool {
        self.inner.set_pump_flow_factor(factor)
    }

    fn fault_bits(&self) -> (u32, u32) {
        let (a, e) = self.inner.fault_bits();
        (a | self.active, e | self.effect)
    }
}

/// The random stream of fault `f` in a run seeded `seed`: ChaCha8 seeded by the scenario seed,
/// stream `1 + index` (stream 0 is left to other uses of the seed).
pub fn fault_rng(seed: u64, f: &Fault) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(1 + f.index as u64);
    r
}
