//! The paper's finding on the emulated flume (Rampazzo et al. 2019, Table 4 and section 6), with
//! the control period h and the run length taken from the scenario files (0.1 s and 1440 s).

use bench_rig::run::Outcome;
use bench_rig::scenario;
use bench_rig::summary::{run_scenario, Summary};
use std::path::Path;

fn run(name: &str) -> Summary {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let sc = scenario::load(&repo.join(format!("scenarios/{name}.toml"))).unwrap();
    let out = std::env::temp_dir().join(format!("tidebench-paper-{}-{name}", std::process::id()));
    run_scenario(&sc, &out, None).unwrap()
}

fn controller<'a>(s: &'a Summary, name: &str) -> &'a bench_rig::summary::ControllerSummary {
    s.controllers.iter().find(|c| c.run.name == name).unwrap()
}

#[test]
fn on_the_sinusoid_the_pi_itse_is_at_least_four_times_the_ipi_itse() {
    let s = run("paper-sinusoid");
    assert_eq!(s.control_period_s, 0.1);
    assert_eq!(s.run_length_s, 1440.0);
    let pi = controller(&s, "PI (Table 3)");
    let ipi = controller(&s, "i-PI (rule)");
    assert_eq!(pi.run.outcome, Outcome::Completed);
    assert_eq!(ipi.run.outcome, Outcome::Completed);
    assert_eq!(pi.run.metrics.run_length_s, ipi.run.metrics.run_length_s);
    let ratio = pi.run.metrics.itse_cm2_s2 / ipi.run.metrics.itse_cm2_s2;
    assert!(ratio >= 4.0, "ITSE PI / i-PI = {ratio}");
}

#[test]
fn with_the_ipi_the_error_stays_within_a_tenth_of_a_cm_on_ebb_and_flood_tides() {
    for name in ["paper-ebb", "paper-flood"] {
        let s = run(name);
        let ipi = controller(&s, "i-PI (rule)");
        assert_eq!(ipi.run.outcome, Outcome::Completed, "{name}");
        let e = ipi.run.metrics.max_abs_error_after_transient_cm;
        assert!(
            e <= 0.1,
            "{name}: max |e| after {} s = {e} cm",
            s.transient_s
        );
    }
}

#[test]
fn table_3_ipi_run_literally_fails_and_the_design_check_says_why() {
    let s = run("paper-sinusoid");
    let lit = controller(&s, "i-PI (Table 3, literal)");
    let rule = controller(&s, "i-PI (rule)");
    // It does not track: either the plant leaves its range or the error is far beyond the rule's.
    let tracks = lit.run.outcome == Outcome::Completed
        && lit.run.metrics.max_abs_error_after_transient_cm
            <= 10.0 * rule.run.metrics.max_abs_error_after_transient_cm;
    assert!(
        !tracks,
        "Table 3 taken literally tracked: {:?}",
        lit.run.metrics
    );
    let d = lit.design_check.unwrap();
    // alpha is 5 orders of magnitude above this flume's input gain: the cancellation pole
    // b/(alpha h) is far slower than 1/TI, which the Routh condition needs.
    assert!(
        d.cancellation_rad_s < d.routh_min_cancellation_rad_s,
        "{d:?}"
    );
    assert!(d.verdict.contains("alpha too large"), "{}", d.verdict);
    let r = rule.design_check.unwrap();
    assert_eq!(r.verdict, "inside all three bounds", "{r:?}");
}
