//! `tidebench diagnose` on a rig it has no code for (issue 15): the shipped draining tank, as a
//! real process, against a recording plant-emulator made from a variant of the file with a leak
//! concealed, at a twentieth of the file's sub-step and with the transmitter's noise. The exit
//! status says "named" (1) and the improved model file and report are written.

use crate::common::tidebench;
use plant_emulator::{parse_model, Seconds};

const DRAINING: &str = include_str!("../../../models/draining-tank.toml");

fn leaky_recording() -> String {
    let cut = DRAINING.find("[uncertain]").unwrap();
    let text = DRAINING[..cut]
        .replacen(
            "[[level_sensor]]",
            "[[leak]]\nname = \"seep\"\nfrom = \"tank\"\nto = \"floor_drain\"\nconductance_m2_s = 1e-5\n\n[[level_sensor]]",
            1,
        )
        .replacen("max_substep_s = 0.5 ", "max_substep_s = 0.025 ", 1);
    let p = parse_model(&text, "truth.toml").unwrap();
    let mut st = p.initial_state(3);
    let mut y = [0.0];
    let mut csv = String::from("t_s,level_ma\n");
    for k in 0..900 {
        p.sense(&mut st, &mut y);
        csv.push_str(&format!("{k},{}\n", y[0]));
        p.step_input(&mut st, 0.0, Seconds(1.0));
    }
    csv
}

#[test]
fn diagnose_names_a_leak_in_a_draining_tank_from_its_shipped_model_file_and_exits_1() {
    let dir = testkit::tmp("cli-diagnose-draining");
    let rec = dir.join("drain.csv");
    std::fs::write(&rec, leaky_recording()).unwrap();
    let out = dir.join("out");
    let (code, stdout, stderr) = tidebench(&[
        "diagnose",
        "--model",
        "embedded:models/draining-tank.toml",
        "--recording",
        rec.to_str().unwrap(),
        "--columns",
        "t=t_s[s],level=level_ma[mA]",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stdout}\n{stderr}");
    let shown = format!("{stdout}{stderr}");
    assert!(shown.contains("leakage at tank"), "{shown}");
    let report = std::fs::read_to_string(out.join("report.json")).unwrap();
    assert!(
        report.contains("\"named\"") || report.contains("named"),
        "{report}"
    );
    assert!(std::fs::read_dir(&out).unwrap().count() >= 3);
}
