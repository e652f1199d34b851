//! The vocabulary both sides of the plant/controller link share: unit types, the HIL frame
//! layouts ([`frame`], documented byte by byte in docs/wire-format.md) and sequence-number
//! bookkeeping ([`seq`]).
//!
//! `no_std`, no allocation. Architecture invariant: this crate knows neither the plant model nor
//! any control law; it only names the quantities that cross the link and their units.
#![no_std]

pub mod frame;
pub mod seq;
pub mod units;

pub use frame::{
    peek_kind, Command, DecodeError, Frame, Kind, SensorSample, Source, Status, CHANNEL_COMMAND,
    CHANNEL_SAMPLE, CHANNEL_STATUS, DEFAULT_PREFIX, WIRE_VERSION,
};
pub use seq::{SeqClass, SeqCounters, SeqTracker};
pub use units::{Seconds, Steps};
