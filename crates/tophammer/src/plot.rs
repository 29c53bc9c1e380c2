//! Line plots of recorded signals: one or more stacked panels sharing the x axis (the paper's
//! Fig. 8 and Fig. 10 layout: stress wave on top, boundary damping below).
//!
//! ```text
//! ┌──────────── title ─────────────┐
//! │ panel 0: y label [unit], series │  legend upper right
//! ├─────────────────────────────────┤
//! │ panel 1                          │
//! └──── x label [unit] (bottom) ────┘
//! ```
//!
//! Output is PNG or SVG, chosen by the file extension. The DejaVu Sans font shipped in
//! `assets/` is compiled in and registered before drawing, so no system font or fontconfig is
//! needed. Long series are reduced by [`decimate_min_max`] to at most two points per pixel
//! column (the smallest and largest value of each column), which keeps every peak visible.
//! Constant series get a range padded around their value; non-finite points are skipped.
//! A series whose x goes back somewhere (an x-y curve such as a force-penetration loop) is
//! drawn whole, point by point in order (it is not decimated: pixel columns do not bin it).
//!
//! Data too long to hold (a long run's strain group) is drawn with [`line_plot_streamed`]: each
//! series is a source of points read twice, once for the x extent and once through a
//! [`MinMaxDecimator`] with the plot's own pixel columns, so memory stays bounded by the image
//! width and the picture is the one [`line_plot`] draws from the whole data, pixel for pixel.

use crate::error::SimError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// The shipped font (DejaVu Sans, licence in `assets/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

/// One labelled curve y(x).
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Legend text, e.g. `gauge 0`.
    pub label: &'a str,
    /// Abscissae (usually time \[s\]): non-decreasing, or any order for an x-y curve (e.g.
    /// force against penetration), which is drawn whole, without decimation.
    pub x: &'a [f64],
    /// Ordinates, same length as `x`.
    pub y: &'a [f64],
}

/// One panel: its y axis label (with unit) and its curves.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    /// Y axis label with its unit, e.g. `stress [MPa]`.
    pub y_label: String,
    /// The curves, drawn in order with distinct colours and a legend.
    pub series: Vec<Series<'a>>,
}

/// A figure: a title and stacked panels sharing one x axis.
#[derive(Debug, Clone)]
pub struct Figure<'a> {
    /// Title above the panels.
    pub title: String,
    /// X axis label with its unit, e.g. `t [s]`, written under the bottom panel.
    pub x_label: String,
    /// Panels from top to bottom.
    pub panels: Vec<Panel<'a>>,
    /// Image width \[px\].
    pub width_px: u32,
    /// Image height \[px\].
    pub height_px: u32,
    /// Smallest and largest finite x of the data, when the series are a reduction of it (as
    /// [`line_plot_streamed`] gives); `None`: taken from the series.
    pub x_extent: Option<(f64, f64)>,
}

impl<'a> Figure<'a> {
    /// A 1200 px wide figure, 300 px of height per panel (at least 400 px).
    pub fn new(title: &str, x_label: &str, panels: Vec<Panel<'a>>) -> Self {
        let height_px = (300 * panels.len() as u32).max(400);
        Self {
            title: title.to_string(),
            x_label: x_label.to_string(),
            panels,
            width_px: 1200,
            height_px,
            x_extent: None,
        }
    }
}

fn plot_err(path: &Path, message: String) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        source: std::io::Error::other(message),
    }
}

fn register_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
                .map_err(|_| "the shipped font assets/DejaVuSans.ttf could not be read".to_string())
        })
        .clone()
}

/// Writes `fig` to `path`: PNG for `.png`, SVG for `.svg`.
///
/// Refuses (with an error, no panic) a figure without panels, a series whose `x` and `y`
/// lengths differ, a zero image size and any other extension.
pub fn line_plot(path: impl AsRef<Path>, fig: &Figure) -> Result<(), SimError> {
    let path = path.as_ref();
    if fig.panels.is_empty() {
        return Err(plot_err(path, "the figure has no panel".to_string()));
    }
    if fig.width_px < 200 || fig.height_px < 100 * fig.panels.len() as u32 {
        return Err(plot_err(
            path,
            format!(
                "image {}x{} px is too small: at least 200 px wide and 100 px per panel",
                fig.width_px, fig.height_px
            ),
        ));
    }
    for p in &fig.panels {
        for s in &p.series {
            if s.x.len() != s.y.len() {
                return Err(plot_err(
                    path,
                    format!(
                        "series `{}`: {} x values but {} y values",
                        s.label,
                        s.x.len(),
                        s.y.len()
                    ),
                ));
            }
        }
    }
    register_font().map_err(|m| plot_err(path, m))?;
    let size = (fig.width_px, fig.height_px);
    match path.extension().and_then(|e| e.to_str()) {
        Some("png") => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw(root, fig).map_err(|m| plot_err(path, m))
        }
        Some("svg") => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw(root, fig).map_err(|m| plot_err(path, m))
        }
        _ => Err(plot_err(
            path,
            "unknown image type: the file name must end in .png or .svg".to_string(),
        )),
    }
}

/// Smallest and largest finite value (`(inf, -inf)` when there is none).
fn extent<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

/// Axis range of the data extent `(lo, hi)`: widened by `pad_fraction` of the span, or padded
/// around a flat (constant) extent; `(0, 1)` without data.
fn padded((lo, hi): (f64, f64), pad_fraction: f64) -> (f64, f64) {
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    // A flat (constant) series gets a band of ±5 % of its magnitude, or ±1 around zero.
    if span <= 1e-12 * lo.abs().max(hi.abs()) {
        let half = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        return (lo - half, hi + half);
    }
    (lo - pad_fraction * span, hi + pad_fraction * span)
}

/// Margin around each panel and width of the y label area \[px\] (see [`plot_columns`]).
const MARGIN_PX: u32 = 12;
const Y_LABEL_AREA_PX: u32 = 90;

/// Pixel columns of the plotting area of every panel of `fig` (its width less the margins and
/// the y label area): the columns the curves are decimated to.
pub fn plot_columns(fig: &Figure) -> usize {
    fig.width_px
        .saturating_sub(2 * MARGIN_PX + Y_LABEL_AREA_PX)
        .max(1) as usize
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String> {
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| err.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(&fig.title, ("sans-serif", 24)).map_err(e)?;
    let (x0, x1) = padded(
        fig.x_extent.unwrap_or_else(|| {
            extent(
                fig.panels
                    .iter()
                    .flat_map(|p| p.series.iter().flat_map(|s| s.x.iter())),
            )
        }),
        0.0,
    );
    let areas = root.split_evenly((fig.panels.len(), 1));
    let n_panels = fig.panels.len();
    for (i, (area, panel)) in areas.iter().zip(&fig.panels).enumerate() {
        let last = i + 1 == n_panels;
        let (y0, y1) = padded(extent(panel.series.iter().flat_map(|s| s.y.iter())), 0.05);
        let mut chart = ChartBuilder::on(area)
            .margin(MARGIN_PX)
            .x_label_area_size(if last { 45 } else { 25 })
            .y_label_area_size(Y_LABEL_AREA_PX)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(if last { fig.x_label.as_str() } else { "" })
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 14))
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(e)?;
        // Two points per pixel column of the plotting area keep every peak.
        let columns = plot_columns(fig);
        debug_assert_eq!(
            columns,
            chart.plotting_area().dim_in_pixel().0 as usize,
            "plot_columns agrees with the layout"
        );
        for (k, s) in panel.series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            let points = if s.x.windows(2).all(|w| w[0] <= w[1]) {
                decimate_min_max(s.x, s.y, x0, x1, columns)
            } else {
                // an x-y curve (x going back, e.g. a force-penetration loop): every finite
                // point, in order; pixel columns do not bin it
                finite_points(s.x, s.y)
            };
            chart
                // One pixel wide: plotters joins wider polylines with unbounded miters, which
                // shoot spikes out of the panel where a decimated curve zigzags.
                .draw_series(LineSeries::new(points, color.stroke_width(1)))
                .map_err(e)?
                .label(s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1))
                });
        }
        if !panel.series.is_empty() {
            chart
                .configure_series_labels()
                .label_font(("sans-serif", 14))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(e)?;
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// The finite points of the curve `(x, y)`, in order.
fn finite_points(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter()
        .zip(y)
        .map(|(&a, &b)| (a, b))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect()
}

/// Tick text: plain decimals for magnitudes in [1e-3, 1e4), otherwise `1.5e8` style, with no
/// trailing zeros.
fn tick_label(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".to_string();
    }
    if (1e-3..1e4).contains(&a) {
        let text = format!("{v:.4}");
        let text = text.trim_end_matches('0').trim_end_matches('.');
        return text.to_string();
    }
    let text = format!("{v:.3e}");
    match text.split_once('e') {
        Some((m, e)) => {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{e}")
        }
        None => text,
    }
}

/// Reduces the curve (x, y) to at most two points per column of `columns` equal columns over
/// `[x_min, x_max]`: in each column the point of smallest and of largest y, in their original
/// order. Every local extreme that is the extreme of its column survives, so peaks stay visible;
/// the global minimum and maximum are always kept. Non-finite points are dropped; a curve of at
/// most `2·columns` points is returned whole. `x` should be non-decreasing.
pub fn decimate_min_max(
    x: &[f64],
    y: &[f64],
    x_min: f64,
    x_max: f64,
    columns: usize,
) -> Vec<(f64, f64)> {
    let mut d = MinMaxDecimator::new(x_min, x_max, columns);
    for (&a, &b) in x.iter().zip(y) {
        d.push(a, b);
    }
    d.finish()
}

/// [`decimate_min_max`] fed one point at a time, for a curve too long to hold: the same points
/// come out, and it holds at most about `4·columns` points whatever the length of the curve.
#[derive(Debug)]
pub struct MinMaxDecimator {
    x_min: f64,
    scale: f64,
    columns: usize,
    /// False for an empty or non-finite `[x_min, x_max]`: every finite point is kept.
    binned: bool,
    /// Points pushed, finite or not.
    seen: usize,
    /// The finite points while at most `2·columns` were pushed (returned whole then).
    whole: Vec<(f64, f64)>,
    /// Finite points binned so far.
    finite: usize,
    out: Vec<(f64, f64)>,
    current: Option<Column>,
}

impl MinMaxDecimator {
    /// A decimator to `columns` equal columns over `[x_min, x_max]`.
    pub fn new(x_min: f64, x_max: f64, columns: usize) -> Self {
        let columns = columns.max(1);
        Self {
            x_min,
            scale: columns as f64 / (x_max - x_min),
            columns,
            binned: !(x_max.is_nan() || x_min.is_nan() || x_max <= x_min),
            seen: 0,
            whole: Vec::new(),
            finite: 0,
            out: Vec::new(),
            current: None,
        }
    }

    /// Adds the next point of the curve (x non-decreasing).
    pub fn push(&mut self, x: f64, y: f64) {
        self.seen += 1;
        if !(x.is_finite() && y.is_finite()) {
            return;
        }
        let p = (x, y);
        if !self.binned || self.seen <= 2 * self.columns {
            self.whole.push(p);
        } else if !self.whole.is_empty() {
            self.whole = Vec::new();
        }
        if !self.binned {
            return;
        }
        let i = self.finite;
        self.finite += 1;
        let col = (((x - self.x_min) * self.scale).floor().max(0.0) as usize).min(self.columns - 1);
        match &mut self.current {
            Some(c) if c.col == col => {
                if p.1 < c.lo.1 {
                    (c.i_lo, c.lo) = (i, p);
                }
                if p.1 > c.hi.1 {
                    (c.i_hi, c.hi) = (i, p);
                }
            }
            _ => {
                if let Some(c) = self.current.take() {
                    c.flush(&mut self.out);
                }
                self.current = Some(Column {
                    col,
                    i_lo: i,
                    lo: p,
                    i_hi: i,
                    hi: p,
                });
            }
        }
    }

    /// The decimated curve.
    pub fn finish(mut self) -> Vec<(f64, f64)> {
        if !self.binned || self.seen <= 2 * self.columns {
            return self.whole;
        }
        if let Some(c) = self.current.take() {
            c.flush(&mut self.out);
        }
        self.out
    }
}

/// Calls its argument with every point `(x, y)` of a curve, in order.
pub type PointSource<'a> = Box<dyn FnMut(&mut dyn FnMut(f64, f64)) -> Result<(), SimError> + 'a>;

/// A curve read from a source too long to hold: `points` calls its argument with every point
/// `(x, y)` in order (x non-decreasing). It is called twice by [`line_plot_streamed`].
pub struct StreamedSeries<'a> {
    /// Legend text.
    pub label: String,
    /// The source of the points.
    pub points: PointSource<'a>,
}

impl std::fmt::Debug for StreamedSeries<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StreamedSeries")
            .field("label", &self.label)
            .finish_non_exhaustive()
    }
}

/// One panel of streamed curves.
#[derive(Debug)]
pub struct StreamedPanel<'a> {
    /// Y axis label with its unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<StreamedSeries<'a>>,
}

/// Writes the figure of [`Figure::new`]`(title, x_label, panels)` to `path` from streamed
/// curves: a first pass finds the x extent, a second decimates each curve to the plot's pixel
/// columns ([`plot_columns`]) with a [`MinMaxDecimator`]. The image is the one [`line_plot`]
/// draws from the whole curves; memory is bounded by the image width.
pub fn line_plot_streamed(
    path: impl AsRef<Path>,
    title: &str,
    x_label: &str,
    panels: Vec<StreamedPanel>,
) -> Result<(), SimError> {
    line_plot_streamed_and_svg(path.as_ref(), false, title, x_label, panels)
}

/// Writes `fig` to `path` ([`line_plot`]) and, when `svg` (the scenario key `output.svg`), the
/// same figure as SVG beside it (`path` with the extension `.svg`).
pub fn line_plot_and_svg(path: &Path, svg: bool, fig: &Figure) -> Result<(), SimError> {
    line_plot(path, fig)?;
    if svg {
        line_plot(path.with_extension("svg"), fig)?;
    }
    Ok(())
}

/// [`line_plot_streamed`] to `path` and, when `svg`, the same figure as SVG beside it
/// ([`line_plot_and_svg`]); the curves are streamed and decimated once for both.
pub fn line_plot_streamed_and_svg(
    path: &Path,
    svg: bool,
    title: &str,
    x_label: &str,
    mut panels: Vec<StreamedPanel>,
) -> Result<(), SimError> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in panels.iter_mut().flat_map(|p| p.series.iter_mut()) {
        (s.points)(&mut |x, _| {
            if x.is_finite() {
                (lo, hi) = (lo.min(x), hi.max(x));
            }
        })?;
    }
    let empty = panels
        .iter()
        .map(|p| Panel {
            y_label: p.y_label.clone(),
            series: Vec::new(),
        })
        .collect();
    let mut fig = Figure::new(title, x_label, empty);
    fig.x_extent = Some((lo, hi));
    let (x0, x1) = padded((lo, hi), 0.0);
    let columns = plot_columns(&fig);
    // Per panel, each curve's label, x and y after decimation.
    type Curve = (String, Vec<f64>, Vec<f64>);
    let mut curves: Vec<Vec<Curve>> = Vec::new();
    for p in &mut panels {
        let mut panel = Vec::new();
        for s in &mut p.series {
            let mut d = MinMaxDecimator::new(x0, x1, columns);
            (s.points)(&mut |x, y| d.push(x, y))?;
            let (x, y) = d.finish().into_iter().unzip();
            panel.push((s.label.clone(), x, y));
        }
        curves.push(panel);
    }
    for (panel, curves) in fig.panels.iter_mut().zip(&curves) {
        panel.series = curves
            .iter()
            .map(|(label, x, y)| Series { label, x, y })
            .collect();
    }
    line_plot_and_svg(path, svg, &fig)
}

/// The extremes of one pixel column met so far.
#[derive(Debug)]
struct Column {
    col: usize,
    i_lo: usize,
    lo: (f64, f64),
    i_hi: usize,
    hi: (f64, f64),
}

impl Column {
    /// Emits the column's minimum and maximum in their original order (once if the same point).
    fn flush(self, out: &mut Vec<(f64, f64)>) {
        match self.i_lo.cmp(&self.i_hi) {
            std::cmp::Ordering::Less => out.extend([self.lo, self.hi]),
            std::cmp::Ordering::Greater => out.extend([self.hi, self.lo]),
            std::cmp::Ordering::Equal => out.push(self.lo),
        }
    }
}

/// Channel `y` of `group` (scaled by `sy`) against its time (scaled by `sx`), streamed from the
/// recorded columns of a results folder being finished; only the rows `rows` (indices) when
/// `window` gives them, with x measured from its `x0` \[s\].
pub fn column_series<'a>(
    cols: &'a crate::record::Columns,
    group: &'a str,
    label: &str,
    y: &'a str,
    (sx, sy): (f64, f64),
    window: Option<(std::ops::Range<u64>, f64)>,
) -> StreamedSeries<'a> {
    StreamedSeries {
        label: label.to_string(),
        points: Box::new(move |f| {
            let mut i = 0u64;
            cols.for_each_row(group, &["t", y], |r| {
                match &window {
                    None => f(r[0] * sx, r[1] * sy),
                    Some((rows, x0)) if rows.contains(&i) => f((r[0] - x0) * sx, r[1] * sy),
                    Some(_) => {}
                }
                i += 1;
                Ok(())
            })
        }),
    }
}
