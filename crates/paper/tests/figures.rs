//! Every figure `skidpad paper` writes, checked from its own geometry (the layout the renderer
//! drew), and Fig. 7's three views of one result — CSV, figure, report — against each other.

use skidpad_paper::{compute, fig7_marker_name, render_recorded};
use skidpad_report::{layout, Figure, MarkerShape, DOUBLE_COLUMN, SINGLE_COLUMN};
use std::path::PathBuf;
use std::sync::OnceLock;

fn rendered() -> &'static (PathBuf, Vec<(PathBuf, Figure)>) {
    static R: OnceLock<(PathBuf, Vec<(PathBuf, Figure)>)> = OnceLock::new();
    R.get_or_init(|| {
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("skidpad-figures");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let paper = compute().unwrap();
        let (_, figs) = render_recorded(&paper, &dir).unwrap();
        (dir, figs)
    })
}

#[test]
fn every_figure_is_print_sized_and_no_legend_covers_data() {
    let (_, figs) = rendered();
    assert!(figs.len() >= 15, "{} figures", figs.len());
    for (stem, fig) in figs {
        // 17 px at 150 px/in is 8.2 pt when the figure fills its column.
        assert!(fig.smallest_font_pt() >= 8.0, "{stem:?}");
        assert!(
            [SINGLE_COLUMN, DOUBLE_COLUMN].contains(&fig.size.0),
            "{stem:?}: width {} px is neither column",
            fig.size.0
        );
        let l = layout(fig).unwrap();
        assert!(
            l.fits,
            "{stem:?}: the title or the figure legend is wider than the figure"
        );
        for (k, (panel, pl)) in fig.panels.iter().zip(&l.panels).enumerate() {
            assert_eq!(pl.covered, 0, "{stem:?} panel {k}: the legend covers data");
            assert!(
                pl.fits,
                "{stem:?} panel {k}: title or legend outside the panel"
            );
            if panel.equal_aspect {
                let (x0, x1, y0, y1) = pl.ranges;
                let sx = (x1 - x0) / (pl.plot.x1 - pl.plot.x0);
                let sy = (y1 - y0) / (pl.plot.y1 - pl.plot.y0);
                assert!(
                    (sx / sy - 1.0).abs() < 0.02,
                    "{stem:?} panel {k}: {sx} vs {sy} per px"
                );
            }
        }
    }
    // The ground-plane paths are drawn at equal scales.
    let fig6 = figs.iter().find(|(s, _)| s.ends_with("fig6")).unwrap();
    assert!(fig6.1.panels[0].equal_aspect);
}

#[test]
fn fig7_csv_figure_and_report_agree() {
    let (dir, figs) = rendered();
    let csv = std::fs::read_to_string(dir.join("fig7_simulated.csv")).unwrap();
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let report_rows: Vec<Vec<String>> = report
        .lines()
        .filter(|l| l.starts_with("| plant (10) |") || l.starts_with("| real plant |"))
        .filter(|l| l.contains("| ideal |") || l.contains("| limited |"))
        .map(|l| l.split('|').map(|c| c.trim().to_string()).collect())
        .collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 52, "2 plants × 2 actuators × 13 δ");
    assert_eq!(report_rows.len(), rows.len(), "one report row per CSV row");
    for (row, rep) in rows.iter().zip(&report_rows) {
        let (plant, act, delta) = (row[col("plant")], row[col("actuator")], row[col("delta")]);
        let delta: f64 = delta.parse().unwrap();
        let marker = row[col("marker")];
        // The report's row: same plant, actuator, δ, status and marker.
        assert_eq!(
            rep[1],
            if plant == "canonical" {
                "plant (10)"
            } else {
                "real plant"
            }
        );
        assert_eq!(rep[2], act);
        assert!((rep[3].parse::<f64>().unwrap() - delta).abs() < 1e-9);
        assert_eq!(rep[4], row[col("status")]);
        assert_eq!(
            rep[13], marker,
            "report vs CSV at {plant} {act} δ = {delta}"
        );
        // The CSV's marker follows from its own numbers.
        let held = row[col("held")] == "1";
        let stable = row[col("stable")] == "1";
        let max_re: Option<f64> = row[col("max_re_transverse")].parse().ok();
        let residual: Option<f64> = row[col("residual")].parse().ok();
        assert_eq!(
            held,
            stable
                && row[col("status")] == "completed"
                && residual.is_some_and(|r| r < 1e-5)
                && max_re.is_some_and(|m| m < 0.0)
        );
        let peak: f64 = row[col("peak_delta_f")].parse().unwrap();
        let expect = if !held {
            MarkerShape::Cross
        } else if peak > 0.5 {
            MarkerShape::Open
        } else {
            MarkerShape::Filled
        };
        assert_eq!(marker, fig7_marker_name(expect));
        // The figure draws that marker at that steady state, in the plant's colour.
        if residual.is_some() && (act == "ideal" || expect != MarkerShape::Open) {
            let stem = if act == "ideal" {
                "fig7"
            } else {
                "fig7_actuator"
            };
            let fig = &figs.iter().find(|(s, _)| s.ends_with(stem)).unwrap().1;
            let beta: f64 = row[col("beta")].parse().unwrap();
            let color = if plant == "canonical" { 1 } else { 2 };
            let found = fig.panels[0].markers.iter().any(|m| {
                m.color == color
                    && (m.at.0 - delta).abs() < 1e-12
                    && (m.at.1 - beta).abs() < 1e-12
                    && m.shape == expect
            });
            assert!(found, "{stem}: no {marker} marker at {plant} δ = {delta}");
        }
    }
}

#[test]
fn every_table_of_the_report_is_well_formed() {
    // A `|` inside a cell must be escaped, or the row gets more cells than its header.
    let (dir, _) = rendered();
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let cells = |l: &str| l.replace("\\|", "").matches('|').count();
    let mut header: Option<usize> = None;
    for (k, line) in report.lines().enumerate() {
        if line.starts_with('|') {
            match header {
                None => header = Some(cells(line)),
                Some(h) => assert_eq!(cells(line), h, "report.md:{}: {line}", k + 1),
            }
        } else {
            header = None;
        }
    }
}
