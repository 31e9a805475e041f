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

mod draw;

static FONT: Once = Once::new();

pub(crate) fn ensure_font() {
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
pub(crate) fn temp_path(path: &Path) -> PathBuf {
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
    /// Line `i` of `n` that may coincide: solid, 2 px for the last and 2 px wider for each one
    /// drawn before it (at most 8 px), so that coinciding lines stay visible as stripes.
    pub fn nested(color: usize, i: usize, n: usize) -> Self {
        Self {
            color,
            dashed: false,
            width: (2 + 2 * n.saturating_sub(i + 1)).min(8) as u32,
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
    /// Text drawn beside it (`_x` or `_{xy}` for a subscript).
    pub text: String,
    /// Palette colour.
    pub color: usize,
    /// Shape.
    pub shape: MarkerShape,
    /// Size relative to the default (5 px radius at 150 px/in); larger markers drawn first stay
    /// visible around smaller ones at the same place.
    pub size: f64,
}

impl Marker {
    /// A filled circle of palette colour `color` with `text` beside it.
    pub fn new(at: (f64, f64), text: impl Into<String>, color: usize) -> Marker {
        Marker {
            at,
            text: text.into(),
            color,
            shape: MarkerShape::Filled,
            size: 1.0,
        }
    }

    /// With another size (see [`Marker::size`]).
    pub fn sized(mut self, size: f64) -> Marker {
        self.size = size;
        self
    }

    /// With another shape.
    pub fn shape(mut self, shape: MarkerShape) -> Marker {
        self.shape = shape;
        self
    }
}

/// How a marker is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MarkerShape {
    /// Filled circle.
    #[default]
    Filled,
    /// Open circle.
    Open,
    /// Diagonal cross.
    Cross,
    /// Filled square.
    Square,
}

/// A legend entry that is not a series' own label: a kind of marker, or a line style that
/// several series share.
#[derive(Debug, Clone, PartialEq)]
pub struct Key {
    /// Legend text (`_x` for a subscript).
    pub label: String,
    /// What is drawn beside it.
    pub sample: Sample,
}

/// The sample drawn beside a legend text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sample {
    /// A line.
    Line {
        /// Palette colour.
        color: usize,
        /// Dashed.
        dashed: bool,
    },
    /// A marker.
    Marker {
        /// Shape.
        shape: MarkerShape,
        /// Palette colour.
        color: usize,
    },
    /// A filled patch, the sample of shaded [`Cell`]s.
    Patch {
        /// Palette colour.
        color: usize,
        /// Opacity in `[0, 1]`.
        alpha: f64,
    },
}

impl Key {
    /// A line entry.
    pub fn line(label: impl Into<String>, style: LineStyle) -> Key {
        Key {
            label: label.into(),
            sample: Sample::Line {
                color: style.color,
                dashed: style.dashed,
            },
        }
    }

    /// A shaded-area entry (for [`Cell`]s of the same colour and opacity).
    pub fn patch(label: impl Into<String>, color: usize, alpha: f64) -> Key {
        Key {
            label: label.into(),
            sample: Sample::Patch { color, alpha },
        }
    }

    /// A marker entry.
    pub fn marker(label: impl Into<String>, shape: MarkerShape, color: usize) -> Key {
        Key {
            label: label.into(),
            sample: Sample::Marker { shape, color },
        }
    }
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
    /// Where the legend goes: a preferred corner, used when it covers no data.
    pub legend: Legend,
    /// Legend entries after the series' own labels (kinds of markers, shared line styles).
    pub keys: Vec<Key>,
    /// Equal scales on both axes (ground-plane paths).
    pub equal_aspect: bool,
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

/// Legend position inside the axes. The renderer takes the first corner, starting from the
/// preferred one, where the legend covers no line, marker or marker text; when no corner is
/// free it raises the top of the y range until the upper corners are (see [`layout`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Legend {
    /// Upper right first, then the other corners.
    #[default]
    Auto,
    /// Upper left corner.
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
    /// A legend for the whole figure, drawn in a strip below the panels (for figures whose
    /// panels share their series); empty = none.
    pub key: Vec<Key>,
    /// Size of the whole figure in pixels at 150 px per inch: [`SINGLE_COLUMN`] or
    /// [`DOUBLE_COLUMN`] wide, so that fonts keep their printed size ([`FONT_PX`]).
    pub size: (u32, u32),
}

/// Width of a single-column figure: 3.5 in at 150 px/in.
pub const SINGLE_COLUMN: u32 = 525;
/// Width of a double-column figure: 7.16 in at 150 px/in.
pub const DOUBLE_COLUMN: u32 = 1074;
/// Pixels per inch of [`Figure::size`].
pub const PX_PER_INCH: f64 = 150.0;
/// The smallest font, in pixels at [`PX_PER_INCH`]: 17 px = 8.2 pt printed. Every text of a
/// figure (ticks, legends, marker labels) is at least this; labels and titles are larger.
pub const FONT_PX: f64 = 17.0;
const _: () = assert!(
    FONT_PX / PX_PER_INCH * 72.0 >= 8.0,
    "fonts of at least 8 pt"
);

impl Figure {
    /// Printed width \[in\] when the figure fills its column.
    pub fn print_width_in(&self) -> f64 {
        self.size.0 as f64 / PX_PER_INCH
    }

    /// The figure with every panel's legend entries moved into the figure's legend below the
    /// panels (each distinct entry once, in order).
    pub fn with_shared_legend(mut self) -> Figure {
        for p in &mut self.panels {
            for sr in &mut p.series {
                if let Some(l) = sr.label.take() {
                    let k = Key::line(l, sr.style);
                    if !self.key.contains(&k) {
                        self.key.push(k);
                    }
                }
            }
            for k in p.keys.drain(..) {
                if !self.key.contains(&k) {
                    self.key.push(k);
                }
            }
        }
        self
    }

    /// The smallest font of the figure in points at its printed width.
    pub fn smallest_font_pt(&self) -> f64 {
        FONT_PX / PX_PER_INCH * 72.0
    }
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

pub(crate) fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

impl Panel {
    pub(crate) fn ranges(&self) -> ((f64, f64), (f64, f64)) {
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

pub use draw::{layout, render, FigureLayout, PanelLayout, Rect, MAX_AXIS};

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
                markers: vec![Marker::new((1.0, 0.5), "LP", 6)],
                ..Default::default()
            }],
            columns: 1,
            size: (400, 300),
            key: Vec::new(),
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
