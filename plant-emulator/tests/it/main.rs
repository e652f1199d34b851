//! The integration tests of the plant emulator, one binary: malformed model files
//! ([`model_errors`]), scenario physics of the assembled plant ([`physics`]), proptest
//! properties ([`properties`]), the pump fault hook ([`pump_hook`]), the Saint-Venant channel
//! offline ([`saint_venant`]) and in the loop ([`sea_model`]), and the sensors' transport delay
//! ([`sensor_delay`]), rigs other than the flume from the component library ([`rigs`]) and
//! their model files' errors ([`rig_errors`]) and properties ([`rig_properties`]); shared fixtures in [`common`].
//!
//! The one test target outside this binary is `tests/rapier_drive.rs` (feature `rapier`, its
//! own `[[test]]` in Cargo.toml), which CI runs by name.

mod common;
mod model_errors;
mod physics;
mod properties;
mod pump_hook;
mod rig_errors;
mod rig_properties;
mod rigs;
mod saint_venant;
mod sea_model;
mod sensor_delay;
