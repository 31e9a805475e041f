//! # skidpad-report — figures, tables and files
//!
//! A small, domain-free figure description ([`Figure`] of [`Panel`]s of [`Series`] and
//! [`Marker`]s) rendered by plotters to SVG and PNG with an embedded font (DejaVu Sans, no
//! system font libraries needed), CSV tables, and atomic file writes (temporary file in the
//! target folder, then rename) so that no output is ever half-written.
//!
//! ```
//! use skidpad_report::{csv_text, Value};
//! let text = csv_text(
//!     std::path::Path::new("t.csv"),
//!     &["t", "label"],
//!     [vec![Value::Num(0.5), Value::Text("LP".into())]],
//! )
//! .unwrap();
//! assert_eq!(text, "t,label\n5e-1,LP\n");
//! // A NaN is refused, never written.
//! assert!(csv_text(std::path::Path::new("t.csv"), &["t"], [vec![Value::Num(f64::NAN)]]).is_err());
//! ```

use plotters::coord::Shift;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// Errors while writing outputs.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file could not be written.
    #[error("cannot write `{path}`: {message}")]
    Io {
        /// Target path.
        path: String,
        /// OS message.
        message: String,
    },
    /// Plot rendering failed.
    #[error("cannot render figure `{path}`: {message}")]
    Render {
        /// Target path.
        path: String,
        /// Backend message.
        message: String,
    },
    /// A value to be written is NaN or infinite, or text that would break the CSV.
    #[error("refusing to write `{path}`: column `{column}` holds {what}")]
    Cell {
        /// Target path.
        path: String,
        /// Column name.
        column: String,
        /// What is wrong with it.
        what: &'static str,
    },
}

static FONT: Once = Once::new();

fn ensure_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/DejaVuSans.ttf");
        for style in [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ] {
            // The embedded font is valid; a failure here would only lose text, never panic.
            let _ = plotters::style::register_font("sans-serif", style, bytes);
        }
    });
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let tmp = temp_path(path);
    let io = |e: std::io::Error| ReportError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    std::fs::write(&tmp, bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

/// Removes the temporary files ([`write_atomic`]'s `.tmp-<pid>-<name>`) that a killed run left
/// in `dir`: those whose process is gone (on Linux, no `/proc/<pid>`; elsewhere nothing is
/// removed). Returns how many were removed.
pub fn clean_stale_temps(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return 0;
    }
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        let Some(pid) = name
            .strip_prefix(".tmp-")
            .and_then(|rest| rest.split_once('-'))
            .and_then(|(pid, _)| pid.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id()
            && !proc.join(pid.to_string()).exists()
            && std::fs::remove_file(e.path()).is_ok()
        {
            removed += 1;
        }
    }
    removed
}

/// A temporary sibling of `path` that keeps its extension (image encoders look at it).
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    path.with_file_name(format!(".tmp-{}-{}", std::process::id(), name))
}

/// One cell of a CSV table: the one place where skidpad decides how a value is written.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number, written in shortest round-trip scientific form (`1.5e-2`); must be finite.
    Num(f64),
    /// An empty cell (a value that does not exist for this row).
    Missing,
    /// A count or index.
    Int(u64),
    /// A flag, written `1` or `0`.
    Bool(bool),
    /// Text (labels, statuses); must not hold a comma, quote or line break.
    Text(String),
}

impl Value {
    /// `Num` when finite, else `Missing`.
    pub fn finite_or_missing(v: f64) -> Value {
        if v.is_finite() {
            Value::Num(v)
        } else {
            Value::Missing
        }
    }

    /// `Num` of `Some` (finite or missing), `Missing` of `None`.
    pub fn opt(v: Option<f64>) -> Value {
        v.map_or(Value::Missing, Value::finite_or_missing)
    }
}

/// Why a row could not be written as CSV.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CellError {
    /// The cell at this index holds NaN or infinity.
    NonFinite(usize),
    /// The text cell at this index holds a comma, quote or line break.
    Text(usize),
}

/// Appends one CSV line (with its newline) to `out`.
pub fn csv_line(values: &[Value], out: &mut String) -> Result<(), CellError> {
    for (k, v) in values.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        match v {
            Value::Num(x) if x.is_finite() => {
                let _ = write!(out, "{x:e}");
            }
            Value::Num(_) => return Err(CellError::NonFinite(k)),
            Value::Missing => {}
            Value::Int(i) => {
                let _ = write!(out, "{i}");
            }
            Value::Bool(b) => out.push(if *b { '1' } else { '0' }),
            Value::Text(t) if t.contains([',', '"', '\n', '\r']) => return Err(CellError::Text(k)),
            Value::Text(t) => out.push_str(t),
        }
    }
    out.push('\n');
    Ok(())
}

/// The CSV text of a table: header, then one line per row.
pub fn csv_text<H: AsRef<str>>(
    path: &Path,
    header: &[H],
    rows: impl IntoIterator<Item = Vec<Value>>,
) -> Result<String, ReportError> {
    let mut s = header
        .iter()
        .map(|h| h.as_ref())
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    for row in rows {
        csv_line(&row, &mut s).map_err(|e| {
            let (k, what) = match e {
                CellError::NonFinite(k) => (k, "a non-finite value"),
                CellError::Text(k) => (k, "text with a comma, quote or line break"),
            };
            ReportError::Cell {
                path: path.display().to_string(),
                column: header.get(k).map(|h| h.as_ref()).unwrap_or("?").to_string(),
                what,
            }
        })?;
    }
    Ok(s)
}

/// Writes a CSV table of typed cells atomically.
pub fn write_table<H: AsRef<str>>(
    path: &Path,
    header: &[H],
    rows: impl IntoIterator<Item = Vec<Value>>,
) -> Result<(), ReportError> {
    write_atomic(path, csv_text(path, header, rows)?.as_bytes())
}

/// Writes a CSV table of numbers atomically. Every value must be finite.
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<(), ReportError> {
    write_table(
        path,
        header,
        rows.iter()
            .map(|r| r.iter().map(|&v| Value::Num(v)).collect()),
    )
}

/// Line style of a series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineStyle {
    /// Index into the palette.
    pub color: usize,
    /// Dashed (unstable branches) or solid.
    pub dashed: bool,
    /// Stroke width in pixels.
    pub width: u32,
}

impl LineStyle {
    /// A solid line of palette colour `color`.
    pub fn solid(color: usize) -> Self {
        Self {
            color,
            dashed: false,
            width: 2,
        }
    }
    /// A dashed line of palette colour `color`.
    pub fn dashed(color: usize) -> Self {
        Self {
            color,
            dashed: true,
            width: 2,
        }
    }
}

/// A polyline.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry; `None` keeps it out of the legend.
    pub label: Option<String>,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Style.
    pub style: LineStyle,
}

/// A labelled marker (special points).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Position.
    pub at: (f64, f64),
    /// Text drawn beside it.
    pub text: String,
    /// Palette colour.
    pub color: usize,
}

/// One set of axes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Title above the axes.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Lines.
    pub series: Vec<Series>,
    /// Markers.
    pub markers: Vec<Marker>,
    /// Fixed x range, else from the data.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range, else from the data.
    pub y_range: Option<(f64, f64)>,
    /// Where the legend goes.
    pub legend: Legend,
    /// Shaded rectangles drawn below everything else (e.g. a basin of attraction).
    pub cells: Vec<Cell>,
}

/// A shaded rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Lower-left corner.
    pub from: (f64, f64),
    /// Upper-right corner.
    pub to: (f64, f64),
    /// Palette colour.
    pub color: usize,
    /// Opacity in `[0, 1]`.
    pub alpha: f64,
}

/// Legend position inside the axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Legend {
    /// Upper left corner.
    #[default]
    UpperLeft,
    /// Upper right corner.
    UpperRight,
    /// Lower left corner.
    LowerLeft,
    /// Lower right corner.
    LowerRight,
}

/// A figure: panels on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Caption drawn at the top.
    pub title: String,
    /// Panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Pixel size of the whole figure.
    pub size: (u32, u32),
}

/// Colour-blind-safe palette (Okabe–Ito).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

impl Panel {
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
        let mut yr = xr;
        let pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .chain(self.markers.iter().map(|m| m.at));
        for (x, y) in pts.filter(|(x, y)| x.is_finite() && y.is_finite()) {
            if let Some((a, b)) = self.x_range {
                if x < a || x > b {
                    continue;
                }
            }
            xr = (xr.0.min(x), xr.1.max(x));
            yr = (yr.0.min(y), yr.1.max(y));
        }
        let pad = |r: (f64, f64)| {
            if !r.0.is_finite() {
                return (-1.0, 1.0);
            }
            let w = (r.1 - r.0).max(1e-12 * (1.0 + r.0.abs()));
            (r.0 - 0.05 * w, r.1 + 0.05 * w)
        };
        (
            self.x_range.unwrap_or(pad(xr)),
            self.y_range.unwrap_or(pad(yr)),
        )
    }
}

/// A drawing backend's message (plotters' errors are generic over the backend; they end up as
/// the text of a `ReportError::Render`).
struct DrawError(String);

impl DrawError {
    fn of(e: impl std::fmt::Display) -> DrawError {
        DrawError(e.to_string())
    }
}

/// The largest axis value a figure draws: beyond it the tick computation of the plotting
/// library does not terminate (ranges near ±1e308), and no physical quantity of skidpad's is
/// that large.
pub const MAX_AXIS: f64 = 1e100;

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), DrawError> {
    let ((x0, x1), (y0, y1)) = panel.ranges();
    for (axis, lo, hi) in [("x", x0, x1), ("y", y0, y1)] {
        let ok = lo.is_finite() && hi.is_finite() && lo < hi && lo.abs().max(hi.abs()) <= MAX_AXIS;
        if !ok {
            return Err(DrawError(format!(
                "panel `{}`: the {axis} range [{lo:.3e}, {hi:.3e}] cannot be drawn (finite, increasing and within ±{MAX_AXIS:e} expected)",
                panel.title
            )));
        }
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(DrawError::of)?;
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(DrawError::of)?;
    for c in &panel.cells {
        let col = color(c.color).mix(c.alpha.clamp(0.0, 1.0));
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [c.from, c.to],
                col.filled(),
            )))
            .map_err(DrawError::of)?;
    }
    let inside = |p: &(f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
    let mut any_label = false;
    for s in &panel.series {
        let c = color(s.style.color);
        let style = c.stroke_width(s.style.width);
        // Split at points outside the window so that nothing is drawn over the axes.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for p in &s.points {
            if inside(p) {
                if let Some(r) = runs.last_mut() {
                    r.push(*p);
                }
            } else if !runs.last().map(|r| r.is_empty()).unwrap_or(true) {
                runs.push(Vec::new());
            }
        }
        let mut labelled = false;
        for run in runs.into_iter().filter(|r| r.len() >= 2) {
            let anno = if s.style.dashed {
                chart
                    .draw_series(DashedLineSeries::new(run, 8, 6, style))
                    .map_err(DrawError::of)?
            } else {
                chart
                    .draw_series(LineSeries::new(run, style))
                    .map_err(DrawError::of)?
            };
            if let (Some(l), false) = (&s.label, labelled) {
                let dashed = s.style.dashed;
                anno.label(l.clone()).legend(move |(x, y)| {
                    if dashed {
                        PathElement::new(vec![(x, y), (x + 8, y)], c.stroke_width(2))
                    } else {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    }
                });
                labelled = true;
                any_label = true;
            }
        }
    }
    for m in panel.markers.iter().filter(|m| inside(&m.at)) {
        let c = color(m.color);
        chart
            .draw_series(std::iter::once(Circle::new(m.at, 5, c.filled())))
            .map_err(DrawError::of)?;
        chart
            .draw_series(std::iter::once(Text::new(
                m.text.clone(),
                m.at,
                ("sans-serif", 15).into_font().color(&BLACK),
            )))
            .map_err(DrawError::of)?;
    }
    if any_label {
        chart
            .configure_series_labels()
            .position(match panel.legend {
                Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
                Legend::UpperRight => SeriesLabelPosition::UpperRight,
                Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
                Legend::LowerRight => SeriesLabelPosition::LowerRight,
            })
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(DrawError::of)?;
    }
    Ok(())
}

fn draw_figure<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<(), DrawError> {
    root.fill(&WHITE).map_err(DrawError::of)?;
    let root = root
        .titled(&fig.title, ("sans-serif", 22))
        .map_err(DrawError::of)?;
    let cols = fig.columns.max(1);
    let rows = fig.panels.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        draw_panel(area, panel)?;
    }
    root.present().map_err(DrawError::of)
}

/// Renders `fig` to `<stem>.svg` and `<stem>.png`, each written atomically.
pub fn render(fig: &Figure, stem: &Path) -> Result<Vec<PathBuf>, ReportError> {
    ensure_font();
    let svg_path = stem.with_extension("svg");
    let png_path = stem.with_extension("png");
    let err = |p: &Path, m: DrawError| ReportError::Render {
        path: p.display().to_string(),
        message: m.0,
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, fig.size).into_drawing_area();
        draw_figure(root, fig).map_err(|m| err(&svg_path, m))?;
    }
    write_atomic(&svg_path, svg.as_bytes())?;
    // The bitmap encoder writes through the `image` crate, which picks the format from the
    // extension: the temporary file keeps `.png`, then is renamed into place.
    let tmp = temp_path(&png_path);
    {
        let root = BitMapBackend::new(&tmp, fig.size).into_drawing_area();
        if let Err(m) = draw_figure(root, fig) {
            let _ = std::fs::remove_file(&tmp);
            return Err(err(&png_path, m));
        }
    }
    std::fs::rename(&tmp, &png_path).map_err(|e| ReportError::Io {
        path: png_path.display().to_string(),
        message: e.to_string(),
    })?;
    Ok(vec![svg_path, png_path])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_svg_png_and_csv() {
        let dir = std::env::temp_dir().join(format!("skidpad-report-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fig = Figure {
            title: "test δ β".into(),
            panels: vec![Panel {
                title: "sin".into(),
                x_label: "x".into(),
                y_label: "y".into(),
                series: vec![
                    Series {
                        label: Some("stable".into()),
                        points: (0..50)
                            .map(|i| (i as f64 * 0.1, (i as f64 * 0.1).sin()))
                            .collect(),
                        style: LineStyle::solid(0),
                    },
                    Series {
                        label: Some("unstable".into()),
                        points: (0..50)
                            .map(|i| (i as f64 * 0.1, (i as f64 * 0.1).cos()))
                            .collect(),
                        style: LineStyle::dashed(1),
                    },
                ],
                markers: vec![Marker {
                    at: (1.0, 0.5),
                    text: "LP".into(),
                    color: 6,
                }],
                ..Default::default()
            }],
            columns: 1,
            size: (400, 300),
        };
        let files = render(&fig, &dir.join("fig")).unwrap();
        for f in &files {
            assert!(std::fs::metadata(f).unwrap().len() > 1000, "{f:?}");
        }
        let png = std::fs::read(dir.join("fig.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        write_csv(&dir.join("t.csv"), &["a", "b"], &[vec![1.0, 2.0]]).unwrap();
        assert!(
            write_csv(&dir.join("u.csv"), &["a", "b"], &[vec![1.0, f64::NAN]])
                .unwrap_err()
                .to_string()
                .contains("`b`")
        );
        assert!(!dir.join("u.csv").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[cfg(test)]
mod stale {
    use super::*;

    #[test]
    fn temporaries_of_dead_processes_are_removed_and_others_kept() {
        let dir = std::env::temp_dir().join(format!("skidpad-stale-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // pid 4194304 is above Linux's largest pid: that process cannot exist.
        let dead = dir.join(".tmp-4194304-fig.png");
        let mine = dir.join(format!(".tmp-{}-fig.png", std::process::id()));
        let data = dir.join("fig.png");
        for p in [&dead, &mine, &data] {
            std::fs::write(p, b"x").unwrap();
        }
        let removed = clean_stale_temps(&dir);
        if Path::new("/proc/self").exists() {
            assert_eq!(removed, 1);
            assert!(!dead.exists());
        }
        assert!(mine.exists() && data.exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
