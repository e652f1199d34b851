//! The crest trajectory of a recorded experiment: the recorded commands replayed through
//! plant-emulator's own reduced drive (its pulse generator, `plant_emulator::replay_reduced`)
//! at a top rate and acceleration the fit may recalibrate. A replay costs far more than the
//! hydraulics it feeds when the drive moves often, and most evaluations of a fit (every
//! Jacobian column of a non-drive parameter) keep the drive's parameters: replays are cached by
//! (experiment, rate, ramp time).

use std::sync::{Arc, Mutex};

use plant_emulator::PulseProfile;

use crate::model::Experiment;

/// Tick of the replay's pulse generator \[s\], when the model file's is finer: a fifth of the
/// cost of the 1 ms tick, for a crest that differs from `plant_emulator::Plant`'s by 5.5e-4 mm
/// RMS and 2.1e-3 mm at most over 300 s of moves of up to 0.1 mm (bench-rig's test
/// `diagnosis_flume`, `flume_agrees_with_plant_emulator`): a twentieth of the potentiometer's
/// 0.01 mm noise.
pub const REPLAY_TICK_S: f64 = 0.005;

/// Most cached replays (a fit touches the current drive parameters, each drive column of the
/// Jacobian and the trial step: a handful per thread).
const CACHE: usize = 12;

type Entry = (usize, u64, u64, Arc<Vec<f64>>);

/// The drive replay of one rig's experiments.
pub struct DriveReplay {
    profile: PulseProfile,
    steps_per_mm: f64,
    cache: Mutex<Vec<Entry>>,
}

impl DriveReplay {
    /// From the model file's drive profile and its microsteps per mm.
    pub fn new(mut profile: PulseProfile, steps_per_mm: f64) -> Self {
        profile.tick_s = profile.tick_s.max(REPLAY_TICK_S);
        Self {
            profile,
            steps_per_mm,
            cache: Mutex::new(Vec::with_capacity(CACHE)),
        }
    }

    /// The model file's top rate [steps/s] and ramp time \[s\].
    pub fn nominal(&self) -> (f64, f64) {
        let p = &self.profile;
        (
            p.max_rate_steps_per_s,
            p.max_rate_steps_per_s / p.acceleration_steps_per_s2,
        )
    }

    /// Crest travel \[mm\] at each sample of experiment `x` (before the sample's command acts)
    /// with top rate `rate` [steps/s] and ramp time `ramp_s` \[s\] (acceleration `rate / ramp`).
    pub fn crest_mm(&self, x: usize, ex: &Experiment, rate: f64, ramp_s: f64) -> Arc<Vec<f64>> {
        let key = (x, rate.to_bits(), ramp_s.to_bits());
        if let Ok(c) = self.cache.lock() {
            if let Some(e) = c.iter().find(|e| (e.0, e.1, e.2) == key) {
                return e.3.clone();
            }
        }
        let mut p = self.profile;
        p.max_rate_steps_per_s = rate.max(1.0);
        p.acceleration_steps_per_s2 = rate.max(1.0) / ramp_s.max(1e-9);
        let targets: Vec<i64> = ex.u.iter().map(|v| v.round() as i64).collect();
        let dt: Vec<f64> = (0..ex.len())
            .map(|k| {
                if k + 1 < ex.len() {
                    ex.t_s[k + 1] - ex.t_s[k]
                } else {
                    0.0
                }
            })
            .collect();
        let mut steps = Vec::with_capacity(ex.len());
        let start = targets.first().copied().unwrap_or(0);
        plant_emulator::replay_reduced(&p, start, &targets, &dt, &mut steps);
        let crest = Arc::new(
            steps
                .iter()
                .map(|&s| s as f64 / self.steps_per_mm)
                .collect::<Vec<f64>>(),
        );
        if let Ok(mut c) = self.cache.lock() {
            if c.len() >= CACHE {
                c.remove(0);
            }
            c.push((key.0, key.1, key.2, crest.clone()));
        }
        crest
    }
}
