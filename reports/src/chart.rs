//! Line and scatter charts of a run, written as SVG and PNG (plotters). Long series are
//! decimated by min/max bucketing, which keeps every peak a reader would look for.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One series of a chart.
pub struct Series<'a> {
    /// Legend entry.
    pub name: &'a str,
    /// Abscissae, in the unit of the chart's `x_label`.
    pub x: &'a [f64],
    /// Ordinates, one per abscissa, in the unit of the chart's `y_label`.
    pub y: &'a [f64],
    /// Draw points instead of a line (for scatter plots such as velocity-stage).
    pub points: bool,
}

/// A chart: title, axis labels with units, series.
pub struct Chart<'a> {
    /// Caption above the plot; also names the chart in a [`ChartError`].
    pub title: &'a str,
    /// Horizontal axis label with its unit, e.g. `t [s]`.
    pub x_label: &'a str,
    /// Vertical axis label with its unit, e.g. `level [cm]`.
    pub y_label: &'a str,
    /// The series drawn, in legend order (colours cycle after six).
    pub series: Vec<Series<'a>>,
}

/// Failure to draw or write a chart.
#[derive(Debug, thiserror::Error)]
#[error("chart `{title}`: {message}")]
pub struct ChartError {
    /// Title of the chart that failed.
    pub title: String,
    /// What went wrong (plotters' or the file system's message).
    pub message: String,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// Size of every figure, pixels.
pub const SIZE: (u32, u32) = (960, 420);
/// Points per series after decimation.
pub const MAX_POINTS: usize = 2400;

/// At most `max` points per series, keeping the min and max of each bucket (in time order).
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

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 0.0 { 0.01 * lo.abs() } else { 1.0 };
        return (lo - d, hi + d);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    c: &Chart<'_>,
    data: &[Vec<(f64, f64)>],
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1) = range(data.iter().flatten().map(|p| p.0));
    let (y0, y1) = range(data.iter().flatten().map(|p| p.1));
    let mut chart = ChartBuilder::on(&root)
        .caption(c.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(72)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(c.x_label)
        .y_desc(c.y_label)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    for (k, (s, pts)) in c.series.iter().zip(data).enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let anno = if s.points {
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 1, colour.filled())))
                .map_err(e)?
        } else {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(1)))
                .map_err(e)?
        };
        anno.label(s.name).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
        });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `<stem>.svg` and `<stem>.png`; returns both paths.
pub fn render(c: &Chart<'_>, stem: &Path) -> Result<(PathBuf, PathBuf), ChartError> {
    let err = |message: String| ChartError {
        title: c.title.to_string(),
        message,
    };
    let data: Vec<Vec<(f64, f64)>> = c
        .series
        .iter()
        .map(|s| {
            if s.points {
                decimate(s.x, s.y, 4 * MAX_POINTS)
            } else {
                decimate(s.x, s.y, MAX_POINTS)
            }
        })
        .collect();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    draw(SVGBackend::new(&svg, SIZE).into_drawing_area(), c, &data).map_err(err)?;
    draw(BitMapBackend::new(&png, SIZE).into_drawing_area(), c, &data).map_err(err)?;
    Ok((svg, png))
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
}
