//! The integration tests of the diagnosis, one binary: bad input gets a clear error and no
//! panic ([`bad_input`]); acceptance on the real benchmarks shipped under data/, fitted and
//! selected on the estimation record and scored once on the untouched test record
//! ([`real_data`]).

mod bad_input;
mod real_data;
