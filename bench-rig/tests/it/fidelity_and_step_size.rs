//! Closed-loop agreement on the paper scenarios:
//! - the reduced and the full (paper eq. 1) stepper, driven by the commands the paper scenarios
//!   produce, give the same weir trajectory within `CREST_TOL_MM`; in closed loop they give the
//!   same tracking (ITSE and RMS on the true error within `ITSE_REL_TOL`);
//! - halving the hydraulic RK4 sub-step changes the closed-loop level by less than
//!   `SUBSTEP_TOL_CM`.
//!
//! Both runs of a pair see the same noise (same seed), so what differs is the model alone.

use bench_rig::scenario::{self, FidelitySpec, Scenario};
use bench_rig::summary::run_scenario;
use plant_emulator::{Fidelity, Health};
use std::path::{Path, PathBuf};
use wire::{Seconds, Steps};

const CREST_TOL_MM: f64 = 1e-3;
const ITSE_REL_TOL: f64 = 0.1;
const SUBSTEP_TOL_CM: f64 = 1e-6;

fn load(name: &str) -> Scenario {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let mut sc = scenario::load(&repo.join(format!("scenarios/{name}.toml"))).unwrap();
    sc.file
        .controllers
        .retain(|c| c.name == "PI (Table 3)" || c.name == "i-PI (rule)");
    sc.file.comparisons.clear();
    sc
}

fn column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    lines
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn out(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("tidebench-fidelity-{}-{tag}", std::process::id()))
}

/// Replays the commands a closed-loop run recorded into a fresh plant at `fidelity` (open
/// loop) and returns the crest travel and rotor position at every sample.
fn replay(sc: &Scenario, fidelity: Fidelity, commands: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let plant = bench_rig::summary::plant_for(sc, None)
        .unwrap()
        .with_fidelity(fidelity);
    let (mut state, _) = plant
        .equilibrium(bench_rig::laws::initial_level_cm(sc).unwrap(), 1)
        .unwrap();
    let crest = plant
        .truth_channels()
        .iter()
        .position(|c| c.name == "crest.travel")
        .unwrap();
    let rotor = plant
        .truth_channels()
        .iter()
        .position(|c| c.name == "rotor.position")
        .unwrap();
    let mut truth = vec![0.0; plant.truth_channels().len()];
    let (mut c, mut r) = (Vec::new(), Vec::new());
    for u in commands {
        plant.truth(&state, &mut truth);
        c.push(truth[crest]);
        r.push(truth[rotor]);
        let rep = plant.step(&mut state, Steps(*u as i64), Seconds(0.1));
        assert_eq!(rep.health, Health::Ok);
    }
    (c, r)
}

#[test]
fn reduced_and_full_stepper_agree_on_the_weir_trajectory_of_the_paper_scenarios() {
    for name in ["paper-sinusoid", "paper-ebb", "paper-flood"] {
        let sc = load(name);
        let s = run_scenario(&sc, &out(name), Some(FidelitySpec::Reduced)).unwrap();
        for c in &s.controllers {
            let commands = column(&out(name).join(&c.run.recording), "u_steps");
            let (crest_r, rotor_r) = replay(&sc, Fidelity::Reduced, &commands);
            let (crest_f, rotor_f) = replay(&sc, Fidelity::Full, &commands);
            let dc = max_diff(&crest_r, &crest_f);
            let dr = max_diff(&rotor_r, &rotor_f);
            eprintln!(
                "{name} / {}: max |crest diff| {dc:.3e} mm, max |rotor diff| {dr:.1} steps",
                c.run.name
            );
            assert!(
                dc < CREST_TOL_MM,
                "{name} / {}: crest differs by {dc} mm",
                c.run.name
            );
        }
    }
}

/// In closed loop the two fidelities do not give the same trajectory sample by sample (the
/// rate-limited, rounded i-PI loop amplifies differences of a fraction of a step into a different
/// but equally valid noise-driven path after a few minutes); they give the same tracking.
#[test]
fn reduced_and_full_stepper_give_the_same_tracking_in_closed_loop() {
    let sc = load("paper-sinusoid");
    let reduced = run_scenario(&sc, &out("cl-reduced"), Some(FidelitySpec::Reduced)).unwrap();
    let full = run_scenario(&sc, &out("cl-full"), Some(FidelitySpec::Full)).unwrap();
    for (r, f) in reduced.controllers.iter().zip(&full.controllers) {
        let (mr, mf) = (
            r.run.true_error_metrics.unwrap(),
            f.run.true_error_metrics.unwrap(),
        );
        let d_itse = (mf.itse_cm2_s2 / mr.itse_cm2_s2 - 1.0).abs();
        let d_rms = (mf.rms_error_after_transient_cm / mr.rms_error_after_transient_cm - 1.0).abs();
        eprintln!(
            "{}: true ITSE {:.2} vs {:.2}, RMS after transient {:.5} vs {:.5} cm",
            r.run.name,
            mr.itse_cm2_s2,
            mf.itse_cm2_s2,
            mr.rms_error_after_transient_cm,
            mf.rms_error_after_transient_cm
        );
        assert!(
            d_itse < ITSE_REL_TOL,
            "{}: ITSE differs by {:.1} %",
            r.run.name,
            100.0 * d_itse
        );
        assert!(
            d_rms < ITSE_REL_TOL,
            "{}: RMS differs by {:.1} %",
            r.run.name,
            100.0 * d_rms
        );
    }
}

#[test]
fn halving_the_hydraulic_substep_changes_the_closed_loop_result_by_less_than_the_tolerance() {
    let sc = load("paper-sinusoid");
    let mut fine = load("paper-sinusoid");
    assert!(fine.model_text.contains("max_substep_s = 0.01 "));
    fine.model_text = fine
        .model_text
        .replace("max_substep_s = 0.01 ", "max_substep_s = 0.005 ");
    let a = run_scenario(&sc, &out("coarse"), None).unwrap();
    let b = run_scenario(&fine, &out("fine"), None).unwrap();
    for (x, y) in a.controllers.iter().zip(&b.controllers) {
        let la = column(
            &out("coarse").join(&x.run.recording),
            "true_lagoon_level_cm",
        );
        let lb = column(&out("fine").join(&y.run.recording), "true_lagoon_level_cm");
        let d = max_diff(&la, &lb);
        eprintln!("{}: max |level diff| {d:.3e} cm", x.run.name);
        assert!(d < SUBSTEP_TOL_CM, "{}: {d} cm", x.run.name);
        let di = (x.run.metrics.itse_cm2_s2 / y.run.metrics.itse_cm2_s2 - 1.0).abs();
        assert!(
            di < 0.01,
            "{}: ITSE changes by {:.2} %",
            x.run.name,
            100.0 * di
        );
    }
}
