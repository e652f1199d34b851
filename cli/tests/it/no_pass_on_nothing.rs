//! "No pass on nothing": what a hostile but realistic user tried under `tidebench check`, and
//! that the same file without the hostile line still passes (the instrument can tell).

use crate::common::{repo, tidebench, tmp};
use std::path::PathBuf;

/// paper-sinusoid shortened to 480 s (4 800 periods; transient 240 s), model path absolute.
fn sinusoid() -> String {
    std::fs::read_to_string(repo().join("scenarios/paper-sinusoid.toml"))
        .unwrap()
        .replace(
            "../models/padova-flume.toml",
            &repo()
                .join("models/padova-flume.toml")
                .display()
                .to_string(),
        )
        .replacen("duration_s = 1440.0", "duration_s = 480.0", 1)
}

/// Writes `text` as `<tag>/bad.toml`; returns (file, output folder).
fn write(tag: &str, text: &str) -> (PathBuf, PathBuf) {
    let dir = tmp(tag);
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    (path, dir.join("out"))
}

fn check(tag: &str, text: &str) -> (i32, String, String, PathBuf) {
    let (path, out) = write(tag, text);
    let (code, stdout, stderr) = tidebench(&[
        "check",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    (code, stdout, stderr, out)
}

/// 1-based line of the line that starts with `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.trim_start().starts_with(needle))
        .unwrap()
        + 1
}

#[test]
fn a_sinusoid_of_period_0_or_5e_324_or_amplitude_nan_is_refused_at_load_with_exit_2_naming_the_field(
) {
    let good = sinusoid();
    let (code, _, stderr, _) = check("nothing-ref-good", &good);
    assert_eq!(code, 0, "the normal case must pass: {stderr}");
    for (from, to, field) in [
        ("period_s = 480.0", "period_s = 0", "period_s"),
        ("period_s = 480.0", "period_s = 5e-324", "period_s"),
        ("period_s = 480.0", "period_s = 0.1", "period_s"), // one control period: aliased
        ("amplitude_cm = 0.75", "amplitude_cm = nan", "amplitude_cm"),
        ("mean_cm = 33.5", "mean_cm = inf", "mean_cm"),
    ] {
        let t = good.replacen(from, to, 1);
        let (code, _, stderr, _) = check("nothing-ref-bad", &t);
        assert_eq!(code, 2, "{to}: {stderr}");
        let line = line_of(&t, to);
        assert!(
            stderr.contains(&format!("bad.toml:{line}:")) && stderr.contains(&format!("`{field}`")),
            "{to}: no file:{line} and field `{field}` in: {stderr}"
        );
    }
}

#[test]
fn a_tide_of_range_nan_or_a_period_too_short_for_its_m4_is_refused_at_load_naming_the_field() {
    let flood = std::fs::read_to_string(repo().join("scenarios/paper-flood.toml"))
        .unwrap()
        .replace(
            "../models/padova-flume.toml",
            &repo()
                .join("models/padova-flume.toml")
                .display()
                .to_string(),
        );
    let e = bench_rig::scenario::parse(&flood, &repo().join("scenarios/bad.toml"));
    assert!(e.is_ok(), "the normal case must load: {:?}", e.err());
    let range = flood
        .lines()
        .find(|l| l.trim_start().starts_with("range_cm"))
        .unwrap()
        .to_string();
    let period = flood
        .lines()
        .find(|l| l.trim_start().starts_with("period_s"))
        .unwrap()
        .to_string();
    for (from, to, field) in [
        (range.as_str(), "range_cm = nan", "range_cm"),
        (period.as_str(), "period_s = 0.3", "period_s"), // M4 half-period 0.15 s < 2 h
    ] {
        let t = flood.replacen(from, to, 1);
        let (code, _, stderr, _) = check("nothing-tide-bad", &t);
        assert_eq!(code, 2, "{to}: {stderr}");
        let line = line_of(&t, to);
        assert!(
            stderr.contains(&format!("bad.toml:{line}:")) && stderr.contains(&format!("`{field}`")),
            "{to}: no file:{line} and field `{field}` in: {stderr}"
        );
    }
}

/// A `nan` fault on the controlled probe for the whole run: every reading NaN, every error
/// non-finite, ITSE 0.0. Before: every threshold held, exit 0.
#[test]
fn a_controlled_probe_reading_nan_all_run_fails_check_with_exit_1_and_the_valid_sample_reason() {
    let good = sinusoid();
    let (code, _, stderr, _) = check("nothing-nan-good", &good);
    assert_eq!(code, 0, "the normal case must pass: {stderr}");
    let bad = format!(
        "{good}\n[[fault]]\nkind = \"nan\"\ntarget = \"probe_inlet\"\nstart_s = 0.0\nend_s = 480.0\n"
    );
    let (code, _, stderr, out) = check("nothing-nan-bad", &bad);
    assert_eq!(code, 1, "{stderr}");
    let reason = "valid samples 0 of 4800 (min 95 %)";
    assert!(
        stderr.contains(&format!(
            "paper-sinusoid / PI (Table 3): invalid_sample_fraction: {reason}"
        )),
        "{stderr}"
    );
    // Every threshold of the gated controllers fails, each with its reason.
    for c in ["PI (Table 3)", "i-PI (rule)"] {
        assert!(
            stderr.contains(&format!("{c}: itse_cm2_s2: {reason}")),
            "{c}: {stderr}"
        );
        assert!(
            stderr.contains(&format!(
                "{c}: max_abs_error_after_transient_cm: valid samples after the transient (t >= 240 s) 0 of 2400 (min 95 %)"
            )),
            "{c}: {stderr}"
        );
    }
    assert!(
        stderr.contains(
            "itse_cm2_s2 PI (Table 3) / i-PI (rule): `PI (Table 3)`: valid samples 0 of 4800"
        ),
        "the comparison fails too: {stderr}"
    );
    let summary = std::fs::read_to_string(out.join("paper-sinusoid/summary.json")).unwrap();
    assert!(
        summary.contains(&format!("\"reason\": \"{reason}\"")),
        "{summary}"
    );
    assert!(summary.contains("\"check\": \"invalid_sample_fraction\""));
}

/// A NaN reading for 10 % of the run (48 s of 480): below the 95 % floor, a failed gate; 2 %
/// (9.6 s) still passes.
#[test]
fn a_controlled_probe_reading_nan_a_tenth_of_the_run_fails_check_with_exit_1() {
    let good = sinusoid();
    // Centred on the trough at 360 s, where the reference is flat: holding the command
    // through the fault costs no tracking, so only the count of valid samples decides.
    let fault = |s: f64| {
        format!(
            "{good}\n[[fault]]\nkind = \"nan\"\ntarget = \"probe_inlet\"\nstart_s = {:?}\nduration_s = {s:?}\n",
            360.0 - s / 2.0
        )
    };
    // 2 % of the run NaN (and of the after-transient window, 4 %): still a measurement.
    let (code, _, stderr, _) = check("nothing-tenth-good", &fault(9.6));
    assert_eq!(code, 0, "2 % lost must still pass: {stderr}");
    let (code, _, stderr, _) = check("nothing-tenth-bad", &fault(48.0));
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("invalid_sample_fraction: valid samples 4320 of 4800 (min 95 %)"),
        "{stderr}"
    );
}

#[test]
fn a_transient_after_the_last_period_is_refused_at_load_with_exit_2_naming_transient_s() {
    let good = sinusoid();
    // The last period starts at 479.9 s: a transient there leaves one period in the window.
    let edge = good.replacen("transient_s = 240.0", "transient_s = 479.9", 1);
    let (code, _, stderr, _) = check("nothing-transient-good", &edge);
    assert_eq!(code, 0, "a one-period window is still a window: {stderr}");
    for (to, what) in [
        (
            "transient_s = 479.95",
            "start of the run's last control period",
        ),
        ("transient_s = 600.0", "[0, duration_s)"),
    ] {
        let t = good.replacen("transient_s = 240.0", to, 1);
        let (code, _, stderr, _) = check("nothing-transient-bad", &t);
        assert_eq!(code, 2, "{to}: {stderr}");
        let line = line_of(&t, to);
        assert!(
            stderr.contains(&format!("bad.toml:{line}:"))
                && stderr.contains("`transient_s`")
                && stderr.contains(what),
            "{to}: {stderr}"
        );
    }
}

/// `--duration-s` bypassed the file's `transient_s < duration_s`: a 100 s run of
/// paper-sinusoid (transient 240 s) would gate its after-transient thresholds on no sample.
#[test]
fn a_duration_flag_shorter_than_the_transient_runs_but_its_after_transient_gates_fail() {
    let sc = repo().join("scenarios/paper-sinusoid.toml");
    let out = tmp("nothing-duration");
    let (code, stdout, stderr) = tidebench(&[
        "run",
        "--transport",
        "zenoh",
        "--only",
        "PI (Table 3)",
        "--duration-s=100",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let c = &s["controllers"][0];
    assert_eq!(c["verdict"], "fail", "{c}");
    let verdicts = c["verdicts"].as_array().unwrap();
    // the instrument: the run has verdicts, and the failing one says why
    assert!(!verdicts.is_empty());
    assert!(
        verdicts
            .iter()
            .any(|v| v["verdict"] == "fail" && v["reason"].is_string()),
        "{verdicts:?}"
    );
}
