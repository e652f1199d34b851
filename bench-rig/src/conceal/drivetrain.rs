//! The hidden effects between the controller's command and the weir crest, around
//! `plant_emulator`'s drive (which turns a target in steps into the screw's travel):
//!
//! command -> [transport delay] -> [dead band of the drive's positioner] -> Plant drive (screw
//! travel) -> [steps lost above a speed] -> [backlash screw to weir] -> [compliant coupling] ->
//! weir crest (what the potentiometer and the hydraulics see).
//!
//! All act on the closed loop's own time line (every drive step of at most the model's
//! `max_substep_s`), not on the 0.1 s samples.

use std::collections::VecDeque;

/// The effects before the drive (null by default).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CommandEffects {
    /// Transport delay command -> drive \[s\] (0 = none).
    pub delay_s: f64,
    /// Dead band of the drive's positioner \[steps\] (0 = none).
    pub dead_band_steps: f64,
}

/// The command path: a transport delay, then the positioner's dead band.
///
/// Delay: a command sent at `t` reaches the drive at `t + D` \[s\] (a fieldbus or a PLC scan in
/// between; a pure dead time, FIFO). Dead band: the positioner takes a new target only when it
/// differs from the target it is holding by more than `b` steps, `held = u if |u - held| > b`
/// (a position controller's in-position window, which keeps a stepper from hunting); a smaller
/// change is ignored, so the weir stays put. Units: s, steps. Valid for any `D >= 0`, `b >= 0`.
/// Source: IEC 61800-7 (drive profiles: positioning window); the dead time is generic.
#[derive(Clone, Debug)]
pub struct CommandPath {
    e: CommandEffects,
    queue: VecDeque<(f64, i64)>,
    held: i64,
}

impl CommandPath {
    /// A path holding `u0` (the drive's target at rest).
    pub fn new(e: CommandEffects, u0: i64) -> CommandPath {
        CommandPath {
            e,
            queue: VecDeque::new(),
            held: u0,
        }
    }

    /// The controller sends `u` at `t_s`.
    pub fn send(&mut self, t_s: f64, u: i64) {
        self.queue.push_back((t_s + self.e.delay_s, u));
    }

    /// The next arrival strictly after `t_s`, if any.
    pub fn next_arrival_after(&self, t_s: f64) -> Option<f64> {
        self.queue.iter().map(|q| q.0).find(|&a| a > t_s)
    }

    /// The drive's target at `t_s` (every command arrived by then taken in order).
    pub fn target_at(&mut self, t_s: f64) -> i64 {
        while let Some(&(arrive, u)) = self.queue.front() {
            if arrive > t_s {
                break;
            }
            self.queue.pop_front();
            if (u - self.held).abs() as f64 > self.e.dead_band_steps {
                self.held = u;
            }
        }
        self.held
    }
}

/// The effects after the drive (null by default).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WeirEffects {
    /// Crest speed above which the stepper slips \[mm/s\] (0 = never).
    pub slip_above_mm_s: f64,
    /// Backlash (total play) between screw and weir \[mm\] (0 = none).
    pub backlash_mm: f64,
    /// Compliant coupling: natural period \[s\] and damping ratio \[-\] (None = rigid).
    pub coupling: Option<(f64, f64)>,
}

/// The link from the drive's screw travel to the weir crest.
///
/// - Lost steps: a hybrid stepper whose commanded speed exceeds what its pull-out torque can
///   carry falls behind its field; when the lag passes one electrical cycle (4 full steps) the
///   rotor slips a whole cycle and the motion is lost for good. Lumped: the commanded travel in
///   excess of `v_slip dt` accumulates as lag and is shed in whole cycles
///   (`cycle_mm = 4 microsteps_per_step / steps_per_mm`). Valid for a load that does not
///   reverse the motor. Source: Acarnley (2002), "Stepping motors", 6 (pull-out torque, loss of
///   synchronism).
/// - Backlash: the weir moves only when the screw's nut bears on one of its faces, play `b`:
///   `w = s - b/2` if `s > w + b/2`, `w = s + b/2` if `s < w - b/2`, else `w` stays (the plate's
///   seals hold it where it was left). Source: Tao & Kokotovic (1996), "Adaptive control of
///   systems with actuator and sensor nonlinearities", 2 (the play operator).
/// - Compliant coupling: a weir plate hung on an elastic link (a cable with a counterweight, a
///   long slender rod): `x'' = w^2 (s - x) + 2 zeta w (s' - x')`, `w = 2 pi / T`, the plate
///   following the screw `s` as a damped spring-mass. Integrated with Heun steps of at most
///   1 ms, `s` linear across each drive step. Valid for small deflections (linear spring).
///   Source: any vibration text, e.g. Den Hartog (1956), "Mechanical vibrations", 2.
#[derive(Clone, Debug)]
pub struct WeirLink {
    e: WeirEffects,
    cycle_mm: f64,
    screw_mm: f64,
    lag_mm: f64,
    lost_mm: f64,
    weir_mm: f64,
    plate: [f64; 2],
}

impl WeirLink {
    /// A link at rest with the screw (and the weir) at `screw_mm`.
    pub fn new(e: WeirEffects, cycle_mm: f64, screw_mm: f64) -> WeirLink {
        WeirLink {
            e,
            cycle_mm,
            screw_mm,
            lag_mm: 0.0,
            lost_mm: 0.0,
            weir_mm: screw_mm,
            plate: [screw_mm, 0.0],
        }
    }

    /// The weir crest travel now \[mm\].
    pub fn weir_mm(&self) -> f64 {
        match self.e.coupling {
            Some(_) => self.plate[0],
            None => self.weir_mm,
        }
    }

    /// The screw moved to `screw_mm` over `dt_s`: the weir's travel at the end \[mm\].
    pub fn advance(&mut self, screw_mm: f64, dt_s: f64) -> f64 {
        let d = screw_mm - self.screw_mm;
        let s0 = self.screw_mm - self.lost_mm;
        self.screw_mm = screw_mm;
        if self.e.slip_above_mm_s > 0.0 && dt_s > 0.0 {
            self.slip(d, dt_s);
        }
        let motor = screw_mm - self.lost_mm;
        let half = 0.5 * self.e.backlash_mm;
        if motor > self.weir_mm + half {
            self.weir_mm = motor - half;
        } else if motor < self.weir_mm - half {
            self.weir_mm = motor + half;
        }
        if let Some((period_s, zeta)) = self.e.coupling {
            self.spring(s0, motor, dt_s, period_s, zeta);
        }
        self.weir_mm()
    }

    fn slip(&mut self, d_mm: f64, dt_s: f64) {
        let allowed = self.e.slip_above_mm_s * dt_s;
        if d_mm.abs() > allowed {
            self.lag_mm += (d_mm.abs() - allowed) * d_mm.signum();
        } else {
            // below the pull-out speed the rotor catches up its lag within the cycle
            self.lag_mm = 0.0;
        }
        let cycles = (self.lag_mm.abs() / self.cycle_mm).floor();
        if cycles > 0.0 {
            let shed = cycles * self.cycle_mm * self.lag_mm.signum();
            self.lost_mm += shed;
            self.lag_mm -= shed;
        }
    }

    fn spring(&mut self, s0: f64, s1: f64, dt_s: f64, period_s: f64, zeta: f64) {
        let w = 2.0 * std::f64::consts::PI / period_s;
        let n = (dt_s / 1e-3).ceil().max(1.0);
        let h = dt_s / n;
        let ds = if dt_s > 0.0 { (s1 - s0) / dt_s } else { 0.0 };
        let f = |x: [f64; 2], s: f64| [x[1], w * w * (s - x[0]) + 2.0 * zeta * w * (ds - x[1])];
        for j in 0..(n as usize) {
            let a = s0 + (s1 - s0) * j as f64 / n;
            let b = s0 + (s1 - s0) * (j + 1) as f64 / n;
            let k1 = f(self.plate, a);
            let p = [self.plate[0] + h * k1[0], self.plate[1] + h * k1[1]];
            let k2 = f(p, b);
            self.plate[0] += 0.5 * h * (k1[0] + k2[0]);
            self.plate[1] += 0.5 * h * (k1[1] + k2[1]);
        }
    }
}
