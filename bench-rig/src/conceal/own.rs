//! Concealed-effect recordings of the flume: the PI of `scenarios/paper-sinusoid.toml`
//! (kp = 150e3 step/cm, ti = 7 s, h = 0.1 s) tracks the paper's sinusoid (33.5 cm +- 0.75 cm,
//! 480 s) in closed loop around `plant_emulator`'s drive (reduced fidelity, stepped at 10 ms) and
//! the flume hydraulics of [`diagnosis::flume`] at 10 ms RK4 steps, with calibratable drift of the
//! discharge coefficient, the exchange area and the pump flow, sensor noise and quantisation as
//! in the model file (probe 0.01 cm, 0.05 mm; potentiometer 0.01 mm, 0.01 mm), and at most one
//! hidden effect. Seeded: the same case gives the same recording.

use controller::pi::{Pi, PiGains};
use controller::{ActuatorLimits, Controller, RefSample, Seconds, Steps};
use plant_emulator::hydraulics::orifice_flow_m3_s;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use diagnosis::flume::{self, FlumeConsts, FlumeEffects, FlumeState};
use diagnosis::DiagnoseError;

/// One case of the suite.
#[derive(Clone, Debug)]
pub struct Case {
    /// Name, e.g. `backlash`.
    pub name: String,
    /// The hidden effect (all-null for a case with none).
    pub hidden: FlumeEffects,
    /// Relative drift of (discharge coefficient, inlet area, pump flow).
    pub drift: [f64; 3],
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Length \[s\].
    pub duration_s: f64,
}

pub use super::recording::Recording;

fn quantise(x: f64, q: f64) -> f64 {
    (x / q).round() * q
}

/// Sea level \[m\] at which the pump balances the weir (and spill) for a crest height, by
/// bisection.
fn equilibrium_sea_m(c: &FlumeConsts, e: &FlumeEffects, crest_m: f64) -> f64 {
    let (mut lo, mut hi) = (crest_m, crest_m + 0.3);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        let s = FlumeState {
            sea_m: mid,
            lagoon_m: mid,
            inlet_m3_s: 0.0,
        };
        let mut tmp = s;
        flume::step(c, e, &mut tmp, crest_m, crest_m, 1e-3);
        if tmp.sea_m > s.sea_m {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Generate the closed-loop recording of `case` on the plant-emulator model `model_text`.
pub fn generate(model_text: &str, case: &Case) -> Result<Recording, DiagnoseError> {
    let bad = |d: String| DiagnoseError::Model {
        path: "generator model".into(),
        detail: d,
    };
    let plant = plant_emulator::parse_model(model_text, "generator model")
        .map_err(|e| bad(e.to_string()))?;
    let mut c =
        flume::consts_from_model(model_text).ok_or_else(|| bad("not a flume model".into()))?;
    c.discharge_coefficient *= 1.0 + case.drift[0];
    c.inlet_area_m2 *= 1.0 + case.drift[1];
    c.pump_flow_m3_s *= 1.0 + case.drift[2];
    let e = case.hidden;
    let (mut ps, hold) = plant
        .equilibrium(33.5, case.seed)
        .map_err(|e| bad(e.to_string()))?;
    let (min, max) = plant.travel_limits();
    let limits = ActuatorLimits {
        min,
        max,
        max_rate_steps_per_s: plant.max_step_rate_steps_per_s(),
    };
    let mut pi = Pi::new(
        PiGains {
            kp_steps_per_cm: 150e3,
            ti_s: 7.0,
        },
        limits,
    )
    .map_err(|e| bad(format!("{e:?}")))?;
    let crest0_mm = ps.crest_travel_mm();
    let sea0 = equilibrium_sea_m(&c, &e, c.crest_at_zero_m + crest0_mm * 1e-3);
    let mut st = FlumeState {
        sea_m: sea0,
        lagoon_m: sea0,
        inlet_m3_s: 0.0,
    };
    st.inlet_m3_s = orifice_flow_m3_s(c.inlet_area_m2, 0.0, c.laminar_head_m);
    pi.reset(hold, sea0 * 100.0);
    let mut rng = ChaCha8Rng::seed_from_u64(case.seed);
    let noise = Normal::new(0.0, 1.0).map_err(|e| bad(e.to_string()))?;
    let h = 0.1;
    let n = (case.duration_s / h).round() as usize;
    let mut rec = Recording {
        t_s: Vec::with_capacity(n),
        u_steps: Vec::new(),
        probe_inlet_cm: Vec::new(),
        weir_pot_mm: Vec::new(),
        probe_sea_cm: Vec::new(),
    };
    let delay_n = (e.delay_s / h).round() as usize;
    let mut queue: std::collections::VecDeque<Steps> = std::iter::repeat_n(hold, delay_n).collect();
    // backlash on the crest: play of width b between the screw (drive travel) and the weir
    let mut weir_mm = crest0_mm;
    let (mut prev_raw, mut motor_mm, mut dz_rest) = (crest0_mm, crest0_mm, crest0_mm);
    let mut seiche = e.seiche;
    let mut qw_prev = flume::weir_q(&c, &e, sea0, c.crest_at_zero_m + crest0_mm * 1e-3);
    let mut lag_cm = sea0 * 100.0;
    let lag_a = if e.probe_lag_s > 0.0 {
        (-h / e.probe_lag_s).exp()
    } else {
        0.0
    };
    for k in 0..n {
        let t = k as f64 * h;
        let w = 2.0 * std::f64::consts::PI / 480.0;
        let r = RefSample {
            y_cm: 33.5 + 0.75 * (w * t).sin(),
            dy_cm_per_s: 0.75 * w * (w * t).cos(),
        };
        lag_cm = lag_a * lag_cm + (1.0 - lag_a) * st.lagoon_m * 100.0;
        let mut y = lag_cm + e.probe_offset_cm + 0.01 * noise.sample(&mut rng);
        if e.probe_max_cm > 0.0 {
            y = y.min(e.probe_max_cm);
        }
        let y = quantise(y, 0.005);
        let pot = quantise(weir_mm + 0.01 * noise.sample(&mut rng), 0.01);
        let sea = quantise(
            (st.sea_m + seiche.z_m) * 100.0 + 0.01 * noise.sample(&mut rng),
            0.005,
        );
        let out = pi.update(y, r, Seconds(h));
        rec.t_s.push(t);
        rec.u_steps.push(out.u.0 as f64);
        rec.probe_inlet_cm.push(y);
        rec.weir_pot_mm.push(pot);
        rec.probe_sea_cm.push(sea);
        queue.push_back(out.u);
        let target = queue.pop_front().unwrap_or(out.u);
        for _ in 0..10 {
            let rep = plant.step(&mut ps, target, Seconds(0.01));
            if rep.health != plant_emulator::Health::Ok {
                return Err(bad(format!(
                    "drive unhealthy at t = {t} s: {:?}",
                    rep.health
                )));
            }
            // drive train as in `flume::crest_effects`: missed steps, dead zone, backlash
            let raw = ps.crest_travel_mm();
            let d = raw - prev_raw;
            prev_raw = raw;
            let lim = e.missed_above_mm_s * 0.01;
            motor_mm += if lim > 0.0 { d.clamp(-lim, lim) } else { d };
            if (motor_mm - dz_rest).abs() > e.dead_zone_mm {
                dz_rest = motor_mm;
            }
            let screw = dz_rest;
            let half = 0.5 * e.backlash_mm;
            let prev = weir_mm;
            if screw > weir_mm + half {
                weir_mm = screw - half;
            } else if screw < weir_mm - half {
                weir_mm = screw + half;
            }
            flume::step(
                &c,
                &e,
                &mut st,
                c.crest_at_zero_m + prev * 1e-3,
                c.crest_at_zero_m + weir_mm * 1e-3,
                0.01,
            );
            let qw = flume::weir_q(&c, &e, st.sea_m, c.crest_at_zero_m + weir_mm * 1e-3);
            seiche.step((qw - qw_prev) / 0.01, 0.01);
            qw_prev = qw;
        }
        if !(st.sea_m.is_finite() && st.lagoon_m.is_finite()) {
            return Err(bad(format!("hydraulics non-finite at t = {t} s")));
        }
    }
    Ok(rec)
}

/// How large a case's hidden effect is, in units of each channel's noise: the RMS of the
/// difference between the case's recording and the same case (same seed, same drift) with
/// nothing hidden, per channel (inlet probe, weir potentiometer, sea probe), divided by the
/// channel's noise standard deviation (0.01 cm, 0.01 mm, 0.01 cm). Closed loop: the controller
/// reacts to the effect, so this is the effect's footprint on what is recorded.
pub fn signature_in_noise_units(model_text: &str, case: &Case) -> Result<[f64; 3], DiagnoseError> {
    let with = generate(model_text, case)?;
    let mut plain = case.clone();
    plain.hidden = FlumeEffects::default();
    let without = generate(model_text, &plain)?;
    let rms = |a: &[f64], b: &[f64]| {
        let n = a.len().min(b.len()).max(1) as f64;
        (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n).sqrt()
    };
    Ok([
        rms(&with.probe_inlet_cm, &without.probe_inlet_cm) / 0.01,
        rms(&with.weir_pot_mm, &without.weir_pot_mm) / 0.01,
        rms(&with.probe_sea_cm, &without.probe_sea_cm) / 0.01,
    ])
}

/// The suite: thirteen hidden effects at about the noise level and three without, each with its own
/// parameter drift (a few per cent) and seed.
pub fn suite(duration_s: f64) -> Vec<Case> {
    let none = FlumeEffects::default();
    let mk = |name: &str, hidden: FlumeEffects, drift: [f64; 3], seed: u64| Case {
        name: name.into(),
        hidden,
        drift,
        seed,
        duration_s,
    };
    vec![
        mk(
            "backlash",
            FlumeEffects {
                backlash_mm: 0.04,
                ..none
            },
            [0.03, -0.02, 0.02],
            11,
        ),
        mk(
            "transport delay",
            FlumeEffects {
                delay_s: 0.5,
                ..none
            },
            [-0.02, 0.03, -0.01],
            12,
        ),
        mk(
            "sensor offset",
            FlumeEffects {
                probe_offset_cm: 0.03,
                ..none
            },
            [0.02, 0.02, -0.03],
            13,
        ),
        mk(
            "sensor lag",
            FlumeEffects {
                probe_lag_s: 2.0,
                ..none
            },
            [-0.03, -0.02, 0.02],
            14,
        ),
        mk(
            "sensor saturation",
            FlumeEffects {
                probe_max_cm: 34.24,
                ..none
            },
            [0.01, 0.03, 0.01],
            15,
        ),
        mk(
            "spill",
            FlumeEffects {
                spill: (0.340, 0.2),
                ..none
            },
            [0.02, -0.03, 0.03],
            16,
        ),
        mk(
            "leakage",
            FlumeEffects {
                leak_m2_per_s: 1e-3,
                ..none
            },
            [-0.02, 0.02, 0.02],
            17,
        ),
        mk(
            "pump curve",
            FlumeEffects {
                pump_beta_per_m: 3.0,
                ..none
            },
            [0.03, 0.01, -0.02],
            18,
        ),
        mk(
            "head-dependent Cd",
            FlumeEffects {
                cd_gamma: 0.15,
                ..none
            },
            [-0.01, -0.03, 0.03],
            19,
        ),
        mk(
            "inlet inertia",
            FlumeEffects {
                inlet_column_m: 4.0,
                ..none
            },
            [0.02, 0.02, 0.01],
            20,
        ),
        mk(
            "dead zone",
            FlumeEffects {
                dead_zone_mm: 0.04,
                ..none
            },
            [-0.03, 0.01, 0.02],
            24,
        ),
        mk(
            "missed steps",
            FlumeEffects {
                missed_above_mm_s: 0.95,
                ..none
            },
            [0.02, -0.02, -0.02],
            25,
        ),
        mk(
            "seiche",
            FlumeEffects {
                seiche: flume::Seiche {
                    kappa_per_m2: 2.0,
                    period_s: 4.4,
                    zeta: 0.05,
                    ..flume::Seiche::default()
                },
                ..none
            },
            [0.01, -0.02, 0.03],
            26,
        ),
        mk("none", none, [0.03, -0.03, 0.02], 21),
        mk("none", none, [-0.02, 0.03, -0.03], 22),
        mk("none", none, [0.01, 0.02, 0.03], 23),
    ]
}
