//! The bench library's integration tests, one binary (one link, one process): each module is
//! a file of one idea, named as what it proves. `common` has the shared helpers; testkit's
//! per-thread counting allocator is the global allocator, for the no-allocation tests.

#[global_allocator]
static ALLOC: testkit::alloc::Counting = testkit::alloc::Counting;

mod alpha_bound_on_flume;
mod common;
mod delay_scenarios_match_tune;
mod determinism;
mod diagnosis_flume;
mod diagnosis_own_suite;
mod diagnosis_verdicts;
mod faults;
mod faults_no_alloc;
mod fidelity_and_step_size;
mod gauge_reference;
mod mcap_recording;
mod model_free_family;
mod no_alloc;
mod no_pass_on_nothing;
mod paper_findings;
mod parquet_recording;
mod report_figures;
mod rule_matches_scenarios;
mod shipped_digests;
mod tracking_envelope;
