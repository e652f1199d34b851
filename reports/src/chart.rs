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

/// The largest magnitude an axis may reach: plotters draws a range of 1e200 and fails on one of
/// 1e250 (and hangs on an infinite one); a run's figure beyond 1e100 of its unit shows a number
/// gone wrong, not a measurement.
pub const MAX_AXIS_ABS: f64 = 1e100;
/// The finest span an axis may have relative to its magnitude (a few ulps of an f64).
pub const MIN_AXIS_SPAN_REL: f64 = 1e-15;
/// The smallest padding of an axis whose values are all equal (or almost).
const MIN_PAD: f64 = 1e-12;

/// The padded range of `vals` (finite values only; none: `0..1`), or, when no axis can show
/// it, the bare extremes for the "out of range" panel.
fn range(vals: impl Iterator<Item = f64>) -> Axis {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals {
        lo = lo.min(v);
        hi = hi.max(v);
    }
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
    let magnitude = a.abs().max(b.abs());
    let drawable = lo.abs().max(hi.abs()) <= MAX_AXIS_ABS && b - a >= MIN_AXIS_SPAN_REL * magnitude;
    if drawable {
        Ok((a, b))
    } else {
        Err((lo, hi))
    }
}

type Axis = Result<(f64, f64), (f64, f64)>;

/// What the "out of range" panel says: each axis no figure can show, with its extremes.
fn out_of_range_note(c: &Chart<'_>, x: Axis, y: Axis) -> String {
    let say = |label: &str, r: Axis| {
        r.err()
            .map(|(lo, hi)| format!("{label} from {lo:.3e} to {hi:.3e}"))
    };
    let parts: Vec<String> = [say(c.x_label, x), say(c.y_label, y)]
        .into_iter()
        .flatten()
        .collect();
    format!("out of range: {}", parts.join(", "))
}

fn draw_note<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    c: &Chart<'_>,
    note: &str,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(c.title, ("sans-serif", 20)).map_err(e)?;
    let (w, h) = root.dim_in_pixel();
    root.draw(&Rectangle::new(
        [(8, 8), (w as i32 - 8, h as i32 - 8)],
        RGBColor(214, 39, 40).stroke_width(2),
    ))
    .map_err(e)?;
    let style = TextStyle::from(("sans-serif", 16).into_font()).pos(
        plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ),
    );
    root.draw_text(note, &style, (w as i32 / 2, h as i32 / 2))
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    c: &Chart<'_>,
    data: &[Vec<(f64, f64)>],
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let x = range(data.iter().flatten().map(|p| p.0));
    let y = range(data.iter().flatten().map(|p| p.1));
    let (Ok((x0, x1)), Ok((y0, y1))) = (x, y) else {
        return draw_note(root, c, &out_of_range_note(c, x, y));
    };
    root.fill(&WHITE).map_err(e)?;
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

    /// Renders one series in a thread; None when it has not finished after 60 s (a hang).
    fn render_within_a_minute(y: [f64; 2], tag: &str) -> Option<String> {
        let stem =
            std::env::temp_dir().join(format!("tidebench-chart-{}-{tag}", std::process::id()));
        let (tx, rx) = std::sync::mpsc::channel();
        let s = stem.clone();
        std::thread::spawn(move || {
            let x = [0.0, 1.0];
            let c = Chart {
                title: "level",
                x_label: "t [min]",
                y_label: "level [cm]",
                series: vec![Series {
                    name: "y",
                    x: &x,
                    y: &y,
                    points: false,
                }],
            };
            let _ = tx.send(render(&c, &s).map_err(|e| e.to_string()));
        });
        let r = rx.recv_timeout(std::time::Duration::from_secs(60)).ok()?;
        let (svg, png) = r.expect("renders");
        assert!(png.is_file());
        Some(std::fs::read_to_string(svg).unwrap())
    }

    #[test]
    fn an_infinite_or_absurd_axis_is_drawn_as_an_out_of_range_panel_not_hung_on() {
        // the instrument: an ordinary chart has an axis and no such note
        let ok = render_within_a_minute([33.0, 34.0], "ok").expect("an ordinary chart draws");
        assert!(!ok.contains("out of range"));
        for (tag, y) in [
            ("inf", [-1e308, 1e308]),
            ("1e250", [0.0, 1e250]),
            ("tiny", [1e300, 1e300 * (1.0 + 1e-15)]),
        ] {
            let svg = render_within_a_minute(y, tag).unwrap_or_else(|| panic!("{tag}: hung"));
            assert!(
                svg.contains("out of range: level [cm] from"),
                "{tag}: {svg}"
            );
        }
        // what a figure can show stays a figure: a flat line near zero, a span of 1e100
        for (tag, y) in [("near-zero", [-1e-300, 1e-300]), ("1e100", [-1e100, 1e100])] {
            let svg = render_within_a_minute(y, tag).unwrap_or_else(|| panic!("{tag}: hung"));
            assert!(!svg.contains("out of range"), "{tag}");
        }
    }

    #[test]
    fn decimation_skips_non_finite_points() {
        let d = decimate(&[0.0, 1.0, 2.0], &[1.0, f64::NAN, 3.0], 10);
        assert_eq!(d, vec![(0.0, 1.0), (2.0, 3.0)]);
    }
}
