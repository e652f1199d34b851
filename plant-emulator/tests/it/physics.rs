//! Scenario tests of the assembled plant: equilibrium, full vs reduced drive, the 9 ms current
//! rise, NaN and huge-dt health, end stops.

use crate::common::nominal;
use plant_emulator::stepper::MotorState;
use plant_emulator::{Fidelity, Health, Seconds, Steps};

#[test]
fn equilibrium_holds_levels_for_600_s() {
    for f in [Fidelity::Reduced, Fidelity::Full] {
        let p = nominal().with_fidelity(f);
        let (mut s, hold) = p.equilibrium(33.5, 3).expect("reachable");
        let start = s.level_m().to_vec();
        assert!((start[1] - 0.335).abs() < 1e-7, "{start:?}");
        for _ in 0..6000 {
            let r = p.step(&mut s, hold, Seconds(0.1));
            assert_eq!(r.health, Health::Ok);
            for (a, b) in s.level_m().iter().zip(&start) {
                assert!((a - b).abs() < 1e-6, "{f:?}: {a} vs {b} at {:?}", s.time());
            }
        }
    }
}

#[test]
fn unreachable_level_is_an_error() {
    let p = nominal();
    assert!(p.equilibrium(20.0, 0).is_err());
    assert!(p.equilibrium(50.0, 0).is_err());
    assert!(p.equilibrium(f64::NAN, 0).is_err());
}

/// Paper-like command: sinusoidal crest target of 6.5 mm amplitude, 480 s period, around the
/// equilibrium, then a triangular calibration wave (±5 mm, 60 s period), sampled every 0.1 s.
fn command(hold: Steps, spmm: f64, k: usize) -> Steps {
    let t = k as f64 * 0.1;
    let mm = if t < 480.0 {
        6.5 * (2.0 * std::f64::consts::PI * t / 480.0).sin()
    } else {
        let ph = ((t - 480.0) / 60.0).fract();
        5.0 * (1.0 - 4.0 * (ph - 0.5).abs()).clamp(-1.0, 1.0)
    };
    Steps(hold.0 + (mm * spmm).round() as i64)
}

#[test]
fn full_and_reduced_crest_agree_on_the_paper_command() {
    let red = nominal();
    let full = red.with_fidelity(Fidelity::Full);
    let (mut sr, hold) = red.equilibrium(33.5, 1).expect("eq");
    let (mut sf, _) = full.equilibrium(33.5, 1).expect("eq");
    let mut max_mm: f64 = 0.0;
    let mut max_level_m: f64 = 0.0;
    for k in 0..(600 * 10) {
        let u = command(hold, red.steps_per_mm(), k);
        assert_eq!(red.step(&mut sr, u, Seconds(0.1)).health, Health::Ok);
        assert_eq!(full.step(&mut sf, u, Seconds(0.1)).health, Health::Ok);
        max_mm = max_mm.max((sr.crest_travel_mm() - sf.crest_travel_mm()).abs());
        max_level_m = max_level_m.max((sr.level_m()[1] - sf.level_m()[1]).abs());
    }
    println!("max crest |diff| {max_mm:.6} mm, max lagoon level |diff| {max_level_m:e} m");
    assert!(max_mm < 0.01, "crest differs by {max_mm} mm");
    assert!(max_level_m < 1e-5, "lagoon differs by {max_level_m} m");
}

#[test]
fn phase_current_rises_with_the_9_ms_time_constant() {
    let p = nominal();
    let m = p.motor().expect("the flume has a drive");
    let v = 10.0;
    // Rotor at rest on a detent (th = 0): phase A makes no torque there, so it stays at rest.
    let mut s = MotorState::default();
    let dt = 5e-5;
    for _ in 0..180 {
        m.rk4_open_loop(&mut s, v, 0.0, dt);
    }
    let ratio = s.x[0] / (v / m.resistance_ohm);
    assert!(
        (ratio - 0.632).abs() < 0.02 * 0.632,
        "iA(9 ms)/(V/R) = {ratio}"
    );
    // Only the small reflected load torque acts on the rotor: it moves far less than a microstep.
    assert!(
        s.x[2].abs() < m.angle_rad(0.1),
        "rotor moved {} rad",
        s.x[2]
    );
}

#[test]
fn nan_in_a_scaled_parameter_gives_unhealthy_state_without_panic() {
    let p = nominal();
    let (s0, hold) = p.equilibrium(33.5, 0).expect("eq");
    for (c, f) in [
        ("inlet", "area_m2"),
        ("weir", "discharge_coefficient"),
        ("drive", "resistance_ohm"),
    ] {
        let bad = p.with_scaled_parameter(c, f, f64::NAN).expect("accepted");
        for fid in [Fidelity::Reduced, Fidelity::Full] {
            let bad = bad.with_fidelity(fid);
            let mut s = bad
                .with_fidelity(fid)
                .equilibrium(33.5, 0)
                .map(|x| x.0)
                .unwrap_or_else(|_| {
                    let mut s = p.with_fidelity(fid).equilibrium(33.5, 0).expect("eq").0;
                    // a state from the nominal plant of the same fidelity
                    let _ = &mut s;
                    s
                });
            let r = bad.step(&mut s, hold, Seconds(0.1));
            assert!(
                matches!(r.health, Health::NonFinite { .. }),
                "{c}.{f}: {r:?}"
            );
            let before = s.clone().level_m().to_vec();
            let again = bad.step(&mut s, hold, Seconds(0.1));
            assert_eq!(again.health, r.health, "sticky");
            assert_eq!(s.level_m(), &before[..], "unchanged once unhealthy");
        }
    }
    let _ = s0;
}

#[test]
fn huge_or_nan_dt_gives_unhealthy_state() {
    let p = nominal();
    let (mut s, hold) = p.equilibrium(33.5, 0).expect("eq");
    let r = p.step(&mut s, hold, Seconds(1e12));
    assert!(
        matches!(
            r.health,
            Health::OutOfRange {
                quantity: "dt_s",
                ..
            }
        ),
        "{r:?}"
    );
    let (mut s, _) = p.equilibrium(33.5, 0).expect("eq");
    assert!(matches!(
        p.step(&mut s, hold, Seconds(f64::NAN)).health,
        Health::NonFinite { .. }
    ));
    let (mut s, _) = p.equilibrium(33.5, 0).expect("eq");
    assert!(matches!(
        p.step(&mut s, hold, Seconds(-0.1)).health,
        Health::OutOfRange { .. }
    ));
}

#[test]
fn target_beyond_the_end_stop_stops_there() {
    for f in [Fidelity::Reduced, Fidelity::Full] {
        let p = nominal().with_fidelity(f);
        let (mut s, _) = p.equilibrium(33.5, 0).expect("eq");
        let mut r = p.step(&mut s, Steps(i64::MAX), Seconds(0.1));
        for _ in 0..1200 {
            r = p.step(&mut s, Steps(i64::MAX), Seconds(0.1));
        }
        assert!(r.at_end_stop, "{f:?}");
        assert!(
            s.crest_travel_mm() <= 100.0 + 1e-9,
            "{}",
            s.crest_travel_mm()
        );
        assert!(s.crest_travel_mm() > 99.99, "{}", s.crest_travel_mm());
    }
}

#[test]
fn state_from_another_fidelity_is_reported_not_used() {
    let p = nominal();
    let (mut s, hold) = p.equilibrium(33.5, 0).expect("eq");
    let r = p
        .with_fidelity(Fidelity::Full)
        .step(&mut s, hold, Seconds(0.1));
    assert!(matches!(r.health, Health::OutOfRange { .. }));
}

#[test]
fn truth_and_sensor_channels_are_described() {
    let p = nominal();
    let names: Vec<_> = p.truth_channels().iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "sea.level",
            "lagoon.level",
            "crest.travel",
            "rotor.position",
            "inlet.flow",
            "weir.flow",
            "pump.flow"
        ]
    );
    assert_eq!(p.with_fidelity(Fidelity::Full).truth_channels().len(), 9);
    let units: Vec<_> = p.sensors().iter().map(|c| c.unit).collect();
    assert_eq!(units, ["cm", "cm", "mm"]);
    let (mut s, _) = p.equilibrium(33.5, 9).expect("eq");
    let mut y = [0.0; 3];
    p.sense(&mut s, &mut y);
    assert!(
        (y[0] - 33.5).abs() < 0.06 && (y[2] - 50.35).abs() < 0.06,
        "{y:?}"
    );
}

#[test]
fn the_inlet_orifice_of_the_controlled_probe_is_the_exchange_into_the_lagoon() {
    let plant =
        plant_emulator::load_model(&testkit::repo().join("models/padova-flume.toml")).unwrap();
    let (i, area) = plant.inlet_orifice_of_sensor("probe_inlet").unwrap();
    assert_eq!(plant.truth_channels()[i].name, "inlet.flow");
    assert_eq!(area, 0.05);
    assert!(plant.inlet_orifice_of_sensor("weir_pot").is_none());
    assert!(plant.inlet_orifice_of_sensor("nope").is_none());
}
