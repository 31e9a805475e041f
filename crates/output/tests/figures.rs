//! What the figures show, from their data: the series they draw and the points they label.

use skidpad_analysis::{diagram, DiagramSpec};
use skidpad_cont::Label;
use skidpad_output::{diagram_figure, run_figure};
use skidpad_steer::{run, Plant, Reference, SimSpec, Steering};
use skidpad_vehicle::{Car, ModelKind, Param, Road};

#[test]
fn a_diagram_draws_its_branch_and_labels_every_fold() {
    let b = diagram(&DiagramSpec::new(
        Car::paper(Road::Low),
        ModelKind::Full,
        Param::Delta,
    ))
    .unwrap();
    let fig = diagram_figure("t", &[(&b, "LFR".into())], None);
    assert_eq!(fig.panels.len(), 2, "β and r");
    for (k, panel) in fig.panels.iter().enumerate() {
        // Every branch point is drawn (segments share their ends), in the branch's order.
        let drawn: Vec<(f64, f64)> = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .collect();
        for p in &b.points {
            assert!(
                drawn.contains(&(p.param, p.state[k])),
                "panel {k}: point at δ = {} not drawn",
                p.param
            );
        }
        // Dashed exactly where unstable.
        for s in &panel.series {
            let unstable = s.style.dashed;
            for w in s.points.windows(2) {
                let q = b
                    .points
                    .iter()
                    .find(|p| (p.param, p.state[k]) == w[1])
                    .unwrap();
                if q.label.is_none() {
                    assert_eq!(!q.stable, unstable, "panel {k} at δ = {}", q.param);
                }
            }
        }
        // One marker per fold, labelled LP, at the fold.
        let lps: Vec<_> = b.special(Label::Lp).collect();
        assert_eq!(panel.markers.len(), lps.len());
        for (m, lp) in panel.markers.iter().zip(lps) {
            assert_eq!((m.at, m.text.as_str()), ((lp.param, lp.state[k]), "LP"));
        }
    }
}

#[test]
fn a_run_figure_draws_each_series_and_the_path_at_equal_scales() {
    let mut spec = SimSpec::new(
        Road::Low,
        Steering::Step {
            amplitude: 0.02,
            at: 0.0,
        },
    )
    .controlled(Plant::Real, Reference::Linear);
    spec.t_end = 2.0;
    let r = run(&spec).unwrap();
    let fig = run_figure("t", &[(&r, "MCS".into())], true);
    let s = &r.series;
    let pts = |a: &[f64], b: &[f64]| a.iter().copied().zip(b.iter().copied()).collect::<Vec<_>>();
    assert_eq!(fig.panels[0].series[0].points, pts(&s.t, &s.beta));
    assert_eq!(fig.panels[0].series[1].points, pts(&s.t, &s.beta_ref));
    assert!(
        fig.panels[0].series[1].style.dashed,
        "the reference is dashed"
    );
    assert_eq!(fig.panels[1].series[0].points, pts(&s.t, &s.r));
    assert_eq!(fig.panels[2].series[0].points, pts(&s.t, &s.delta_f));
    // The driver's δ beside δ_f.
    assert!(fig.panels[2]
        .series
        .iter()
        .any(|x| x.points == pts(&s.t, &s.delta)));
    assert_eq!(fig.panels[3].series[0].points, pts(&s.x, &s.y));
    assert!(fig.panels[3].equal_aspect);
    assert_eq!(fig.key[0].label, "MCS");
}
