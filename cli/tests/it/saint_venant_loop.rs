//! The Saint-Venant sea basin inside the closed loop (models/padova-flume-sv.toml,
//! docs/saint-venant.md): the same scenario and controller on the channel plant and on the
//! two-volume plant agree in the slow limit, part at the paper's tide period the way the offline
//! cross-check says (the channel delays the inlet behind the weir), run bit-for-bit repeatably,
//! and a bad `[sea]` table is an error before any run.

use bench_rig::run::recording_file_name;
use bench_rig::scenario::{self, Scenario};
use bench_rig::summary::{plant_for, run_scenario, run_scenario_with, Summary};
use plant_emulator::sea_response::fit_harmonic;
use reports::columns::Columns;
use std::path::PathBuf;
use testkit::repo;

/// Probe noise of the shipped models, 1 sigma, cm.
const PROBE_SIGMA_CM: f64 = 0.01;

/// `scenarios/<name>.toml` with its sinusoid period, run length and transient replaced.
fn scenario(name: &str, period_s: f64, duration_s: f64, transient_s: f64) -> Scenario {
    let path = repo().join(format!("scenarios/{name}.toml"));
    let text = std::fs::read_to_string(&path).expect("scenario");
    let swap = |t: String, key: &str, v: f64| {
        let line = t
            .lines()
            .find(|l| l.starts_with(&format!("{key} = ")))
            .unwrap_or_else(|| panic!("{name}: no `{key}` line"))
            .to_string();
        t.replacen(&line, &format!("{key} = {v:?}"), 1)
    };
    let text = swap(text, "period_s", period_s);
    let text = swap(text, "duration_s", duration_s);
    let text = swap(text, "transient_s", transient_s);
    scenario::parse(&text, &path).expect("scenario parses")
}

fn out_dir(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("tidebench-svloop-{}-{tag}", std::process::id()))
}

/// Runs only `controller` of `sc`; returns the summary and its recording.
fn run_one(sc: &Scenario, controller: &str, tag: &str) -> (Summary, Columns) {
    let dir = out_dir(tag);
    let only = [controller.to_string()];
    let s = run_scenario_with(sc, &dir, None, Some(&only), &mut |sc, plant, spec, dir| {
        bench_rig::run::run_controller(sc, plant, spec, dir)
    })
    .expect("run");
    let cols = Columns::read(&dir.join(recording_file_name(controller))).expect("recording");
    (s, cols)
}

fn after(c: &Columns, name: &str, from_s: f64) -> (Vec<f64>, Vec<f64>) {
    let t = c.get("t_s").expect("t_s");
    let y = c.get(name).unwrap_or_else(|| panic!("no column {name}"));
    t.iter()
        .zip(y)
        .filter(|(t, _)| **t >= from_s)
        .map(|(t, y)| (*t, *y))
        .unzip()
}

/// Centred moving mean of `x` over `w` samples (the first and last `w / 2` samples dropped).
fn moving_mean(x: &[f64], w: usize) -> Vec<f64> {
    let mut sum: f64 = x.iter().take(w).sum();
    let mut out = vec![sum / w as f64];
    for i in w..x.len() {
        sum += x[i] - x[i - w];
        out.push(sum / w as f64);
    }
    out
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|d| d * d).sum::<f64>() / x.len() as f64).sqrt()
}

/// Samples in 60 s at h = 0.1 s: long against the channel's seiche (fundamental 7.1-7.6 s,
/// docs/physics-cross-check.md), short against the 1 h forcing (a 60 s mean scales a 3600 s
/// sinusoid by 0.9995).
const SLOW_WINDOW: usize = 600;

/// Slow limit: a 1 h sinusoid (7.5 times the paper's period), i-PI (rule), same seed (both
/// plants see the same noise draws). The measured inlet level on the channel plant and on the
/// two-volume plant, averaged over 60 s, differ by less than the probe noise (0.01 cm, 1 sigma)
/// at worst and half of it in RMS, after the first quarter period. What the 60 s mean removes is
/// the channel's own physics: the controller's crest moves ring the basin's seiche, which the
/// two volumes cannot have, so about the 60 s mean the channel's true level moves more than three
/// times as much as the two volumes' (docs/saint-venant.md).
#[test]
fn slow_sinusoid_closed_loop_ipi_agrees_on_both_basins_within_probe_noise() {
    let (period, from) = (3600.0, 900.0);
    let (_, a) = run_one(
        &scenario("paper-sinusoid", period, period, from),
        "i-PI (rule)",
        "slow-2v",
    );
    let (_, b) = run_one(
        &scenario("saint-venant-sinusoid", period, period, from),
        "i-PI (rule)",
        "slow-sv",
    );
    let (_, ya) = after(&a, "y_cm", from);
    let (_, yb) = after(&b, "y_cm", from);
    assert_eq!(ya.len(), yb.len());
    let swing = ya.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v))
        - ya.iter().fold(f64::INFINITY, |m, &v| m.min(v));
    assert!(
        swing > 1.0,
        "the reference must move the level ({swing} cm)"
    );
    let diff: Vec<f64> = ya.iter().zip(&yb).map(|(x, y)| x - y).collect();
    let slow = moving_mean(&diff, SLOW_WINDOW);
    let slow_max = slow.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
    let fast_about_mean = |c: &Columns| {
        let (_, y) = after(c, "true_lagoon_level_cm", from);
        let m = moving_mean(&y, SLOW_WINDOW);
        let centred: Vec<f64> = y[SLOW_WINDOW / 2..]
            .iter()
            .zip(&m)
            .map(|(y, m)| y - m)
            .collect();
        rms(&centred)
    };
    let (fast_a, fast_b) = (fast_about_mean(&a), fast_about_mean(&b));
    eprintln!(
        "slow limit: measured level differs by {:.5} cm RMS raw, {:.5} cm RMS / {slow_max:.5} cm \
         max over 60 s means; true level about its 60 s mean: two-volume {fast_a:.5} cm RMS, \
         Saint-Venant {fast_b:.5} cm RMS",
        rms(&diff),
        rms(&slow),
    );
    assert!(
        slow_max < PROBE_SIGMA_CM,
        "60 s means differ by {slow_max} cm"
    );
    assert!(rms(&slow) < 0.5 * PROBE_SIGMA_CM, "{} cm RMS", rms(&slow));
    assert!(fast_b > 3.0 * fast_a, "{fast_b} vs {fast_a} cm");
}

/// Delay of `inlet` behind `weir` at `period_s` (s), and the amplitude ratio inlet / weir.
fn lag_and_ratio(c: &Columns, period_s: f64, from_s: f64) -> (f64, f64) {
    let (t, weir) = after(c, "true_sea_level_cm", from_s);
    let (_, inlet) = after(c, "true_lagoon_level_cm", from_s);
    let hw = fit_harmonic(&t, &weir, period_s, from_s);
    let hi = fit_harmonic(&t, &inlet, period_s, from_s);
    let tau = std::f64::consts::TAU;
    let mut lag = (hw.phase_rad - hi.phase_rad).rem_euclid(tau);
    if lag > 0.5 * tau {
        lag -= tau;
    }
    (lag / tau * period_s, hi.amplitude / hw.amplitude)
}

/// At the paper's 8 min period the two basins part as the offline cross-check shows
/// (docs/physics-cross-check.md: 1.12 s against 0.63 s of inlet delay behind the weir at
/// 522 s, amplitude ratios within 0.03 %): in the closed loop, PI and i-PI alike, the channel
/// delays the inlet behind the weir by more than the two volumes (margin 0.2 s, under half the
/// offline gap), by less than the two-volume delay plus twice the weir-to-inlet wave travel
/// time, and the amplitude ratios stay within 1 %.
#[test]
fn at_the_paper_period_the_channel_delays_the_inlet_more_in_closed_loop() {
    let (period, from) = (480.0, 240.0);
    let travel_s = 1.6 / (plant_emulator::hydraulics::G_M_S2 * 0.335).sqrt();
    for controller in ["PI (Table 3)", "i-PI (rule)"] {
        let (_, a) = run_one(
            &scenario("paper-sinusoid", period, 1440.0, from),
            controller,
            "paper-2v",
        );
        let (_, b) = run_one(
            &scenario("saint-venant-sinusoid", period, 1440.0, from),
            controller,
            "paper-sv",
        );
        let (lag_a, ratio_a) = lag_and_ratio(&a, period, from);
        let (lag_b, ratio_b) = lag_and_ratio(&b, period, from);
        eprintln!(
            "{controller}: inlet behind weir: two-volume {lag_a:.3} s (ratio {ratio_a:.5}), \
             Saint-Venant {lag_b:.3} s (ratio {ratio_b:.5})"
        );
        assert!(lag_b > lag_a + 0.2, "{controller}: {lag_b} s vs {lag_a} s");
        assert!(
            lag_b < lag_a + 2.0 * travel_s,
            "{controller}: {lag_b} s vs {lag_a} s"
        );
        assert!(
            (ratio_a - ratio_b).abs() < 0.01,
            "{controller}: {ratio_a} vs {ratio_b}"
        );
    }
}

/// Two lockstep runs of the channel scenario give the same digests and bytes; the two-volume
/// scenario gives other digests (the channel is what ran).
#[test]
fn two_lockstep_runs_on_the_channel_plant_give_the_same_digest() {
    let digests = |name: &str, tag: &str| {
        let sc = scenario(name, 480.0, 300.0, 60.0);
        let dir = out_dir(tag);
        let s = run_scenario(&sc, &dir, None).expect("run");
        s.controllers
            .iter()
            .map(|c| {
                let bytes = std::fs::read(dir.join(&c.run.recording)).expect("recording");
                (c.run.digest.clone(), bytes)
            })
            .collect::<Vec<_>>()
    };
    let a = digests("saint-venant-sinusoid", "det-a");
    let b = digests("saint-venant-sinusoid", "det-b");
    let c = digests("paper-sinusoid", "det-c");
    assert_eq!(a.len(), 2);
    for ((x, y), z) in a.iter().zip(&b).zip(&c) {
        assert_eq!(x.0, y.0);
        assert!(x.1 == y.1, "recordings differ between two runs");
        assert!(x.1.len() > 10_000, "recording suspiciously short");
        assert_ne!(x.0, z.0, "the channel scenario ran the two volumes?");
    }
}

/// A scenario whose model has a bad `[sea]` table: a model error naming the key, before any
/// run; the tidebench binary says so with exit code 2.
#[test]
fn bad_sea_table_is_a_model_error_before_any_run() {
    let dir = out_dir("bad-sea");
    std::fs::create_dir_all(dir.join("models")).expect("dir");
    std::fs::create_dir_all(dir.join("scenarios")).expect("dir");
    let model = std::fs::read_to_string(repo().join("models/padova-flume-sv.toml"))
        .expect("model")
        .replacen("cells = 16", "cells = 0", 1);
    std::fs::write(dir.join("models/padova-flume-sv.toml"), model).expect("write");
    let sc_text =
        std::fs::read_to_string(repo().join("scenarios/saint-venant-sinusoid.toml")).expect("sc");
    let sc_path = dir.join("scenarios/saint-venant-sinusoid.toml");
    std::fs::write(&sc_path, &sc_text).expect("write");
    let sc = scenario::load(&sc_path).expect("the scenario itself is fine");
    let e = plant_for(&sc, None).expect_err("bad [sea]");
    assert!(e.to_string().contains("sea.cells"), "{e}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .arg("run")
        .arg(&sc_path)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .expect("tidebench");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("sea.cells"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
