//! The delay scenarios' i-PIs are the commands' output: "i-PI (rule)" is what
//! `tidebench design` gives (the foundation's rule on the delayed plant), "i-PI delay-aware"
//! what `tidebench tune` gives (delay from the step test's dead time, predictor on the measured
//! input gain), each to the 5 significant figures the files carry. If the plant, the rule or
//! the identification changes, this names the file to regenerate.

use bench_rig::design::ipi_rule;
use bench_rig::run::limits_for;
use bench_rig::scenario::{self, ControllerSpec, DerivativeSpec};
use bench_rig::summary::{identify_plant, plant_for};
use bench_rig::tune;
use std::path::Path;

fn close(a: f64, b: f64) -> bool {
    ((a - b) / b).abs() < 1e-3
}

fn levant_l(spec: &ControllerSpec) -> f64 {
    match spec.derivative {
        Some(DerivativeSpec::Levant { l_cm_per_s2, .. }) => l_cm_per_s2,
        _ => panic!("{}: not Levant", spec.name),
    }
}

#[test]
fn delay_scenario_ipis_are_design_and_tune_output() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    for d in [1, 2, 4] {
        let name = format!("delay-{d}s");
        let sc = scenario::load(&repo.join(format!("scenarios/{name}.toml"))).unwrap();
        let get = |n: &str| sc.file.controllers.iter().find(|c| c.name == n).unwrap();
        let plant = plant_for(&sc, None).unwrap();
        let id = identify_plant(&sc, &plant).unwrap();
        let h = *sc.file.scenario.control_period_s.get_ref();
        let rule = ipi_rule(&id, h, limits_for(&sc, &plant).max_rate_steps_per_s).unwrap();
        let spec = get("i-PI (rule)");
        let msg = format!("{name}: i-PI (rule) differs from `tidebench design`: {rule:?}");
        assert!(
            close(
                ControllerSpec::gain(&spec.alpha_cm_per_s_step),
                rule.alpha_cm_per_s_step
            ),
            "{msg}"
        );
        assert!(
            close(
                ControllerSpec::gain(&spec.kp_steps_per_cm),
                rule.kp_steps_per_cm
            ),
            "{msg}"
        );
        assert!(close(ControllerSpec::gain(&spec.ti_s), rule.ti_s), "{msg}");
        assert!(close(levant_l(spec), rule.levant_l_cm_per_s2), "{msg}");

        let t = tune::tune(&sc, 5).unwrap();
        let da = t.ipi_delay.expect("a dead time of several periods");
        let spec = get("i-PI delay-aware");
        let msg = format!("{name}: i-PI delay-aware differs from `tidebench tune`: {t:?}");
        assert_eq!(
            spec.delay_samples.as_ref().map(|v| *v.get_ref()),
            Some(t.delay_samples),
            "{msg}"
        );
        assert!(
            close(
                ControllerSpec::gain(&spec.alpha_cm_per_s_step),
                da.alpha_cm_per_s_step
            ),
            "{msg}"
        );
        assert!(
            close(
                ControllerSpec::gain(&spec.kp_steps_per_cm),
                da.kp_steps_per_cm
            ),
            "{msg}"
        );
        assert!(close(ControllerSpec::gain(&spec.ti_s), da.ti_s), "{msg}");
        assert!(
            close(
                ControllerSpec::gain(&spec.predictor_gain_cm_per_s_step),
                t.fopdt.input_gain_cm_per_s_step.mean
            ),
            "{msg}"
        );
        assert!(
            close(
                levant_l(spec),
                da.levant_l_cm_per_s2
                    .max(2.0 * t.reference_curvature_cm_per_s2)
            ),
            "{msg}"
        );
    }
}
