//! The i-PI parameters in the shipped scenarios are the output of the documented rule
//! (controller::tuning::ipi_from_rule) applied to a step test on the scenario's flume, rounded to three
//! significant figures: if the plant or the rule changes, this test says which file to update
//! (`tidebench design SCENARIO` prints the new values).

use bench_rig::design::ipi_rule;
use bench_rig::run::limits_for;
use bench_rig::scenario::{self, ControllerSpec, DerivativeSpec};
use bench_rig::summary::{identify_plant, plant_for};
use std::path::Path;

fn close(a: f64, b: f64) -> bool {
    ((a - b) / b).abs() < 0.006
}

#[test]
fn shipped_ipi_parameters_are_the_rules_output() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    for name in [
        "paper-sinusoid",
        "paper-ebb",
        "paper-flood",
        "paper-triangle",
        "mayport-ebb",
    ] {
        let sc = scenario::load(&repo.join(format!("scenarios/{name}.toml"))).unwrap();
        let plant = plant_for(&sc, None).unwrap();
        let id = identify_plant(&sc, &plant).unwrap();
        let h = *sc.file.scenario.control_period_s.get_ref();
        let d = ipi_rule(&id, h, limits_for(&sc, &plant).max_rate_steps_per_s).unwrap();
        let spec = sc
            .file
            .controllers
            .iter()
            .find(|c| c.name == "i-PI (rule)")
            .unwrap();
        let alpha = ControllerSpec::gain(&spec.alpha_cm_per_s_step);
        let kp = ControllerSpec::gain(&spec.kp_steps_per_cm);
        let ti = ControllerSpec::gain(&spec.ti_s);
        let Some(DerivativeSpec::Levant { l_cm_per_s2, .. }) = spec.derivative else {
            panic!("{name}: not Levant")
        };
        let msg = format!("{name}: scenario has alpha {alpha}, kp {kp}, ti {ti}, L {l_cm_per_s2}; the rule gives {d:?}");
        assert!(close(alpha, d.alpha_cm_per_s_step), "{msg}");
        assert!(close(kp, d.kp_steps_per_cm), "{msg}");
        assert!(close(ti, d.ti_s), "{msg}");
        assert!(close(l_cm_per_s2, d.levant_l_cm_per_s2), "{msg}");
    }
}
