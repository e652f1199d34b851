//! Replay as a regression oracle: a recorded run's commands are reproduced exactly by the same
//! controllers; a deliberately changed gain is caught with the time of first divergence; a
//! recording from another model version, or without its summary, is refused with a clear error.

use crate::common::{repo, tidebench};

#[test]
fn replay_reproduces_catches_a_changed_gain_and_refuses_another_model() {
    // A private copy of the scenario and model, so the model can be changed afterwards.
    let dir = std::env::temp_dir().join(format!("tidebench-replay-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("scenarios")).unwrap();
    std::fs::create_dir_all(dir.join("models")).unwrap();
    std::fs::copy(
        repo().join("models/padova-flume.toml"),
        dir.join("models/padova-flume.toml"),
    )
    .unwrap();
    let text = std::fs::read_to_string(repo().join("scenarios/paper-sinusoid.toml"))
        .unwrap()
        .replace("duration_s = 1440.0", "duration_s = 600.0");
    let scen = dir.join("scenarios/s.toml");
    std::fs::write(&scen, text).unwrap();
    let out = dir.join("out");
    let (code, _, err) = tidebench(&[
        "run",
        scen.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    for rec in [
        "recording-pi-table-3.csv",
        "recording-i-pi-rule.csv",
        "recording-i-pi-table-3-literal.csv",
    ] {
        let (code, stdout, err) = tidebench(&["replay", out.join(rec).to_str().unwrap()]);
        assert_eq!(code, 0, "{rec}: {stdout}{err}");
        assert!(
            stdout.contains("6000 commands") && stdout.contains("max difference 0 steps"),
            "{stdout}"
        );
    }
    // A changed gain is caught, with the time of the first divergence.
    let (code, stdout, err) = tidebench(&[
        "replay",
        out.join("recording-i-pi-rule.csv").to_str().unwrap(),
        "--set",
        "kp_steps_per_cm=36000",
    ]);
    assert_eq!(code, 1, "{stdout}{err}");
    assert!(err.contains("`i-PI (rule)` diverges at t = "), "{err}");
    assert!(stdout.contains("\"first_divergence\": {"), "{stdout}");
    // Another model version is refused.
    let model = dir.join("models/padova-flume.toml");
    let m = std::fs::read_to_string(&model).unwrap().replacen(
        "flow_m3_s = 0.006",
        "flow_m3_s = 0.0061",
        1,
    );
    std::fs::write(&model, m).unwrap();
    let (code, _, err) = tidebench(&[
        "replay",
        out.join("recording-pi-table-3.csv").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("another model version"), "{err}");
    // A recording without its summary is refused.
    let lone = dir.join("lone.csv");
    std::fs::copy(out.join("recording-pi-table-3.csv"), &lone).unwrap();
    let (code, _, err) = tidebench(&["replay", lone.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("summary.json"), "{err}");
}

#[test]
fn a_run_on_the_embedded_default_replays_without_being_told_its_scenario() {
    let out = crate::common::tmp("replay-embedded");
    let (code, _, err) = crate::common::tidebench_outside(&[
        "run",
        "--duration-s",
        "20",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let rec = out.join("recording-i-pi-rule.csv");
    let (code, stdout, err) = tidebench(&["replay", rec.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(stdout.contains("200 commands"), "{stdout}");
}

#[test]
fn a_moved_scenario_is_replayed_from_the_mcap_and_without_it_the_error_says_scenario() {
    let dir = crate::common::tmp("replay-moved");
    std::fs::create_dir_all(&dir).unwrap();
    let scen = crate::common::pi_scenario(&dir, 300.0);
    let out = dir.join("out");
    let (code, _, err) = tidebench(&[
        "run",
        scen.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    std::fs::remove_file(&scen).unwrap();
    let rec = out.join("recording-pi-table-3.csv");
    let (code, stdout, err) = tidebench(&["replay", rec.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(
        err.contains("attached to"),
        "the warning says where it came from: {err}"
    );
    std::fs::remove_file(rec.with_extension("mcap")).unwrap();
    let (code, stdout, err) = tidebench(&["replay", rec.to_str().unwrap()]);
    assert_eq!(code, 2, "{stdout}{err}");
    assert!(err.contains("--scenario"), "{err}");
}
