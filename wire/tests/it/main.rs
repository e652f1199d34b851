//! The integration tests of the wire crate, one binary: the frames' byte contract against
//! docs/wire-format.md ([`frames`]) and the sequence-number tracker against a slow reference
//! ([`seq`]).

mod common;
mod frames;
mod seq;
