//! The range of an axis: padded extremes of what it shows, refused (the "out of range" panel)
//! when no figure can show it; on a log axis, the positive values only.

/// The largest magnitude an axis may reach: plotters draws a range of 1e200 and fails on one of
/// 1e250 (and hangs on an infinite one); a run's figure beyond 1e100 of its unit shows a number
/// gone wrong, not a measurement.
pub const MAX_AXIS_ABS: f64 = 1e100;
/// The finest span an axis may have relative to its magnitude (a few ulps of an f64).
pub const MIN_AXIS_SPAN_REL: f64 = 1e-15;
/// The smallest padding of an axis whose values are all equal (or almost).
const MIN_PAD: f64 = 1e-12;

/// A drawable range `Ok((lo, hi))`, or the bare extremes `Err((lo, hi))` no axis can show.
pub type Axis = Result<(f64, f64), (f64, f64)>;

/// The padded range of `vals` (finite values only; none: `0..1`), or, when no axis can show
/// it, the bare extremes for the "out of range" panel.
pub fn linear(vals: impl Iterator<Item = f64>) -> Axis {
    let (lo, hi) = extremes(vals);
    if !lo.is_finite() || !hi.is_finite() {
        return Ok((0.0, 1.0));
    }
    let (a, b) = if hi - lo < 1e-12 {
        let d = if lo.abs() > 0.0 {
            (0.01 * lo.abs()).max(MIN_PAD)
        } else {
            1.0
        };
        (lo - d, hi + d)
    } else {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    };
    checked(lo, hi, a, b)
}

/// The range of the positive finite `vals` on a log axis, padded by 10 % of a decade each side
/// (none: `1..10`).
pub fn log(vals: impl Iterator<Item = f64>) -> Axis {
    let (lo, hi) = extremes(vals.filter(|v| *v > 0.0));
    if !lo.is_finite() || !hi.is_finite() {
        return Ok((1.0, 10.0));
    }
    let pad = 10f64.powf(0.1);
    let (a, b) = if hi / lo < 1.0 + 1e-9 {
        (lo / 2.0, hi * 2.0)
    } else {
        (lo / pad, hi * pad)
    };
    if a <= 0.0 {
        return Err((lo, hi));
    }
    checked(lo, hi, a, b)
}

/// A range given by the caller (a zoom): drawable or refused like any other.
pub fn fixed(lo: f64, hi: f64) -> Axis {
    if lo.is_finite() && hi.is_finite() && hi > lo {
        checked(lo, hi, lo, hi)
    } else {
        Err((lo, hi))
    }
}

fn extremes(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

fn checked(lo: f64, hi: f64, a: f64, b: f64) -> Axis {
    let magnitude = a.abs().max(b.abs());
    let drawable = lo.abs().max(hi.abs()) <= MAX_AXIS_ABS && b - a >= MIN_AXIS_SPAN_REL * magnitude;
    if drawable {
        Ok((a, b))
    } else {
        Err((lo, hi))
    }
}

/// The runs of a line inside `lo..=hi` (a zoomed axis): a point outside ends a run, so a line
/// leaves the frame instead of being drawn across the axes.
pub fn runs_within(pts: &[(f64, f64)], lo: f64, hi: f64) -> Vec<&[(f64, f64)]> {
    pts.split(|p| p.1 < lo || p.1 > hi)
        .filter(|r| !r.is_empty())
        .collect()
}

/// Levels of a shaded bin's share of time: a bin is drawn at its share rounded up to a quarter,
/// so one limited period in a bin still shows.
const SHARE_LEVELS: f64 = 4.0;

/// The share of each of `bins` equal bins of `lo..hi` that `spans` cover, rounded up to a
/// quarter, as `(from, to, share)`, adjacent bins of one share joined and empty ones left out:
/// a few rectangles, shaded by how much of their time the spans take, where thousands of
/// one-period spans would be drawn (and joined into one wrongly solid block).
pub fn shares(spans: &[(f64, f64)], lo: f64, hi: f64, bins: usize) -> Vec<(f64, f64, f64)> {
    let width = (hi - lo) / bins.max(1) as f64;
    if width.is_nan() || width <= 0.0 || !width.is_finite() {
        return Vec::new();
    }
    let mut covered = vec![0.0; bins.max(1)];
    for &(a, b) in spans {
        let (a, b) = (a.max(lo), b.min(hi));
        if a.is_nan() || b.is_nan() || b <= a {
            continue;
        }
        let first = ((a - lo) / width) as usize;
        let last = (((b - lo) / width) as usize).min(covered.len() - 1);
        for (k, c) in covered.iter_mut().enumerate().take(last + 1).skip(first) {
            let (ba, bb) = (lo + k as f64 * width, lo + (k + 1) as f64 * width);
            *c += (b.min(bb) - a.max(ba)).max(0.0);
        }
    }
    let mut out: Vec<(f64, f64, f64)> = Vec::new();
    for (k, c) in covered.iter().enumerate() {
        let share = ((c / width).min(1.0) * SHARE_LEVELS).ceil() / SHARE_LEVELS;
        let (a, b) = (lo + k as f64 * width, lo + (k + 1) as f64 * width);
        match out.last_mut() {
            _ if share <= 0.0 => {}
            Some(last) if last.2 == share && (last.1 - a).abs() < 1e-9 * width => last.1 = b,
            _ => out.push((a, b, share)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_axis_spans_the_positive_values_only() {
        let (a, b) = log([-5.0, 0.0, 120.0, 20_000.0].into_iter()).unwrap();
        assert!(a > 0.0 && a < 120.0 && b > 20_000.0, "{a} {b}");
    }

    #[test]
    fn a_shaded_bin_shows_the_share_of_its_time_the_spans_cover() {
        // bins of 1: [0,1) all covered, [1,2) a tenth, [2,3) nothing, [3,4) half, clipped at 4
        let s = shares(&[(0.0, 1.1), (3.5, 9.0)], 0.0, 4.0, 4);
        assert_eq!(s, vec![(0.0, 1.0, 1.0), (1.0, 2.0, 0.25), (3.0, 4.0, 0.5)]);
        // one share throughout: one rectangle
        assert_eq!(shares(&[(0.0, 4.0)], 0.0, 4.0, 4), vec![(0.0, 4.0, 1.0)]);
    }

    #[test]
    fn a_line_beyond_a_zoomed_axis_is_cut_into_runs_inside_it() {
        let pts = [(0.0, 0.0), (1.0, 5.0), (2.0, 0.1), (3.0, 0.2), (4.0, -7.0)];
        let r = runs_within(&pts, -1.0, 1.0);
        assert_eq!(r, vec![&pts[0..1], &pts[2..4]]);
    }
}
