//! hil's integration tests, one binary: the node binaries and the CLI over real Zenoh sessions
//! on loopback (parity with lockstep, hostile and stray peers, the watchdog, the link tuning,
//! an external Python controller). `common` has the shared helpers.

mod common;
mod hil_bad_input;
mod hil_hostile;
mod hil_latency_plot;
mod hil_latency_trust;
mod hil_orphans;
mod hil_parity;
mod hil_python;
mod hil_record_forgery;
mod hil_watchdog;
mod tune_link;
