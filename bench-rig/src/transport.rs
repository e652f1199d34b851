//! The transport seam: how a sensor sample reaches the controller and a command comes back.
//!
//! The lockstep loop in [`crate::run`] talks only to these two traits. The in-process
//! implementations below call the controller and the plant directly; the Zenoh transport (the two
//! binaries) implements the same traits, so neither the loop nor the controller changes with the
//! transport.

use controller::{ControlOutput, Controller, RefSample};
use plant_emulator::{Plant, PlantState, StepReport};
use wire::{Seconds, Steps};

/// What the bench hands the controller each control period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorFrame<'a> {
    /// Sequence number of the sample, 0 for the first period.
    pub seq: u64,
    /// Time of the sample since the start of the run.
    pub t: Seconds,
    /// Measured controlled level.
    pub y_cm: f64,
    /// Reference value and exact derivative at `t`.
    pub reference: RefSample,
    /// Every sensor channel in the model's order (a wire transport sends the sea probe and the
    /// weir potentiometer from here).
    pub sensors: &'a [f64],
    /// First frame of a run: the controller resets bumplessly to this applied command, at this
    /// frame's level, before answering (the wire's `reset` flag with `applied_steps`).
    pub reset: Option<Steps>,
    /// Last frame of the run (the wire's `final` flag).
    pub final_sample: bool,
}

/// What comes back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandFrame {
    /// The sequence number of the sample this command answers.
    pub seq_echo: u64,
    /// The controller's output for that sample: the command `u` the plant is to hold for the
    /// period, with the law's diagnostics (raw value, saturation, sample validity, F and dy
    /// estimates).
    pub output: ControlOutput,
}

/// A link failure: the loop stops and keeps what it recorded.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// No command answered the sample in time (a lockstep Zenoh link: the startup timeout for
    /// the first sample, the command timeout for the others).
    #[error("no command for sample {seq} within {timeout_s} s")]
    Timeout {
        /// Sequence number of the unanswered sample.
        seq: u64,
        /// How long the link waited \[s\].
        timeout_s: f64,
    },
    /// A command answered another sample than the one just sent.
    #[error("command answers sample {got}, expected {expected}")]
    OutOfSequence {
        /// The sample the command should have answered.
        expected: u64,
        /// The sample it names.
        got: u64,
    },
    /// The transport itself failed (a publish or receive error); the payload is its message.
    #[error("link closed: {0}")]
    Closed(String),
}

/// The controller side of the loop.
pub trait ControllerLink {
    /// Delivers one sample and returns the command that answers it; `dt` is the control period.
    /// A frame with `reset` set first restarts the controller bumplessly.
    fn exchange(&mut self, frame: &SensorFrame<'_>, dt: Seconds)
        -> Result<CommandFrame, LinkError>;
    /// Fault layer only (`crate::faults`): bits of the faults whose window is on this period and
    /// of those that acted. Plain links have none.
    fn fault_bits(&self) -> (u32, u32) {
        (0, 0)
    }
}

/// The plant side of the loop.
pub trait PlantLink {
    /// Sensor channels in the model's order.
    fn sense(&mut self, out: &mut [f64]);
    /// Noise-free channels for the recording (the plant emulator knows them; a real rig may not).
    fn truth(&mut self, out: &mut [f64]);
    /// Holds `target` for `dt` and advances the plant.
    fn apply(&mut self, target: Steps, dt: Seconds) -> StepReport;
    /// Period `k` starts (called by the loop before `sense`; the fault layer keeps time by it).
    fn begin_period(&mut self, _k: u64) {}
    /// Actuator fault hook: scale every pump's flow by `factor` from the next `apply` on (see
    /// `plant_emulator::PlantState::set_pump_flow_factor`). Returns false when the plant has no
    /// such hook (a real rig).
    fn set_pump_flow_factor(&mut self, _factor: f64) -> bool {
        false
    }
    /// Fault layer only: as [`ControllerLink::fault_bits`].
    fn fault_bits(&self) -> (u32, u32) {
        (0, 0)
    }
}

/// A borrowed link is a link (so a decorator can wrap a link its owner still needs afterwards).
impl<C: ControllerLink + ?Sized> ControllerLink for &mut C {
    fn exchange(
        &mut self,
        frame: &SensorFrame<'_>,
        dt: Seconds,
    ) -> Result<CommandFrame, LinkError> {
        (**self).exchange(frame, dt)
    }
    fn fault_bits(&self) -> (u32, u32) {
        (**self).fault_bits()
    }
}

impl<P: PlantLink + ?Sized> PlantLink for &mut P {
    fn sense(&mut self, out: &mut [f64]) {
        (**self).sense(out)
    }
    fn truth(&mut self, out: &mut [f64]) {
        (**self).truth(out)
    }
    fn apply(&mut self, target: Steps, dt: Seconds) -> StepReport {
        (**self).apply(target, dt)
    }
    fn begin_period(&mut self, k: u64) {
        (**self).begin_period(k)
    }
    fn set_pump_flow_factor(&mut self, factor: f64) -> bool {
        (**self).set_pump_flow_factor(factor)
    }
    fn fault_bits(&self) -> (u32, u32) {
        (**self).fault_bits()
    }
}

/// A controller called directly, in this process.
pub struct InProcessController<C: Controller> {
    /// The control law, reset and updated directly by [`ControllerLink::exchange`].
    pub controller: C,
}

impl<C: Controller> ControllerLink for InProcessController<C> {
    fn exchange(
        &mut self,
        frame: &SensorFrame<'_>,
        dt: Seconds,
    ) -> Result<CommandFrame, LinkError> {
        if let Some(u0) = frame.reset {
            self.controller.reset(u0, frame.y_cm);
        }
        let output = self.controller.update(frame.y_cm, frame.reference, dt);
        Ok(CommandFrame {
            seq_echo: frame.seq,
            output,
        })
    }
}

/// The plant emulator stepped directly, in this process. The caller owns the state.
pub struct InProcessPlant<'a> {
    /// The plant model (shared, immutable).
    pub plant: &'a Plant,
    /// This run's plant state, integrated by [`PlantLink::apply`].
    pub state: PlantState,
}

impl PlantLink for InProcessPlant<'_> {
    fn sense(&mut self, out: &mut [f64]) {
        self.plant.sense(&mut self.state, out);
    }

    fn truth(&mut self, out: &mut [f64]) {
        self.plant.truth(&self.state, out);
    }

    fn apply(&mut self, target: Steps, dt: Seconds) -> StepReport {
        self.plant.step(&mut self.state, target, dt)
    }

    fn set_pump_flow_factor(&mut self, factor: f64) -> bool {
        self.state.set_pump_flow_factor(factor);
        true
    }
}

/// The plant emulator's per-period record for the bench, on `<prefix>/record`.
///
/// Emulator-only (it carries the noise-free truth channels a real rig does not have): it is not
/// part of the board wire format of docs/wire-format.md. Little-endian, fixed layout per model:
///
/// | offset | size | field |
/// |---|---|---|
/// | 0 | 1 | `b'R'` (row) or `b'E'` (end of run; the rest is UTF-8 JSON: outcome and link stats) |
/// | 1 | 1 | version ([`VERSION`](record::VERSION)) |
/// | 2 | 1 | number of sensors S |
/// | 3 | 1 | number of truth channels T |
/// | 4 | 8 | k (u64) |
/// | 12 | 8 × 8 | t_s, yr_cm, dyr_cm_per_s, y_cm, u_unlimited_steps, f_hat_cm_per_s, dy_hat_cm_per_s, health value (f64) |
/// | 76 | 8 | u_steps (i64) |
/// | 84 | 1 | bits: saturated, sample_valid, at_end_stop |
/// | 85 | 1 | health: 0 ok, 1 non-finite, 2 out of range |
/// | 86 | 32 | health quantity name, UTF-8, zero padded |
/// | 118 | 4 | fault_active (u32: bit i, fault i's window is on) |
/// | 122 | 4 | fault_effect (u32: bit i, fault i acted this period) |
/// | 126 | 8 S | sensors (f64) |
/// | 126 + 8 S | 8 T | truth channels (f64) |
pub mod record {
    use crate::row::Row;
    use controller::{ControlOutput, RefSample};
    use plant_emulator::Health;
    use wire::{Seconds, Steps};

    /// Layout version of the record, byte 1 (2: the fault masks at bytes 118..126).
    pub const VERSION: u8 = 2;
    /// Tag (byte 0) of a row record: one control period.
    pub const ROW: u8 = b'R';
    /// Tag (byte 0) of the end-of-run record: the rest after the version byte is UTF-8 JSON.
    pub const END: u8 = b'E';
    const FIXED: usize = 126;
    const NAME: usize = 32;

    /// Bytes of a row record for a model with `n_sensors` and `n_truth` channels.
    pub const fn len(n_sensors: usize, n_truth: usize) -> usize {
        FIXED + 8 * (n_sensors + n_truth)
    }

    /// Why a record could not be read.
    #[derive(Debug, thiserror::Error, PartialEq)]
    pub enum RecordError {
        /// The record is not [`len`] bytes long for the model's channel counts.
        #[error("record of {got} bytes, expected {expected}")]
        Length {
            /// Bytes received.
            got: usize,
            /// Bytes a row record of this model has.
            expected: usize,
        },
        /// Another layout version (the payload) than [`VERSION`]: an emulator of another
        /// release.
        #[error("record version {0}, expected {VERSION}")]
        Version(u8),
        /// The record's channel counts (bytes 2 and 3) are not the model's: the emulator runs
        /// another model.
        #[error(
            "record for {got_s} sensors and {got_t} truth channels, the model has {s} and {t}"
        )]
        Shape {
            /// Sensors the record says it carries.
            got_s: usize,
            /// Truth channels the record says it carries.
            got_t: usize,
            /// Sensors of the model.
            s: usize,
            /// Truth channels of the model.
            t: usize,
        },
        /// Byte 0 (the payload; 0 for an empty record) is not [`ROW`].
        #[error("not a row record (tag {0})")]
        Tag(u8),
    }

    /// Writes `row` into `out` (exactly [`len`] bytes, preallocated by the caller).
    pub fn encode_row(row: &Row<'_>, out: &mut [u8]) {
        let (ns, nt) = (row.sensors.len(), row.truth.len());
        debug_assert_eq!(out.len(), len(ns, nt));
        out[0] = ROW;
        out[1] = VERSION;
        out[2] = ns as u8;
        out[3] = nt as u8;
        out[4..12].copy_from_slice(&row.k.to_le_bytes());
        let (code, value, name): (u8, f64, &str) = match row.health {
            Health::Ok => (0, 0.0, ""),
            Health::NonFinite { quantity } => (1, 0.0, quantity),
            Health::OutOfRange { quantity, value } => (2, value, quantity),
        };
        let o = &row.out;
        let f = [
            row.t.s(),
            row.reference.y_cm,
            row.reference.dy_cm_per_s,
            row.y_cm,
            o.u_unlimited,
            o.f_hat_cm_per_s,
            o.dy_hat_cm_per_s,
            value,
        ];
        for (i, v) in f.iter().enumerate() {
            out[12 + 8 * i..20 + 8 * i].copy_from_slice(&v.to_le_bytes());
        }
        out[76..84].copy_from_slice(&o.u.0.to_le_bytes());
        out[84] = o.saturated as u8 | (o.sample_valid as u8) << 1 | (row.at_end_stop as u8) << 2;
        out[85] = code;
        let nb = name.as_bytes();
        let n = nb.len().min(NAME);
        out[86..86 + NAME].fill(0);
        out[86..86 + n].copy_from_slice(&nb[..n]);
        out[118..122].copy_from_slice(&row.fault_active.to_le_bytes());
        out[122..126].copy_from_slice(&row.fault_effect.to_le_bytes());
        let mut at = FIXED;
        for v in row.sensors.iter().chain(row.truth.iter()) {
            out[at..at + 8].copy_from_slice(&v.to_le_bytes());
            at += 8;
        }
    }

    /// A decoded row; `sensors` and `truth` are filled into the caller's buffers.
    pub struct DecodedRow {
        /// Period number, 0 first ([`Row::k`]).
        pub k: u64,
        /// Time of the period's sample \[s\] ([`Row::t`]).
        pub t: Seconds,
        /// Reference level and exact derivative ([`Row::reference`]).
        pub reference: RefSample,
        /// Measured controlled level \[cm\] ([`Row::y_cm`]).
        pub y_cm: f64,
        /// The applied command and the law's diagnostics ([`Row::out`]).
        pub out: ControlOutput,
        /// Plant health after the period, its quantity name interned ([`Row::health`]).
        pub health: Health,
        /// The drive was at an end stop ([`Row::at_end_stop`]).
        pub at_end_stop: bool,
        /// Bit i: fault i's window was on ([`Row::fault_active`]).
        pub fault_active: u32,
        /// Bit i: fault i acted ([`Row::fault_effect`]).
        pub fault_effect: u32,
    }

    fn u32_at(b: &[u8], at: usize) -> u32 {
        let mut a = [0u8; 4];
        a.copy_from_slice(&b[at..at + 4]);
        u32::from_le_bytes(a)
    }

    fn f64_at(b: &[u8], at: usize) -> f64 {
        let mut a = [0u8; 8];
        a.copy_from_slice(&b[at..at + 8]);
        f64::from_le_bytes(a)
    }

    /// Reads a row record for a model with `sensors.len()` sensors and `truth.len()` truth
    /// channels. `intern` maps a health quantity name to the model's own `&'static str`.
    pub fn decode_row(
        b: &[u8],
        sensors: &mut [f64],
        truth: &mut [f64],
        intern: impl Fn(&str) -> &'static str,
    ) -> Result<DecodedRow, RecordError> {
        let (s, t) = (sensors.len(), truth.len());
        if b.first() != Some(&ROW) {
            return Err(RecordError::Tag(b.first().copied().unwrap_or(0)));
        }
        if b.len() != len(s, t) {
            return Err(RecordError::Length {
                got: b.len(),
                expected: len(s, t),
            });
        }
        if b[1] != VERSION {
            return Err(RecordError::Version(b[1]));
        }
        if b[2] as usize != s || b[3] as usize != t {
            return Err(RecordError::Shape {
                got_s: b[2] as usize,
                got_t: b[3] as usize,
                s,
                t,
            });
        }
        let mut k = [0u8; 8];
        k.copy_from_slice(&b[4..12]);
        let f = |i: usize| f64_at(b, 12 + 8 * i);
        let mut u = [0u8; 8];
        u.copy_from_slice(&b[76..84]);
        let name_bytes = &b[86..86 + NAME];
        let end = name_bytes.iter().position(|&c| c == 0).unwrap_or(NAME);
        let name = intern(std::str::from_utf8(&name_bytes[..end]).unwrap_or("?"));
        let health = match b[85] {
            0 => Health::Ok,
            1 => Health::NonFinite { quantity: name },
            _ => Health::OutOfRange {
                quantity: name,
                value: f(7),
            },
        };
        for (i, v) in sensors.iter_mut().chain(truth.iter_mut()).enumerate() {
            *v = f64_at(b, FIXED + 8 * i);
        }
        Ok(DecodedRow {
            k: u64::from_le_bytes(k),
            t: Seconds(f(0)),
            reference: RefSample {
                y_cm: f(1),
                dy_cm_per_s: f(2),
            },
            y_cm: f(3),
            out: ControlOutput {
                u: Steps(i64::from_le_bytes(u)),
                u_unlimited: f(4),
                saturated: b[84] & 1 != 0,
                sample_valid: b[84] & 2 != 0,
                f_hat_cm_per_s: f(5),
                dy_hat_cm_per_s: f(6),
            },
            health,
            at_end_stop: b[84] & 4 != 0,
            fault_active: u32_at(b, 118),
            fault_effect: u32_at(b, 122),
        })
    }

    /// An end-of-run record: tag, version, then JSON.
    pub fn encode_end(json: &str) -> Vec<u8> {
        let mut v = Vec::with_capacity(2 + json.len());
        v.push(END);
        v.push(VERSION);
        v.extend_from_slice(json.as_bytes());
        v
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn a_row_round_trips_bit_for_bit() {
            let sensors = [33.5, f64::NAN, -0.25];
            let truth = [1.0, 2.0, f64::INFINITY, 4.0];
            let row = Row {
                k: 7,
                t: Seconds(0.7),
                reference: RefSample {
                    y_cm: 33.6,
                    dy_cm_per_s: 1e-3,
                },
                y_cm: 33.5,
                out: ControlOutput {
                    u: Steps(-12345),
                    u_unlimited: -12345.4,
                    saturated: true,
                    sample_valid: false,
                    f_hat_cm_per_s: 0.1,
                    dy_hat_cm_per_s: 0.2,
                },
                sensors: &sensors,
                truth: &truth,
                health: Health::OutOfRange {
                    quantity: "lagoon.level",
                    value: 99.0,
                },
                at_end_stop: true,
                fault_active: 0x8000_0001,
                fault_effect: 1,
            };
            let mut buf = vec![0u8; len(3, 4)];
            encode_row(&row, &mut buf);
            let (mut s, mut t) = ([0.0; 3], [0.0; 4]);
            let d = decode_row(&buf, &mut s, &mut t, |_| "lagoon.level").unwrap();
            assert_eq!(d.k, 7);
            assert_eq!(d.out, row.out);
            assert_eq!(d.health, row.health);
            assert!(d.at_end_stop);
            assert_eq!((d.fault_active, d.fault_effect), (0x8000_0001, 1));
            for (a, b) in s
                .iter()
                .zip(sensors.iter())
                .chain(t.iter().zip(truth.iter()))
            {
                assert_eq!(a.to_bits(), b.to_bits());
            }
            assert!(matches!(
                decode_row(&buf[..10], &mut s, &mut t, |_| ""),
                Err(RecordError::Length { .. })
            ));
        }
    }
}
