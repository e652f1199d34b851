//! The sensors' transport delay (`delay_s` in the model file, `Plant::with_sensor_delay`).

use crate::common::NOMINAL;
use plant_emulator::{parse_model, ModelErrorKind as K, Plant, Seconds, Steps};

fn quiet_plant() -> Plant {
    parse_model(NOMINAL, "models/padova-flume.toml")
        .unwrap()
        .with_scaled_parameter("probe_inlet", "noise_sigma_cm", 0.0)
        .unwrap()
}

/// Readings of probe_inlet every h while the weir steps down 1 mm at t = 0.
fn readings(plant: &Plant, n: usize) -> Vec<f64> {
    let h = Seconds(0.1);
    let (mut st, u0) = plant.equilibrium(33.5, 7).unwrap();
    let mut buf = vec![0.0; plant.sensors().len()];
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        plant.sense(&mut st, &mut buf);
        out.push(buf[0]);
        plant.step(&mut st, Steps(u0.0 - 20_000), h);
    }
    out
}

#[test]
fn delayed_probe_reads_the_undelayed_probe_d_periods_late() {
    let plain = quiet_plant();
    assert_eq!(plain.sensor_delay_s("probe_inlet"), Some(0.0));
    let delayed = plain.with_sensor_delay("probe_inlet", 2.0).unwrap();
    let a = readings(&plain, 600);
    let b = readings(&delayed, 600);
    // The level moves (the test is not vacuous) ...
    assert!((a[599] - a[0]).abs() > 0.02, "{} {}", a[0], a[599]);
    // ... the delayed probe holds the first reading for 2 s, then lags by exactly 20 periods.
    assert!(b[..=20].iter().all(|v| *v == a[0]));
    for k in 20..600 {
        assert_eq!(b[k], a[k - 20], "k = {k}");
    }
    // The other sensors are untouched.
    assert_eq!(delayed.sensor_delay_s("probe_sea"), Some(0.0));
}

#[test]
fn model_file_delay_equals_the_override() {
    let text = NOMINAL.replacen(
        "offset_cm = 0.0               # chosen here: calibrated probe",
        "offset_cm = 0.0\ndelay_s = 1.0",
        1,
    );
    let from_file = parse_model(&text, "m.toml")
        .unwrap()
        .with_scaled_parameter("probe_inlet", "noise_sigma_cm", 0.0)
        .unwrap();
    assert_eq!(from_file.sensor_delay_s("probe_inlet"), Some(1.0));
    let overridden = quiet_plant().with_sensor_delay("probe_inlet", 1.0).unwrap();
    assert_eq!(readings(&from_file, 200), readings(&overridden, 200));
}

#[test]
fn bad_delays_are_rejected_with_the_field_named() {
    let text = NOMINAL.replacen(
        "offset_cm = 0.0               # chosen here: calibrated probe",
        "offset_cm = 0.0\ndelay_s = -1.0",
        1,
    );
    let e = parse_model(&text, "m.toml").expect_err("negative delay");
    assert_eq!(e.kind(), K::InvalidValue, "{e}");
    assert!(e.to_string().contains("delay_s"), "{e}");
    let p = quiet_plant();
    assert!(p.with_sensor_delay("probe_inlet", f64::NAN).is_err());
    assert!(p.with_sensor_delay("probe_inlet", -0.5).is_err());
    let e = p
        .with_sensor_delay("no_such_probe", 1.0)
        .expect_err("unknown");
    assert_eq!(e.kind(), K::UnknownParameter);
}

#[test]
fn probe_resolution_scales_for_plant_variations() {
    // `[[plant.scale]] probe_inlet.resolution_mm`: the reading is a multiple of the scaled step.
    let base = quiet_plant();
    let fine = base
        .with_scaled_parameter("probe_inlet", "resolution_mm", 0.01)
        .unwrap();
    let i = base
        .sensors()
        .iter()
        .position(|s| s.name == "probe_inlet")
        .unwrap();
    let (mut sb, _) = base.equilibrium(33.5012345, 1).unwrap();
    let (mut sf, _) = fine.equilibrium(33.5012345, 1).unwrap();
    let (mut yb, mut yf) = (
        vec![0.0; base.sensors().len()],
        vec![0.0; fine.sensors().len()],
    );
    base.sense(&mut sb, &mut yb);
    fine.sense(&mut sf, &mut yf);
    let steps = |y: f64, q: f64| (y / q - (y / q).round()).abs();
    assert!(steps(yb[i], 0.005) < 1e-6, "{}", yb[i]);
    assert!(steps(yf[i], 0.00005) < 1e-6, "{}", yf[i]);
    assert!(
        steps(yf[i], 0.005) > 1e-3,
        "the fine reading is off the coarse grid: {}",
        yf[i]
    );
    assert!(base
        .with_scaled_parameter("probe_inlet", "resolution_mm", -1.0)
        .is_err());
}
