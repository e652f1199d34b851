//! The plant's command watchdog: what the emulated drive does when the controller goes quiet.
//!
//! Real time only (in lockstep the bench drives both sides and a missing command ends the run).
//! The plant emulator calls [`Watchdog::period`] once per control period with whether a valid
//! command answered that period's sample by its deadline, and [`Watchdog::peer_lost`] /
//! [`Watchdog::peer_back`] when the controller's liveliness token goes and comes back.
//!
//! State machine (`N` = [`WatchdogConfig::timeout_periods`], at least 1):
//!
//! ```text
//!            valid command                   no valid command, missed + 1 < N
//!   Live ───────────────────► Live     Live / Held{m} ───────────────────────► Held{m + 1}
//!   Held{m} ──valid command──► Live     Live / Held{m} ──no valid command, missed + 1 = N──► Tripped(NoCommand)
//!   Live / Held{m} ──controller token gone──► Tripped(PeerLost)
//!   any ──the bench's token gone (`--exit-with-bench`)──► Tripped(BenchLost), then the plant stops
//!   Tripped ──valid command (same or a restarted controller)──► Live   (counted as a recovery)
//! ```
//!
//! - `Live`: the command of this period is applied.
//! - `Held{m}`: `m` periods in a row without a valid command: the last applied command is held.
//! - `Tripped`: the safe state: [`SafeAction::Hold`] keeps the crest where the last command put
//!   it, [`SafeAction::MoveTo`] drives it to a configured position (checked against the travel
//!   by the caller). It lasts until a valid command answers a sample again, which is how a
//!   restarted controller (a new process, its command counter back at 0) takes over without a
//!   restart of the plant: commands are matched on the sample they answer, and the plant resets
//!   its command-sequence bookkeeping when the controller's token comes back.
//!
//! The plant emulator publishes every change of state (and once a second) as a `Status` frame
//! with `watchdog_tripped`, `safe_state` and `peer_missing`, and records the state of every period
//! in its recording's `watchdog` column ([`Watchdog::code`], [`WATCHDOG_LABELS`]).
//! No allocation, no clock: time is counted in periods.

use wire::Steps;

/// What the drive does once the watchdog has tripped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SafeAction {
    /// Keep the last applied command.
    Hold,
    /// Command this position (microsteps; the caller checks it is within the travel).
    MoveTo(Steps),
}

/// The watchdog's configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WatchdogConfig {
    /// Control periods in a row without a valid command before the watchdog trips (>= 1).
    pub timeout_periods: u32,
    /// What the drive does once tripped.
    pub action: SafeAction,
}

/// Why the watchdog tripped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TripCause {
    /// `timeout_periods` periods without a valid command.
    NoCommand,
    /// The controller's liveliness token went away.
    PeerLost,
    /// The bench that started the plant went away (`--exit-with-bench`): the plant applies the
    /// safe state and stops; no command ends this trip.
    BenchLost,
}

/// The watchdog's state (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WatchState {
    /// A valid command answered this period's sample in time: it is applied.
    Live,
    /// No valid command for `missed` periods in a row (fewer than the timeout): the last
    /// applied command is held.
    Held {
        /// Periods in a row without a valid command, 1 to `timeout_periods - 1`.
        missed: u32,
    },
    /// The safe state, until a valid command answers a sample again.
    Tripped {
        /// Why it tripped.
        cause: TripCause,
    },
}

/// Labels of [`Watchdog::code`], for the recording's `watchdog` column.
pub const WATCHDOG_LABELS: &[&str] = &["live", "held", "tripped"];

/// The plant's command watchdog; see the module doc.
#[derive(Clone, Debug)]
pub struct Watchdog {
    cfg: WatchdogConfig,
    state: WatchState,
    peer_present: bool,
    trips: u64,
    recoveries: u64,
}

impl Watchdog {
    /// A watchdog in `Live`, its peer present (the caller waited for its token).
    pub fn new(cfg: WatchdogConfig) -> Watchdog {
        Watchdog {
            cfg: WatchdogConfig {
                timeout_periods: cfg.timeout_periods.max(1),
                ..cfg
            },
            state: WatchState::Live,
            peer_present: true,
            trips: 0,
            recoveries: 0,
        }
    }

    /// The configuration in force (`timeout_periods` raised to at least 1).
    pub fn config(&self) -> WatchdogConfig {
        self.cfg
    }

    /// The state of the last period (or after a peer loss).
    pub fn state(&self) -> WatchState {
        self.state
    }

    /// One control period; `fresh` = a valid command answered this period's sample in time.
    /// Returns the state for this period.
    pub fn period(&mut self, fresh: bool) -> WatchState {
        self.state = match (self.state, fresh) {
            (
                s @ WatchState::Tripped {
                    cause: TripCause::BenchLost,
                },
                _,
            ) => s,
            (WatchState::Tripped { .. }, true) => {
                self.recoveries += 1;
                WatchState::Live
            }
            (_, true) => WatchState::Live,
            (WatchState::Tripped { cause }, false) => WatchState::Tripped { cause },
            (s, false) => {
                let missed = match s {
                    WatchState::Held { missed } => missed + 1,
                    _ => 1,
                };
                if missed >= self.cfg.timeout_periods {
                    self.trips += 1;
                    WatchState::Tripped {
                        cause: TripCause::NoCommand,
                    }
                } else {
                    WatchState::Held { missed }
                }
            }
        };
        self.state
    }

    /// The controller's liveliness token is gone: trip now (unless already tripped).
    pub fn peer_lost(&mut self) {
        self.peer_present = false;
        if !self.tripped() {
            self.trips += 1;
            self.state = WatchState::Tripped {
                cause: TripCause::PeerLost,
            };
        }
    }

    /// The bench's liveliness token is gone: the safe state now, whatever the state was (a trip
    /// for another cause becomes this one; counted as a trip only if not tripped already).
    pub fn bench_lost(&mut self) {
        if !self.tripped() {
            self.trips += 1;
        }
        self.state = WatchState::Tripped {
            cause: TripCause::BenchLost,
        };
    }

    /// The controller's token is back. The watchdog stays tripped until a valid command.
    pub fn peer_back(&mut self) {
        self.peer_present = true;
    }

    /// Whether the controller's liveliness token is there (as last reported).
    pub fn peer_present(&self) -> bool {
        self.peer_present
    }

    /// Whether the watchdog is in the safe state.
    pub fn tripped(&self) -> bool {
        matches!(self.state, WatchState::Tripped { .. })
    }

    /// The command to apply this period: `command` when live, the held one when held, the safe
    /// action's when tripped.
    pub fn target(&self, command: Option<Steps>, held: Steps) -> Steps {
        match (self.state, self.cfg.action) {
            (WatchState::Tripped { .. }, SafeAction::MoveTo(s)) => s,
            (WatchState::Live, _) => command.unwrap_or(held),
            _ => held,
        }
    }

    /// Index into [`WATCHDOG_LABELS`].
    pub fn code(&self) -> u8 {
        match self.state {
            WatchState::Live => 0,
            WatchState::Held { .. } => 1,
            WatchState::Tripped { .. } => 2,
        }
    }

    /// Times it tripped so far.
    pub fn trips(&self) -> u64 {
        self.trips
    }

    /// Times a valid command ended a trip.
    pub fn recoveries(&self) -> u64 {
        self.recoveries
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dog(n: u32, action: SafeAction) -> Watchdog {
        Watchdog::new(WatchdogConfig {
            timeout_periods: n,
            action,
        })
    }

    #[test]
    fn trips_on_the_nth_period_without_a_command_and_not_before() {
        let mut w = dog(3, SafeAction::Hold);
        assert_eq!(w.period(false), WatchState::Held { missed: 1 });
        assert_eq!(w.period(false), WatchState::Held { missed: 2 });
        assert_eq!(
            w.period(false),
            WatchState::Tripped {
                cause: TripCause::NoCommand
            }
        );
        assert_eq!(w.trips(), 1);
        // A command in between restarts the count.
        let mut w = dog(3, SafeAction::Hold);
        w.period(false);
        w.period(false);
        assert_eq!(w.period(true), WatchState::Live);
        assert_eq!(w.period(false), WatchState::Held { missed: 1 });
        assert_eq!(w.trips(), 0);
    }

    #[test]
    fn a_lost_token_trips_at_once_and_a_valid_command_recovers() {
        let mut w = dog(50, SafeAction::MoveTo(Steps(1234)));
        w.peer_lost();
        assert!(w.tripped() && !w.peer_present());
        assert_eq!(w.target(None, Steps(7)), Steps(1234));
        assert_eq!(w.code(), 2);
        w.peer_back();
        // Still tripped until a command actually arrives.
        assert!(w.period(false) != WatchState::Live);
        assert_eq!(w.period(true), WatchState::Live);
        assert_eq!(w.target(Some(Steps(9)), Steps(7)), Steps(9));
        assert_eq!((w.trips(), w.recoveries()), (1, 1));
    }

    #[test]
    fn a_lost_bench_trips_at_once_from_any_state_and_no_command_ends_it() {
        for before in 0..3 {
            let mut w = dog(3, SafeAction::MoveTo(Steps(500)));
            for _ in 0..before {
                w.period(false); // live, held 1, held 2
            }
            w.bench_lost();
            let lost = WatchState::Tripped {
                cause: TripCause::BenchLost,
            };
            assert_eq!(w.state(), lost);
            assert_eq!(w.target(Some(Steps(9)), Steps(7)), Steps(500));
            assert_eq!(w.period(true), lost, "a command does not end it");
            assert_eq!((w.trips(), w.recoveries()), (1, 0));
        }
        // Already tripped for another cause: the cause changes, not the trip count.
        let mut w = dog(1, SafeAction::Hold);
        w.period(false);
        w.bench_lost();
        assert_eq!(w.trips(), 1);
        assert_eq!(w.target(None, Steps(42)), Steps(42));
    }

    #[test]
    fn hold_keeps_the_last_command_when_held_or_tripped() {
        let mut w = dog(1, SafeAction::Hold);
        w.period(false);
        assert!(w.tripped());
        assert_eq!(w.target(None, Steps(42)), Steps(42));
        // timeout 0 means 1: never trips without a missed period.
        let mut w = dog(0, SafeAction::Hold);
        assert_eq!(w.config().timeout_periods, 1);
        assert_eq!(w.period(true), WatchState::Live);
    }
}
