//! The Saint-Venant channel against the default two-volume sea basin: they agree in the slow
//! limit, and at short periods the channel shows what the lumped model cannot (a propagation
//! delay, the basin's seiche). See docs/physics-cross-check.md.

use crate::common::{nominal, NOMINAL};
use plant_emulator::hydraulics::G_M_S2;
use plant_emulator::parse_model;
use plant_emulator::saint_venant::{SaintVenantBasin, SaintVenantConfig, SeaModelError};
use plant_emulator::sea_response::{crest_forced_run, inlet_response, SeaModel};

fn sv() -> SeaModel {
    SeaModel::SaintVenant(SaintVenantConfig::default())
}

/// Crest amplitude of the paper's 0.75 cm tide (the level follows the crest at long periods).
const CREST_AMPLITUDE_M: f64 = 0.0075;

/// Slow limit: with the crest forced at tidal periods, the channel's weir and inlet levels track
/// the two volumes' within the probe noise (0.1 mm, 1 sigma), over whole runs.
#[test]
fn slow_limit_levels_agree_with_two_volume_within_probe_noise() {
    let p = nominal();
    for period_s in [480.0, 1800.0] {
        let dur = 2.0 * period_s;
        let a = crest_forced_run(
            &p,
            SeaModel::TwoVolume,
            33.5,
            CREST_AMPLITUDE_M,
            period_s,
            period_s,
            dur,
            1.0,
        )
        .expect("two-volume run");
        let b = crest_forced_run(
            &p,
            sv(),
            33.5,
            CREST_AMPLITUDE_M,
            period_s,
            period_s,
            dur,
            1.0,
        )
        .expect("channel run");
        let max_diff = |x: &[f64], y: &[f64]| {
            x.iter()
                .zip(y)
                .fold(0.0_f64, |m, (u, v)| m.max((u - v).abs()))
        };
        let d_in = max_diff(&a.inlet_level_m, &b.inlet_level_m);
        let d_weir = max_diff(&a.weir_level_m, &b.weir_level_m);
        let swing = a
            .inlet_level_m
            .iter()
            .fold(f64::NEG_INFINITY, |m, &v| m.max(v))
            - a.inlet_level_m.iter().fold(f64::INFINITY, |m, &v| m.min(v));
        assert!(
            swing > 5e-3,
            "the forcing must move the level (swing {swing} m)"
        );
        assert!(
            d_in < 1e-4,
            "T {period_s} s: inlet levels differ by {d_in} m"
        );
        assert!(
            d_weir < 1e-4,
            "T {period_s} s: weir levels differ by {d_weir} m"
        );
    }
}

/// Wave speed of the channel at the 33.5 cm mean level, m/s.
fn wave_speed_m_s() -> f64 {
    (G_M_S2 * 0.335).sqrt()
}

/// The channel has the seiche of a closed basin, which the two volumes cannot have: the inlet
/// amplitude peaks between the fundamental period of the basin beyond the panels (panels shut,
/// `2 (Ls + Ll - L1) / c`) and that of the whole flume (panels open, `2 (Ls + Ll) / c`).
#[test]
fn channel_resonates_between_the_shut_and_open_panel_seiche_periods() {
    let p = nominal();
    let basin = SaintVenantBasin::from_plant(&p, SaintVenantConfig::default()).expect("basin");
    let [l1, l2, l3] = basin.section_lengths_m();
    let (t_shut, t_open) = (
        2.0 * (l2 + l3) / wave_speed_m_s(),
        2.0 * (l1 + l2 + l3) / wave_speed_m_s(),
    );
    let mut best = (0.0, 0.0);
    let mut lumped_prev = 0.0;
    let mut t = 5.0;
    while t <= 10.0 {
        let r = inlet_response(&p, sv(), CREST_AMPLITUDE_M, t, 24).expect("response");
        if r.inlet_amplitude_m > best.1 {
            best = (t, r.inlet_amplitude_m);
        }
        let lumped =
            inlet_response(&p, SeaModel::TwoVolume, CREST_AMPLITUDE_M, t, 24).expect("response");
        // The two volumes are a low-pass: the inlet amplitude only grows with the period.
        assert!(
            lumped.inlet_amplitude_m > lumped_prev,
            "two volumes resonate? {lumped:?}"
        );
        lumped_prev = lumped.inlet_amplitude_m;
        t += 0.125;
    }
    assert!(
        best.0 >= t_shut - 0.125 && best.0 <= t_open + 0.125,
        "peak at {} s, expected in [{t_shut}, {t_open}] s",
        best.0
    );
    assert!(
        best.1
            > 5.0
                * inlet_response(&p, sv(), CREST_AMPLITUDE_M, 15.0, 24)
                    .expect("r")
                    .inlet_amplitude_m
    );
}

/// At tidal periods the two models give the same inlet/weir amplitude ratio (within 0.1 %), but
/// the channel delays the inlet more (the travel of the long wave the lumped model lacks); at
/// short periods the two part: the amplitude ratios differ by more than 20 % at 10 s.
#[test]
fn channel_adds_delay_at_tidal_periods_and_parts_at_short_ones() {
    let p = nominal();
    for period_s in [480.0, 960.0] {
        let a =
            inlet_response(&p, SeaModel::TwoVolume, CREST_AMPLITUDE_M, period_s, 6).expect("2v");
        let b = inlet_response(&p, sv(), CREST_AMPLITUDE_M, period_s, 6).expect("sv");
        assert!(
            (a.amplitude_ratio - b.amplitude_ratio).abs() < 1e-3,
            "{a:?} {b:?}"
        );
        assert!(
            b.lag_s > a.lag_s + 0.2,
            "channel delay {} s vs lumped {} s",
            b.lag_s,
            a.lag_s
        );
        assert!(
            b.lag_s < 2.0 * (1.6 / wave_speed_m_s()) + a.lag_s,
            "delay {} s too long",
            b.lag_s
        );
    }
    let a = inlet_response(&p, SeaModel::TwoVolume, CREST_AMPLITUDE_M, 10.0, 24).expect("2v");
    let b = inlet_response(&p, sv(), CREST_AMPLITUDE_M, 10.0, 24).expect("sv");
    assert!(
        (a.amplitude_ratio - b.amplitude_ratio).abs() > 0.2 * a.amplitude_ratio,
        "{a:?} {b:?}"
    );
}

/// The channel is laid out from the plant's areas, so it stores exactly the two volumes' water.
#[test]
fn channel_geometry_matches_the_two_volume_areas() {
    let p = nominal();
    let basin = SaintVenantBasin::from_plant(&p, SaintVenantConfig::default()).expect("basin");
    let [l1, l2, l3] = basin.section_lengths_m();
    assert!(
        (l1 - 0.5).abs() < 1e-12 && (l2 - 1.1).abs() < 1e-12 && (l3 - 5.3).abs() < 1e-12,
        "{l1} {l2} {l3}"
    );
    let s = basin.state_at_rest(0.335, 0.0);
    assert!((basin.volume_m3(&s) - (2.0 + 25.6) * 0.335).abs() < 1e-12);
    assert_eq!(basin.cells(), 16);
    assert_eq!(basin.inlet_cell(), 5);
}

/// Bad input: a model that is not the two-volume flume, bad discretisation, non-finite time
/// step: typed errors or a refused step, never a panic.
#[test]
fn bad_input_is_an_error_not_a_panic() {
    let three = NOMINAL.replace(
        "[[orifice]]",
        "[[volume]]\nname = \"extra\"\narea_m2 = 1.0\nmax_level_m = 0.6\n\n[[orifice]]",
    );
    let p3 = parse_model(&three, "three.toml").expect("three-volume model");
    assert!(matches!(
        SaintVenantBasin::from_plant(&p3, SaintVenantConfig::default()),
        Err(SeaModelError::NotTwoVolume(_))
    ));
    let p = nominal();
    let bad = [
        SaintVenantConfig {
            cells_sea: 0,
            ..SaintVenantConfig::default()
        },
        SaintVenantConfig {
            cfl: 2.0,
            ..SaintVenantConfig::default()
        },
        SaintVenantConfig {
            manning_n_s_m13: f64::NAN,
            ..SaintVenantConfig::default()
        },
    ];
    for c in bad {
        assert!(
            matches!(
                SaintVenantBasin::from_plant(&p, c),
                Err(SeaModelError::Config(_))
            ),
            "{c:?}"
        );
    }
    let narrow = SaintVenantConfig {
        geometry: plant_emulator::saint_venant::FlumeGeometry {
            width_m: 1.0,
            sea_length_m: 1.6,
        },
        ..SaintVenantConfig::default()
    };
    assert!(matches!(
        SaintVenantBasin::from_plant(&p, narrow),
        Err(SeaModelError::Geometry(_))
    ));
    let basin = SaintVenantBasin::from_plant(&p, SaintVenantConfig::default()).expect("basin");
    let mut s = basin.state_at_rest(0.335, 0.05);
    let before = s.clone();
    assert!(!basin.step(&mut s, 0.05, f64::NAN));
    assert!(!basin.step(&mut s, f64::INFINITY, 0.1));
    assert_eq!(s, before);
    assert!(crest_forced_run(&p, sv(), 33.5, 0.001, -1.0, 0.0, 10.0, 0.1).is_err());
}
