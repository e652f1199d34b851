//! The integration tests of the diagnosis, one binary: bad input gets a clear error and no
//! panic ([`bad_input`]); acceptance on the real benchmarks shipped under data/, fitted and
//! selected on the estimation record and scored once on the untouched test record
//! ([`real_data`]); a rig the diagnosis has no code for, diagnosed as its components from
//! recordings the emulator made with an effect concealed ([`new_rigs`]).

mod bad_input;
mod new_rigs;
mod real_data;
