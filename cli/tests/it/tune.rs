//! `tidebench tune` (bench-rig/src/tune.rs): the tuned scenario runs and `check` accepts it,
//! the tuned controllers match or beat the foundation's on the paper scenarios, and retuning
//! after a +-30 % plant change is one command whose output still holds the thresholds.

use crate::common::{repo, tidebench, tmp};
use bench_rig::run::{run_controller, ControllerRun, Outcome};
use bench_rig::scenario::{self, Scenario};
use bench_rig::summary::plant_for;
use bench_rig::tune;

fn run_named(sc: &Scenario, name: &str, out: &std::path::Path) -> ControllerRun {
    let plant = plant_for(sc, None).unwrap();
    let spec = sc
        .file
        .controllers
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("{}: no controller `{name}`", sc.path.display()));
    let run = run_controller(sc, &plant, spec, out).unwrap();
    assert_eq!(run.outcome, Outcome::Completed, "{name}");
    run
}

/// Stated tolerance: a tuned controller "matches" the foundation's when its ITSE is at most
/// 1.1 x (the tuning averages five step tests where the foundation's rule used one).
const MATCH: f64 = 1.1;

#[test]
fn tuned_controllers_match_or_beat_the_foundations_on_the_paper_scenarios() {
    let out = tmp("tune-paper");
    for name in ["paper-sinusoid", "paper-ebb", "paper-flood"] {
        let base = scenario::load(&repo().join(format!("scenarios/{name}.toml"))).unwrap();
        let t = tune::tune(&base, 5).unwrap();
        let path = repo().join(format!("scenarios/{name}-tuned.toml"));
        let text = tune::tuned_scenario_text(&base, &t, &path, "test").unwrap();
        let tuned = scenario::parse(&text, &path).unwrap();
        let pi = run_named(&base, "PI (Table 3)", &out).metrics.itse_cm2_s2;
        let ipi = run_named(&base, "i-PI (rule)", &out).metrics.itse_cm2_s2;
        let amigo = run_named(&tuned, tune::AMIGO_NAME, &out)
            .metrics
            .itse_cm2_s2;
        let tuned_ipi = run_named(&tuned, tune::IPI_NAME, &out).metrics.itse_cm2_s2;
        assert!(
            amigo <= MATCH * pi,
            "{name}: AMIGO {amigo} vs PI (Table 3) {pi}"
        );
        assert!(
            tuned_ipi <= MATCH * ipi,
            "{name}: tuned i-PI {tuned_ipi} vs i-PI (rule) {ipi}"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn tune_writes_a_scenario_that_check_accepts() {
    let dir = tmp("tune-cli");
    let out = dir.join("tuned.toml");
    let base = repo().join("scenarios/paper-sinusoid.toml");
    let (code, stdout, stderr) = tidebench(&[
        "tune",
        base.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(stdout.contains("FOPDT (5 step tests"), "{stdout}");
    let text = std::fs::read_to_string(&out).unwrap();
    for name in [tune::SIMC_NAME, tune::AMIGO_NAME, tune::IPI_NAME] {
        assert!(text.contains(name), "{name} missing:\n{text}");
    }
    let (code, stdout, stderr) = tidebench(&[
        "check",
        out.to_str().unwrap(),
        "--out",
        dir.join("check").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn retuning_after_a_30_percent_plant_change_holds_the_thresholds() {
    let dir = tmp("tune-retune");
    let base = repo().join("scenarios/paper-sinusoid.toml");
    let mut files = Vec::new();
    for scale in [
        "weir.discharge_coefficient=0.7",
        "weir.discharge_coefficient=1.3",
        "inlet.area_m2=0.7",
        "inlet.area_m2=1.3",
        "pump.flow_m3_s=0.7",
        "pump.flow_m3_s=1.3",
    ] {
        let out = dir.join(format!("{scale}.toml"));
        // One command per plant change.
        let (code, stdout, stderr) = tidebench(&[
            "tune",
            base.to_str().unwrap(),
            "--scale",
            scale,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{scale}: {stdout}\n{stderr}");
        // The change is in the tuned scenario, so check runs the changed plant.
        let sc = scenario::load(&out).unwrap();
        let pl = sc.file.plant.as_ref().expect("[plant]");
        assert_eq!(pl.scale.len(), 1, "{scale}");
        files.push(out.to_str().unwrap().to_string());
    }
    let mut args = vec!["check".to_string()];
    args.extend(files);
    args.push("--out".into());
    args.push(dir.join("check").to_str().unwrap().into());
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, stdout, stderr) = tidebench(&refs);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn tune_rejects_a_bad_scale_flag_with_exit_2() {
    let dir = tmp("tune-bad");
    let base = repo().join("scenarios/paper-sinusoid.toml");
    for bad in [
        "weir.discharge_coefficient=abc",
        "nosuch.field=1.1",
        "weir=1.1",
    ] {
        let (code, _, stderr) = tidebench(&[
            "tune",
            base.to_str().unwrap(),
            "--scale",
            bad,
            "--out",
            dir.join("x.toml").to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{bad}: {stderr}");
        assert!(stderr.contains("error:"), "{stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
