//! One control period as the loop produced it, and where it goes: the types the loop, the
//! transports, the recorder and the fault tally share (a leaf: it names no other module).

use controller::{ControlOutput, RefSample};
use plant_emulator::Health;
use wire::Seconds;

/// One control period as the loop produced it: what a [`RowSink`] receives.
#[derive(Clone, Copy, Debug)]
pub struct Row<'a> {
    /// Period number, 0 first (the recording's `seq`).
    pub k: u64,
    pub t: Seconds,
    pub reference: RefSample,
    /// Measured controlled level.
    pub y_cm: f64,
    /// The command applied for this period.
    pub out: ControlOutput,
    pub sensors: &'a [f64],
    pub truth: &'a [f64],
    /// Plant health after the period.
    pub health: Health,
    pub at_end_stop: bool,
    /// Bit i: fault i of the scenario's `[[fault]]` list had its window on this period
    /// (0 without faults).
    pub fault_active: u32,
    /// Bit i: fault i acted on this period (a frame dropped, a reading changed, steps lost...).
    pub fault_effect: u32,
}

/// Where the loop puts each period: the recorder and the metrics in process, a publisher in the
/// plant-emulator binary (whose bench then feeds the same `run::Scoring`).
pub trait RowSink {
    type Error: std::fmt::Display;
    fn row(&mut self, row: &Row<'_>) -> Result<(), Self::Error>;
}
