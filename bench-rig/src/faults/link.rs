//! Link faults: a [`ControllerLink`] decorator that puts the plant/controller link's two
//! directions through delay, jitter, drop, duplicate, reorder, stale and frozen faults, for any
//! transport (in process, Zenoh).
//!
//! Model, per control period k (lockstep, whole periods):
//! - Every frame sent at k gets an arrival period `k + delay + U{0..=jitter}` from the faults
//!   active at k (drop: no arrival; reorder: one period later and after that period's on-time
//!   frames; duplicate: a second copy right after the first; stale: the frame sent `age`
//!   periods ago is sent again instead of this one; frozen: the payload stays what it was when
//!   the fault began, the sequence number still counts up).
//! - At period k the frames arriving at k are handed to the receiver in arrival order. The
//!   receiver keeps the rule of the wire (`wire::SeqTracker`): only a frame newer than the newest
//!   it took is used; a duplicate, reordered or stale one is rejected and counted. On a Zenoh link
//!   the controller process applies the same rule to what it receives; the layer does not send it
//!   frames it would drop, so a lockstep run never waits out a timeout for an answer that cannot
//!   come.
//! - The controller answers each sample it takes; the answer travels back through the command
//!   direction the same way; the plant applies the newest command that has arrived, or holds the
//!   one it applied last.
//! - Plausibility: with `[faults] valid_level_*_cm`, a controlled reading outside the range is
//!   replaced by NaN at the controller's input, which every control law rejects (holds its last
//!   output and counts the sample, `controller::Controller::update`).
//!
//! The frames of the first period (the bumpless reset) and of the last (the wire's `final`
//! flag) always pass unchanged, so every transport starts and ends a run cleanly.
//!
//! Nothing allocates per period: the in-flight rings are sized at construction from the largest
//! delay, jitter and age of the scenario's faults. Randomness: one ChaCha8 stream per fault,
//! seeded from the scenario seed, drawn a fixed number of times per active period, so a run is
//! reproducible and the same on every transport.

use crate::scenario::fault_spec::{Direction, Fault, FaultKind, Target};
use crate::transport::{CommandFrame, ControllerLink, LinkError, SensorFrame};
use controller::{ControlOutput, RefSample};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use wire::{Seconds, SeqClass, SeqTracker, Steps};

/// Arrival of a frame: period and order inside the period (0 on time, 1 late: reordered,
/// duplicate copy, stale replay).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Arrival {
    k: u64,
    late: bool,
}

#[derive(Clone, Copy, Debug)]
struct UpSlot {
    sent_k: Option<u64>,
    seq: u64,
    t: Seconds,
    y_cm: f64,
    reference: RefSample,
    reset: Option<Steps>,
    final_sample: bool,
    arrivals: [Option<Arrival>; 2],
}

#[derive(Clone, Copy, Debug)]
struct DownSlot {
    sent_k: Option<u64>,
    cmd: CommandFrame,
    arrivals: [Option<Arrival>; 2],
}

const EMPTY_UP: UpSlot = UpSlot {
    sent_k: None,
    seq: 0,
    t: Seconds(0.0),
    y_cm: 0.0,
    reference: RefSample {
        y_cm: 0.0,
        dy_cm_per_s: 0.0,
    },
    reset: None,
    final_sample: false,
    arrivals: [None, None],
};

fn hold(u: Steps) -> ControlOutput {
    ControlOutput {
        u,
        u_unlimited: u.0 as f64,
        saturated: false,
        sample_valid: true,
        f_hat_cm_per_s: 0.0,
        dy_hat_cm_per_s: 0.0,
    }
}

/// What the link layer counted over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct LinkCounters {
    /// Samples the controller took and answered.
    pub samples_delivered: u64,
    /// Frames lost on the way (drop; a stale replay's displaced frame; a frame still in flight
    /// when its ring slot was reused).
    pub samples_lost: u64,
    /// Commands lost on the way back, for the same reasons.
    pub commands_lost: u64,
    /// Frames the receiver rejected by sequence number (duplicate, reordered, stale).
    pub samples_rejected: u64,
    /// Commands the plant side rejected by sequence number (a duplicate, reordered or stale
    /// answer).
    pub commands_rejected: u64,
    /// Samples outside `[faults] valid_level_*_cm`, handed on as NaN.
    pub samples_implausible: u64,
    /// Periods in which no new command reached the plant (it held the last one).
    pub held_periods: u64,
}

/// The link-fault decorator around any [`ControllerLink`].
pub struct FaultyController<C: ControllerLink> {
    inner: C,
    faults: Vec<Fault>,
    rngs: Vec<ChaCha8Rng>,
    k: u64,
    up: Vec<UpSlot>,
    up_sensors: Vec<f64>,
    down: Vec<DownSlot>,
    n_sensors: usize,
    frozen_up: Option<usize>,
    frozen_down: Option<ControlOutput>,
    rx_controller: SeqTracker,
    rx_plant: SeqTracker,
    applied: CommandFrame,
    valid_min_cm: f64,
    valid_max_cm: f64,
    active: u32,
    effect: u32,
    /// What the layer counted so far (copied into the run's `FaultReport::link`).
    pub counters: LinkCounters,
}

impl<C: ControllerLink> FaultyController<C> {
    /// `faults`: the scenario's compiled faults (non-link ones are ignored); `seed`: the
    /// scenario seed; `n_sensors`: sensor channels per frame; `valid_range_cm`: the plausible
    /// controlled reading (`(-inf, inf)` for none).
    pub fn new(
        inner: C,
        faults: &[Fault],
        seed: u64,
        n_sensors: usize,
        valid_range_cm: (f64, f64),
    ) -> Self {
        let faults: Vec<Fault> = faults
            .iter()
            .filter(|f| matches!(f.target, Target::Link(_)))
            .cloned()
            .collect();
        let rngs = faults
            .iter()
            .map(|f| super::plant::fault_rng(seed, f))
            .collect();
        let mut span = 0;
        for f in &faults {
            span += match f.kind {
                FaultKind::Delay { periods } => periods,
                FaultKind::Jitter { max_periods } => max_periods,
                FaultKind::Stale { age_periods, .. } => age_periods,
                FaultKind::Reorder { .. } => 1,
                _ => 0,
            };
        }
        let cap = (span + 2) as usize;
        FaultyController {
            inner,
            faults,
            rngs,
            k: 0,
            up: vec![EMPTY_UP; cap],
            up_sensors: vec![0.0; cap * n_sensors],
            down: vec![
                DownSlot {
                    sent_k: None,
                    cmd: CommandFrame {
                        seq_echo: 0,
                        output: hold(Steps(0)),
                    },
                    arrivals: [None, None],
                };
                cap
            ],
            n_sensors,
            frozen_up: None,
            frozen_down: None,
            rx_controller: SeqTracker::new(),
            rx_plant: SeqTracker::new(),
            applied: CommandFrame {
                seq_echo: 0,
                output: hold(Steps(0)),
            },
            valid_min_cm: valid_range_cm.0,
            valid_max_cm: valid_range_cm.1,
            active: 0,
            effect: 0,
            counters: LinkCounters::default(),
        }
    }

    /// The wrapped link.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// Bits of the link faults whose window is on this period, and of those that acted.
    pub fn bits(&self) -> (u32, u32) {
        (self.active, self.effect)
    }

    fn cap(&self) -> usize {
        self.up.len()
    }

    /// Arrival of a frame sent now in direction `dir`, and what the faults did to it; draws
    /// every active fault's random numbers the same number of times whatever happens.
    fn route(&mut self, dir: Direction, exempt: bool) -> Route {
        let mut r = Route {
            arrival: Some(Arrival {
                k: self.k,
                late: false,
            }),
            duplicate: false,
            stale_age: None,
            freeze: false,
        };
        let mut delay = 0;
        for (i, f) in self.faults.iter().enumerate() {
            if f.target != Target::Link(dir) || !f.active(self.k) {
                continue;
            }
            let rng = &mut self.rngs[i];
            let u: f64 = rng.gen();
            if exempt {
                continue;
            }
            let hit = match f.kind {
                FaultKind::Delay { periods } => {
                    delay += periods;
                    true
                }
                FaultKind::Jitter { max_periods } => {
                    let d = (u * (max_periods + 1) as f64) as u64;
                    delay += d.min(max_periods);
                    d > 0
                }
                FaultKind::Drop { probability } if u < probability => {
                    r.arrival = None;
                    true
                }
                FaultKind::Duplicate { probability } if u < probability => {
                    r.duplicate = true;
                    true
                }
                FaultKind::Reorder { probability } if u < probability => {
                    delay += 1;
                    if let Some(a) = r.arrival.as_mut() {
                        a.late = true;
                    }
                    true
                }
                FaultKind::Stale {
                    probability,
                    age_periods,
                } if u < probability && self.k >= age_periods => {
                    r.stale_age = Some(age_periods);
                    true
                }
                FaultKind::Frozen => {
                    r.freeze = true;
                    true
                }
                _ => false,
            };
            if hit {
                self.effect |= f.bit();
            }
        }
        if let Some(a) = r.arrival.as_mut() {
            a.k += delay;
        }
        r
    }

    /// Hands the controller every sample arriving this period, in order.
    fn deliver_samples(&mut self, dt: Seconds) -> Result<(), LinkError> {
        let cap = self.cap();
        for late in [false, true] {
            for age in (0..cap as u64).rev() {
                let Some(sent) = self.k.checked_sub(age) else {
                    continue;
                };
                let i = sent as usize % cap;
                if self.up[i].sent_k != Some(sent) {
                    continue;
                }
                for copy in 0..2 {
                    let want = Arrival { k: self.k, late };
                    if self.up[i].arrivals[copy] != Some(want) {
                        continue;
                    }
                    self.up[i].arrivals[copy] = None;
                    self.take_sample(i, dt)?;
                }
            }
        }
        Ok(())
    }

    fn take_sample(&mut self, i: usize, dt: Seconds) -> Result<(), LinkError> {
        let s = self.up[i];
        if s.reset.is_some() {
            self.rx_controller.reset(s.seq);
        }
        match self.rx_controller.observe(s.seq) {
            SeqClass::InOrder | SeqClass::Gap { .. } => {}
            _ => {
                self.counters.samples_rejected += 1;
                return Ok(());
            }
        }
        let mut y = s.y_cm;
        if y.is_finite() && !(self.valid_min_cm..=self.valid_max_cm).contains(&y) {
            y = f64::NAN;
            self.counters.samples_implausible += 1;
        }
        let n = self.n_sensors;
        let frame = SensorFrame {
            seq: s.seq,
            t: s.t,
            y_cm: y,
            reference: s.reference,
            sensors: &self.up_sensors[i * n..(i + 1) * n],
            reset: s.reset,
            final_sample: s.final_sample,
        };
        let cmd = self.inner.exchange(&frame, dt)?;
        self.counters.samples_delivered += 1;
        self.send_command(cmd, s.reset.is_some() || s.final_sample);
        Ok(())
    }

    fn send_command(&mut self, mut cmd: CommandFrame, exempt: bool) {
        let cap = self.cap();
        let r = self.route(Direction::ControllerToPlant, exempt);
        if r.freeze {
            let f = *self.frozen_down.get_or_insert(cmd.output);
            cmd.output = f;
        } else {
            self.frozen_down = None;
        }
        let i = self.k as usize % cap;
        if self.down[i].sent_k == Some(self.k) {
            // A second answer in the same period supersedes the first one (sent at once).
        } else if self.down[i].arrivals.iter().any(|a| a.is_some()) {
            self.counters.commands_lost += 1;
        }
        self.down[i] = DownSlot {
            sent_k: Some(self.k),
            cmd,
            arrivals: [r.arrival, None],
        };
        if r.arrival.is_none() {
            self.counters.commands_lost += 1;
        }
        if r.duplicate {
            self.down[i].arrivals[1] = r.arrival.map(|a| Arrival { late: true, ..a });
        }
        if let Some(age) = r.stale_age {
            // The command sent `age` periods ago goes out again, late in this period; the new
            // one is lost in its place.
            let j = (self.k - age) as usize % cap;
            if self.down[j].sent_k == Some(self.k - age) {
                self.down[j].arrivals[1] = Some(Arrival {
                    k: self.k,
                    late: true,
                });
            }
            self.down[i].arrivals = [None, None];
            self.counters.commands_lost += 1;
        }
    }

    /// The newest command arriving this period that the plant takes, if any.
    fn deliver_commands(&mut self) -> bool {
        let cap = self.cap();
        let mut took = false;
        for late in [false, true] {
            for age in (0..cap as u64).rev() {
                let Some(sent) = self.k.checked_sub(age) else {
                    continue;
                };
                let i = sent as usize % cap;
                if self.down[i].sent_k != Some(sent) {
                    continue;
                }
                for copy in 0..2 {
                    if self.down[i].arrivals[copy] != Some(Arrival { k: self.k, late }) {
                        continue;
                    }
                    self.down[i].arrivals[copy] = None;
                    let c = self.down[i].cmd;
                    match self.rx_plant.observe(c.seq_echo) {
                        SeqClass::InOrder | SeqClass::Gap { .. } => {
                            self.applied = c;
                            took = true;
                        }
                        _ => self.counters.commands_rejected += 1,
                    }
                }
            }
        }
        took
    }
}

struct Route {
    arrival: Option<Arrival>,
    duplicate: bool,
    stale_age: Option<u64>,
    freeze: bool,
}

impl<C: ControllerLink> ControllerLink for FaultyController<C> {
    fn exchange(
        &mut self,
        frame: &SensorFrame<'_>,
        dt: Seconds,
    ) -> Result<CommandFrame, LinkError> {
        self.k = frame.seq;
        self.active = self
            .faults
            .iter()
            .filter(|f| f.active(self.k))
            .fold(0, |m, f| m | f.bit());
        self.effect = 0;
        if let Some(u0) = frame.reset {
            // A run (re)starts: nothing is in flight, both receivers expect this frame.
            for s in self.up.iter_mut() {
                *s = EMPTY_UP;
            }
            for d in self.down.iter_mut() {
                d.sent_k = None;
                d.arrivals = [None, None];
            }
            self.rx_plant.reset(frame.seq);
            self.frozen_up = None;
            self.frozen_down = None;
            self.applied = CommandFrame {
                seq_echo: frame.seq,
                output: hold(u0),
            };
        }
        let cap = self.cap();
        let n = self.n_sensors;
        let exempt = frame.reset.is_some() || frame.final_sample;
        let r = self.route(Direction::PlantToController, exempt);
        let i = self.k as usize % cap;
        if self.up[i].arrivals.iter().any(|a| a.is_some()) {
            self.counters.samples_lost += 1;
        }
        // The payload: this frame's, or the one frozen when a frozen fault began.
        let (y, src) = if r.freeze {
            let j = *self.frozen_up.get_or_insert(i);
            if j == i {
                (frame.y_cm, None)
            } else {
                (self.up[j].y_cm, Some(j))
            }
        } else {
            self.frozen_up = None;
            (frame.y_cm, None)
        };
        match src {
            Some(j) => {
                self.up_sensors.copy_within(j * n..(j + 1) * n, i * n);
                // The frozen payload moves along with the newest slot (old slots are reused).
                self.frozen_up = Some(i);
            }
            None => self.up_sensors[i * n..(i + 1) * n].copy_from_slice(&frame.sensors[..n]),
        }
        self.up[i] = UpSlot {
            sent_k: Some(self.k),
            seq: frame.seq,
            t: frame.t,
            y_cm: y,
            reference: frame.reference,
            reset: frame.reset,
            final_sample: frame.final_sample,
            arrivals: [r.arrival, None],
        };
        if r.arrival.is_none() {
            self.counters.samples_lost += 1;
        }
        if r.duplicate {
            self.up[i].arrivals[1] = r.arrival.map(|a| Arrival { late: true, ..a });
        }
        if let Some(age) = r.stale_age {
            let j = (self.k - age) as usize % cap;
            if self.up[j].sent_k == Some(self.k - age) {
                self.up[j].arrivals[1] = Some(Arrival {
                    k: self.k,
                    late: true,
                });
            }
            self.up[i].arrivals = [None, None];
            self.counters.samples_lost += 1;
        }
        self.deliver_samples(dt)?;
        if !self.deliver_commands() {
            self.counters.held_periods += 1;
        }
        Ok(self.applied)
    }

    fn fault_bits(&self) -> (u32, u32) {
        let (a, e) = self.inner.fault_bits();
        (a | self.active, e | self.effect)
    }
}
