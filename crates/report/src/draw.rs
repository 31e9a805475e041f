//! Drawing a [`Figure`] with plotters: layout, legend placement, ticks, text with subscripts.
//!
//! Plotters draws the axes, grid and lines; the titles, axis labels, marker texts and the
//! legend are drawn here, because plotters has neither subscripts nor a legend placement that
//! avoids the data. Every size is given in pixels at [`PX_PER_INCH`] and multiplied by a scale:
//! 4 for the SVG (written with a `viewBox`, so its coordinates resolve a quarter of a pixel),
//! 2 for the PNG (300 px per printed inch).

use crate::{
    color, ensure_font, temp_path, write_atomic, Figure, Key, Legend, MarkerShape, Panel,
    ReportError, Sample, FONT_PX,
};
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// The largest axis value a figure draws: beyond it the tick computation of the plotting
/// library does not terminate (ranges near ±1e308), and no physical quantity of skidpad's is
/// that large.
pub const MAX_AXIS: f64 = 1e100;

const SVG_SCALE: f64 = 4.0;
const PNG_SCALE: f64 = 2.0;
/// Plotters' font "size" is 1.24 times the pixel height it draws.
const PLOTTERS_EM: f64 = 1.24;
const TITLE_PX: f64 = 20.0;
const LABEL_PX: f64 = 19.0;
/// Legends and marker texts: 19 px, so that their subscripts (80 %, at least 17 px) keep 8 pt.
const LEGEND_PX: f64 = 19.0;

/// A pixel rectangle (unscaled pixels at 150 px/in, from the figure's top-left corner).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left.
    pub x0: f64,
    /// Top.
    pub y0: f64,
    /// Right.
    pub x1: f64,
    /// Bottom.
    pub y1: f64,
}

impl Rect {
    fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }

    fn grown(&self, d: f64) -> Rect {
        Rect {
            x0: self.x0 - d,
            y0: self.y0 - d,
            x1: self.x1 + d,
            y1: self.y1 + d,
        }
    }

    fn intersects(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    /// Whether the segment `p`–`q` passes through the rectangle.
    fn hits_segment(&self, p: (f64, f64), q: (f64, f64)) -> bool {
        clip_segment(p, q, (self.x0, self.x1, self.y0, self.y1)).is_some()
    }
}

/// The part `[t0, t1]` of the segment `p + t (q − p)`, `t ∈ [0, 1]`, inside the box
/// `(x0, x1, y0, y1)` (Liang–Barsky), if any.
fn clip_segment(
    p: (f64, f64),
    q: (f64, f64),
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Option<(f64, f64)> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (pk, qk) in [
        (-dx, p.0 - x0),
        (dx, x1 - p.0),
        (-dy, p.1 - y0),
        (dy, y1 - p.1),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
        } else {
            let t = qk / pk;
            if pk < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((t0, t1))
}

/// Where a panel's parts ended up, for checking a figure from its own geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelLayout {
    /// The plotting area.
    pub plot: Rect,
    /// The legend box, if the panel has one.
    pub legend: Option<Rect>,
    /// Line segments, markers and marker texts under the legend box (0 = it covers no data).
    pub covered: usize,
    /// The panel title and the legend fit inside the panel.
    pub fits: bool,
    /// The data ranges drawn, `(x0, x1, y0, y1)`.
    pub ranges: (f64, f64, f64, f64),
}

/// Where a figure's parts ended up (see [`layout`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FigureLayout {
    /// Per panel.
    pub panels: Vec<PanelLayout>,
    /// The figure title and the figure legend fit inside the figure's width.
    pub fits: bool,
}

/// The layout of every panel of `fig` exactly as [`crate::render`] draws it (it draws the
/// figure into a discarded SVG to find it).
pub fn layout(fig: &Figure) -> Result<FigureLayout, ReportError> {
    ensure_font();
    let (w, h) = scaled(fig.size, SVG_SCALE);
    let mut svg = String::new();
    let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
    draw_figure_as(root, &settled(fig), SVG_SCALE, true).map_err(|m| ReportError::Render {
        path: "(layout)".into(),
        message: m.0,
    })
}

fn scaled((w, h): (u32, u32), s: f64) -> (u32, u32) {
    ((w as f64 * s).round() as u32, (h as f64 * s).round() as u32)
}

/// A drawing backend's message (plotters' errors are generic over the backend; they end up as
/// the text of a `ReportError::Render`).
pub(crate) struct DrawError(pub(crate) String);

impl DrawError {
    fn of(e: impl std::fmt::Display) -> DrawError {
        DrawError(e.to_string())
    }
}

/// Renders `fig` to `<stem>.svg` and `<stem>.png`, each written atomically.
pub fn render(fig: &Figure, stem: &Path) -> Result<Vec<PathBuf>, ReportError> {
    ensure_font();
    let fig = &settled(fig);
    let svg_path = stem.with_extension("svg");
    let png_path = stem.with_extension("png");
    let err = |p: &Path, m: DrawError| ReportError::Render {
        path: p.display().to_string(),
        message: m.0,
    };
    let mut svg = String::new();
    let (sw, sh) = scaled(fig.size, SVG_SCALE);
    {
        let root = SVGBackend::with_string(&mut svg, (sw, sh)).into_drawing_area();
        let _ = draw_figure_as(root, fig, SVG_SCALE, true).map_err(|m| err(&svg_path, m))?;
    }
    // Display size = the figure's size; user units = the scaled drawing (a quarter pixel).
    let head = format!(r#"<svg width="{sw}" height="{sh}" "#);
    let svg = svg.replacen(
        &head,
        &format!(r#"<svg width="{}" height="{}" "#, fig.size.0, fig.size.1),
        1,
    );
    write_atomic(&svg_path, svg.as_bytes())?;
    // The bitmap encoder writes through the `image` crate, which picks the format from the
    // extension: the temporary file keeps `.png`, then is renamed into place.
    let tmp = temp_path(&png_path);
    {
        let root = BitMapBackend::new(&tmp, scaled(fig.size, PNG_SCALE)).into_drawing_area();
        if let Err(m) = draw_figure_as(root, fig, PNG_SCALE, true).map(|_| ()) {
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

/// The figure as it will be drawn: every panel legend moves into one legend for the figure
/// below the panels when one of them is wider than 80 % of its panel, or when some panel has no
/// corner where its legend would cover no data (found by a dry run on a discarded SVG).
fn settled(fig: &Figure) -> Figure {
    let (w, h) = scaled(fig.size, 1.0);
    let mut svg = String::new();
    let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
    let panel_w = w as f64 / fig.columns.max(1) as f64;
    let too_wide = fig.panels.iter().any(|p| {
        legend_entries(p).iter().any(|e| {
            (SAMPLE_W + 18.0) + text_width(&root, &e.label, LEGEND_PX, 1.0) > 0.8 * panel_w
        })
    });
    let crowded = || {
        draw_figure_as(root.clone(), fig, 1.0, false)
            .map(|l| l.panels.iter().any(|p| p.covered > 0))
            .unwrap_or(false)
    };
    if too_wide || crowded() {
        fig.clone().with_shared_legend()
    } else {
        fig.clone()
    }
}

/// Draws `fig` (settled) at scale `s`; `raise` lets a panel raise its y range to free a corner
/// for its legend (the dry run of [`settled`] does not).
fn draw_figure_as<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &Figure,
    s: f64,
    raise: bool,
) -> Result<FigureLayout, DrawError> {
    root.fill(&WHITE).map_err(DrawError::of)?;
    let (w, _) = root.dim_in_pixel();
    let mut fits = text_width(&root, &fig.title, TITLE_PX * s, s) <= w as f64 - 8.0 * s;
    let title_h = if fig.title.is_empty() {
        0.0
    } else {
        rich(
            &root,
            &fig.title,
            (w as f64 / 2.0, 6.0 * s),
            TITLE_PX * s,
            Align::Center,
            false,
            s,
        )?;
        (TITLE_PX * 1.5 + 8.0) * s
    };
    // The figure's own legend: entries flowing in rows in a strip at the bottom.
    let line_h = LEGEND_PX * 1.45 * s;
    let gap = 18.0 * s;
    let widths: Vec<f64> = fig
        .key
        .iter()
        .map(|k| (SAMPLE_W + 6.0) * s + text_width(&root, &k.label, LEGEND_PX * s, s))
        .collect();
    let mut rows_of_key: Vec<Vec<usize>> = Vec::new();
    let mut used = f64::INFINITY;
    fits &= widths.iter().all(|kw| *kw <= w as f64 - 20.0 * s);
    for (i, kw) in widths.iter().enumerate() {
        if used + gap + kw > w as f64 - 20.0 * s {
            rows_of_key.push(Vec::new());
            used = 0.0;
        } else {
            used += gap;
        }
        used += kw;
        if let Some(r) = rows_of_key.last_mut() {
            r.push(i);
        }
    }
    let key_h = if rows_of_key.is_empty() {
        0.0
    } else {
        rows_of_key.len() as f64 * line_h + 12.0 * s
    };
    let (_, full_h) = root.dim_in_pixel();
    for (ri, row) in rows_of_key.iter().enumerate() {
        let total: f64 = row.iter().map(|&i| widths[i]).sum::<f64>() + gap * (row.len() - 1) as f64;
        let mut x = (w as f64 - total) / 2.0;
        let cy = full_h as f64 - key_h + 6.0 * s + line_h * (ri as f64 + 0.5);
        for &i in row {
            draw_key(&root, &fig.key[i], (x, cy), s)?;
            x += widths[i] + gap;
        }
    }
    let body = root.margin(title_h as i32, key_h as i32, 0, 0);
    let cols = fig.columns.max(1);
    let rows = fig.panels.len().div_ceil(cols).max(1);
    let areas = body.split_evenly((rows, cols));
    let mut out = Vec::new();
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        out.push(draw_panel(area, panel, s, raise)?);
    }
    root.present().map_err(DrawError::of)?;
    Ok(FigureLayout { panels: out, fits })
}

#[derive(Clone, Copy, PartialEq)]
enum Align {
    Left,
    Center,
}

/// Text split into normal and subscript runs: `_x` or `_{xy}` is a subscript.
fn runs(text: &str) -> Vec<(String, bool)> {
    let mut out: Vec<(String, bool)> = vec![(String::new(), false)];
    let mut it = text.chars().peekable();
    while let Some(c) = it.next() {
        // `_{…}`, or `_x` with a single character x not followed by a letter or digit (so
        // identifiers such as `lost_control` stay as they are).
        let mut ahead = it.clone();
        let next = ahead.next();
        let single = next.is_some_and(|n| !n.is_whitespace() && n != '{')
            && !ahead.next().is_some_and(|m| m.is_alphanumeric());
        if c == '_' && (next == Some('{') || single) {
            let mut sub = String::new();
            if next == Some('{') {
                it.next();
                for n in it.by_ref() {
                    if n == '}' {
                        break;
                    }
                    sub.push(n);
                }
            } else if let Some(n) = it.next() {
                sub.push(n);
            }
            out.push((sub, true));
            out.push((String::new(), false));
        } else if let Some(last) = out.last_mut() {
            last.0.push(c);
        }
    }
    out.retain(|(t, _)| !t.is_empty());
    out
}

fn font(px: f64) -> TextStyle<'static> {
    ("sans-serif", px * PLOTTERS_EM).into_font().color(&BLACK)
}

/// The space after a subscript, as a share of the text size (so `|δ_f|`'s bar clears the f).
const SUB_GAP: f64 = 0.12;

/// The size of a subscript of text at `px`: 80 % of it, but never below the smallest font
/// ([`FONT_PX`] at scale `s`).
fn sub_px(px: f64, s: f64) -> f64 {
    (0.8 * px).max(FONT_PX * s)
}

fn text_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    px: f64,
    s: f64,
) -> f64 {
    runs(text)
        .iter()
        .map(|(t, sub)| {
            let f = font(if *sub { sub_px(px, s) } else { px });
            area.estimate_text_size(t, &f)
                .map(|(w, _)| w as f64)
                .unwrap_or(0.6 * px * t.chars().count() as f64)
                + if *sub { SUB_GAP * px } else { 0.0 }
        })
        .sum()
}

/// Draws `text` (with subscripts) with its top at `at.1`, left-aligned or centred on `at.0`;
/// `vertical` turns it to read upwards, centred on `at.1` at the column `at.0`. Returns its
/// width.
fn rich<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    at: (f64, f64),
    px: f64,
    align: Align,
    vertical: bool,
    s: f64,
) -> Result<f64, DrawError> {
    let total = text_width(area, text, px, s);
    let mut pos = if align == Align::Center {
        -total / 2.0
    } else {
        0.0
    };
    for (t, sub) in runs(text) {
        let size = if sub { sub_px(px, s) } else { px };
        let drop = if sub { 0.42 * px } else { 0.0 };
        let mut f = font(size).pos(Pos::new(HPos::Left, VPos::Top));
        let p = if vertical {
            f = f.transform(FontTransform::Rotate270);
            (at.0 + drop, at.1 - pos)
        } else {
            (at.0 + pos, at.1 + drop)
        };
        area.draw(&Text::new(t.clone(), (p.0 as i32, p.1 as i32), f))
            .map_err(DrawError::of)?;
        pos += area
            .estimate_text_size(&t, &font(size))
            .map(|(w, _)| w as f64)
            .unwrap_or(0.6 * size * t.chars().count() as f64)
            + if sub { SUB_GAP * px } else { 0.0 };
    }
    Ok(total)
}

/// Tick labels with as many decimals as the ticks need and a true minus sign.
fn tick_labels(lo: f64, hi: f64, n: usize) -> (Vec<f64>, usize, bool) {
    let r: RangedCoordf64 = (lo..hi).into();
    let keys = r.key_points(n);
    let span = hi - lo;
    let big = keys.iter().fold(0.0_f64, |a, k| a.max(k.abs()));
    let sci = big >= 1e5 || (big > 0.0 && big < 1e-3);
    let mut d = 0;
    if !sci {
        for k in &keys {
            let mut dk = 0;
            while dk < 10 {
                let m = 10f64.powi(dk as i32);
                if ((k * m).round() / m - k).abs() <= 1e-9 * span {
                    break;
                }
                dk += 1;
            }
            d = d.max(dk);
        }
    }
    (keys, d, sci)
}

fn fmt_tick(v: f64, decimals: usize, sci: bool, span: f64) -> String {
    let v = if v.abs() < 1e-12 * span { 0.0 } else { v };
    let s = if sci {
        let s = format!("{v:.1e}");
        s.replace(".0e", "e")
    } else {
        format!("{v:.decimals$}")
    };
    s.replace('-', "\u{2212}")
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    s: f64,
    raise: bool,
) -> Result<PanelLayout, DrawError> {
    let ((mut x0, mut x1), (mut y0, mut y1)) = panel.ranges();
    for (axis, lo, hi) in [("x", x0, x1), ("y", y0, y1)] {
        let ok = lo.is_finite() && hi.is_finite() && lo < hi && lo.abs().max(hi.abs()) <= MAX_AXIS;
        if !ok {
            return Err(DrawError(format!(
                "panel `{}`: the {axis} range [{lo:.3e}, {hi:.3e}] cannot be drawn (finite, increasing and within ±{MAX_AXIS:e} expected)",
                panel.title
            )));
        }
    }
    let (aw, _) = area.dim_in_pixel();
    let (ax, ay) = (
        area.get_base_pixel().0 as f64,
        area.get_base_pixel().1 as f64,
    );
    let title_h = if panel.title.is_empty() {
        6.0 * s
    } else {
        (LABEL_PX * 1.4 + 6.0) * s
    };
    let margin = 10.0 * s;
    let x_area = (FONT_PX * 1.3 + LABEL_PX * 1.4 + 11.0) * s;
    let y_ticks_w = {
        let (keys, d, sci) = tick_labels(y0, y1, 6);
        keys.iter()
            .map(|k| text_width(area, &fmt_tick(*k, d, sci, y1 - y0), FONT_PX * s, s))
            .fold(0.0, f64::max)
    };
    let y_area = y_ticks_w + (LABEL_PX * 1.4 + 19.0) * s;
    let geom = (margin, title_h, x_area, y_area);
    // The plotting area as plotters lays it out, from a chart built on the ranges so far
    // (building draws nothing).
    let rect_of = |c: &Chart<'_, DB>| {
        let (px, py) = c.plotting_area().get_pixel_range();
        Rect {
            x0: px.start as f64 - ax,
            y0: py.start as f64 - ay,
            x1: px.end as f64 - ax,
            y1: py.end as f64 - ay,
        }
    };
    let first = build_chart(area, geom, (x0, x1, y0, y1))?;
    let plot = rect_of(&first);
    drop(first);
    let (pw, ph) = (plot.x1 - plot.x0, plot.y1 - plot.y0);
    if panel.equal_aspect {
        (x0, x1, y0, y1) = equalise((x0, x1), (y0, y1), pw / ph);
    }
    // Legend size.
    let entries = legend_entries(panel);
    let line_h = LEGEND_PX * 1.45 * s;
    let sample_w = SAMPLE_W * s;
    let pad = 6.0 * s;
    let inset = 6.0 * s;
    let legend_size = (!entries.is_empty()).then(|| {
        let tw = entries
            .iter()
            .map(|e| text_width(area, &e.label, LEGEND_PX * s, s))
            .fold(0.0, f64::max);
        (
            2.0 * pad + sample_w + 6.0 * s + tw,
            2.0 * pad + line_h * entries.len() as f64,
        )
    });
    // Choose the corner in the mapping plotters draws with; raise the y range when no corner
    // is free.
    let mut chosen = None;
    if let Some((lw, lh)) = legend_size {
        for attempt in 0..2 {
            let c = build_chart(area, geom, (x0, x1, y0, y1))?;
            let map = |p: (f64, f64)| {
                let (px, py) = c.backend_coord(&p);
                (px as f64 - ax, py as f64 - ay)
            };
            let mut best: Option<(usize, Rect)> = None;
            for corner in corners(panel.legend) {
                let r = corner_rect(corner, &plot, (lw, lh), inset);
                let n = covered(area, panel, &r, map, &plot, s);
                if best.is_none_or(|(b, _)| n < b) {
                    best = Some((n, r));
                }
                if n == 0 {
                    break;
                }
            }
            let (n, r) = best.expect("four corners");
            if n == 0 || attempt == 1 || !raise || lh + 2.0 * inset >= 0.6 * ph {
                chosen = Some(r);
                break;
            }
            // Free the top band of the legend's height: y1 moves up by that share.
            let band = (lh + 2.0 * inset + 4.0 * s) / ph;
            y1 += (y1 - y0) * band / (1.0 - band);
            if panel.equal_aspect {
                (x0, x1, y0, y1) = equalise((x0, x1), (y0, y1), pw / ph);
            }
        }
    }
    let (_, dx, sx) = tick_labels(x0, x1, 6);
    let (_, dy, sy) = tick_labels(y0, y1, 6);
    let mut chart = build_chart(area, geom, (x0, x1, y0, y1))?;
    let (xspan, yspan) = (x1 - x0, y1 - y0);
    let xf = move |v: &f64| fmt_tick(*v, dx, sx, xspan);
    let yf = move |v: &f64| fmt_tick(*v, dy, sy, yspan);
    chart
        .configure_mesh()
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .label_style(font(FONT_PX * s))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .axis_style(BLACK.stroke_width(s.round().max(1.0) as u32))
        // Tick marks of 5 px (0.85 mm printed), pointing out of the frame.
        .set_all_tick_mark_size((5.0 * s) as i32)
        .draw()
        .map_err(DrawError::of)?;
    // Titles and axis labels (with subscripts).
    let (ppx, ppy) = chart.plotting_area().get_pixel_range();
    let plot_abs = Rect {
        x0: ppx.start as f64 - ax,
        y0: ppy.start as f64 - ay,
        x1: ppx.end as f64 - ax,
        y1: ppy.end as f64 - ay,
    };
    if !panel.title.is_empty() {
        rich(
            area,
            &panel.title,
            ((plot_abs.x0 + plot_abs.x1) / 2.0, 4.0 * s),
            LABEL_PX * s,
            Align::Center,
            false,
            s,
        )?;
    }
    rich(
        area,
        &panel.x_label,
        (
            (plot_abs.x0 + plot_abs.x1) / 2.0,
            plot_abs.y1 + FONT_PX * 1.3 * s + 11.0 * s,
        ),
        LABEL_PX * s,
        Align::Center,
        false,
        s,
    )?;
    rich(
        area,
        &panel.y_label,
        (
            plot_abs.x0 - y_ticks_w - (LABEL_PX * 1.3 + 15.0) * s,
            (plot_abs.y0 + plot_abs.y1) / 2.0,
        ),
        LABEL_PX * s,
        Align::Center,
        true,
        s,
    )?;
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
    for sr in &panel.series {
        let c = color(sr.style.color);
        let style = c.stroke_width((sr.style.width as f64 * s).round().max(1.0) as u32);
        for run in visible_runs(&sr.points, (x0, x1, y0, y1)) {
            if sr.style.dashed {
                chart
                    .draw_series(DashedLineSeries::new(
                        run,
                        (8.0 * s) as u32,
                        (6.0 * s) as u32,
                        style,
                    ))
                    .map_err(DrawError::of)?;
            } else {
                chart
                    .draw_series(LineSeries::new(run, style))
                    .map_err(DrawError::of)?;
            }
        }
    }
    let plot_area = chart.plotting_area();
    let map = |p: (f64, f64)| {
        let (px, py) = chart.backend_coord(&p);
        (px as f64 - ax, py as f64 - ay)
    };
    let labels = marker_labels(area, panel, map, &plot, s);
    for (m, label) in panel.markers.iter().zip(&labels) {
        if !inside(&m.at) {
            continue;
        }
        draw_marker(area, m.shape, color(m.color), map(m.at), s * m.size)?;
        if let Some(t) = label {
            rich(
                area,
                &m.text,
                (t.x0, t.y0),
                LEGEND_PX * s,
                Align::Left,
                false,
                s,
            )?;
        }
    }
    let _ = plot_area;
    // The legend, drawn where it was placed, and what it covers as drawn.
    let mut legend = None;
    let mut cov = 0;
    if let Some(r) = chosen {
        // Checked again on the chart as drawn.
        cov = covered(
            area,
            panel,
            &r,
            |p| {
                let (px, py) = chart.backend_coord(&p);
                (px as f64 - ax, py as f64 - ay)
            },
            &plot,
            s,
        );
        area.draw(&Rectangle::new(
            [(r.x0 as i32, r.y0 as i32), (r.x1 as i32, r.y1 as i32)],
            WHITE.mix(0.92).filled(),
        ))
        .map_err(DrawError::of)?;
        area.draw(&Rectangle::new(
            [(r.x0 as i32, r.y0 as i32), (r.x1 as i32, r.y1 as i32)],
            RGBColor(170, 170, 170).stroke_width(s.round().max(1.0) as u32),
        ))
        .map_err(DrawError::of)?;
        for (i, e) in entries.iter().enumerate() {
            let cy = r.y0 + pad + line_h * (i as f64 + 0.5);
            draw_key(area, e, (r.x0 + pad, cy), s)?;
        }
        legend = Some(r);
    }
    let unscale = |r: Rect| Rect {
        x0: (r.x0 + ax) / s,
        y0: (r.y0 + ay) / s,
        x1: (r.x1 + ax) / s,
        y1: (r.y1 + ay) / s,
    };
    let title_fits = text_width(area, &panel.title, LABEL_PX * s, s) <= aw as f64;
    let legend_fits = legend.is_none_or(|r| r.x0 >= plot_abs.x0 - 1.0 && r.y1 <= plot_abs.y1 + 1.0);
    Ok(PanelLayout {
        plot: unscale(plot_abs),
        legend: legend.map(unscale),
        covered: cov,
        fits: title_fits && legend_fits,
        ranges: (x0, x1, y0, y1),
    })
}

const SAMPLE_W: f64 = 30.0;

/// One legend entry with its sample starting at `x` on the line centred at `cy`; returns its
/// width.
fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    e: &Key,
    (lx0, cy): (f64, f64),
    s: f64,
) -> Result<f64, DrawError> {
    let lx1 = lx0 + SAMPLE_W * s;
    match e.sample {
        Sample::Line { color: c, dashed } => {
            let st = color(c).stroke_width((2.0 * s).round() as u32);
            if dashed {
                let seg = 6.0 * s;
                let mut x = lx0;
                while x < lx1 {
                    area.draw(&PathElement::new(
                        vec![
                            (x as i32, cy as i32),
                            ((x + seg).min(lx1) as i32, cy as i32),
                        ],
                        st,
                    ))
                    .map_err(DrawError::of)?;
                    x += 1.8 * seg;
                }
            } else {
                area.draw(&PathElement::new(
                    vec![(lx0 as i32, cy as i32), (lx1 as i32, cy as i32)],
                    st,
                ))
                .map_err(DrawError::of)?;
            }
        }
        Sample::Marker { shape, color: c } => {
            draw_marker(area, shape, color(c), ((lx0 + lx1) / 2.0, cy), s)?;
        }
        Sample::Patch { color: c, alpha } => {
            let h = 0.45 * LEGEND_PX * s;
            area.draw(&Rectangle::new(
                [(lx0 as i32, (cy - h) as i32), (lx1 as i32, (cy + h) as i32)],
                color(c).mix(alpha.clamp(0.0, 1.0)).filled(),
            ))
            .map_err(DrawError::of)?;
        }
    }
    let w = rich(
        area,
        &e.label,
        (lx1 + 6.0 * s, cy - 0.55 * LEGEND_PX * s),
        LEGEND_PX * s,
        Align::Left,
        false,
        s,
    )?;
    Ok(SAMPLE_W * s + 6.0 * s + w)
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The panel's chart: margins `(margin, top, x label area, y label area)` and ranges
/// `(x0, x1, y0, y1)`.
fn build_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    (margin, top, x_area, y_area): (f64, f64, f64, f64),
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Result<Chart<'a, DB>, DrawError> {
    // The right margin holds half of the last x tick label.
    ChartBuilder::on(area)
        .margin(margin as i32)
        .margin_right((2.6 * margin) as i32)
        .margin_top(top as i32)
        .x_label_area_size(x_area as i32)
        .y_label_area_size(y_area as i32)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(DrawError::of)
}

/// The parts of a polyline inside the window `(x0, x1, y0, y1)`, each segment clipped at the
/// window's edge (so a line leaving the window runs up to the frame, and nothing is drawn over
/// the axes); non-finite points break the line.
fn visible_runs(
    points: &[(f64, f64)],
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let clip = |p: (f64, f64), q: (f64, f64)| {
        let (dx, dy) = (q.0 - p.0, q.1 - p.1);
        clip_segment(p, q, (x0, x1, y0, y1)).map(|(t0, t1)| {
            (
                (p.0 + t0 * dx, p.1 + t0 * dy),
                (p.0 + t1 * dx, p.1 + t1 * dy),
            )
        })
    };
    let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    for w in points.windows(2) {
        let (p, q) = (w[0], w[1]);
        let seg = if finite(&p) && finite(&q) {
            clip(p, q)
        } else {
            None
        };
        match seg {
            Some((a, b)) => {
                let run = runs.last_mut().expect("one run");
                if run.last() != Some(&a) {
                    if !run.is_empty() {
                        runs.push(Vec::new());
                    }
                    runs.last_mut().expect("one run").push(a);
                }
                runs.last_mut().expect("one run").push(b);
                if b != q {
                    runs.push(Vec::new());
                }
            }
            None => {
                if !runs.last().is_none_or(|r| r.is_empty()) {
                    runs.push(Vec::new());
                }
            }
        }
    }
    runs.retain(|r| r.len() >= 2);
    runs
}

/// Widens one range about its centre so that both axes have the same scale, for a plotting
/// area of width/height `aspect`.
fn equalise(x: (f64, f64), y: (f64, f64), aspect: f64) -> (f64, f64, f64, f64) {
    let (wx, wy) = (x.1 - x.0, y.1 - y.0);
    if wx / wy > aspect {
        let h = wx / aspect;
        let c = (y.0 + y.1) / 2.0;
        (x.0, x.1, c - h / 2.0, c + h / 2.0)
    } else {
        let w = wy * aspect;
        let c = (x.0 + x.1) / 2.0;
        (c - w / 2.0, c + w / 2.0, y.0, y.1)
    }
}

fn legend_entries(panel: &Panel) -> Vec<Key> {
    let mut out: Vec<Key> = Vec::new();
    for s in &panel.series {
        if let Some(l) = &s.label {
            if !out.iter().any(|e| &e.label == l) {
                out.push(Key::line(l.clone(), s.style));
            }
        }
    }
    out.extend(panel.keys.iter().cloned());
    out
}

#[derive(Clone, Copy, PartialEq)]
enum Corner {
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
}

fn corners(pref: Legend) -> [Corner; 4] {
    use Corner::*;
    match pref {
        Legend::Auto | Legend::UpperRight => [UpperRight, UpperLeft, LowerRight, LowerLeft],
        Legend::UpperLeft => [UpperLeft, UpperRight, LowerLeft, LowerRight],
        Legend::LowerLeft => [LowerLeft, LowerRight, UpperLeft, UpperRight],
        Legend::LowerRight => [LowerRight, LowerLeft, UpperRight, UpperLeft],
    }
}

fn corner_rect(c: Corner, plot: &Rect, (w, h): (f64, f64), inset: f64) -> Rect {
    let (x0, y0) = match c {
        Corner::UpperLeft => (plot.x0 + inset, plot.y0 + inset),
        Corner::UpperRight => (plot.x1 - inset - w, plot.y0 + inset),
        Corner::LowerLeft => (plot.x0 + inset, plot.y1 - inset - h),
        Corner::LowerRight => (plot.x1 - inset - w, plot.y1 - inset - h),
    };
    Rect {
        x0,
        y0,
        x1: x0 + w,
        y1: y0 + h,
    }
}

/// Line segments, markers and marker texts of `panel` that `r` covers, in the pixel mapping
/// `to_px`.
fn covered<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    r: &Rect,
    to_px: impl Fn((f64, f64)) -> (f64, f64),
    plot: &Rect,
    s: f64,
) -> usize {
    let grown = r.grown(2.0 * s);
    let mut n = 0;
    for sr in &panel.series {
        for w in sr.points.windows(2) {
            if !(w[0].0.is_finite()
                && w[0].1.is_finite()
                && w[1].0.is_finite()
                && w[1].1.is_finite())
            {
                continue;
            }
            if grown.hits_segment(to_px(w[0]), to_px(w[1])) {
                n += 1;
            }
        }
    }
    for m in &panel.markers {
        if r.grown(6.0 * s * m.size).contains(to_px(m.at)) {
            n += 1;
        }
    }
    for t in marker_labels(area, panel, &to_px, plot, s)
        .into_iter()
        .flatten()
    {
        if t.intersects(r) {
            n += 1;
        }
    }
    n
}

/// Where each marker's text goes: right of and above the marker, moved up (then down) by a
/// line while it would overlap a text placed before it or leave the plot rectangle `plot`, then
/// the same left of the marker. `None` for markers without text.
fn marker_labels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    to_px: impl Fn((f64, f64)) -> (f64, f64),
    plot: &Rect,
    s: f64,
) -> Vec<Option<Rect>> {
    let mut placed: Vec<Rect> = Vec::new();
    panel
        .markers
        .iter()
        .map(|m| {
            if m.text.is_empty() {
                return None;
            }
            let p = to_px(m.at);
            let tw = text_width(area, &m.text, LEGEND_PX * s, s);
            let h = LEGEND_PX * 1.15 * s;
            let at = |left: bool, k: f64| {
                let x0 = if left {
                    p.0 - 7.0 * s - tw
                } else {
                    p.0 + 7.0 * s
                };
                Rect {
                    x0,
                    y0: p.1 - LEGEND_PX * s - 2.0 * s + k * h,
                    x1: x0 + tw,
                    y1: p.1 - 2.0 * s + k * h,
                }
            };
            let within =
                |r: &Rect| r.x0 >= plot.x0 && r.x1 <= plot.x1 && r.y0 >= plot.y0 && r.y1 <= plot.y1;
            let candidates: Vec<Rect> = [false, true]
                .into_iter()
                .flat_map(|left| {
                    [0.0, -1.0, 1.0, -2.0, 2.0, -3.0]
                        .into_iter()
                        .map(move |k| at(left, k))
                })
                .collect();
            let r = candidates
                .iter()
                .find(|r| within(r) && !placed.iter().any(|q| q.intersects(r)))
                .or_else(|| candidates.iter().find(|r| within(r)))
                .copied()
                .unwrap_or(at(false, 0.0));
            placed.push(r);
            Some(r)
        })
        .collect()
}

fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    shape: MarkerShape,
    c: RGBColor,
    (x, y): (f64, f64),
    s: f64,
) -> Result<(), DrawError> {
    let r = (5.0 * s) as i32;
    let p = (x as i32, y as i32);
    let w = (1.5 * s).round().max(1.0) as u32;
    match shape {
        MarkerShape::Filled => area.draw(&Circle::new(p, r, c.filled())),
        MarkerShape::Open => area.draw(&Circle::new(p, r, c.stroke_width(w))),
        MarkerShape::Square => area.draw(&Rectangle::new(
            [(p.0 - r, p.1 - r), (p.0 + r, p.1 + r)],
            c.filled(),
        )),
        MarkerShape::Cross => {
            area.draw(&PathElement::new(
                vec![(p.0 - r, p.1 - r), (p.0 + r, p.1 + r)],
                c.stroke_width(w),
            ))
            .map_err(DrawError::of)?;
            area.draw(&PathElement::new(
                vec![(p.0 - r, p.1 + r), (p.0 + r, p.1 - r)],
                c.stroke_width(w),
            ))
        }
    }
    .map_err(DrawError::of)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subscripts_and_ticks() {
        assert_eq!(
            runs("F_f and δ_{f,1}'"),
            vec![
                ("F".to_string(), false),
                ("f".to_string(), true),
                (" and δ".to_string(), false),
                ("f,1".to_string(), true),
                ("'".to_string(), false)
            ]
        );
        assert_eq!(
            runs("lost_control"),
            vec![("lost_control".to_string(), false)]
        );
        assert_eq!(runs("a_f [m]")[1], ("f".to_string(), true));
        let (keys, d, sci) = tick_labels(-0.06, 0.06, 6);
        assert!(!sci && d == 2, "{keys:?} {d}");
        assert_eq!(fmt_tick(-1e-17, 2, false, 0.12), "0.00");
        assert_eq!(fmt_tick(-0.04, 2, false, 0.12), "\u{2212}0.04");
        let (_, d, _) = tick_labels(0.0, 7000.0, 6);
        assert_eq!(d, 0);
        assert_eq!(fmt_tick(7000.0, d, false, 7000.0), "7000");
    }

    #[test]
    fn lines_are_clipped_at_the_window() {
        // In, out through the right edge, back in: two runs ending and starting on the edge.
        let runs = visible_runs(
            &[(0.0, 0.0), (0.5, 0.0), (2.0, 0.0), (0.5, 0.5)],
            (-1.0, 1.0, -1.0, 1.0),
        );
        assert_eq!(runs.len(), 2, "{runs:?}");
        assert_eq!(runs[0], vec![(0.0, 0.0), (0.5, 0.0), (1.0, 0.0)]);
        assert!((runs[1][0].0 - 1.0).abs() < 1e-15 && (runs[1][0].1 - 1.0 / 3.0).abs() < 1e-15);
        // A segment crossing the whole window from outside to outside.
        let runs = visible_runs(&[(-2.0, 0.0), (2.0, 0.0)], (-1.0, 1.0, -1.0, 1.0));
        assert_eq!(runs, vec![vec![(-1.0, 0.0), (1.0, 0.0)]]);
    }

    #[test]
    fn segments_through_rectangles() {
        let r = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: 1.0,
            y1: 1.0,
        };
        assert!(r.hits_segment((-1.0, 0.5), (2.0, 0.5)));
        assert!(!r.hits_segment((-1.0, 2.0), (2.0, 2.0)));
        assert!(r.hits_segment((0.5, 0.5), (0.6, 0.6)));
        assert!(!r.hits_segment((1.5, -1.0), (3.0, 0.5)));
    }
}

#[cfg(test)]
mod placement {
    use crate::*;

    fn fig(points: Vec<(f64, f64)>) -> Figure {
        Figure {
            title: String::new(),
            panels: vec![Panel {
                series: vec![Series {
                    label: Some("a legend entry".into()),
                    points,
                    style: LineStyle::solid(0),
                }],
                ..Default::default()
            }],
            columns: 1,
            size: (SINGLE_COLUMN, 400),
            key: Vec::new(),
        }
    }

    #[test]
    fn the_legend_avoids_a_line_along_the_top() {
        // y = 1 along the whole top edge, falling to 0 at the right: the upper corners are
        // taken, the lower left is free.
        let pts: Vec<(f64, f64)> = (0..=100)
            .map(|i| {
                let x = i as f64 / 100.0;
                (x, if x < 0.9 { 1.0 } else { 10.0 * (1.0 - x) })
            })
            .collect();
        let l = layout(&fig(pts)).unwrap();
        let p = &l.panels[0];
        let lg = p.legend.unwrap();
        assert_eq!(p.covered, 0);
        assert!(
            lg.y0 > (p.plot.y0 + p.plot.y1) / 2.0,
            "{lg:?} in {:?}",
            p.plot
        );
    }

    #[test]
    fn with_no_free_corner_the_legend_moves_below_the_panels() {
        // A zig-zag over the whole window: no corner is free, so the entry goes into the
        // figure's legend and the data keep their range.
        let pts: Vec<(f64, f64)> = (0..=200)
            .map(|i| (i as f64 / 200.0, (i % 2) as f64))
            .collect();
        let l = layout(&fig(pts)).unwrap();
        let p = &l.panels[0];
        assert_eq!((p.legend, p.covered), (None, 0));
        assert!(p.ranges.3 < 1.1, "{:?}", p.ranges);
        assert!(l.fits);
    }
}
