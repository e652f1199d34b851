//! Every member of the model-free family and both derivative estimators run from a scenario file
//! and track the paper sinusoid on the emulated flume (i-PD and i-PID with a small TD, i-P
//! without the integral, the algebraic window estimator in place of Levant's).

use bench_rig::run::Outcome;
use bench_rig::scenario;
use bench_rig::summary::run_scenario;
use std::path::Path;

fn run_variant(tag: &str, law: &str) -> (Outcome, f64) {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let model = repo.join("models/padova-flume.toml");
    let text = format!(
        "[scenario]\nname = \"family-{tag}\"\nmodel = \"{}\"\nduration_s = 960.0\ncontrol_period_s = 0.1\nseed = 5\n\
         initial_level_cm = 33.5\ntransient_s = 240.0\ncontrolled_sensor = \"probe_inlet\"\n\n\
         [reference]\nkind = \"sinusoid\"\nmean_cm = 33.5\namplitude_cm = 0.75\nperiod_s = 480.0\n\n\
         [[controller]]\nname = \"{tag}\"\n{law}\n",
        model.display()
    );
    let dir = std::env::temp_dir().join(format!("tidebench-family-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    let sc = scenario::load(&path).unwrap();
    let s = run_scenario(&sc, &dir.join("out"), None).unwrap();
    let c = &s.controllers[0];
    (
        c.run.outcome.clone(),
        c.run
            .true_error_metrics
            .unwrap()
            .max_abs_error_after_transient_cm,
    )
}

const LEVANT: &str =
    "derivative = { kind = \"levant\", l_cm_per_s2 = 2.09e-3, discretisation = \"implicit\" }";

#[test]
fn every_model_free_kind_tracks_the_sinusoid() {
    let cases = [
        ("ip", format!("kind = \"ip\"\nalpha_cm_per_s_step = 3.0e-6\nkp_steps_per_cm = 35300.0\n{LEVANT}"), 0.1),
        ("ipi", format!("kind = \"ipi\"\nalpha_cm_per_s_step = 3.0e-6\nkp_steps_per_cm = 35300.0\nti_s = 37.8\n{LEVANT}"), 0.05),
        ("ipd", format!("kind = \"ipd\"\nalpha_cm_per_s_step = 3.0e-6\nkp_steps_per_cm = 35300.0\ntd_s = 1.0\n{LEVANT}"), 0.1),
        ("ipid", format!("kind = \"ipid\"\nalpha_cm_per_s_step = 3.0e-6\nkp_steps_per_cm = 35300.0\nti_s = 37.8\ntd_s = 1.0\n{LEVANT}"), 0.05),
        (
            "ipi-algebraic",
            "kind = \"ipi\"\nalpha_cm_per_s_step = 3.0e-6\nkp_steps_per_cm = 35300.0\nti_s = 37.8\nderivative = { kind = \"algebraic\", window_samples = 64 }".to_string(),
            0.1,
        ),
    ];
    for (tag, law, bound) in cases {
        let (outcome, e) = run_variant(tag, &law);
        eprintln!("{tag}: true max |e| after transient {e:.4} cm");
        assert_eq!(outcome, Outcome::Completed, "{tag}");
        assert!(
            e < bound,
            "{tag}: true max |e| after transient {e} cm, bound {bound}"
        );
    }
}
