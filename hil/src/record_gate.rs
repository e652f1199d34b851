//! Who may write the record: the bench's check of every frame on `<prefix>/record`.
//!
//! The bench scores what arrives on the record key, and the plant's end record ends the run.
//! So every frame there is checked against the run it claims to belong to before anything is
//! read from it:
//!
//! - the sender: the attachment must be the plant's identity with this run's nonce,
//!   `tidebench-id/1 plant plant run=<16 hex digits>` ([`crate::auth::record_attachment`]); the
//!   bench makes the nonce ([`RunNonce::random`]) and hands it to the plant it spawns
//!   (`tidebench-plant --run-nonce`). With `--plant external` the bench cannot hand it over: it
//!   takes the nonce of the first frame from the plant's identity that starts a run (row 0, or an
//!   end record after no row) and holds every later frame to it;
//! - the sequence: a row is taken only if its period `k` is the next one (0, 1, 2, ... with no
//!   gap, no repeat), and an end record only if the number of rows it says the plant sent is the
//!   number taken.
//!
//! A frame that fails either check is foreign: counted by reason ([`ForeignCounts`]), logged
//! (the first 20, then one line per 1000), never decoded further, recorded, scored, or allowed
//! to end the run. The sender check runs before the payload is decoded, so a flood of foreign
//! frames costs a byte comparison each.
//!
//! What this does not stop: the nonce travels in the clear, so a process that can subscribe to
//! the record key reads it and can write frames the bench takes (the next row before the plant's
//! own, which the bench then refuses as a repeat and counts; or an end record). Against that, the
//! router's access control on a lab network (docs/lab-network.md: only the plant's certificate
//! may put on `<prefix>/record`).

use crate::auth::{parse_record_attachment, record_attachment, Identity, Role, RunNonce};

/// What the sequence check needs of a frame from the run's sender.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordFrame {
    /// A row record of period `k`.
    Row {
        /// Its period number.
        k: u64,
    },
    /// An end record; `rows`: how many rows it says the plant published (None: it does not say).
    End {
        /// The `rows` field of its JSON.
        rows: Option<u64>,
    },
}

/// Why a frame on the record key is not the run's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Foreign {
    /// No attachment at all.
    #[error("no sender identity attached")]
    Unidentified,
    /// An attachment that is not the plant's identity (malformed, another role, another name).
    #[error("the sender is not the plant")]
    NotThePlant,
    /// The plant's identity without this run's nonce (none, or another one).
    #[error("the plant's identity without this run's nonce")]
    OtherRun,
    /// The run's sender, but not the next row: a repeat, a replay or a jump ahead.
    #[error("row {got} where row {expected} was due")]
    RowOutOfSequence {
        /// The row's period.
        got: u64,
        /// The period due next.
        expected: u64,
    },
    /// The run's sender, but an end record that does not close the rows taken.
    #[error("an end record after {rows:?} rows where {taken} were taken")]
    EndOutOfSequence {
        /// The rows the end record says the plant sent.
        rows: Option<u64>,
        /// The rows the bench took.
        taken: u64,
    },
}

/// Foreign frames refused so far, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ForeignCounts {
    /// [`Foreign::Unidentified`].
    pub unidentified: u64,
    /// [`Foreign::NotThePlant`].
    pub not_the_plant: u64,
    /// [`Foreign::OtherRun`].
    pub other_run: u64,
    /// [`Foreign::RowOutOfSequence`] and [`Foreign::EndOutOfSequence`].
    pub out_of_sequence: u64,
    /// Of all of them, how many were end records.
    pub end_records: u64,
}

impl ForeignCounts {
    /// Every foreign frame (each counted under one reason).
    pub fn total(&self) -> u64 {
        self.unidentified + self.not_the_plant + self.other_run + self.out_of_sequence
    }
}

/// The record key's gate for one run.
#[derive(Debug)]
pub struct RecordGate {
    key: String,
    plant: Identity,
    run: Option<RunNonce>,
    exact: Option<Vec<u8>>,
    next_k: u64,
    counts: ForeignCounts,
}

impl RecordGate {
    /// The gate of a run whose plant was given `run` (a spawned plant), for messages about `key`.
    pub fn for_run(key: &str, plant: Identity, run: RunNonce) -> RecordGate {
        RecordGate {
            exact: Some(record_attachment(&plant, run)),
            run: Some(run),
            ..RecordGate::pin_first(key, plant)
        }
    }

    /// The gate of a run with an external plant: the first frame from `plant` that starts a run
    /// pins its nonce.
    pub fn pin_first(key: &str, plant: Identity) -> RecordGate {
        RecordGate {
            key: key.to_string(),
            plant,
            run: None,
            exact: None,
            next_k: 0,
            counts: ForeignCounts::default(),
        }
    }

    /// The run's nonce (None: an external plant's, not seen yet).
    pub fn run(&self) -> Option<RunNonce> {
        self.run
    }

    /// The period of the next row to take (= rows taken).
    pub fn next_k(&self) -> u64 {
        self.next_k
    }

    /// Foreign frames so far.
    pub fn counts(&self) -> ForeignCounts {
        self.counts
    }

    /// The first check, before the payload is read: the nonce `attachment` carries if it is the
    /// plant's identity with this run's (or, not pinned yet, any) nonce. A refusal is counted
    /// (`is_end`: the frame is tagged as an end record).
    pub fn sender(&mut self, attachment: Option<&[u8]>, is_end: bool) -> Result<RunNonce, Foreign> {
        let r = self.check_sender(attachment);
        if let Err(f) = r {
            self.refuse(f, is_end);
        }
        r
    }

    fn check_sender(&self, attachment: Option<&[u8]>) -> Result<RunNonce, Foreign> {
        let a = attachment.ok_or(Foreign::Unidentified)?;
        if let (Some(exact), Some(run)) = (&self.exact, self.run) {
            if a == exact.as_slice() {
                return Ok(run);
            }
        }
        let (id, nonce) = parse_record_attachment(a).map_err(|_| Foreign::NotThePlant)?;
        if id.role != Role::Plant || id.name != self.plant.name {
            return Err(Foreign::NotThePlant);
        }
        match (nonce, self.run) {
            (Some(n), None) => Ok(n),
            (Some(n), Some(run)) if n == run => Ok(run),
            _ => Err(Foreign::OtherRun),
        }
    }

    /// The second check, once the frame from `run` (what [`RecordGate::sender`] returned) is
    /// read: Ok when it is the run's next frame (a row then counts as taken; the first frame of
    /// an external plant's run pins its nonce). A refusal is counted.
    pub fn sequence(&mut self, run: RunNonce, frame: RecordFrame) -> Result<(), Foreign> {
        let r = self.check_sequence(run, frame);
        match r {
            Ok(()) => {
                self.run = Some(run);
                if let RecordFrame::Row { .. } = frame {
                    self.next_k += 1;
                }
            }
            Err(f) => self.refuse(f, matches!(frame, RecordFrame::End { .. })),
        }
        r
    }

    fn check_sequence(&self, run: RunNonce, frame: RecordFrame) -> Result<(), Foreign> {
        if self.run.is_some_and(|r| r != run) {
            return Err(Foreign::OtherRun);
        }
        let taken = self.next_k;
        match frame {
            RecordFrame::Row { k } if k == taken => Ok(()),
            RecordFrame::Row { k } => Err(Foreign::RowOutOfSequence {
                got: k,
                expected: taken,
            }),
            RecordFrame::End { rows } if rows == Some(taken) => Ok(()),
            RecordFrame::End { rows } => Err(Foreign::EndOutOfSequence { rows, taken }),
        }
    }

    fn refuse(&mut self, why: Foreign, is_end: bool) {
        let c = &mut self.counts;
        match why {
            Foreign::Unidentified => c.unidentified += 1,
            Foreign::NotThePlant => c.not_the_plant += 1,
            Foreign::OtherRun => c.other_run += 1,
            Foreign::RowOutOfSequence { .. } | Foreign::EndOutOfSequence { .. } => {
                c.out_of_sequence += 1
            }
        }
        if is_end {
            c.end_records += 1;
        }
        let n = c.total();
        if n <= 20 || n.is_multiple_of(1000) {
            let what = if is_end { "end record" } else { "frame" };
            eprintln!(
                "drop: {what} #{n} on {} refused: {why} (counted as foreign)",
                self.key
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::auth::PLANT_NAME;

    const KEY: &str = "tidebench/rig0/record";
    const RUN: RunNonce = RunNonce(0x5eed_0000_0000_0001);

    fn plant() -> Identity {
        Identity::new(Role::Plant, PLANT_NAME).unwrap()
    }

    fn ours() -> Vec<u8> {
        record_attachment(&plant(), RUN)
    }

    /// Sender and sequence checks of one frame, as the runner makes them.
    fn take(g: &mut RecordGate, a: Option<&[u8]>, f: RecordFrame) -> Result<(), Foreign> {
        let run = g.sender(a, matches!(f, RecordFrame::End { .. }))?;
        g.sequence(run, f)
    }

    #[test]
    fn the_runs_rows_in_sequence_and_its_end_are_taken() {
        let mut g = RecordGate::for_run(KEY, plant(), RUN);
        for k in 0..5 {
            assert_eq!(take(&mut g, Some(&ours()), RecordFrame::Row { k }), Ok(()));
        }
        let end = RecordFrame::End { rows: Some(5) };
        assert_eq!(take(&mut g, Some(&ours()), end), Ok(()));
        assert_eq!(g.counts().total(), 0);
        assert_eq!(g.next_k(), 5);
    }

    #[test]
    fn frames_from_anyone_else_are_refused_and_counted_by_reason() {
        let mut g = RecordGate::for_run(KEY, plant(), RUN);
        let other_run = record_attachment(&plant(), RunNonce(RUN.0 ^ 1));
        let controller = record_attachment(&Identity::new(Role::Controller, "plant").unwrap(), RUN);
        let other_plant = record_attachment(&Identity::new(Role::Plant, "rig7").unwrap(), RUN);
        let row = RecordFrame::Row { k: 0 };
        let end = RecordFrame::End { rows: Some(0) };
        assert_eq!(take(&mut g, None, row), Err(Foreign::Unidentified));
        assert_eq!(take(&mut g, Some(b"junk"), end), Err(Foreign::NotThePlant));
        assert_eq!(
            take(&mut g, Some(&controller), row),
            Err(Foreign::NotThePlant)
        );
        assert_eq!(
            take(&mut g, Some(&other_plant), row),
            Err(Foreign::NotThePlant)
        );
        assert_eq!(
            take(&mut g, Some(&plant().attachment()), end),
            Err(Foreign::OtherRun)
        );
        assert_eq!(take(&mut g, Some(&other_run), row), Err(Foreign::OtherRun));
        assert_eq!(
            g.counts(),
            ForeignCounts {
                unidentified: 1,
                not_the_plant: 3,
                other_run: 2,
                out_of_sequence: 0,
                end_records: 2,
            }
        );
        // None of them moved the run on: its own row 0 is still the one due.
        assert_eq!(g.next_k(), 0);
        assert_eq!(take(&mut g, Some(&ours()), row), Ok(()));
    }

    #[test]
    fn repeats_jumps_and_early_ends_with_the_runs_nonce_are_refused() {
        let mut g = RecordGate::for_run(KEY, plant(), RUN);
        let a = ours();
        for k in 0..3 {
            take(&mut g, Some(&a), RecordFrame::Row { k }).unwrap();
        }
        for (f, why) in [
            (
                RecordFrame::Row { k: 1 },
                Foreign::RowOutOfSequence {
                    got: 1,
                    expected: 3,
                },
            ),
            (
                RecordFrame::Row { k: 9 },
                Foreign::RowOutOfSequence {
                    got: 9,
                    expected: 3,
                },
            ),
            (
                RecordFrame::End { rows: Some(2) },
                Foreign::EndOutOfSequence {
                    rows: Some(2),
                    taken: 3,
                },
            ),
            (
                RecordFrame::End { rows: None },
                Foreign::EndOutOfSequence {
                    rows: None,
                    taken: 3,
                },
            ),
        ] {
            assert_eq!(take(&mut g, Some(&a), f), Err(why));
        }
        assert_eq!(g.counts().out_of_sequence, 4);
        assert_eq!(g.counts().end_records, 2);
        assert_eq!(take(&mut g, Some(&a), RecordFrame::Row { k: 3 }), Ok(()));
    }

    #[test]
    fn an_external_plants_first_row_pins_its_nonce() {
        let mut g = RecordGate::pin_first(KEY, plant());
        let theirs = record_attachment(&plant(), RunNonce(7));
        let late = record_attachment(&plant(), RunNonce(8));
        // Nothing but row 0 (or an end after no row) starts the run.
        assert!(take(&mut g, Some(&theirs), RecordFrame::Row { k: 4 }).is_err());
        assert!(take(&mut g, Some(&theirs), RecordFrame::End { rows: Some(3) }).is_err());
        assert_eq!(g.run(), None);
        assert_eq!(
            take(&mut g, Some(&theirs), RecordFrame::Row { k: 0 }),
            Ok(())
        );
        assert_eq!(g.run(), Some(RunNonce(7)));
        assert_eq!(
            take(&mut g, Some(&late), RecordFrame::Row { k: 1 }),
            Err(Foreign::OtherRun)
        );
        assert_eq!(
            take(&mut g, Some(&late), RecordFrame::End { rows: Some(1) }),
            Err(Foreign::OtherRun)
        );
        assert_eq!(
            take(&mut g, Some(&theirs), RecordFrame::Row { k: 1 }),
            Ok(())
        );
    }

    proptest::proptest! {
        #[test]
        fn no_attachment_bytes_but_the_runs_own_are_taken(
            a in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..120)
        ) {
            let mut g = RecordGate::for_run(KEY, plant(), RUN);
            let ok = take(&mut g, Some(&a), RecordFrame::Row { k: 0 }).is_ok();
            proptest::prop_assert_eq!(ok, a == ours());
        }
    }
}
