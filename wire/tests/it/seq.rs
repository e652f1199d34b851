//! SeqTracker against a naive reference kept with a HashSet.

use crate::common::proptest_config;
use proptest::prelude::*;
use std::collections::HashSet;
use wire::{SeqClass, SeqCounters, SeqTracker};

/// The documented rules, written the slow way: the full set of accepted numbers, no bitmap.
#[derive(Default)]
struct Reference {
    accepted: HashSet<u64>,
    newest: Option<u64>,
    counters: SeqCounters,
}

impl Reference {
    fn observe(&mut self, s: u64) -> SeqClass {
        let c = &mut self.counters;
        c.received += 1;
        let expected = self.newest.map_or(0, |n| n + 1);
        if s >= expected {
            self.newest = Some(s);
            self.accepted.insert(s);
            if s == expected {
                c.in_order += 1;
                SeqClass::InOrder
            } else {
                c.gap_events += 1;
                c.missing += s - expected;
                SeqClass::Gap {
                    missing: s - expected,
                }
            }
        } else if self.newest.unwrap() - s >= 64 {
            c.stale += 1;
            SeqClass::Stale
        } else if self.accepted.contains(&s) {
            c.duplicates += 1;
            SeqClass::Duplicate
        } else {
            self.accepted.insert(s);
            c.reordered += 1;
            c.missing -= 1;
            SeqClass::Reordered
        }
    }
}

/// 0..n, each number dropped, sent once or several times, each copy displaced by up to
/// `jitter` positions.
fn stream() -> impl Strategy<Value = Vec<u64>> {
    (0usize..400, 0u32..200).prop_flat_map(|(n, jitter)| {
        proptest::collection::vec(
            (
                prop_oneof![2 => Just(0usize), 12 => Just(1), 3 => Just(2), 1 => Just(3)],
                proptest::collection::vec(0..=jitter, 3),
            ),
            n,
        )
        .prop_map(|plan| {
            let mut keyed: Vec<(u64, u64)> = Vec::new();
            for (i, (copies, jit)) in plan.into_iter().enumerate() {
                for j in jit.iter().take(copies) {
                    keyed.push((i as u64 + u64::from(*j), i as u64));
                }
            }
            keyed.sort_by_key(|&(k, _)| k);
            keyed.into_iter().map(|(_, s)| s).collect()
        })
    })
}

/// A fully shuffled multiset drawn from 0..n (drops and duplicates included).
fn shuffled() -> impl Strategy<Value = Vec<u64>> {
    (1u64..300).prop_flat_map(|n| proptest::collection::vec(0..n, 0..400).prop_shuffle())
}

fn check(seqs: &[u64]) -> Result<(), TestCaseError> {
    let mut t = SeqTracker::new();
    let mut r = Reference::default();
    for (i, &s) in seqs.iter().enumerate() {
        let got = t.observe(s);
        let want = r.observe(s);
        prop_assert_eq!(got, want, "arrival #{} (seq {})", i, s);
        prop_assert_eq!(t.counters(), r.counters);
    }
    let c = t.counters();
    prop_assert_eq!(
        c.received,
        c.in_order + c.gap_events + c.duplicates + c.reordered + c.stale
    );
    prop_assert_eq!(c.received, seqs.len() as u64);
    prop_assert_eq!(t.newest(), r.newest);
    // missing = the numbers in 0..=newest never accepted in time.
    let span = r.newest.map_or(0, |n| n + 1);
    prop_assert_eq!(c.missing, span - r.accepted.len() as u64);
    Ok(())
}

proptest! {
    #![proptest_config(proptest_config(2_000))]

    #[test]
    fn matches_reference_on_jittered_streams(seqs in stream()) {
        check(&seqs)?;
    }

    #[test]
    fn matches_reference_on_shuffled_multisets(seqs in shuffled()) {
        check(&seqs)?;
    }

    /// A clean stream is all in order.
    #[test]
    fn clean_stream_is_in_order(n in 0u64..500) {
        let mut t = SeqTracker::new();
        for s in 0..n {
            prop_assert_eq!(t.observe(s), SeqClass::InOrder);
        }
        prop_assert_eq!(t.counters(), SeqCounters { received: n, in_order: n, ..Default::default() });
    }

    /// A joining tracker is the same as one expecting the first arrival.
    #[test]
    fn joining_equals_expecting_the_first(seqs in shuffled(), base in any::<u32>()) {
        let seqs: Vec<u64> = seqs.iter().map(|s| s + u64::from(base)).collect();
        let mut j = SeqTracker::joining();
        let mut e = SeqTracker::expecting(seqs.first().copied().unwrap_or(0));
        for &s in &seqs {
            prop_assert_eq!(j.observe(s), e.observe(s));
        }
        prop_assert_eq!(j.counters(), e.counters());
    }
}
