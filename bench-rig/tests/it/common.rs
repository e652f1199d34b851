//! Helpers the library's integration tests share.

pub use testkit::{repo, tmp};

/// `scenario` (a file of scenarios/) with only its `i-PI (rule)` controller and no
/// comparison, run in process into the fresh folder [`tmp`]`(tag)`: the scenario, its summary
/// and the folder.
pub fn run_rule_ipi_alone(
    scenario: &str,
    tag: &str,
) -> (
    bench_rig::scenario::Scenario,
    bench_rig::summary::Summary,
    std::path::PathBuf,
) {
    let mut sc = bench_rig::scenario::load(&repo().join("scenarios").join(scenario)).unwrap();
    sc.file.controllers.retain(|c| c.name == "i-PI (rule)");
    sc.file.comparisons.clear();
    let out = tmp(tag);
    let summary = bench_rig::summary::run_scenario(&sc, &out, None).unwrap();
    (sc, summary, out)
}
