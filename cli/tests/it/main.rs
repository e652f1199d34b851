//! The `tidebench` CLI's integration tests, one binary: the binary as a user runs it (exit
//! codes, outputs, bad input). `common` has the shared helpers; testkit's counting allocator
//! is the global allocator, for the allocation budgets of the hostile-input targets.

#[global_allocator]
static ALLOC: testkit::alloc::Counting = testkit::alloc::Counting;

mod bad_input;
mod bounded;
mod bounded_work;
mod cli;
mod common;
mod conceal_cli;
mod concealed_independent;
mod diagnose_damaged;
mod diagnose_rigs;
mod emulate;
mod faults_shipped;
mod hostile_input;
mod no_data_lost;
mod no_pass_on_nothing;
mod one_writer;
mod readme_matches;
mod recording_readers;
mod replay;
mod replay_damaged;
mod report_in_browser;
mod saint_venant_loop;
mod sane_values;
mod shipped;
mod spreadsheet;
mod sweep;
mod tune;
mod verdicts;
mod walkthrough;
