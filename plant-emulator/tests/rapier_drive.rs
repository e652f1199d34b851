//! The rapier3d multibody weir drive (feature `rapier`) against the lumped drive, fed the same
//! commands: those of closed-loop runs of the paper scenarios on the lumped plant (the paper's
//! Table 3 PI, sinusoid and the M2+M4 ebb and flood tides). See docs/physics-cross-check.md.
//!
//! Tolerances: the multibody chain adds the backlash `b` (0.05 mm, chosen), on whose low end the
//! weight keeps the carriage, and the stepper's compliance (nm); so it must equal the lumped
//! crest minus `b/2` within 1 um, in every direction of motion.

mod common;

use common::{closed_loop, diff, full_crest, DT};
use controller::reference::{M2M4Tide, Reference, Sinusoid};
use plant_emulator::rapier_drive::{
    trajectory_digest, RapierDrive, RapierDriveError, RapierDriveParams,
};
use plant_emulator::{parse_model, Plant, Steps};

const NOMINAL: &str = include_str!("../../models/padova-flume.toml");
const BACKLASH_MM: f64 = 0.05;
/// Compliance and integration allowance, mm (1 um).
const EPS_MM: f64 = 1e-3;

fn nominal() -> Plant {
    parse_model(NOMINAL, "padova-flume.toml").expect("nominal model")
}

fn rapier(p: &Plant, params: RapierDriveParams, hold: Steps, us: &[Steps]) -> Vec<f64> {
    let mut d = RapierDrive::new(p, params, hold).expect("drive");
    d.follow(us, DT.0).expect("follow")
}

#[test]
fn multibody_drive_is_the_lumped_drive_less_half_the_backlash_on_paper_scenarios() {
    let p = nominal();
    let params = RapierDriveParams::from_plant(&p, BACKLASH_MM).expect("the flume has a drive");
    let sinusoid = Sinusoid::new(33.5, 0.75, 480.0, 0.0).expect("ref");
    let ebb = M2M4Tide::ebb(33.5, 1.5, 480.0, 0.15).expect("ref");
    let flood = M2M4Tide::flood(33.5, 1.5, 480.0, 0.15).expect("ref");
    let cases: [(&str, &dyn Reference); 3] =
        [("sinusoid", &sinusoid), ("ebb", &ebb), ("flood", &flood)];
    for (name, r) in cases {
        let (hold, us, reduced) = closed_loop(&p, r, 480.0);
        let full = full_crest(&p, &us);
        let mb = rapier(&p, params, hold, &us);
        let swing = reduced.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v))
            - reduced.iter().fold(f64::INFINITY, |m, &v| m.min(v));
        assert!(
            swing > 10.0,
            "{name}: the crest must move (swing {swing} mm)"
        );
        let (max_red, rms_red) = diff(&mb, &reduced);
        let (max_full, _) = diff(&mb, &full);
        let low_end: Vec<f64> = reduced.iter().map(|x| x - 0.5 * BACKLASH_MM).collect();
        let (max_low, _) = diff(&mb, &low_end);
        assert!(
            max_red <= 0.5 * BACKLASH_MM + EPS_MM,
            "{name}: vs reduced {max_red} mm"
        );
        assert!(
            rms_red <= 0.5 * BACKLASH_MM + EPS_MM,
            "{name}: rms vs reduced {rms_red} mm"
        );
        assert!(
            max_full <= 0.5 * BACKLASH_MM + EPS_MM,
            "{name}: vs full {max_full} mm"
        );
        assert!(max_low <= EPS_MM, "{name}: vs reduced - b/2 {max_low} mm");
    }
}

/// A 120 s run of the paper sinusoid: the multibody trajectory, quantised to nm, has this
/// digest (rapier3d-f64 0.36, 1 ms step). A change in rapier, the reflection or the pulse
/// generator shows here first.
#[test]
fn multibody_sinusoid_trajectory_digest_is_pinned() {
    let p = nominal();
    let sinusoid = Sinusoid::new(33.5, 0.75, 480.0, 0.0).expect("ref");
    let (hold, us, _) = closed_loop(&p, &sinusoid, 120.0);
    let params = RapierDriveParams::from_plant(&p, BACKLASH_MM).expect("the flume has a drive");
    let a = rapier(&p, params, hold, &us);
    let b = rapier(&p, params, hold, &us);
    assert_eq!(
        trajectory_digest(&a),
        trajectory_digest(&b),
        "not repeatable"
    );
    assert_eq!(
        trajectory_digest(&a),
        0xd00e_22f5_7241_8ee5,
        "digest {:#018x}",
        trajectory_digest(&a)
    );
}

/// With no backlash the chain follows the pulses to within the stepper's compliance.
#[test]
fn without_backlash_the_multibody_drive_follows_the_lumped_drive_within_a_micrometre() {
    let p = nominal();
    let ebb = M2M4Tide::ebb(33.5, 1.5, 480.0, 0.15).expect("ref");
    let (hold, us, reduced) = closed_loop(&p, &ebb, 120.0);
    let mb = rapier(
        &p,
        RapierDriveParams::from_plant(&p, 0.0).expect("the flume has a drive"),
        hold,
        &us,
    );
    let (m, _) = diff(&mb, &reduced);
    assert!(m <= EPS_MM, "{m} mm");
}

/// The end stop holds the chain against the motor, which saturates at its pull-out force (here
/// the stop is set inside the pulse generator's range so the motor pushes on).
#[test]
fn end_stop_holds_the_carriage_against_the_capped_motor() {
    let p = nominal();
    let (_, hold) = p.equilibrium(33.5, 7).expect("eq");
    let x_hold_mm = hold.0 as f64 / p.steps_per_mm();
    let stop_m = (x_hold_mm + 0.5) * 1e-3;
    let mut params = RapierDriveParams::from_plant(&p, BACKLASH_MM).expect("the flume has a drive");
    params.travel_limits_m[1] = stop_m;
    let mut d = RapierDrive::new(&p, params, hold).expect("drive");
    let up = Steps(hold.0 + (2.0 * p.steps_per_mm()) as i64);
    let x = d.follow(&[up; 40], DT.0).expect("follow");
    let last = *x.last().expect("samples");
    let rotor = d.rotor_travel_mm();
    assert!(
        (rotor - stop_m * 1e3).abs() <= EPS_MM,
        "rotor {rotor} mm, stop {} mm",
        stop_m * 1e3
    );
    assert!(
        (last - (stop_m * 1e3 - 0.5 * BACKLASH_MM)).abs() <= EPS_MM,
        "carriage {last} mm"
    );
    assert!(
        d.commanded_steps() == up.0,
        "the pulses went on to the target"
    );
}

/// A motor whose pull-out force is below the load plus friction cannot raise the weir.
#[test]
fn a_motor_weaker_than_the_load_stalls() {
    let p = nominal();
    let (_, hold) = p.equilibrium(33.5, 7).expect("eq");
    let nominal_params =
        RapierDriveParams::from_plant(&p, BACKLASH_MM).expect("the flume has a drive");
    let params = RapierDriveParams {
        pull_out_force_n: 0.5 * (nominal_params.load_force_n + nominal_params.friction_force_n),
        ..nominal_params
    };
    let x0 = hold.0 as f64 / p.steps_per_mm();
    let up = Steps(hold.0 + p.steps_per_mm() as i64);
    let mut d = RapierDrive::new(&p, params, hold).expect("drive");
    let x = d.follow(&[up; 20], DT.0).expect("follow");
    let moved = x.last().expect("samples") - x0;
    assert!(
        moved.abs() < 0.1,
        "stalled motor moved the weir {moved} mm of 1 mm"
    );
    let mut strong = RapierDrive::new(&p, nominal_params, hold).expect("drive");
    let x = strong.follow(&[up; 20], DT.0).expect("follow");
    let moved = x.last().expect("samples") - x0;
    assert!(
        (moved - 1.0).abs() <= 0.5 * BACKLASH_MM + EPS_MM,
        "nominal motor moved {moved} mm"
    );
}

#[test]
fn bad_parameters_are_errors_not_panics() {
    let p = nominal();
    let (_, hold) = p.equilibrium(33.5, 7).expect("eq");
    let ok = RapierDriveParams::from_plant(&p, BACKLASH_MM).expect("the flume has a drive");
    let bad = [
        RapierDriveParams {
            rotor_mass_kg: f64::NAN,
            ..ok
        },
        RapierDriveParams {
            stiffness_n_per_m: 0.0,
            ..ok
        },
        RapierDriveParams {
            backlash_m: -1.0,
            ..ok
        },
        RapierDriveParams {
            travel_limits_m: [0.1, 0.0],
            ..ok
        },
    ];
    for b in bad {
        assert!(
            matches!(
                RapierDrive::new(&p, b, hold),
                Err(RapierDriveError::Parameter(_))
            ),
            "{b:?}"
        );
    }
    let mut d = RapierDrive::new(&p, ok, hold).expect("drive");
    assert!(matches!(
        d.follow(&[hold], 0.00015),
        Err(RapierDriveError::Period { .. })
    ));
}

/// Regression (CI of stop 22): the drive became optional (a rig without a `[drive]`), and the
/// cross-check read `plant.drive` as if it were always there. A driveless rig is an error.
#[test]
fn a_rig_without_a_drive_has_no_multibody_drive_and_says_so() {
    let tank = parse_model(
        include_str!("../../models/draining-tank.toml"),
        "draining-tank.toml",
    )
    .expect("draining tank");
    assert_eq!(
        RapierDriveParams::from_plant(&tank, BACKLASH_MM).unwrap_err(),
        RapierDriveError::NoDrive
    );
    let ok = RapierDriveParams::from_plant(&nominal(), BACKLASH_MM).expect("the flume has one");
    assert!(matches!(
        RapierDrive::new(&tank, ok, Steps(0)),
        Err(RapierDriveError::NoDrive)
    ));
}
