//! Drawing one chart on one backend (SVG or bitmap): the axes on linear or log coordinates, the
//! shaded spans, the series in their order (the last on top), the legend; or the "out of
//! range" panel when an axis cannot be drawn. The caller presents the backend (once: a
//! bitmap is encoded on each present).

use super::axis::{self, Axis};
use super::style::{Style, SHADE_RGB};
use super::{Chart, Prepared};
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

type Area<DB> = DrawingArea<DB, Shift>;

/// Draws `c` with its prepared points onto `root`.
pub fn draw<DB: DrawingBackend>(
    root: Area<DB>,
    c: &Chart<'_>,
    data: &Prepared,
) -> Result<(), String> {
    let xs = || data.iter().flatten().map(|p| p.0);
    let ys = || data.iter().flatten().map(|p| p.1);
    let x = if c.x_log {
        axis::log(xs())
    } else {
        axis::linear(xs())
    };
    let y = match c.y_range {
        Some((lo, hi)) => axis::fixed(lo, hi),
        None if c.y_log => axis::log(ys()),
        None => axis::linear(ys()),
    };
    let (Ok((x0, x1)), Ok((y0, y1))) = (x, y) else {
        return draw_note(root, c, &out_of_range_note(c, x, y));
    };
    let lin = |a: f64, b: f64| RangedCoordf64::from(a..b);
    let log = |a: f64, b: f64| LogCoord::from((a..b).log_scale());
    let y = (y0, y1);
    match (c.x_log, c.y_log) {
        (false, false) => plot(root, c, data, lin(x0, x1), lin(y0, y1), y),
        (true, false) => plot(root, c, data, log(x0, x1), lin(y0, y1), y),
        (false, true) => plot(root, c, data, lin(x0, x1), log(y0, y1), y),
        (true, true) => plot(root, c, data, log(x0, x1), log(y0, y1), y),
    }
}

/// A tick label of a log axis: plain below 1e5, else in exponent form.
fn log_tick(v: &f64) -> String {
    if (1e-3..1e5).contains(&v.abs()) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.0e}")
    }
}

fn plot<DB, X, Y>(
    root: Area<DB>,
    c: &Chart<'_>,
    data: &Prepared,
    x: X,
    y: Y,
    (y0, y1): (f64, f64),
) -> Result<(), String>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let (x0, x1) = (x.range().start, x.range().end);
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(c.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(72)
        .build_cartesian_2d(x, y)
        .map_err(e)?;
    let x_fmt = |v: &f64| c.x_ticks.map_or_else(|| log_tick(v), |f| f(*v));
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(c.x_label)
        .y_desc(c.y_label)
        .light_line_style(RGBColor(235, 235, 235));
    if c.x_log || c.x_ticks.is_some() {
        mesh.x_label_formatter(&x_fmt);
    }
    if c.y_log {
        mesh.y_label_formatter(&log_tick);
    }
    mesh.draw().map_err(e)?;
    if let Some(sh) = &c.shaded {
        shade(&mut chart, sh, (x0, x1), (y0, y1)).map_err(e)?;
    }
    for (k, (s, pts)) in c.series.iter().zip(data).enumerate() {
        let st = s.style.unwrap_or_else(|| super::style::of_index(k));
        let zoom = c.y_range.is_some().then_some((y0, y1));
        line(
            &mut chart,
            pts,
            st,
            s.mark == super::Mark::Points,
            zoom,
            s.name,
        )
        .map_err(e)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)?;
    Ok(())
}

type Ctx<'a, DB, X, Y> = ChartContext<'a, DB, Cartesian2d<X, Y>>;

/// Bins of the horizontal axis a shading is drawn in (about two pixels each).
const SHADE_BINS: usize = 430;

/// The shaded spans behind the series, each bin as dark as the share of its time they cover.
fn shade<DB, X, Y>(
    chart: &mut Ctx<'_, DB, X, Y>,
    sh: &super::Shading<'_>,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let fill = RGBColor(SHADE_RGB.0, SHADE_RGB.1, SHADE_RGB.2);
    let bins = axis::shares(&sh.spans, x0, x1, SHADE_BINS);
    let rects = bins
        .iter()
        .map(|&(a, b, share)| Rectangle::new([(a, y0), (b, y1)], fill.mix(share).filled()));
    chart
        .draw_series(rects)?
        .label(sh.label)
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], fill.filled()));
    Ok(())
}

/// One series: points, or a line, solid or dashed; on a zoomed axis, only its runs inside the
/// frame. Its legend entry goes with its last run.
fn line<DB, X, Y>(
    chart: &mut Ctx<'_, DB, X, Y>,
    pts: &[(f64, f64)],
    st: Style,
    points: bool,
    zoom: Option<(f64, f64)>,
    name: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let colour = st.colour();
    let width = st.width_px.max(2);
    let legend = move |(x, y): (i32, i32)| {
        PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(width))
    };
    if points {
        let dots = pts.iter().map(|p| Circle::new(*p, 2, colour.filled()));
        chart.draw_series(dots)?.label(name).legend(legend);
        return Ok(());
    }
    let runs: Vec<&[(f64, f64)]> = match zoom {
        Some((lo, hi)) => axis::runs_within(pts, lo, hi),
        None => vec![pts],
    };
    let style = colour.stroke_width(st.width_px);
    for (k, r) in runs.iter().enumerate() {
        let run = r.iter().copied();
        let anno = if st.dashed {
            chart.draw_series(DashedLineSeries::new(run, 6, 4, style))?
        } else {
            chart.draw_series(LineSeries::new(run, style))?
        };
        if k + 1 == runs.len() {
            anno.label(name).legend(legend);
        }
    }
    if runs.is_empty() {
        let none = std::iter::empty::<PathElement<(f64, f64)>>();
        chart.draw_series(none)?.label(name).legend(legend);
    }
    Ok(())
}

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

fn draw_note<DB: DrawingBackend>(root: Area<DB>, c: &Chart<'_>, note: &str) -> Result<(), String> {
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
    Ok(())
}
