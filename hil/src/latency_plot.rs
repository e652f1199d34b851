//! The HdrHistogram percentile plot of `tidebench latency`: latency in µs against the
//! percentile on the log axis of 1/(1-q) (90 % at 10, 99 % at 100, 99.9 % at 1000), one line per
//! histogram (the bare ping-pong and the round trip through the controller), written as PNG and
//! SVG next to the interval log.

use crate::latency::LatencyHist;
use reports::chart::{self, Chart, ChartError, Series};
use std::path::{Path, PathBuf};

/// Quantile steps per halving of the distance to 1 (HdrHistogram's percentile output uses 5).
const TICKS_PER_HALF_DISTANCE: u32 = 5;

/// The percentile distribution of `h` as (1/(1-q), latency in µs), q rising; the maximum is
/// placed at q = 1 - 1/n (n values recorded), where the largest of n samples sits. Empty when
/// nothing was recorded.
pub fn percentile_curve(h: &LatencyHist) -> Vec<(f64, f64)> {
    let n = h.h.len();
    if n == 0 {
        return Vec::new();
    }
    let max_x = n as f64;
    let mut out: Vec<(f64, f64)> =
        h.h.iter_quantiles(TICKS_PER_HALF_DISTANCE)
            .map(|v| (v.quantile_iterated_to(), v.value_iterated_to()))
            .filter(|(q, _)| *q < 1.0)
            .map(|(q, ns)| ((1.0 / (1.0 - q)).min(max_x), ns as f64 / 1e3))
            .collect();
    out.push((max_x.max(1.0), h.h.max() as f64 / 1e3));
    out
}

/// Writes `<stem>.svg` and `<stem>.png`: each `(name, histogram)` as a line.
pub fn write(
    stem: &Path,
    hists: &[(&str, &LatencyHist)],
) -> Result<(PathBuf, PathBuf), ChartError> {
    let curves: Vec<(Vec<f64>, Vec<f64>)> = hists
        .iter()
        .map(|(_, h)| percentile_curve(h).into_iter().unzip())
        .collect();
    let series = hists
        .iter()
        .zip(&curves)
        .map(|((name, _), (x, y))| Series::line(name, x, y))
        .collect();
    let c = Chart {
        x_log: true,
        x_ticks: Some(chart::percentile_tick),
        ..Chart::new(
            "Round-trip latency by percentile (HdrHistogram; the maximum at 1 - 1/n)",
            "percentile (log axis of 1/(1-q))",
            "round trip [µs]",
            series,
        )
    };
    chart::render(&c, stem)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_curve_rises_to_the_maximum_at_the_last_of_n_samples() {
        let mut h = LatencyHist::new();
        for k in 1..=1000u64 {
            h.record_ns(k * 1_000);
        }
        let c = percentile_curve(&h);
        assert!(
            c.windows(2).all(|w| w[0].0 <= w[1].0 && w[0].1 <= w[1].1),
            "{c:?}"
        );
        let (x_last, us_last) = *c.last().unwrap();
        assert_eq!(x_last, 1000.0);
        assert!((us_last - 1000.0).abs() < 1.0, "{us_last}");
        // the median near 500 us at 1/(1-0.5) = 2
        let median = c.iter().find(|p| p.0 >= 2.0).unwrap();
        assert!((median.1 - 500.0).abs() < 5.0, "{median:?}");
        assert!(percentile_curve(&LatencyHist::new()).is_empty());
    }
}
