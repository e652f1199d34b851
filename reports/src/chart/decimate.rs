//! Fewer points, the same picture: a line keeps the minimum and maximum of each bucket of
//! samples (every peak a reader looks for), a scatter keeps one point per cell of a grid a few
//! pixels wide (what the eye can tell apart), a path in the plane (a state against another) the
//! points where it enters another cell of such a grid.

/// At most `max` points of a line, keeping the min and max of each bucket (in time order);
/// non-finite points are dropped.
pub fn decimate(x: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    let pts: Vec<(f64, f64)> = (0..n)
        .filter(|&i| x[i].is_finite() && y[i].is_finite())
        .map(|i| (x[i], y[i]))
        .collect();
    if pts.len() <= max || max < 4 {
        return pts;
    }
    let buckets = max / 2;
    let per = pts.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(max);
    for chunk in pts.chunks(per) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out
}

/// The points of a scatter, one per occupied cell of a `cells.0` x `cells.1` grid over the
/// extremes of all the `sets` together (the first point of each cell, in order); non-finite
/// points are dropped. Every set keeps its own cells.
pub fn decimate_scatter(sets: &[(&[f64], &[f64])], cells: (usize, usize)) -> Vec<Vec<(f64, f64)>> {
    on_grid(sets, cells, true)
}

/// The points of a path (drawn as a line in point order) where it enters another cell of a
/// `cells.0` x `cells.1` grid over the extremes of all the `sets`; non-finite points are
/// dropped.
pub fn decimate_path(sets: &[(&[f64], &[f64])], cells: (usize, usize)) -> Vec<Vec<(f64, f64)>> {
    on_grid(sets, cells, false)
}

/// Keeps a point when its cell was never seen (`once_per_cell`) or differs from the last kept.
fn on_grid(
    sets: &[(&[f64], &[f64])],
    cells: (usize, usize),
    once_per_cell: bool,
) -> Vec<Vec<(f64, f64)>> {
    let finite = |(x, y): (&[f64], &[f64])| {
        x.iter()
            .zip(y)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| (*a, *b))
            .collect::<Vec<_>>()
    };
    let all: Vec<Vec<(f64, f64)>> = sets.iter().map(|s| finite(*s)).collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in all.iter().flatten() {
        (x0, x1, y0, y1) = (x0.min(p.0), x1.max(p.0), y0.min(p.1), y1.max(p.1));
    }
    let (nx, ny) = (cells.0.max(1), cells.1.max(1));
    let cell = |v: f64, lo: f64, hi: f64, n: usize| {
        let span = hi - lo;
        if span > 0.0 && span.is_finite() {
            (((v - lo) / span * n as f64) as usize).min(n - 1)
        } else {
            0
        }
    };
    all.into_iter()
        .map(|pts| {
            let mut seen = vec![false; if once_per_cell { nx * ny } else { 0 }];
            let mut last = usize::MAX;
            pts.into_iter()
                .filter(|p| {
                    let k = cell(p.1, y0, y1, ny) * nx + cell(p.0, x0, x1, nx);
                    if once_per_cell {
                        !std::mem::replace(&mut seen[k], true)
                    } else {
                        k != std::mem::replace(&mut last, k)
                    }
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_extremes_and_the_bound() {
        let x: Vec<f64> = (0..100_000).map(|i| i as f64).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (t * 0.001).sin()).collect();
        y[54_321] = 9.0;
        y[12_345] = -9.0;
        let d = decimate(&x, &y, 1000);
        assert!(d.len() <= 1000);
        assert!(d.iter().any(|p| p.1 == 9.0) && d.iter().any(|p| p.1 == -9.0));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "time order kept");
    }

    #[test]
    fn decimation_skips_non_finite_points() {
        let d = decimate(&[0.0, 1.0, 2.0], &[1.0, f64::NAN, 3.0], 10);
        assert_eq!(d, vec![(0.0, 1.0), (2.0, 3.0)]);
    }

    #[test]
    fn a_scatter_keeps_one_point_per_cell_and_its_corners() {
        // a loop traced ten times: ten times the points, the same cells
        let t: Vec<f64> = (0..36_000).map(|i| i as f64 * 0.01).collect();
        let (x, y): (Vec<f64>, Vec<f64>) = t.iter().map(|t| (t.cos(), (2.0 * t).sin())).unzip();
        let d = decimate_scatter(&[(&x, &y)], (100, 50));
        assert!(d[0].len() < 3_600 && d[0].len() > 100, "{}", d[0].len());
        let x_max = d[0].iter().map(|p| p.0).fold(f64::MIN, f64::max);
        assert!(x_max > 0.999, "the extreme cell is kept");
    }

    #[test]
    fn a_path_keeps_a_point_each_time_it_enters_another_cell() {
        let x = [0.0, 0.01, 0.02, 0.5, 0.51, 1.0, 0.0];
        let y = [0.0, 0.0, 0.0, 0.5, 0.5, 1.0, 0.0];
        let d = decimate_path(&[(&x, &y)], (10, 10));
        assert_eq!(d[0], vec![(0.0, 0.0), (0.5, 0.5), (1.0, 1.0), (0.0, 0.0)]);
    }
}
