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
    /// Time of the period's sample since the start of the run, t = k h \[s\].
    pub t: Seconds,
    /// The reference level yr \[cm\] and its exact derivative dyr/dt \[cm/s\] at `t`.
    pub reference: RefSample,
    /// Measured controlled level y \[cm\]: the controlled sensor's reading as the plant side
    /// gave it (noise and any sensor fault included, before the `[faults]` plausibility check).
    pub y_cm: f64,
    /// The command applied for this period.
    pub out: ControlOutput,
    /// Every sensor reading of the period, in the model's sensor order and units (after the
    /// fault layer's sensor faults, when there is one).
    pub sensors: &'a [f64],
    /// The plant's noise-free truth channels, in the model's order (what the emulator knows
    /// and a real rig does not; empty when the plant reports none).
    pub truth: &'a [f64],
    /// Plant health after the period.
    pub health: Health,
    /// The drive hit an end stop during the period or rests on the one beyond which its target
    /// lies (its own travel limit, or a spurious `end_stop` fault holding it back).
    pub at_end_stop: bool,
    /// Bit i: fault i of the scenario's `[[fault]]` list had its window on this period
    /// (0 without faults).
    pub fault_active: u32,
    /// Bit i: fault i acted on this period (a frame dropped, a reading changed, steps lost...).
    pub fault_effect: u32,
}

/// Where the loop puts each period: the recorder and the metrics in process, a publisher in the
/// plant emulator binary `tidebench-plant` (whose bench then feeds the same `run::Scoring`).
pub trait RowSink {
    /// Why a row could not be taken (a recording write error); `Infallible` for sinks that
    /// only keep numbers in memory.
    type Error: std::fmt::Display;
    /// Takes one period. An error ends the loop at once: `run::run_loop` returns it.
    fn row(&mut self, row: &Row<'_>) -> Result<(), Self::Error>;
}
