//! Rigs other than the flume, built from the component library (issue 15): each component
//! against an equation it must satisfy that the emulator does not use (an analytic solution, a
//! steady state, a conservation sum), and the shipped model files of the Cascaded Tanks and the
//! draining tank.

use plant_emulator::{parse_model, Health, InputUnit, Plant, PlantState, Seconds};

const TANKS: &str = include_str!("../../../models/cascaded-tanks.toml");
const DRAINING: &str = include_str!("../../../models/draining-tank.toml");
const G: f64 = 9.80665;

fn rig(text: &str) -> Plant {
    parse_model(text, "rig.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// Steps `p` for `t_s` in steps of `dt_s` with the input held at `u`.
fn run(p: &Plant, st: &mut PlantState, u: f64, dt_s: f64, t_s: f64) {
    for _ in 0..(t_s / dt_s).round() as usize {
        let r = p.step_input(st, u, Seconds(dt_s));
        assert_eq!(r.health, Health::Ok);
    }
}

/// A prismatic tank with one orifice to a drain, as a model file.
fn prismatic_tank(extra: &str) -> String {
    format!(
        "[model]\nname = \"t\"\n[solver]\nmax_substep_s = 0.01\n[[drain]]\nname = \"d\"\n\
         [[volume]]\nname = \"tank\"\narea_m2 = 0.05\nmax_level_m = 1.0\ninitial_level_m = 0.4\n\
         [[orifice]]\nname = \"o\"\nfrom = \"tank\"\nto = \"d\"\narea_m2 = 5e-5\ndischarge_coefficient = 0.62\n\
         [[level_sensor]]\nname = \"level\"\nvolume = \"tank\"\nunit = \"cm\"\ngain_per_m = 100.0\n{extra}"
    )
}

#[test]
fn a_prismatic_tank_drains_along_torricellis_closed_form() {
    // A dh/dt = -Cd a sqrt(2 g h)  =>  sqrt(h) = sqrt(h0) - Cd a sqrt(2 g) t / (2 A)
    let p = rig(&prismatic_tank(""));
    let mut st = p.initial_state(1);
    run(&p, &mut st, 0.0, 1.0, 300.0);
    let c = 0.62 * 5e-5 * (2.0 * G).sqrt() / (2.0 * 0.05);
    let want = (0.4f64.sqrt() - c * 300.0).powi(2);
    let got = st.level_m()[0];
    assert!((got - want).abs() < 1e-7, "{got} vs {want}");
}

#[test]
fn the_tapered_tank_loses_exactly_what_its_outlet_passed() {
    let p = rig(DRAINING);
    let mut st = p.initial_state(1);
    run(&p, &mut st, 0.0, 1.0, 400.0);
    // V(h) of the table [[0, 0.05], [0.5, 0.08]]: A(z) = 0.05 + 0.06 z, V = 0.05 h + 0.03 h^2
    let v = |h: f64| 0.05 * h + 0.03 * h * h;
    let lost = v(0.45) - v(st.level_m()[0]);
    let passed = st.transferred_m3()[0];
    assert!(lost > 0.01, "the tank drained {lost} m^3");
    assert!((lost - passed).abs() < 1e-12, "{lost} vs {passed}");
}

#[test]
fn the_cascaded_tanks_settle_where_the_pump_balances_each_outlet() {
    // steady state: k_p u = a1 sqrt(2 g h1) = a2 sqrt(2 g h2)
    let p = rig(TANKS);
    assert_eq!(p.input().map(|i| i.unit), Some(InputUnit::Volts));
    let mut st = p.state_at_levels(&[0.0, 0.0], 1).unwrap();
    run(&p, &mut st, 4.0, 4.0, 40_000.0);
    let q = 1.25e-5 * 4.0;
    let h = (q / (1.8e-5 * (2.0 * G).sqrt())).powi(2);
    for got in st.level_m() {
        assert!((got - h).abs() < 1e-6 * h.max(1.0), "{got} vs {h}");
    }
    let mut y = [0.0];
    p.sense_noise_free(&mut st, &mut y);
    assert!(
        (y[0] - 40.0 * h).abs() < 1e-4,
        "the sensor reads {} V",
        y[0]
    );
}

#[test]
fn an_overshot_gate_fed_by_a_flow_input_holds_the_head_poleni_gives() {
    let text = "[model]\nname = \"g\"\n[solver]\nmax_substep_s = 0.01\n\
        [input]\nname = \"q\"\nunit = \"L/s\"\nmin = 0.0\nmax = 10.0\n[[drain]]\nname = \"d\"\n\
        [[volume]]\nname = \"pool\"\narea_m2 = 0.2\nmax_level_m = 1.0\ninitial_level_m = 0.3\n\
        [[inflow]]\nname = \"feed\"\nto = \"pool\"\n\
        [[gate]]\nname = \"g\"\nfrom = \"pool\"\nto = \"d\"\nkind = \"overshot\"\nwidth_m = 0.3\ndischarge_coefficient = 0.42\nheight_m = 0.3\n\
        [[level_sensor]]\nname = \"h\"\nvolume = \"pool\"\nunit = \"mm\"\ngain_per_m = 1000.0\n";
    let p = rig(text);
    let mut st = p.initial_state(1);
    run(&p, &mut st, 2.0, 1.0, 600.0);
    // Q = Cd b sqrt(2 g) H^(3/2), Q = 2 L/s
    let head = (2e-3 / (0.42 * 0.3 * (2.0 * G).sqrt())).powf(2.0 / 3.0);
    let got = st.level_m()[0] - 0.3;
    assert!((got - head).abs() < 1e-6, "{got} vs {head}");
}

#[test]
fn an_undershot_gate_passes_the_sluice_flow_at_its_head() {
    let text = "[model]\nname = \"s\"\n[[drain]]\nname = \"d\"\n\
        [[volume]]\nname = \"pool\"\narea_m2 = 0.2\nmax_level_m = 1.0\ninitial_level_m = 0.5\n\
        [[gate]]\nname = \"g\"\nfrom = \"pool\"\nto = \"d\"\nkind = \"undershot\"\nwidth_m = 0.3\ndischarge_coefficient = 0.6\nheight_m = 0.02\n\
        [[level_sensor]]\nname = \"h\"\nvolume = \"pool\"\nunit = \"m\"\ngain_per_m = 1.0\n";
    let p = rig(text);
    let mut st = p.initial_state(1);
    let mut flow = vec![0.0; p.truth_channels().len()];
    p.truth(&st, &mut flow);
    let want_l_s = 0.6 * 0.3 * 0.02 * (2.0 * G * 0.5).sqrt() * 1e3;
    assert!(
        (flow[1] - want_l_s).abs() < 1e-12,
        "{} vs {want_l_s}",
        flow[1]
    );
    run(&p, &mut st, 0.0, 1.0, 10.0);
    assert!(st.level_m()[0] < 0.5);
}

#[test]
fn a_tank_fed_beyond_its_outlet_stays_at_its_rim_and_sends_the_caught_share_on() {
    let text = "[model]\nname = \"r\"\n[solver]\nmax_substep_s = 0.1\n\
        [input]\nname = \"q\"\nunit = \"m3/s\"\nmax = 1.0\n[[drain]]\nname = \"d\"\n\
        [[volume]]\nname = \"top\"\narea_m2 = 0.01\nmax_level_m = 0.5\ninitial_level_m = 0.1\noverflow_level_m = 0.3\noverflow_to = \"bottom\"\noverflow_fraction = 0.5\n\
        [[volume]]\nname = \"bottom\"\narea_m2 = 0.01\nmax_level_m = 0.5\n\
        [[inflow]]\nname = \"feed\"\nto = \"top\"\n\
        [[level_sensor]]\nname = \"h\"\nvolume = \"top\"\nunit = \"m\"\ngain_per_m = 1.0\n";
    let p = rig(text);
    let mut st = p.initial_state(1);
    run(&p, &mut st, 1e-4, 1.0, 100.0);
    // 1e-2 m^3 in: 0.002 m^3 fills the top to its rim, half the remaining 0.008 m^3 is caught
    assert!((st.level_m()[0] - 0.3).abs() < 1e-12, "{}", st.level_m()[0]);
    assert!((st.level_m()[1] - 0.4).abs() < 1e-9, "{}", st.level_m()[1]);
}

#[test]
fn a_level_sensor_reads_gain_times_level_plus_its_offset_in_its_own_unit() {
    let p = rig(DRAINING);
    assert_eq!(p.sensors()[0].unit, "mA");
    let mut st = p.initial_state(1);
    let mut y = [0.0];
    p.sense_noise_free(&mut st, &mut y);
    assert!((y[0] - (4.0 + 32.0 * 0.45)).abs() < 1e-12, "{}", y[0]);
    assert_eq!(
        p.level_of_reading(0, y[0]).map(|h| (h * 1e9).round()),
        Some(0.45e9)
    );
    let mut noisy = [0.0];
    p.sense(&mut st, &mut noisy);
    assert!(
        (noisy[0] - y[0]).abs() < 0.05 && noisy[0] != y[0],
        "{}",
        noisy[0]
    );
}

#[test]
fn a_non_finite_input_is_reported_as_health_and_the_state_stays_put() {
    let p = rig(TANKS);
    let mut st = p.state_at_levels(&[0.1, 0.1], 1).unwrap();
    let r = p.step_input(&mut st, f64::NAN, Seconds(4.0));
    assert_eq!(r.health, Health::NonFinite { quantity: "input" });
    assert_eq!(st.level_m(), &[0.1, 0.1]);
    assert!(p.state_at_levels(&[0.1], 1).is_err());
    assert!(
        p.state_at_levels(&[0.1, 6.0], 1).is_err(),
        "above the 5 m bound"
    );
}

#[test]
fn a_rig_without_a_drive_has_no_travel_and_no_equilibrium_of_a_crest() {
    let p = rig(DRAINING);
    assert!(!p.has_drive() && p.input().is_none() && p.pulse_profile().is_none());
    assert!(p.equilibrium(30.0, 1).is_err());
    assert_eq!(p.truth_channels().len(), 2, "{:?}", p.truth_channels());
}

#[test]
fn a_fit_sets_fields_and_inserts_a_leak_and_a_rim_into_a_loaded_rig() {
    let p = rig(TANKS);
    let q = p.with_parameter("upper_outlet", "area_m2", 2e-5).unwrap();
    assert!(q.with_parameter("upper_outlet", "area_m2", -1.0).is_err());
    assert!(q.with_parameter("y", "gain_per_m", 20.0).is_ok());
    let leaky = p
        .with_leak(1, 1e-6)
        .unwrap()
        .with_rim(0, 0.3, Some(1), 0.5)
        .unwrap();
    assert_eq!(leaky.truth_channels().len(), p.truth_channels().len() + 1);
    let mut a = p.state_at_levels(&[0.2, 0.2], 1).unwrap();
    let mut b = leaky.state_at_levels(&[0.2, 0.2], 1).unwrap();
    run(&p, &mut a, 0.0, 4.0, 40.0);
    run(&leaky, &mut b, 0.0, 4.0, 40.0);
    assert!(b.level_m()[1] < a.level_m()[1]);
    assert!(p.with_rim(0, 6.0, None, 0.0).is_err() && p.with_leak(7, 1e-6).is_err());
}

#[test]
fn regression_the_inlet_orifice_of_a_rig_without_a_drive_indexes_its_flow_not_past_it() {
    // the truth channels of a rig without a drive have no crest travel or rotor position
    let p = rig(TANKS);
    let (i, area) = p
        .inlet_orifice_of_sensor("y")
        .expect("the upper outlet feeds the lower tank");
    assert_eq!(area, 1.8e-5);
    assert_eq!(p.truth_channels()[i].name, "upper_outlet.flow");
}

#[test]
fn regression_a_fit_cannot_set_a_non_finite_value_and_a_channel_model_cannot_start_from_levels() {
    let p = rig(TANKS);
    assert!(p
        .with_parameter("upper_outlet", "area_m2", f64::NAN)
        .is_err());
    assert!(
        p.with_scaled_parameter("upper_outlet", "area_m2", f64::NAN)
            .is_ok(),
        "scaling lets it through on purpose"
    );
    let sv = parse_model(crate::common::SV, "sv.toml").unwrap();
    assert!(sv.state_at_levels(&[0.3, 0.3], 1).is_err());
}

#[test]
fn a_finer_sub_step_moves_the_tank_toward_torricellis_closed_form_and_a_coarser_one_is_refused() {
    // the closed form of the first test; the file's 0.01 s against 1 s and 0.1 s
    let coarse = rig(&prismatic_tank("").replace("max_substep_s = 0.01", "max_substep_s = 1.0"));
    let c = 0.62 * 5e-5 * (2.0 * G).sqrt() / (2.0 * 0.05);
    let want = (0.4f64.sqrt() - c * 300.0).powi(2);
    let error = |p: &Plant| {
        let mut st = p.initial_state(1);
        run(p, &mut st, 0.0, 1.0, 300.0);
        (st.level_m()[0] - want).abs()
    };
    let fine = coarse.with_max_substep_s(0.1).unwrap();
    assert!(
        error(&fine) < error(&coarse),
        "{} vs {}",
        error(&fine),
        error(&coarse)
    );
    for bad in [2.0, 0.0, -1.0, f64::NAN, 1e-300] {
        let e = coarse.with_max_substep_s(bad).unwrap_err().to_string();
        assert!(e.contains("solver.max_substep_s"), "{bad}: {e}");
    }
}
