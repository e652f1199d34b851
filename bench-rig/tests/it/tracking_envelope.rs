//! Tracking inside the apparatus envelope: for random references (mean, range, period,
//! asymmetry and its phase) the rule-tuned i-PI of paper-sinusoid.toml, unchanged, keeps the true
//! error after the transient under 0.1 cm. The envelope: mean 31-36 cm (the weir travel covers
//! about 28.5-38.5 cm), range 0.5-2 cm, period 6-16 min, a4/a2 0-0.2, psi anywhere.

use bench_rig::run::Outcome;
use bench_rig::scenario;
use bench_rig::summary::run_scenario;
use proptest::prelude::*;
use std::path::Path;

const BOUND_CM: f64 = 0.1;

fn scenario_text(mean: f64, range: f64, period: f64, ratio: f64, psi: f64) -> String {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let base = std::fs::read_to_string(repo.join("scenarios/paper-sinusoid.toml")).unwrap();
    // Keep the header and the rule-tuned i-PI; replace the reference, run length and transient.
    let ipi_start = base.find("[[controller]]\nname = \"i-PI (rule)\"").unwrap();
    let ipi = &base[ipi_start..];
    let ipi_end = ipi[1..]
        .find("[[controller]]")
        .map(|i| i + 1)
        .unwrap_or(ipi.len());
    let header_end = base.find("[reference]").unwrap();
    let model = repo.join("models/padova-flume.toml");
    let header = base[..header_end]
        .replace("../models/padova-flume.toml", model.to_str().unwrap())
        .replace(
            "duration_s = 1440.0",
            &format!("duration_s = {:.1}", 2.5 * period),
        )
        .replace(
            "transient_s = 240.0",
            &format!("transient_s = {:.1}", 0.75 * period),
        )
        .replace(
            "initial_level_cm = 33.5",
            &format!("initial_level_cm = {mean}"),
        );
    format!(
        "{header}[reference]\nkind = \"tide\"\nmean_cm = {mean}\nrange_cm = {range}\nperiod_s = {period}\nratio_a4_a2 = {ratio}\npsi_deg = {psi}\n\n{}",
        &ipi[..ipi_end]
    )
    .replace("itse_max_cm2_s2 = 200.0\n", "")
}

proptest! {
    // a failure's seed is saved beside this file (tracking_envelope.proptest-regressions), not
    // in proptest's default folder for a binary's main.rs
    #![proptest_config(ProptestConfig {
        cases: 10,
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::WithSource("proptest-regressions"),
        )),
        ..ProptestConfig::default()
    })]
    #[test]
    fn ipi_error_after_transient_stays_under_the_bound(mean in 31.0f64..36.0, range in 0.5f64..2.0,
                                                        period in 360.0f64..960.0, ratio in 0.0f64..0.2,
                                                        psi in 0.0f64..360.0) {
        let text = scenario_text(mean, range, period, ratio, psi);
        let dir = std::env::temp_dir().join(format!("tidebench-envelope-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("case.toml");
        std::fs::write(&path, &text).unwrap();
        let sc = scenario::load(&path).unwrap();
        let s = run_scenario(&sc, &dir.join("out"), None).unwrap();
        let c = &s.controllers[0];
        prop_assert_eq!(&c.run.outcome, &Outcome::Completed);
        let e = c.run.true_error_metrics.unwrap().max_abs_error_after_transient_cm;
        prop_assert!(e < BOUND_CM, "true max |e| {} cm for mean {} range {} period {} ratio {} psi {}", e, mean, range, period, ratio, psi);
    }
}
