//! Drive chain: pulse generator (trapezoidal profile toward the commanded step count), then the
//! stepper (reduced: the rotor is where the pulses put it; full: [`crate::stepper`]), the worm
//! gear, the lead screw and the end stops. Crest height = `crest_at_zero_m + travel`.
//!
//! Kinematics: `steps_per_mm = full_steps_per_rev * microsteps_per_step * worm_ratio / lead_mm`
//! (nominal 200 x 16 x 25 / 4 = 20 000 step/mm).
//!
//! Pulse generator (deterministic integer bookkeeping, a standard trapezoidal step profile): at
//! every tick of `tick_s` it chooses the speed for the tick and the whole number of pulses it
//! emits in it, carrying the fraction. Toward the target the speed is
//! `min(|v| + a tick, v_max, sqrt(2 a d))` (`d` the remaining steps, the braking curve), and the
//! pulses are capped at `d`, so an approach stops on the target without overshoot; arriving
//! sets the speed to zero. If the target moves closer than the braking distance (or behind the
//! motion), the generator decelerates at `a` and comes back: it never exceeds its acceleration.
//! The pulses of a tick are spread evenly over it (pulse j of n at j/n of the tick). The target
//! is clamped to the end stops; overshoot past an end stop is stopped there.

use crate::stepper::{electrical_period, MotorParams, MotorState};

/// The parameters a model file gives the drive (SI units, before derivation).
#[derive(Clone, Debug)]
pub(crate) struct DriveSpec {
    pub name: String,
    pub max_rate_steps_per_s: f64,
    pub acceleration_steps_per_s2: f64,
    pub tick_s: f64,
    pub full_steps_per_rev: i64,
    pub microsteps_per_step: i64,
    pub resistance_ohm: f64,
    pub inductance_h: f64,
    pub inertia_kg_m2: f64,
    pub current_rms_a: f64,
    pub nominal_torque_n_m: f64,
    pub viscous_damping_n_m_s_per_rad: f64,
    pub detent_torque_n_m: f64,
    pub iron_loss_resistance_ohm: f64,
    pub bus_voltage_v: f64,
    pub current_loop_bandwidth_hz: f64,
    pub worm_ratio: f64,
    pub worm_efficiency: f64,
    pub lead_mm: f64,
    pub screw_efficiency: f64,
    pub min_travel_mm: f64,
    pub max_travel_mm: f64,
    pub moving_mass_kg: f64,
    pub friction_torque_n_m: f64,
}

/// Derived drive parameters.
#[derive(Clone, Debug)]
pub(crate) struct Drive {
    pub spec: DriveSpec,
    pub steps_per_mm: f64,
    pub min_steps: i64,
    pub max_steps: i64,
    pub motor: MotorParams,
    /// `(cos, sin)` of the electrical angle of each microstep in one electrical period.
    pub table: Vec<(f64, f64)>,
}

/// The pulse generator's parameters alone: what the reduced drive needs to turn a sequence of
/// commanded step counts into positions ([`replay_reduced`]). Units: steps (microsteps), s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PulseProfile {
    /// Top step rate [steps/s].
    pub max_rate_steps_per_s: f64,
    /// Acceleration and deceleration [steps/s^2].
    pub acceleration_steps_per_s2: f64,
    /// Profile update period \[s\].
    pub tick_s: f64,
    /// Lower end stop \[steps\].
    pub min_steps: i64,
    /// Upper end stop \[steps\].
    pub max_steps: i64,
}

impl Drive {
    /// The pulse generator's profile of this drive.
    #[inline]
    pub fn profile(&self) -> PulseProfile {
        PulseProfile {
            max_rate_steps_per_s: self.spec.max_rate_steps_per_s,
            acceleration_steps_per_s2: self.spec.acceleration_steps_per_s2,
            tick_s: self.spec.tick_s,
            min_steps: self.min_steps,
            max_steps: self.max_steps,
        }
    }

    pub fn derive(spec: DriveSpec) -> Drive {
        let microsteps_per_rev = (spec.full_steps_per_rev * spec.microsteps_per_step) as f64;
        let steps_per_mm = microsteps_per_rev * spec.worm_ratio / spec.lead_mm;
        let min_steps = (spec.min_travel_mm * steps_per_mm).round() as i64;
        let max_steps = (spec.max_travel_mm * steps_per_mm).round() as i64;
        let peak_current_a = spec.current_rms_a * core::f64::consts::SQRT_2;
        let wc = 2.0 * core::f64::consts::PI * spec.current_loop_bandwidth_hz;
        let lead_m = spec.lead_mm * 1e-3;
        let load_torque_n_m = spec.moving_mass_kg * crate::hydraulics::G_M_S2 * lead_m
            / (2.0
                * core::f64::consts::PI
                * spec.worm_ratio
                * spec.screw_efficiency
                * spec.worm_efficiency);
        let motor = MotorParams {
            resistance_ohm: spec.resistance_ohm,
            inductance_h: spec.inductance_h,
            inertia_kg_m2: spec.inertia_kg_m2,
            rotor_teeth: spec.full_steps_per_rev as f64 / 4.0,
            torque_constant_n_m_per_a: spec.nominal_torque_n_m / peak_current_a,
            detent_torque_n_m: spec.detent_torque_n_m,
            viscous_damping_n_m_s_per_rad: spec.viscous_damping_n_m_s_per_rad,
            iron_loss_resistance_ohm: spec.iron_loss_resistance_ohm,
            peak_current_a,
            bus_voltage_v: spec.bus_voltage_v,
            kp_v_per_a: spec.inductance_h * wc,
            ki_v_per_a_s: spec.resistance_ohm * wc,
            load_torque_n_m,
            friction_torque_n_m: spec.friction_torque_n_m,
            friction_speed_rad_s: 0.1,
            microsteps_per_rev,
        };
        let period = electrical_period(spec.microsteps_per_step);
        let table = (0..period)
            .map(|k| {
                let a = 2.0 * core::f64::consts::PI * k as f64 / period as f64;
                (a.cos(), a.sin())
            })
            .collect();
        Drive {
            spec,
            steps_per_mm,
            min_steps,
            max_steps,
            motor,
            table,
        }
    }

    /// `(cos, sin)` of the electrical angle of microstep `p`.
    #[inline]
    pub fn cos_sin(&self, p: i64) -> (f64, f64) {
        let n = self.table.len().max(1) as i64;
        self.table
            .get(p.rem_euclid(n) as usize)
            .copied()
            .unwrap_or((1.0, 0.0))
    }

    pub fn clamp_target(&self, t: i64) -> i64 {
        t.clamp(self.min_steps, self.max_steps)
    }
}

/// Pulse-generator state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Pulses {
    /// Position (microsteps) at the start of the current tick.
    pub start_steps: i64,
    /// Signed pulses emitted over the current tick.
    pub planned: i64,
    /// Signed speed during the current tick, steps/s.
    pub speed_steps_s: f64,
    /// Fraction of a pulse carried to the next tick (>= 0).
    pub frac: f64,
    /// Time elapsed in the current tick, s.
    pub elapsed_s: f64,
}

impl Pulses {
    pub fn at_rest(p: i64, tick_s: f64) -> Pulses {
        Pulses {
            start_steps: p,
            planned: 0,
            speed_steps_s: 0.0,
            frac: 0.0,
            elapsed_s: tick_s,
        }
    }

    /// Commanded position at `elapsed_s` into the current tick.
    #[inline]
    pub fn at(&self, elapsed_s: f64, tick_s: f64) -> i64 {
        if self.planned == 0 {
            return self.start_steps;
        }
        let n = self.planned.unsigned_abs() as f64;
        let k = ((n * elapsed_s / tick_s + 1e-9).floor() as i64).min(self.planned.abs());
        self.start_steps + self.planned.signum() * k
    }

    /// Position now (`elapsed_s` into the current tick).
    #[inline]
    pub fn end_or_now(&self, tick_s: f64) -> i64 {
        self.at(self.elapsed_s, tick_s)
    }

    /// Position at the end of the current tick.
    #[inline]
    pub fn end(&self) -> i64 {
        self.start_steps + self.planned
    }

    /// At a tick boundary: commit the tick and plan the next one toward `target` (already
    /// clamped). Returns true if an end stop stopped the motion.
    pub fn plan(&mut self, d: &PulseProfile, target: i64) -> bool {
        let pg = d;
        let tau = pg.tick_s;
        let a = pg.acceleration_steps_per_s2;
        self.start_steps = self.end();
        self.elapsed_s = 0.0;
        let pos = self.start_steps;
        let dist = target - pos;
        let v = self.speed_steps_s;
        if dist == 0 && v == 0.0 {
            self.planned = 0;
            self.frac = 0.0;
            return false;
        }
        let toward = dist != 0 && (v == 0.0 || (v > 0.0) == (dist > 0));
        let (dir, s, cap) = if toward {
            let brake = (2.0 * a * dist.unsigned_abs() as f64).sqrt();
            if v.abs() - a * tau > brake {
                (v.signum() as i64, v.abs() - a * tau, None)
            } else {
                let s = (v.abs() + a * tau).min(pg.max_rate_steps_per_s).min(brake);
                (dist.signum(), s, Some(dist.abs()))
            }
        } else {
            (v.signum() as i64, (v.abs() - a * tau).max(0.0), None)
        };
        let want = self.frac + s * tau;
        let mut n = want.floor() as i64;
        self.frac = want - n as f64;
        let mut speed = s;
        if let Some(c) = cap {
            if n >= c {
                n = c;
                self.frac = 0.0;
                speed = 0.0;
            }
        }
        if s == 0.0 {
            self.frac = 0.0;
        }
        let mut end = pos + dir * n;
        let mut stopped = false;
        if end < d.min_steps || end > d.max_steps {
            end = end.clamp(d.min_steps, d.max_steps);
            speed = 0.0;
            self.frac = 0.0;
            stopped = true;
        }
        self.planned = end - pos;
        self.speed_steps_s = dir as f64 * speed;
        stopped
    }
}

/// Threshold below which a left-over time is dropped, s.
const TIME_EPS_S: f64 = 1e-12;

/// Advance the drive by `h_s`. Reduced fidelity when `motor` is `None`; with a motor state the
/// rotor is integrated with RK4 steps of at most `motor_dt_s`, the driver sampling the commanded
/// microstep at the start of each. Returns true if an end stop was hit.
pub(crate) fn advance(
    d: &Drive,
    pulses: &mut Pulses,
    motor: Option<&mut MotorState>,
    target: i64,
    h_s: f64,
    motor_dt_s: f64,
) -> bool {
    let p = d.profile();
    let Some(m) = motor else {
        return advance_reduced(&p, pulses, target, h_s);
    };
    let tau = p.tick_s;
    let mut rem = h_s;
    let mut hit = false;
    while rem > TIME_EPS_S {
        if pulses.elapsed_s >= tau * (1.0 - 1e-9) {
            hit |= pulses.plan(&p, target);
        }
        let piece = rem.min(tau - pulses.elapsed_s).max(0.0);
        let n = ((piece / motor_dt_s) - 1e-9).ceil().max(1.0);
        let dt = piece / n;
        let mut e = pulses.elapsed_s;
        for _ in 0..(n as u64) {
            let (c, s) = d.cos_sin(pulses.at(e, tau));
            let i = d.motor.peak_current_a;
            d.motor.rk4(m, i * c, i * s, dt);
            e += dt;
        }
        hit |= end_stop(d, m);
        pulses.elapsed_s += piece;
        rem -= piece;
    }
    hit
}

/// The reduced drive (rotor = pulse count) advanced by `h_s`. Returns true if an end stop
/// stopped the motion.
fn advance_reduced(p: &PulseProfile, pulses: &mut Pulses, target: i64, h_s: f64) -> bool {
    let tau = p.tick_s;
    if pulses.planned == 0 && pulses.speed_steps_s == 0.0 && pulses.start_steps == target {
        // At rest on its target: every tick would plan nothing, so only the tick phase advances
        // (same bookkeeping as the loop below: a boundary reached exactly stays pending,
        // elapsed = tick).
        let total = pulses.elapsed_s + h_s;
        let k = (total / tau - 1e-9).floor().max(0.0);
        pulses.elapsed_s = total - k * tau;
        return false;
    }
    let mut rem = h_s;
    let mut hit = false;
    while rem > TIME_EPS_S {
        if pulses.elapsed_s >= tau * (1.0 - 1e-9) {
            hit |= pulses.plan(p, target);
        }
        let piece = rem.min(tau - pulses.elapsed_s).max(0.0);
        pulses.elapsed_s += piece;
        rem -= piece;
    }
    hit
}

/// Replay the reduced drive (the pulse generator's trapezoidal profile, rotor = pulse count) on
/// recorded commands: starting at rest on `start_steps`, `targets[k]` (clamped to the end stops)
/// is commanded for `dt_s[k]` seconds; `out_steps[k]` is the position at the start of interval
/// `k`, before its command acts. The same bookkeeping as [`crate::Plant::step`] at reduced
/// fidelity, without the hydraulics. Allocates only to grow `out_steps`.
pub fn replay_reduced(
    p: &PulseProfile,
    start_steps: i64,
    targets: &[i64],
    dt_s: &[f64],
    out_steps: &mut Vec<i64>,
) {
    let mut pulses = Pulses::at_rest(start_steps, p.tick_s);
    out_steps.clear();
    for (&t, &dt) in targets.iter().zip(dt_s) {
        out_steps.push(pulses.end_or_now(p.tick_s));
        let target = t.clamp(p.min_steps, p.max_steps);
        if dt > 0.0 {
            advance_reduced(p, &mut pulses, target, dt);
        }
    }
}

/// Mechanical end stops on the rotor (full fidelity): clamp the angle, stop the rotor.
fn end_stop(d: &Drive, m: &mut MotorState) -> bool {
    let lo = d.motor.angle_rad(d.min_steps as f64);
    let hi = d.motor.angle_rad(d.max_steps as f64);
    let th = m.x[2];
    if th < lo || th > hi {
        m.x[2] = th.clamp(lo, hi);
        m.x[3] = 0.0;
        true
    } else {
        false
    }
}
