//! Property tests of the plant (proptest).
//!
//! Tolerances: mass balance to 1e-12 m^3 (rounding only: the update moves volume along elements,
//! so it is exact up to floating point); sub-step halving < 1e-6 m on a 60 s open-loop run.

use crate::common::{nominal, proptest_config, NOMINAL};
use plant_emulator::hydraulics::weir_flow_m3_s;
use plant_emulator::{parse_model, Seconds, Steps};
use proptest::prelude::*;

fn stored_m3(p_areas: &[f64], levels: &[f64]) -> f64 {
    p_areas.iter().zip(levels).map(|(a, h)| a * h).sum()
}

const AREAS: [f64; 2] = [2.0, 25.6];

proptest! {
    #![proptest_config(proptest_config(48))]

    /// Pump inflow minus weir outflow, integrated, equals the change in stored volume, and the
    /// reservoir takes up the difference (whole system conserved).
    #[test]
    fn mass_balance_closes(pump in 0.0f64..2.0, cmds in prop::collection::vec(-40_000i64..40_000, 1..40), level_cm in 31.0f64..36.0) {
        let p = nominal().with_scaled_parameter("pump", "flow_m3_s", pump).expect("scale");
        let base = nominal();
        let (mut s, hold) = base.equilibrium(level_cm, 1).expect("eq");
        let v0 = stored_m3(&AREAS, s.level_m());
        let r0 = s.reservoir_volume_m3()[0];
        for c in &cmds {
            let r = p.step(&mut s, Steps(hold.0 + c), Seconds(0.5));
            prop_assert!(r.health == plant_emulator::Health::Ok);
        }
        let moved = s.transferred_m3(); // inlet, weir, pump
        let dv = stored_m3(&AREAS, s.level_m()) - v0;
        prop_assert!((dv - (moved[2] - moved[1])).abs() < 1e-12, "dv {} vs {}", dv, moved[2] - moved[1]);
        let dr = s.reservoir_volume_m3()[0] - r0;
        prop_assert!((dv + dr).abs() < 1e-12, "total changed by {}", dv + dr);
        prop_assert!(s.level_m().iter().all(|h| *h >= 0.0));
    }

    /// Weir flow is monotone non-decreasing in the head.
    #[test]
    fn weir_flow_monotone_in_head(crest in 0.0f64..0.5, a in -0.1f64..0.2, b in -0.1f64..0.2) {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        prop_assert!(weir_flow_m3_s(0.42, 0.5, crest + lo, crest) <= weir_flow_m3_s(0.42, 0.5, crest + hi, crest));
    }

    /// In the reduced model the crest travel is exactly the rotor steps over steps_per_mm.
    #[test]
    fn crest_travel_is_rotor_steps_over_steps_per_mm(cmds in prop::collection::vec(-2_100_000i64..2_100_000, 1..30), dt in 0.001f64..0.7) {
        let p = nominal();
        let (mut s, _) = p.equilibrium(33.5, 2).expect("eq");
        let mut t = vec![0.0; p.truth_channels().len()];
        for c in &cmds {
            p.step(&mut s, Steps(*c), Seconds(dt));
            p.truth(&s, &mut t);
            prop_assert_eq!(t[2], t[3] / p.steps_per_mm());
            prop_assert_eq!(t[3].fract(), 0.0);
            let (lo, hi) = p.travel_limits();
            prop_assert!(t[3] >= lo.0 as f64 && t[3] <= hi.0 as f64);
        }
    }

    /// Same seed: bit-identical sense() sequence and state.
    #[test]
    fn deterministic_for_a_seed(seed in any::<u64>(), cmds in prop::collection::vec(-20_000i64..20_000, 1..20)) {
        let p = nominal();
        let run = || {
            let (mut s, hold) = p.equilibrium(33.5, seed).expect("eq");
            let mut y = vec![0.0; 3];
            let mut out = Vec::new();
            for c in &cmds {
                p.step(&mut s, Steps(hold.0 + c), Seconds(0.1));
                p.sense(&mut s, &mut y);
                out.extend(y.iter().map(|v| v.to_bits()));
            }
            (out, s.level_m().iter().map(|v| v.to_bits()).collect::<Vec<_>>(), s.crest_travel_mm().to_bits())
        };
        prop_assert_eq!(run(), run());
    }
}

/// A volume emptied by a pump that draws from it: the level stops at 0, never below, and the
/// water the pump moves is exactly what the volume held.
#[test]
fn drained_volume_never_goes_negative() {
    let text = NOMINAL.replacen(
        "from = \"reservoir\"\nto = \"sea\"",
        "from = \"lagoon\"\nto = \"reservoir\"",
        1,
    );
    assert_ne!(text, NOMINAL);
    let p = parse_model(&text, "drain")
        .expect("drain model")
        .with_scaled_parameter("pump", "flow_m3_s", 5.0)
        .expect("scale");
    let mut s = p.initial_state(0);
    // Fill the lagoon a little by hand through the equilibrium of the nominal plant.
    let (mut s2, _) = nominal().equilibrium(31.0, 0).expect("eq");
    std::mem::swap(&mut s, &mut s2);
    let total0 = stored_m3(&AREAS, s.level_m()) + s.reservoir_volume_m3()[0];
    for _ in 0..20_000 {
        let r = p.step(&mut s, Steps(0), Seconds(0.1));
        assert_eq!(r.health, plant_emulator::Health::Ok);
        assert!(s.level_m().iter().all(|h| *h >= 0.0), "{:?}", s.level_m());
    }
    assert_eq!(s.level_m()[1], 0.0, "lagoon drained");
    let total = stored_m3(&AREAS, s.level_m()) + s.reservoir_volume_m3()[0];
    assert!((total - total0).abs() < 1e-9, "{total} vs {total0}");
}

/// Pump off: volumes drain over the weir toward the crest, never below zero.
#[test]
fn pump_off_drains_to_the_crest_not_below() {
    let p = nominal()
        .with_scaled_parameter("pump", "flow_m3_s", 0.0)
        .expect("scale");
    let (mut s, hold) = nominal().equilibrium(33.5, 0).expect("eq");
    for _ in 0..6000 {
        p.step(&mut s, hold, Seconds(0.1));
    }
    let crest_m = 0.25 + s.crest_travel_mm() * 1e-3;
    assert!(
        s.level_m()
            .iter()
            .all(|h| *h >= crest_m - 1e-9 && *h >= 0.0),
        "{:?}",
        s.level_m()
    );
}

/// Halving the hydraulic sub-step changes a 60 s open-loop trajectory by less than 1e-6 m.
#[test]
fn halving_the_substep_changes_a_60_s_run_little() {
    let coarse = nominal();
    let fine_text = NOMINAL.replacen("max_substep_s = 0.01", "max_substep_s = 0.005", 1);
    let fine = parse_model(&fine_text, "fine").expect("fine");
    let (mut a, hold) = coarse.equilibrium(33.5, 0).expect("eq");
    let (mut b, _) = fine.equilibrium(33.5, 0).expect("eq");
    let mut worst: f64 = 0.0;
    for k in 0..600 {
        let u = Steps(
            hold.0 + ((k as f64 * 0.1 / 20.0 * std::f64::consts::TAU).sin() * 100_000.0) as i64,
        );
        coarse.step(&mut a, u, Seconds(0.1));
        fine.step(&mut b, u, Seconds(0.1));
        for (x, y) in a.level_m().iter().zip(b.level_m()) {
            worst = worst.max((x - y).abs());
        }
    }
    println!("sub-step halving: max level difference {worst:e} m");
    assert!(worst < 1e-6, "{worst}");
}
