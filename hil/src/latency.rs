//! Latency bookkeeping: HdrHistogram in nanoseconds (1 ns .. 60 s, 3 significant digits),
//! percentile summaries for summary.json, HdrHistogram interval logs, and the deadline/jitter
//! accounting of the real-time emulator.

use hdrhistogram::serialization::interval_log::{IntervalLogWriterBuilder, Tag};
use hdrhistogram::serialization::V2Serializer;
use hdrhistogram::Histogram;
use std::path::Path;
use std::time::Duration;

/// A latency histogram in ns. Recording never allocates (the counts array is preallocated).
pub struct LatencyHist {
    /// The histogram: values in ns, 1 ns to 60 s, 3 significant digits.
    pub h: Histogram<u64>,
}

impl Default for LatencyHist {
    fn default() -> Self {
        LatencyHist::new()
    }
}

impl LatencyHist {
    /// An empty histogram over 1 ns to 60 s at 3 significant digits (allocated here, once).
    pub fn new() -> LatencyHist {
        LatencyHist {
            h: Histogram::new_with_bounds(1, 60_000_000_000, 3).expect("static bounds are valid"),
        }
    }

    /// Records one value; values beyond the range are clamped to it (and still counted).
    #[inline]
    pub fn record_ns(&mut self, ns: u64) {
        self.h.saturating_record(ns.max(1));
    }

    /// Count, min, p50, p90, p99, p99.9, max and mean of what was recorded, in µs.
    pub fn summary(&self) -> Percentiles {
        let us = |q: f64| self.h.value_at_quantile(q) as f64 / 1e3;
        Percentiles {
            count: self.h.len(),
            min_us: self.h.min() as f64 / 1e3,
            p50_us: us(0.50),
            p90_us: us(0.90),
            p99_us: us(0.99),
            p999_us: us(0.999),
            max_us: self.h.max() as f64 / 1e3,
            mean_us: self.h.mean() / 1e3,
        }
    }
}

/// Percentiles of a [`LatencyHist`], in microseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Percentiles {
    /// Values recorded.
    pub count: u64,
    /// Smallest value \[µs\].
    pub min_us: f64,
    /// Median \[µs\].
    pub p50_us: f64,
    /// 90th percentile \[µs\].
    pub p90_us: f64,
    /// 99th percentile \[µs\].
    pub p99_us: f64,
    /// 99.9th percentile \[µs\].
    pub p999_us: f64,
    /// Largest value \[µs\].
    pub max_us: f64,
    /// Mean \[µs\].
    pub mean_us: f64,
}

/// Writes histograms (each with a tag) into one HdrHistogram interval-log file, values in ns
/// (readable by HdrHistogram's HistogramLogProcessor and plotters; max values in ms).
pub fn write_interval_log(
    path: &Path,
    hists: &[(&str, &LatencyHist, Duration)],
) -> std::io::Result<()> {
    let mut out = Vec::new();
    let mut ser = V2Serializer::new();
    {
        let mut b = IntervalLogWriterBuilder::new();
        b.add_comment("tidebench latency histograms, values in ns")
            .with_max_value_divisor(1e6);
        let mut w = b.begin_log_with(&mut out, &mut ser)?;
        for (tag, h, dur) in hists {
            w.write_histogram(&h.h, Duration::ZERO, *dur, Tag::new(tag))
                .map_err(|e| std::io::Error::other(format!("{e:?}")))?;
        }
    }
    std::fs::write(path, out)
}

/// Deadline and jitter accounting of a real-time loop, fed once per period.
///
/// - a period whose command had not arrived by its deadline is a `deadline_miss` (the last
///   command is held);
/// - a command that arrives after its period's deadline (answering an older sample) is a
///   `late_command` (counted, never applied);
/// - tick jitter is `actual start - scheduled start` of each period (never negative: a pacer
///   does not start early), kept in a histogram.
#[derive(Default)]
pub struct DeadlineStats {
    /// Periods accounted.
    pub periods: u64,
    /// Periods whose command had not arrived by the deadline (the last command was held).
    pub deadline_misses: u64,
    /// Commands that arrived after their period's deadline (counted, never applied).
    pub late_commands: u64,
    /// Tick jitter of every period, actual start - scheduled start \[ns\].
    pub jitter: LatencyHist,
    /// Longest run of consecutive deadline misses.
    pub max_consecutive_misses: u64,
    run: u64,
}

impl DeadlineStats {
    /// Nothing counted yet.
    pub fn new() -> DeadlineStats {
        DeadlineStats::default()
    }

    /// One period: it started `jitter_ns` after it was due and its command was (not) on time.
    pub fn period(&mut self, jitter_ns: u64, on_time: bool) {
        self.periods += 1;
        self.jitter.record_ns(jitter_ns);
        if on_time {
            self.run = 0;
        } else {
            self.deadline_misses += 1;
            self.run += 1;
            self.max_consecutive_misses = self.max_consecutive_misses.max(self.run);
        }
    }

    /// A command for an older period arrived (after its deadline).
    pub fn late(&mut self) {
        self.late_commands += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Every period is either on time or a miss; misses and the longest run of misses are
        /// counted exactly; late commands are counted apart; every jitter value is in the
        /// histogram and its max is the largest one recorded (within HdrHistogram's 3 digits).
        #[test]
        fn deadline_accounting_is_exact(
            periods in proptest::collection::vec((0u64..50_000_000, any::<bool>(), 0u8..3), 1..400)
        ) {
            let mut s = DeadlineStats::new();
            let (mut misses, mut run, mut longest, mut late, mut max_j) = (0u64, 0u64, 0u64, 0u64, 0u64);
            for &(j, on_time, lates) in &periods {
                s.period(j, on_time);
                for _ in 0..lates { s.late(); }
                late += lates as u64;
                max_j = max_j.max(j.max(1));
                if on_time { run = 0 } else { misses += 1; run += 1; longest = longest.max(run); }
            }
            prop_assert_eq!(s.periods, periods.len() as u64);
            prop_assert_eq!(s.deadline_misses, misses);
            prop_assert_eq!(s.max_consecutive_misses, longest);
            prop_assert_eq!(s.late_commands, late);
            prop_assert_eq!(s.jitter.h.len(), periods.len() as u64);
            prop_assert!(s.jitter.h.equivalent(s.jitter.h.max(), max_j));
        }
    }

    #[test]
    fn interval_log_round_trips() {
        let mut h = LatencyHist::new();
        for v in [1_000u64, 20_000, 35_000, 1_000_000] {
            h.record_ns(v);
        }
        let p = std::env::temp_dir().join(format!("hil-hist-{}.hlog", std::process::id()));
        write_interval_log(&p, &[("rtt", &h, Duration::from_secs(1))]).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let n = hdrhistogram::serialization::interval_log::IntervalLogIterator::new(&bytes)
            .filter(|e| {
                matches!(
                    e,
                    Ok(hdrhistogram::serialization::interval_log::LogEntry::Interval(_))
                )
            })
            .count();
        assert_eq!(n, 1);
        assert_eq!(h.summary().count, 4);
    }
}
