//! A rig the diagnosis had no code for (issue 15): the single draining tank of
//! models/draining-tank.toml, diagnosed as its components. Each recording is made by
//! plant-emulator from a *variant* of the file with an effect concealed in it, emulated at a
//! twentieth of the file's sub-step (0.025 s against 0.5 s) with the transmitter's own noise and
//! quantisation (the diagnosis fits the noise-free model at the file's sub-step). The equations
//! are the ones the diagnosis fits, so these cases show consistency across integrator step and
//! noise, not correctness against an independent rig (that check is the real Cascaded Tanks
//! record, `real_data`). Each test first checks that its concealed effect moves the
//! recording by far more than the noise (the instrument), then what the diagnosis says.

use diagnosis::{diagnose, Request};
use plant_emulator::{parse_model, Seconds};

const DRAINING: &str = include_str!("../../../models/draining-tank.toml");

/// The file with `from` replaced by `to` (the concealed effect), emulated at 0.025 s sub-steps.
fn truth(from: &str, to: &str) -> String {
    assert!(DRAINING.contains(from), "fixture `{from}`");
    // the emulated rig is what the file's values say; its [uncertain] bounds are the
    // diagnosis's business, and a concealed value may lie beyond them
    let cut = DRAINING.find("[uncertain]").expect("an [uncertain] table");
    DRAINING[..cut].replacen(from, to, 1).replacen(
        "max_substep_s = 0.5 ",
        "max_substep_s = 0.025 ",
        1,
    )
}

/// One draining of `text`'s tank from its initial level, read every second for `secs` s with
/// the transmitter's noise (seed `seed`): the CSV `t_s,level_ma`.
fn record(text: &str, secs: usize, seed: u64) -> String {
    let p = parse_model(text, "truth.toml").unwrap();
    let mut st = p.initial_state(seed);
    let mut y = [0.0];
    let mut csv = String::from("t_s,level_ma\n");
    for k in 0..secs {
        p.sense(&mut st, &mut y);
        csv.push_str(&format!("{k},{}\n", y[0]));
        p.step_input(&mut st, 0.0, Seconds(1.0));
    }
    csv
}

/// Largest difference between two recordings' readings (mA).
fn largest_difference(a: &str, b: &str) -> f64 {
    let col = |s: &str| -> Vec<f64> {
        s.lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect()
    };
    col(a)
        .iter()
        .zip(col(b))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn diagnose_csv(name: &str, csv: &str) -> diagnosis::Report {
    let dir = testkit::tmp(&format!("diag-draining-{name}"));
    let rec = dir.join("recording.csv");
    std::fs::write(&rec, csv).unwrap();
    let r = diagnose(&Request::new(
        testkit::repo().join("models/draining-tank.toml"),
        rec,
        "t=t_s[s],level=level_ma[mA]",
    ))
    .unwrap();
    eprintln!("{}", r.terminal_summary());
    let files = diagnosis::write_outputs(&r, &dir).unwrap();
    assert!(files.iter().all(|f| f.exists()));
    r
}

/// The improved model file of `r` loads in plant-emulator with the named effect in it as a
/// component, and a second diagnosis of the same recording against it names nothing.
fn improved_file_explains_the_recording(
    name: &str,
    r: &diagnosis::Report,
    csv: &str,
    component: &str,
) {
    let text = &r.improved_model_toml;
    parse_model(text, "improved-model.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert!(text.contains(component), "{text}");
    let dir = testkit::tmp(&format!("diag-draining-{name}-again"));
    let (model, rec) = (dir.join("improved-model.toml"), dir.join("recording.csv"));
    std::fs::write(&model, text).unwrap();
    std::fs::write(&rec, csv).unwrap();
    let again = diagnose(&Request::new(model, rec, "t=t_s[s],level=level_ma[mA]")).unwrap();
    assert_eq!(
        again.verdict.kind(),
        "consistent",
        "{}",
        again.terminal_summary()
    );
}

fn named(r: &diagnosis::Report) -> Vec<String> {
    r.final_model()
        .effects
        .iter()
        .map(|e| format!("{} at {}", e.name(), e.place))
        .collect()
}

/// The draining's length: 15 minutes, the last five with the tank empty.
const SECS: usize = 900;
/// The transmitter's noise in the file: 0.004 mA.
const NOISE_MA: f64 = 0.004;

#[test]
fn a_draining_tank_as_its_file_says_is_consistent_after_recalibration_and_names_nothing() {
    let csv = record(
        &truth(
            "discharge_coefficient = 0.62",
            "discharge_coefficient = 0.66",
        ),
        SECS,
        7,
    );
    let r = diagnose_csv("null", &csv);
    assert_eq!(r.verdict.kind(), "consistent", "{:?}", r.verdict);
    assert!(r.ladder.is_empty(), "{:?}", named(&r));
}

#[test]
fn a_leak_concealed_in_a_draining_tank_is_named_as_a_leak_of_the_tank() {
    let hidden = "[[leak]]\nname = \"seep\"\nfrom = \"tank\"\nto = \"floor_drain\"\nconductance_m2_s = 1e-5\n\n[[level_sensor]]";
    let (with, without) = (
        record(&truth("[[level_sensor]]", hidden), SECS, 8),
        record(&truth("", ""), SECS, 8),
    );
    let moved = largest_difference(&with, &without);
    assert!(
        moved > 25.0 * NOISE_MA,
        "the leak moves the reading {moved} mA"
    );
    let r = diagnose_csv("leak", &with);
    let names = named(&r);
    assert_eq!(r.verdict.kind(), "named", "{:?}", r.verdict);
    // a linear outflow from the tank to the drain (the outlet's laminar part would be the same
    // flow here, so the library offers it once, as the tank's leak)
    assert!(
        names.iter().any(|n| n.starts_with("leakage at tank")),
        "{names:?}"
    );
    assert!(
        r.final_model().heldout_rms[0] < 0.5 * r.baseline.heldout_rms[0],
        "{:?}",
        r.final_model().heldout_rms
    );
    improved_file_explains_the_recording("leak", &r, &with, "[[leak]]");
}

#[test]
fn a_transmitter_zero_beyond_its_calibration_bound_is_named_as_a_sensor_offset() {
    let (with, without) = (
        record(&truth("offset = 4.0 ", "offset = 4.3 "), SECS, 9),
        record(&truth("", ""), SECS, 9),
    );
    let moved = largest_difference(&with, &without);
    assert!(
        moved > 25.0 * NOISE_MA,
        "the offset moves the reading {moved} mA"
    );
    let r = diagnose_csv("offset", &with);
    let names = named(&r);
    assert_eq!(r.verdict.kind(), "named", "{:?}", r.verdict);
    assert!(
        names
            .iter()
            .any(|n| n.starts_with("sensor offset at sensor level")),
        "{names:?}"
    );
    improved_file_explains_the_recording("offset", &r, &with, "offset = 4.29");
}

#[test]
fn an_outlet_coefficient_that_grows_with_head_is_named_at_the_outlet() {
    let hidden = "discharge_coefficient = 0.62\nhead_exponent = 0.15\nreference_head_m = 0.2";
    let (with, without) = (
        record(&truth("discharge_coefficient = 0.62", hidden), SECS, 10),
        record(&truth("", ""), SECS, 10),
    );
    let moved = largest_difference(&with, &without);
    assert!(
        moved > 25.0 * NOISE_MA,
        "the varying coefficient moves the reading {moved} mA"
    );
    let r = diagnose_csv("head-cd", &with);
    let names = named(&r);
    assert_eq!(r.verdict.kind(), "named", "{:?}", r.verdict);
    assert!(
        names
            .iter()
            .any(|n| n.starts_with("head-dependent discharge coefficient at outlet")),
        "{names:?}"
    );
    improved_file_explains_the_recording("head-cd", &r, &with, "head_exponent = 0.1");
}

#[test]
fn regression_a_term_the_model_file_gives_is_not_offered_as_an_effect_that_would_replace_it() {
    use diagnosis::model::Rig;
    let with_term = DRAINING.replacen(
        "discharge_coefficient = 0.62",
        "discharge_coefficient = 0.62\nhead_exponent = 0.15\nreference_head_m = 0.2",
        1,
    );
    let csv = record(&truth("", ""), 300, 12);
    let dir = testkit::tmp("diag-draining-file-term");
    let (model, rec) = (dir.join("m.toml"), dir.join("recording.csv"));
    std::fs::write(&model, &with_term).unwrap();
    std::fs::write(&rec, csv).unwrap();
    let req = Request::new(model, rec, "t=t_s[s],level=level_ma[mA]");
    let names = |text: &str| {
        let plant = diagnosis::network::load(text, "m.toml").unwrap();
        let (exps, mapped, _) = diagnosis::network::experiments(&req, &plant).unwrap();
        let rig = diagnosis::network::Network::new(&plant, exps, &mapped, "m.toml").unwrap();
        rig.library().iter().map(|e| e.name()).collect::<Vec<_>>()
    };
    // the instrument: the plain file is offered the head-dependent coefficient
    assert!(names(DRAINING).contains(&"head-dependent discharge coefficient"));
    assert!(!names(&with_term).contains(&"head-dependent discharge coefficient"));
}
