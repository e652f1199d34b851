//! Shared by the drive cross-check test and the `drive_cross_check` example: the commands of a
//! closed-loop run of a paper scenario on the lumped plant, and trajectory comparison.
#![allow(dead_code)]

use controller::pi::{Pi, PiGains};
use controller::reference::Reference;
use controller::{ActuatorLimits, Controller};
use plant_emulator::{Fidelity, Plant, Seconds, Steps};

/// Control period of the paper scenarios.
pub const DT: Seconds = Seconds(0.1);

/// Closed loop on the lumped (reduced) plant with the paper's PI: the hold command, the command
/// of every 0.1 s period and the lumped crest travel (mm) at its end.
pub fn closed_loop(p: &Plant, r: &dyn Reference, duration_s: f64) -> (Steps, Vec<Steps>, Vec<f64>) {
    let (mut s, hold) = p.equilibrium(33.5, 7).expect("eq");
    let (lo, hi) = p.travel_limits();
    let limits = ActuatorLimits {
        min: lo,
        max: hi,
        max_rate_steps_per_s: p.max_step_rate_steps_per_s(),
    };
    let gains = PiGains {
        kp_steps_per_cm: 150e3,
        ti_s: 7.0,
    };
    let mut c = Pi::new(gains, limits).expect("pi");
    let mut y = vec![0.0; p.sensors().len()];
    p.sense(&mut s, &mut y);
    c.reset(hold, y[0]);
    let n = (duration_s / DT.0).round() as usize;
    let (mut us, mut xs) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for k in 0..n {
        let out = c.update(y[0], r.sample(Seconds(k as f64 * DT.0)), DT);
        p.step(&mut s, out.u, DT);
        p.sense(&mut s, &mut y);
        us.push(out.u);
        xs.push(s.crest_travel_mm());
    }
    (hold, us, xs)
}

/// Crest travel of the full-fidelity (eq 1) lumped drive for the same commands.
pub fn full_crest(p: &Plant, commands: &[Steps]) -> Vec<f64> {
    let full = p.with_fidelity(Fidelity::Full);
    let mut s = full.equilibrium(33.5, 7).expect("eq").0;
    commands
        .iter()
        .map(|&u| {
            full.step(&mut s, u, DT);
            s.crest_travel_mm()
        })
        .collect()
}

/// (max |a - b|, rms(a - b)).
pub fn diff(a: &[f64], b: &[f64]) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    let (mut m, mut s) = (0.0_f64, 0.0);
    for (x, y) in a.iter().zip(b) {
        m = m.max((x - y).abs());
        s += (x - y).powi(2);
    }
    (m, (s / a.len().max(1) as f64).sqrt())
}
