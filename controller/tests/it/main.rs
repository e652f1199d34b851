//! The integration tests of the controller crate, one binary: property tests of its public
//! contract ([`properties`]; proptest's saved failure cases are in
//! `properties.proptest-regressions` beside it).

mod properties;
