//! The crest trajectory of a recorded experiment: the recorded commands replayed through
//! plant-emulator's own reduced drive (its pulse generator, `plant_emulator::replay_reduced`)
//! at a top rate and acceleration the fit may recalibrate. A replay costs far more than the
//! hydraulics it feeds when the drive moves often, and most evaluations of a fit (every
//! Jacobian column of a non-drive parameter) keep the drive's parameters: replays are cached by
//! (experiment, rate, ramp time, positioner window).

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

type Entry = ((usize, u64, u64, u64), Arc<Vec<f64>>);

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

    /// The positioner window \[mm\] of [`scan_window`] on experiment `ex`'s training samples of
    /// the potentiometer `pot_mm` (up to `max_mm`, at a resolution of 2 steps, on `threads`
    /// threads), the drive taken at rest a move's time at the model file's top rate plus two
    /// ramps after a target.
    pub fn window_start_mm(
        &self,
        ex: &Experiment,
        pot_mm: &[f64],
        max_mm: f64,
        threads: usize,
    ) -> Option<f64> {
        let (rate, ramp_s) = self.nominal();
        let pot: Vec<f64> = pot_mm
            .iter()
            .zip(&ex.train)
            .map(|(&p, &t)| if t { p } else { f64::NAN })
            .collect();
        scan_window(
            &ex.u,
            &pot,
            self.steps_per_mm,
            max_mm,
            2.0,
            ex.dt_s(0),
            |b| b / rate.max(1.0) + 2.0 * ramp_s,
            threads,
        )
    }

    /// Crest travel \[mm\] at each sample of experiment `x` (before the sample's command acts)
    /// with top rate `rate` [steps/s], ramp time `ramp_s` \[s\] (acceleration `rate / ramp`)
    /// and the positioner's in-position window `band_mm` \[mm\] ([`positioner_targets`]; 0 =
    /// none), for at least the first `need` samples (the replay is causal: a shorter replay is
    /// a prefix of the whole one, to the bit; the vector may be longer than `need`, never
    /// shorter unless the experiment is).
    pub fn crest_mm(
        &self,
        x: usize,
        ex: &Experiment,
        rate: f64,
        ramp_s: f64,
        band_mm: f64,
        need: usize,
    ) -> Arc<Vec<f64>> {
        let key = (x, rate.to_bits(), ramp_s.to_bits(), band_mm.to_bits());
        let need = need.min(ex.len());
        if let Ok(c) = self.cache.lock() {
            if let Some(e) = c.iter().find(|e| e.0 == key && e.1.len() >= need) {
                return e.1.clone();
            }
        }
        let mut p = self.profile;
        p.max_rate_steps_per_s = rate.max(1.0);
        p.acceleration_steps_per_s2 = rate.max(1.0) / ramp_s.max(1e-9);
        let targets = positioner_targets(&ex.u, band_mm * self.steps_per_mm);
        let dt: Vec<f64> = (0..need)
            .map(|k| {
                if k + 1 < ex.len() {
                    ex.t_s[k + 1] - ex.t_s[k]
                } else {
                    0.0
                }
            })
            .collect();
        let mut steps = Vec::with_capacity(need);
        let start = targets.first().copied().unwrap_or(0);
        plant_emulator::replay_reduced(&p, start, &targets[..need], &dt, &mut steps);
        let crest = Arc::new(
            steps
                .iter()
                .map(|&s| s as f64 / self.steps_per_mm)
                .collect::<Vec<f64>>(),
        );
        if let Ok(mut c) = self.cache.lock() {
            // a longer replay of the same drive replaces a shorter one
            c.retain(|e| !(e.0 == key && e.1.len() < need));
            if c.len() >= CACHE {
                c.remove(0);
            }
            c.push((key, crest.clone()));
        }
        crest
    }
}

/// The targets a positioner with an in-position window of `band_steps` takes from the commands
/// `u` \[steps\]: `held = u if |u - held| > b` (a position controller that ignores a new target
/// closer than `b` to the one it holds, so that a stepper does not hunt), starting from the
/// first command. Null: `b = 0` (every command taken). Units: steps. Valid for any `b >= 0`.
/// Source: IEC 61800-7 (drive profiles: the positioning window).
pub fn positioner_targets(u: &[f64], band_steps: f64) -> Vec<i64> {
    let mut held = u.first().map(|v| v.round() as i64).unwrap_or(0);
    u.iter()
        .map(|v| {
            let t = v.round() as i64;
            if (t - held).abs() as f64 > band_steps {
                held = t;
            }
            held
        })
        .collect()
}

/// How well a positioner window of `band_steps` explains the potentiometer `pot_mm` on the
/// whole-step commands `u`: the variance of `pot - held / steps_per_mm` over the samples at
/// which the drive has been at rest for `settle` samples since the last target it took (the
/// offset drops out with the mean). `None` when fewer than a twentieth of the samples are at
/// rest. Cheap (no replay): what [`scan_window`] ranks windows by.
fn window_score(
    u: &[i64],
    pot_mm: &[f64],
    steps_per_mm: f64,
    band_steps: f64,
    settle: usize,
) -> Option<f64> {
    let mut held = *u.first()?;
    let mut since = 0usize;
    let (mut n, mut s1, mut s2) = (0usize, 0.0, 0.0);
    for (k, (&t, &p)) in u.iter().zip(pot_mm).enumerate() {
        // the potentiometer at k reads the crest before command k acts
        if k > 0 && since >= settle && p.is_finite() {
            let d = p - held as f64 / steps_per_mm;
            n += 1;
            s1 += d;
            s2 += d * d;
        }
        if (t - held).abs() as f64 > band_steps {
            held = t;
            since = 0;
        } else {
            since += 1;
        }
    }
    if n < 20 || n * 20 < u.len() {
        return None;
    }
    let m = s1 / n as f64;
    Some(s2 / n as f64 - m * m)
}

/// The positioner window \[mm\] that best explains the potentiometer, scanned over every
/// `resolution_steps` from one resolution up to `max_mm` on `threads` threads: the window's
/// free-run cost is flat almost everywhere and drops only within a few tens of steps of the
/// true window (the held target is a discrete state the free run must reproduce decision for
/// decision), so no gradient finds it and a start must land inside that notch. The drive is
/// taken at rest `settle_s(band)` \[s\] after a target is taken (sample time `dt_s`). `None`
/// when no window leaves enough samples at rest.
#[allow(clippy::too_many_arguments)]
pub fn scan_window(
    u: &[f64],
    pot_mm: &[f64],
    steps_per_mm: f64,
    max_mm: f64,
    resolution_steps: f64,
    dt_s: f64,
    settle_s: impl Fn(f64) -> f64 + Sync,
    threads: usize,
) -> Option<f64> {
    let whole: Vec<i64> = u.iter().map(|v| v.round() as i64).collect();
    let top = (max_mm * steps_per_mm / resolution_steps).floor() as usize;
    let chunks: Vec<(usize, usize)> = (1..=top)
        .step_by(256)
        .map(|a| (a, (a + 255).min(top)))
        .collect();
    let best = crate::par::par_map(&chunks, threads, |&(a, z)| {
        (a..=z)
            .filter_map(|i| {
                let b = i as f64 * resolution_steps;
                let settle = (settle_s(b) / dt_s.max(1e-9)).ceil() as usize + 1;
                window_score(&whole, pot_mm, steps_per_mm, b, settle).map(|s| (b, s))
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
    });
    best.into_iter()
        .flatten()
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(b, _)| b / steps_per_mm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, Normal};

    /// A PI-like command: a slow drift plus a jitter of about a thousand steps a sample.
    fn commands(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|k| {
                let t = k as f64 * 0.1;
                700_000.0 + 40_000.0 * (t / 80.0).sin() + rng.gen_range(-1000.0..1000.0)
            })
            .collect()
    }

    #[test]
    fn the_window_scan_finds_a_positioners_window_from_the_potentiometer_to_the_resolution() {
        let spm = 20_000.0;
        let u = commands(6000, 7);
        let noise = Normal::new(0.0, 0.01).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        for band in [600.0, 3000.0, 7000.0] {
            // the potentiometer reads the held target (the drive at rest at once) plus noise
            let held = positioner_targets(&u, band);
            let mut pot: Vec<f64> = vec![held[0] as f64 / spm];
            pot.extend(held[..held.len() - 1].iter().map(|&h| h as f64 / spm));
            pot.iter_mut().for_each(|p| *p += noise.sample(&mut rng));
            // instrument: the window moves the weir differently from taking every command
            let every = positioner_targets(&u, 0.0);
            assert!(held.iter().zip(&every).filter(|(a, b)| a != b).count() > 1000);
            let found = scan_window(&u, &pot, spm, 1.0, 2.0, 0.1, |_| 0.0, 2).unwrap();
            assert!(
                (found * spm - band).abs() <= 4.0,
                "window {band} steps, found {} steps",
                found * spm
            );
        }
    }

    #[test]
    fn a_window_of_zero_takes_every_command_and_a_window_holds_the_target_within_it() {
        let u = [0.0, 5.0, 9.0, 12.0, 3.0, -8.0];
        assert_eq!(positioner_targets(&u, 0.0), vec![0, 5, 9, 12, 3, -8]);
        assert_eq!(positioner_targets(&u, 10.0), vec![0, 0, 0, 12, 12, -8]);
    }
}
