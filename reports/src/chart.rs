//! Line and scatter charts of a run, written as SVG and PNG (plotters). Long series are
//! decimated (`decimate`: a line keeps the min and max of each bucket, every peak a reader would
//! look for; a scatter one point per few pixels), so a figure's size and drawing time do not grow
//! with the run's length. Axes are linear or logarithmic; a vertical axis may be fixed (a zoom,
//! lines leave the frame beyond it), spans of the horizontal axis shaded (e.g. saturation).
//! `render_all` draws several charts on scoped threads.

mod axis;
mod decimate;
mod draw;
pub mod style;

pub use axis::{MAX_AXIS_ABS, MIN_AXIS_SPAN_REL};
pub use decimate::{decimate, decimate_path, decimate_scatter};
pub use style::Style;

use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// A line in abscissa order (a signal against time), min/max decimated per bucket.
    Line,
    /// Points (a scatter), one kept per cell of [`SCATTER_CELLS`].
    Points,
    /// A line in point order through the plane (a state against another, e.g. velocity-stage),
    /// a point kept where it enters another cell of [`SCATTER_CELLS`].
    Path,
}

/// One series of a chart.
pub struct Series<'a> {
    /// Legend entry.
    pub name: &'a str,
    /// Abscissae, in the unit of the chart's `x_label`.
    pub x: &'a [f64],
    /// Ordinates, one per abscissa, in the unit of the chart's `y_label`.
    pub y: &'a [f64],
    /// How the points are drawn (and decimated).
    pub mark: Mark,
    /// Colour, width and dash; `None`: the palette's colour of the series' position.
    pub style: Option<Style>,
}

impl<'a> Series<'a> {
    /// A line in the palette's colour of its position.
    pub fn line(name: &'a str, x: &'a [f64], y: &'a [f64]) -> Series<'a> {
        Series {
            name,
            x,
            y,
            mark: Mark::Line,
            style: None,
        }
    }

    /// A scatter of points in the palette's colour of its position.
    pub fn scatter(name: &'a str, x: &'a [f64], y: &'a [f64]) -> Series<'a> {
        Series {
            mark: Mark::Points,
            ..Series::line(name, x, y)
        }
    }

    /// A path through the plane in the palette's colour of its position.
    pub fn path(name: &'a str, x: &'a [f64], y: &'a [f64]) -> Series<'a> {
        Series {
            mark: Mark::Path,
            ..Series::line(name, x, y)
        }
    }

    /// The same series in `style`.
    pub fn styled(self, style: Style) -> Series<'a> {
        Series {
            style: Some(style),
            ..self
        }
    }
}

/// Spans of the horizontal axis shaded behind the series, with their legend entry.
pub struct Shading<'a> {
    /// Legend entry, e.g. `command limited (saturated)`.
    pub label: &'a str,
    /// `(from, to)` in the horizontal axis' unit; drawn in bins of about two pixels, each as
    /// dark as the share of its time the spans cover.
    pub spans: Vec<(f64, f64)>,
}

/// A chart: title, axis labels with units, series.
pub struct Chart<'a> {
    /// Caption above the plot; also names the chart in a [`ChartError`].
    pub title: &'a str,
    /// Horizontal axis label with its unit, e.g. `t [s]`.
    pub x_label: &'a str,
    /// Vertical axis label with its unit, e.g. `level [cm]`.
    pub y_label: &'a str,
    /// The series drawn, in legend order; the last is drawn on top.
    pub series: Vec<Series<'a>>,
    /// Logarithmic horizontal axis (non-positive values are not drawn).
    pub x_log: bool,
    /// Logarithmic vertical axis (non-positive values are not drawn).
    pub y_log: bool,
    /// The vertical axis fixed to `(lo, hi)` (a zoom): a line beyond it leaves the frame.
    pub y_range: Option<(f64, f64)>,
    /// Spans of the horizontal axis shaded behind the series.
    pub shaded: Option<Shading<'a>>,
    /// The horizontal axis' tick labels from their value (e.g. a percentile from 1/(1-q)).
    pub x_ticks: Option<fn(f64) -> String>,
}

impl<'a> Chart<'a> {
    /// A chart on linear axes fitted to its series, nothing shaded.
    pub fn new(
        title: &'a str,
        x_label: &'a str,
        y_label: &'a str,
        series: Vec<Series<'a>>,
    ) -> Chart<'a> {
        Chart {
            title,
            x_label,
            y_label,
            series,
            x_log: false,
            y_log: false,
            y_range: None,
            shaded: None,
            x_ticks: None,
        }
    }
}

/// The tick label of a percentile axis whose value is 1/(1-q) (HdrHistogram's percentile
/// plot): 10 is `90%`, 100 `99%`, 1000 `99.9%`.
pub fn percentile_tick(inverse_tail: f64) -> String {
    if inverse_tail.is_nan() || inverse_tail < 1.0 {
        return String::new();
    }
    let pct = 100.0 * (1.0 - 1.0 / inverse_tail);
    let s = format!("{pct:.4}");
    format!("{}%", s.trim_end_matches('0').trim_end_matches('.'))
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

/// What [`render_text`] wrote.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// `<stem>.svg`.
    pub svg: PathBuf,
    /// `<stem>.png`.
    pub png: PathBuf,
    /// The SVG's text (to inline in a page without reading it back).
    pub svg_text: String,
}

/// Size of every figure, pixels.
pub const SIZE: (u32, u32) = (960, 420);
/// Points per line after decimation: a minimum and a maximum per pixel column of the plot.
pub const MAX_POINTS: usize = 1800;
/// Cells of the grid a scatter keeps one point per (3 pixels square).
pub const SCATTER_CELLS: (usize, usize) = (SIZE.0 as usize / 3, SIZE.1 as usize / 3);

/// Cells of the grid a path keeps a point per entry into (2 pixels square).
pub const PATH_CELLS: (usize, usize) = (SIZE.0 as usize / 2, SIZE.1 as usize / 2);

/// The points drawn, per series.
type Prepared = Vec<Vec<(f64, f64)>>;

fn prepare(c: &Chart<'_>) -> Prepared {
    let keep = |p: &(f64, f64)| (!c.x_log || p.0 > 0.0) && (!c.y_log || p.1 > 0.0);
    let of = |m: Mark| -> Vec<(&[f64], &[f64])> {
        c.series
            .iter()
            .filter(|s| s.mark == m)
            .map(|s| (s.x, s.y))
            .collect()
    };
    let mut scattered = decimate_scatter(&of(Mark::Points), SCATTER_CELLS).into_iter();
    let mut paths = decimate_path(&of(Mark::Path), PATH_CELLS).into_iter();
    c.series
        .iter()
        .map(|s| {
            let pts = match s.mark {
                Mark::Points => scattered.next().unwrap_or_default(),
                Mark::Path => paths.next().unwrap_or_default(),
                Mark::Line => decimate(s.x, s.y, MAX_POINTS),
            };
            pts.into_iter().filter(keep).collect()
        })
        .collect()
}

/// Writes `<stem>.svg` and `<stem>.png`; returns both paths.
pub fn render(c: &Chart<'_>, stem: &Path) -> Result<(PathBuf, PathBuf), ChartError> {
    render_text(std::slice::from_ref(c), stem).map(|r| (r.svg, r.png))
}

/// Writes `<stem>.svg` and `<stem>.png` of `panels` stacked top to bottom, each [`SIZE`];
/// returns both paths and the SVG's text.
pub fn render_text(panels: &[Chart<'_>], stem: &Path) -> Result<Rendered, ChartError> {
    let title = panels.first().map_or("", |c| c.title);
    let err = |message: String| ChartError {
        title: title.to_string(),
        message,
    };
    let data: Vec<Prepared> = panels.iter().map(prepare).collect();
    let size = (SIZE.0, SIZE.1 * panels.len().max(1) as u32);
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let mut svg_text = String::new();
    let area = SVGBackend::with_string(&mut svg_text, size).into_drawing_area();
    draw_panels(area, panels, &data).map_err(err)?;
    std::fs::write(&svg, &svg_text).map_err(|e| err(format!("{}: {e}", svg.display())))?;
    let mut rgb = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    let area = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
    draw_panels(area, panels, &data).map_err(err)?;
    write_png(&png, size, &rgb).map_err(|e| err(format!("{}: {e}", png.display())))?;
    Ok(Rendered { svg, png, svg_text })
}

/// Looks the figures' font up once, on this thread, before the workers start: plotters keeps a
/// font found on the system in a cache every thread shares, but a thread that misses it asks
/// fontconfig itself, and workers that start together all miss it (fontconfig's start was a
/// tenth of the main job's figures, once per worker).
fn warm_fonts() {
    // An error here is the figures' own to report, on the first text they draw.
    let _ = ("sans-serif", 16).into_font().box_size("0");
}

/// Writes an RGB image as PNG with png's fast deflate: a figure of flat colours and thin lines
/// compresses almost as well as at the default level, in a fraction of the time (the default
/// level was the largest part of drawing the main job's figures).
fn write_png(path: &Path, size: (u32, u32), rgb: &[u8]) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_compression(png::Compression::Fast);
    let mut w = enc.write_header().map_err(|e| e.to_string())?;
    w.write_image_data(rgb).map_err(|e| e.to_string())?;
    w.finish().map_err(|e| e.to_string())
}

fn draw_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    panels: &[Chart<'_>],
    data: &[Prepared],
) -> Result<(), String> {
    let areas = root.split_evenly((panels.len().max(1), 1));
    for ((c, d), area) in panels.iter().zip(data).zip(areas) {
        draw::draw(area, c, d)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// A figure to draw: its panels (top to bottom) and the stem of its files.
pub type Figure<'a> = (Vec<Chart<'a>>, PathBuf);

/// [`render_text`] of every figure, on as many scoped threads as the machine has cores (at
/// most one per figure); the results in the order of `figures`.
pub fn render_all(figures: &[Figure<'_>]) -> Vec<Result<Rendered, ChartError>> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let workers = cores.min(figures.len()).max(1);
    warm_fonts();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut done: Vec<(usize, Result<Rendered, ChartError>)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some((panels, stem)) = figures.get(i) else {
                            return mine;
                        };
                        mine.push((i, render_text(panels, stem)));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default())
            .collect()
    });
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Renders one series in a thread; None when it has not finished after 60 s (a hang).
    fn render_within_a_minute(y: [f64; 2], tag: &str) -> Option<String> {
        let stem =
            std::env::temp_dir().join(format!("tidebench-chart-{}-{tag}", std::process::id()));
        let (tx, rx) = std::sync::mpsc::channel();
        let s = stem.clone();
        std::thread::spawn(move || {
            let x = [0.0, 1.0];
            let c = Chart::new(
                "level",
                "t [min]",
                "level [cm]",
                vec![Series::line("y", &x, &y)],
            );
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
}
