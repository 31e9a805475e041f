//! # skidpad-paper — Catino, Santini & di Bernardo (CDC 2003), reproduced
//!
//! [`compute`] runs every computation behind the paper's figures 2, 4–11 and the "beyond the
//! paper" studies and returns them as plain typed results ([`Paper`]); [`render`] writes the
//! figures (SVG, PNG), their data (CSV) and `report.md` from those results, where every number
//! is set beside the paper's statement. The paper's claims are tested on the results of
//! [`compute`] (see `tests/claims.rs`), not on the text of the report.
//!
//! ```no_run
//! let paper = skidpad_paper::compute()?;
//! let lfr_folds: Vec<f64> = paper.fig2.lfr.special(skidpad_cont::Label::Lp).map(|s| s.param).collect();
//! println!("LFR folds at δ = {lfr_folds:?}");
//! let files = skidpad_paper::render(&paper, std::path::Path::new("out/paper"))?;
//! # Ok::<(), skidpad_paper::PaperError>(())
//! ```

pub mod claims;
mod render;

pub use claims::{claims, Claim, Verdict};
pub use render::{fig7_figure, fig7_marker_name, render, render_fig4, render_recorded};

use skidpad_analysis::{
    car_portrait, diagram, fold_curves, Basin, DiagramError, DiagramSpec, Portrait, PortraitSpec,
};
use skidpad_cont::{Branch, FoldCurve};
use skidpad_steer::optimise::{self, TuneError, Tuned};
use skidpad_steer::steady::{simulated_steady_state, steady_curve, SimulatedSteadyState};
use skidpad_steer::{run, CarRun, Plant, Reference, SimSpec, SteerError, Steering};
use skidpad_study::{robustness, spin_map, Robustness, SpinMap, SpinMapError};
use skidpad_vehicle::{Actuator, Car, ModelKind, Param, Road, VehicleModel};

/// Why the reproduction failed.
#[derive(Debug, thiserror::Error)]
pub enum PaperError {
    /// A diagram or fold curve failed.
    #[error("{what}: {source}")]
    Diagram {
        /// Which computation.
        what: &'static str,
        /// The cause.
        source: DiagramError,
    },
    /// A manoeuvre failed.
    #[error("{what}: {source}")]
    Steer {
        /// Which run.
        what: &'static str,
        /// The cause.
        source: SteerError,
    },
    /// The `C_e` tuning of Fig. 11 failed.
    #[error("tuning C_e: {0}")]
    Tune(#[from] TuneError),
    /// The spin map failed.
    #[error(transparent)]
    SpinMap(#[from] SpinMapError),
    /// The controller comparison failed.
    #[error("controller comparison: {0}")]
    Compare(#[from] skidpad_study::standard::StandardError),
    /// Writing an output failed.
    #[error(transparent)]
    Report(#[from] skidpad_report::ReportError),
}

fn diagram_err(what: &'static str) -> impl Fn(DiagramError) -> PaperError {
    move |source| PaperError::Diagram { what, source }
}

fn steer_err(what: &'static str) -> impl Fn(SteerError) -> PaperError {
    move |source| PaperError::Steer { what, source }
}

/// One manoeuvre shown in a figure, with its legend label.
#[derive(Debug, Clone, PartialEq)]
pub struct Shown {
    /// Legend label.
    pub label: String,
    /// The run.
    pub run: CarRun,
}

/// Fig. 2: the open-loop diagrams of the real plant on both roads, `δ ∈ [−0.06, 0.06]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig2 {
    /// Low-friction road.
    pub lfr: Branch,
    /// High-friction road.
    pub hfr: Branch,
}

/// Fig. 4: the Magic Formula characteristics of Table 2, `α ∈ [0, 0.5]` rad.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig4 {
    /// Slip angles \[rad\].
    pub alpha: Vec<f64>,
    /// Lateral force per road (low, high) and axle (front, rear) \[N\], at each `alpha`.
    pub force: [[Vec<f64>; 2]; 2],
}

/// A branch of one of the paper's models.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelBranch {
    /// The model.
    pub model: ModelKind,
    /// Its branch in `δ` on the low-friction road.
    pub branch: Branch,
}

/// The closed loop's steady states with one plant (Fig. 7).
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopCurve {
    /// The plant.
    pub plant: Plant,
    /// The continued steady states (reduced system in `(x, δ_f)`).
    pub curve: Branch,
    /// Steady states reached from rest in 30 s at `δ = −0.06, −0.05, …, 0.06` with the paper's
    /// ideal actuator, with their stability at the converged gains.
    pub simulated: Vec<SimulatedSteadyState>,
    /// The same with the limited actuator ([`Actuator::DEFAULT`]).
    pub simulated_limited: Vec<SimulatedSteadyState>,
}

impl ClosedLoopCurve {
    /// The continued steady states as physical `(δ, β, r)` of the paper's low-friction car (the
    /// canonical plant's states mapped back).
    pub fn beta_r(&self) -> Vec<(f64, f64, f64)> {
        let car = Car::paper(Road::Low);
        let can = skidpad_vehicle::Canonical { car };
        self.curve
            .points
            .iter()
            .map(|p| {
                let (b, r) = if self.plant == Plant::Canonical {
                    can.to_single_track(p.state[0], p.state[1], car.vehicle.speed, 1.0)
                } else {
                    (p.state[0], p.state[1])
                };
                (p.param, b, r)
            })
            .collect()
    }
}

/// Fig. 7: open-loop and closed-loop steady states against `δ`.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig7 {
    /// Half-width of the `δ` window.
    pub window: f64,
    /// The open loop (low-friction road).
    pub open: Branch,
    /// MCS with the canonical and with the real plant.
    pub closed: Vec<ClosedLoopCurve>,
    /// The actuator of the limited runs.
    pub limits: Actuator,
}

/// A step-steer figure of several runs.
#[derive(Debug, Clone, PartialEq)]
pub struct StepFigure {
    /// Step amplitude \[rad\].
    pub delta: f64,
    /// The runs, in legend order.
    pub runs: Vec<Shown>,
}

/// Fig. 11: MCS on the untransformed plant with a tuned `C_e`.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig11 {
    /// The `[0 1] P` of the `(β, r)` reference the tuning starts from.
    pub start: Vec<f64>,
    /// The tuning's result.
    pub tuned: Tuned,
    /// Canonical MCS weights on the real plant, and MCS in `(β, r)` with the tuned `C_e`
    /// (ideal actuator), then the latter with the limited actuator.
    pub runs: Vec<Shown>,
    /// The tuning cost over the direction of `C_e` at the tuned norm.
    pub landscape: Vec<optimise::LandscapePoint>,
    /// The claim "still enlarges the stability region", checked: step steers beyond the
    /// open-loop fold with the tuned `C_e`, ideal and limited actuator.
    pub region: Vec<RegionRun>,
}

/// One step steer of the Fig. 11 stability-region check.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionRun {
    /// Step amplitude \[rad\].
    pub delta: f64,
    /// With the ideal actuator.
    pub ideal: CarRun,
    /// With the limited actuator.
    pub limited: CarRun,
    /// Uncontrolled.
    pub open: CarRun,
}

/// Fold curves of one road in `(δ, second)`.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityMap {
    /// The second parameter.
    pub second: Param,
    /// Its window.
    pub window: (f64, f64),
    /// The road.
    pub road: Road,
    /// The fold curves.
    pub curves: Vec<FoldCurve>,
}

/// The phase portrait of the low-friction car at `δ = 0.01`.
#[derive(Debug, Clone, PartialEq)]
pub struct PortraitResult {
    /// Steering angle \[rad\].
    pub delta: f64,
    /// The portrait on the 80 × 80 grid.
    pub portrait: Portrait,
    /// The basin on a 40 × 40 grid (grid convergence).
    pub coarse: Basin,
}

/// Every result behind the paper's figures and the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Paper {
    /// Fig. 2.
    pub fig2: Fig2,
    /// Fig. 4.
    pub fig4: Fig4,
    /// Fig. 5: models (a), (b), (c) on the low-friction road.
    pub fig5: Vec<ModelBranch>,
    /// Model (d) on the low-friction road (report only).
    pub canonical: Branch,
    /// Fig. 6: paths at `δ = 0.03` (HFR open loop, LFR open loop, LFR MCS on plant (10) — the
    /// paper's set-up —, then added: the real plant with the ideal and the limited actuator).
    pub fig6: StepFigure,
    /// Fig. 7.
    pub fig7: Fig7,
    /// Fig. 8 (`δ = 0.02`) and Fig. 9 (`δ = 0.04`): HFR open loop, MCS with the linear and
    /// the nonlinear reference on plant (10) (the paper's set-up), then added: the same two on
    /// the real plant. Ideal actuator.
    pub fig8: StepFigure,
    /// Fig. 9.
    pub fig9: StepFigure,
    /// Fig. 10: MCS designed on (10), on the simplified and on the real plant (ideal actuator),
    /// then added: the real plant with the limited actuator.
    pub fig10: StepFigure,
    /// Fig. 11.
    pub fig11: Fig11,
    /// Stability maps: (δ, V) for both roads, then (δ, μ) for both roads.
    pub maps: Vec<StabilityMap>,
    /// The robustness study (400 seeded cars, seed 2003).
    pub robustness: Robustness,
    /// Open loop, MCS, PI and LQR on the paper's steps and the standard tests.
    pub comparison: skidpad_study::compare::Comparison,
    /// The spin map of the uncontrolled low-friction car.
    pub spin_map: SpinMap,
    /// The phase portrait.
    pub portrait: PortraitResult,
}

fn step(d: f64) -> Steering {
    Steering::Step {
        amplitude: d,
        at: 0.0,
    }
}

fn open(road: Road, d: f64, t_end: f64) -> Result<CarRun, PaperError> {
    let mut s = SimSpec::new(road, step(d));
    s.t_end = t_end;
    run(&s).map_err(steer_err("open-loop run"))
}

/// The paper's assumption for its closed-loop figures: the wheels take the commanded angle.
const IDEAL: Actuator = Actuator::IDEAL;
/// The added variant: the default limited actuator.
const LIMITED: Actuator = Actuator::DEFAULT;

/// An MCS spec on the low-friction car.
fn mcs_spec(plant: Plant, reference: Reference, d: f64, t_end: f64, act: Actuator) -> SimSpec {
    let mut s = SimSpec::new(Road::Low, step(d)).controlled(plant, reference);
    s.t_end = t_end;
    s.car.actuator = act;
    s
}

fn mcs(
    plant: Plant,
    reference: Reference,
    d: f64,
    t_end: f64,
    c_e: Option<Vec<f64>>,
    act: Actuator,
) -> Result<CarRun, PaperError> {
    let mut s = mcs_spec(plant, reference, d, t_end, act);
    if let Some(m) = s.mcs_mut() {
        m.c_e = c_e;
    }
    run(&s).map_err(steer_err("MCS run"))
}

fn shown(label: &str, run: Result<CarRun, PaperError>) -> Result<Shown, PaperError> {
    Ok(Shown {
        label: label.to_string(),
        run: run?,
    })
}

/// One branch in δ on `[−w, w]` for the built-in car.
fn delta_branch(road: Road, model: ModelKind, w: f64) -> Result<Branch, PaperError> {
    let spec = DiagramSpec::new(Car::paper(road), model, Param::Delta).with_window((-w, w));
    diagram(&spec).map_err(diagram_err("a one-parameter diagram"))
}

/// Fig. 4's data.
pub fn fig4() -> Fig4 {
    let alpha: Vec<f64> = (0..=500).map(|i| i as f64 * 1e-3).collect();
    let curve = |mf: skidpad_tyre::MagicFormula| alpha.iter().map(|&a| mf.force(a, 1.0)).collect();
    let axle = |road: Road| {
        let [front, rear] = road.formulas();
        [curve(front), curve(rear)]
    };
    Fig4 {
        force: [axle(Road::Low), axle(Road::High)],
        alpha,
    }
}

/// Runs every computation of the reproduction (about 1 s in release on 2 cores).
pub fn compute() -> Result<Paper, PaperError> {
    let fig2 = Fig2 {
        lfr: delta_branch(Road::Low, ModelKind::Full, 0.06)?,
        hfr: delta_branch(Road::High, ModelKind::Full, 0.06)?,
    };
    let fig5 = [
        ModelKind::Full,
        ModelKind::LinearSlip,
        ModelKind::LinearFront,
    ]
    .into_iter()
    .map(|model| {
        Ok(ModelBranch {
            model,
            branch: delta_branch(Road::Low, model, 0.06)?,
        })
    })
    .collect::<Result<Vec<_>, PaperError>>()?;
    let canonical = delta_branch(Road::Low, ModelKind::Canonical, 0.06)?;
    let fig6 = StepFigure {
        delta: 0.03,
        runs: vec![
            shown("HFR, no control", open(Road::High, 0.03, 6.0))?,
            shown("LFR, no control", open(Road::Low, 0.03, 6.0))?,
            shown(
                "LFR, MCS, plant (10), ideal actuator",
                mcs(Plant::Canonical, Reference::Linear, 0.03, 6.0, None, IDEAL),
            )?,
            shown(
                "added: LFR, MCS, real plant, ideal actuator",
                mcs(Plant::Real, Reference::Linear, 0.03, 6.0, None, IDEAL),
            )?,
            shown(
                "added: LFR, MCS, real plant, limited actuator",
                mcs(Plant::Real, Reference::Linear, 0.03, 6.0, None, LIMITED),
            )?,
        ],
    };
    let fig7 = fig7()?;
    let refs = |d: f64| -> Result<StepFigure, PaperError> {
        let mut runs = vec![shown("HFR, no control", open(Road::High, d, 4.0))?];
        for (plant, tag) in [
            (Plant::Canonical, "plant (10)"),
            (Plant::Real, "added: real plant"),
        ] {
            for (reference, name) in [
                (Reference::Linear, "linear"),
                (Reference::Nonlinear, "nonlinear"),
            ] {
                runs.push(shown(
                    &format!("{tag}, MCS, {name} reference"),
                    mcs(plant, reference, d, 4.0, None, IDEAL),
                )?);
            }
        }
        Ok(StepFigure { delta: d, runs })
    };
    let (fig8, fig9) = (refs(0.02)?, refs(0.04)?);
    let fig10 = StepFigure {
        delta: 0.03,
        runs: vec![
            shown(
                "simplified plant (10), MCS, ideal actuator",
                mcs(Plant::Canonical, Reference::Linear, 0.03, 7.0, None, IDEAL),
            )?,
            shown(
                "real plant (1)-(3), MCS, ideal actuator",
                mcs(Plant::Real, Reference::Linear, 0.03, 7.0, None, IDEAL),
            )?,
            shown(
                "added: real plant (1)-(3), MCS, limited actuator",
                mcs(Plant::Real, Reference::Linear, 0.03, 7.0, None, LIMITED),
            )?,
        ],
    };
    let tuning = optimise::tuning_spec();
    let (start, tuned) = optimise::tune_from_design(&tuning, 100)?;
    let norm = tuned.c_e[0].hypot(tuned.c_e[1]);
    let theta_opt = tuned.c_e[1].atan2(tuned.c_e[0]);
    let thetas: Vec<f64> = (0..120)
        .map(|k| theta_opt - std::f64::consts::PI + k as f64 * std::f64::consts::PI / 60.0)
        .collect();
    let landscape = optimise::cost_landscape(&tuning, norm, &thetas);
    let c_e = Some(tuned.c_e.clone());
    let mut region = Vec::new();
    for d in [0.02, 0.03, 0.04, 0.05, 0.06] {
        region.push(RegionRun {
            delta: d,
            ideal: mcs(
                Plant::Untransformed,
                Reference::Linear,
                d,
                7.0,
                c_e.clone(),
                IDEAL,
            )?,
            limited: mcs(
                Plant::Untransformed,
                Reference::Linear,
                d,
                7.0,
                c_e.clone(),
                LIMITED,
            )?,
            open: open(Road::Low, d, 7.0)?,
        });
    }
    let fig11 = Fig11 {
        runs: vec![
            shown(
                "canonical MCS on the real plant, ideal actuator",
                mcs(Plant::Real, Reference::Linear, 0.02, 7.0, None, IDEAL),
            )?,
            shown(
                "MCS in (β, r), optimal C_e, ideal actuator",
                mcs(
                    Plant::Untransformed,
                    Reference::Linear,
                    0.02,
                    7.0,
                    c_e.clone(),
                    IDEAL,
                ),
            )?,
            shown(
                "added: MCS in (β, r), optimal C_e, limited actuator",
                mcs(
                    Plant::Untransformed,
                    Reference::Linear,
                    0.02,
                    7.0,
                    c_e,
                    LIMITED,
                ),
            )?,
        ],
        start,
        tuned,
        landscape,
        region,
    };
    let mut maps = Vec::new();
    for (second, window) in [(Param::Speed, (5.0, 60.0)), (Param::Mu, (0.2, 1.5))] {
        for road in Road::ALL {
            let curves = fold_curves(
                &Car::paper(road),
                ModelKind::Full,
                second,
                window,
                (-0.5, 0.5),
            )
            .map_err(diagram_err("fold curves"))?;
            maps.push(StabilityMap {
                second,
                window,
                road,
                curves,
            });
        }
    }
    let nominal = Car::paper(Road::Low);
    let robustness = robustness(&nominal, 400, 2003);
    let comparison = skidpad_study::compare::compare()?;
    let spin_map = spin_map(&nominal, (0.004, 0.096, 24), (6.0, 40.0, 15), 10.0)?;
    let spec = PortraitSpec {
        window: [(-0.3, 0.3), (-0.6, 0.6)],
        grid: 80,
        t_end: 20.0,
    };
    let delta = 0.01;
    let portrait = car_portrait(&nominal, delta, &spec);
    let model = VehicleModel::new(nominal, ModelKind::Full);
    let coarse = skidpad_analysis::portrait::basin_grid(
        &model,
        &model.default_params(delta),
        spec.window,
        40,
        spec.t_end,
        portrait.stable_index.map(|i| portrait.equilibria[i].state),
        &skidpad_analysis::portrait::SpinEv,
    );
    Ok(Paper {
        fig2,
        fig4: fig4(),
        fig5,
        canonical,
        fig6,
        fig7,
        fig8,
        fig9,
        fig10,
        fig11,
        maps,
        robustness,
        comparison,
        spin_map,
        portrait: PortraitResult {
            delta,
            portrait,
            coarse,
        },
    })
}

fn fig7() -> Result<Fig7, PaperError> {
    let window = 0.06;
    let open = delta_branch(Road::Low, ModelKind::Full, window)?;
    let mut closed = Vec::new();
    for plant in [Plant::Canonical, Plant::Real] {
        let spec = mcs_spec(plant, Reference::Linear, 0.0, 30.0, IDEAL);
        // The steady states do not depend on the actuator while |δ_f| is within its lock.
        let curve = steady_curve(&spec, window).map_err(steer_err("closed-loop steady states"))?;
        let sims = |act: Actuator| -> Result<Vec<SimulatedSteadyState>, PaperError> {
            let mut sp = spec.clone();
            sp.car.actuator = act;
            let mut out = Vec::new();
            for i in -6..=6 {
                let d = 0.01 * i as f64;
                out.push(
                    simulated_steady_state(&sp, d, 30.0, &curve)
                        .map_err(steer_err("simulated closed-loop steady state"))?,
                );
            }
            Ok(out)
        };
        closed.push(ClosedLoopCurve {
            plant,
            simulated: sims(IDEAL)?,
            simulated_limited: sims(LIMITED)?,
            curve,
        });
    }
    Ok(Fig7 {
        window,
        open,
        closed,
        limits: LIMITED,
    })
}
