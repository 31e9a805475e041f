//! Butcher tableaux of DOPRI5 and DOP853, taken from the `differential-equations` crate (whose
//! coefficients are Hairer's published ones) and laid out for the stepper in [`crate::rk`].

use differential_equations::tableau::ButcherTableau;

skidpad_core::named_enum! {
    /// Which embedded Runge–Kutta pair.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum Method: "method" {
        /// Dormand–Prince 5(4), 7 stages (FSAL), 4th-order dense output.
        Dopri5 = "dopri5" | "rk45",
        /// Dormand–Prince 8(5,3), 12 stages + 3 for the 7th-order dense output.
        Dop853 = "dop853",
    }
}

/// A tableau in the layout the stepper uses.
#[derive(Debug, Clone)]
pub(crate) struct Tableau {
    pub method: Method,
    /// Stages of the step proper (7 or 12; the last DOPRI5 stage is the FSAL one).
    pub stages: usize,
    /// Nodes `c`, all stages including the dense-output ones.
    pub c: Vec<f64>,
    /// Row-major lower-triangular `a`, `total × total`.
    pub a: Vec<f64>,
    /// Number of stages in all (DOP853: 16 = 12 + f(t+h) + 3).
    pub total: usize,
    /// Solution weights `b`.
    pub b: Vec<f64>,
    /// Error weights: DOPRI5 `b − b̂`; DOP853 the 5th-order estimate.
    pub er: Vec<f64>,
    /// DOP853 only: the 3rd-order weights `b̂₃` (the second estimate is `b − b̂₃`).
    pub bh: Vec<f64>,
    /// Dense-output rows `d` (DOPRI5: one row over 7 stages; DOP853: four rows over 16).
    pub d: Vec<Vec<f64>>,
    /// Exponent of the step-size controller, `1/(q + 1)` with `q` the lower order.
    pub expo: f64,
    /// Non-zero entries `(j, a_ij)` of each row of `a` (the stage loops skip the zeros).
    pub rows: Vec<Vec<(usize, f64)>>,
    /// Non-zero solution weights `(j, b_j)` of the stages before the FSAL one.
    pub b_terms: Vec<(usize, f64)>,
    /// DOP853 only: `b − b̂₃`, the weights of the 3rd-order error estimate.
    pub e3: Vec<f64>,
    /// Non-zero entries `(j, d_rj)` of each dense-output row over its stages.
    pub d_terms: Vec<Vec<(usize, f64)>>,
    /// The stage that holds `f(t + h, y_new)` (first-same-as-last): DOPRI5 6, DOP853 12.
    pub fsal: usize,
    /// Stages the dense output combines: DOPRI5 7, DOP853 16 (with its 3 extra stages).
    pub dense_stages: usize,
    /// Rows of dense-output coefficients per state: DOPRI5 5, DOP853 8.
    pub ncont: usize,
    /// Order of the propagated solution (for the initial step guess): 5 or 8.
    pub order: f64,
}

impl Tableau {
    /// The tableau of `method`, built once per process.
    pub fn cached(method: Method) -> &'static Tableau {
        static DOPRI5: std::sync::OnceLock<Tableau> = std::sync::OnceLock::new();
        static DOP853: std::sync::OnceLock<Tableau> = std::sync::OnceLock::new();
        match method {
            Method::Dopri5 => DOPRI5.get_or_init(|| Tableau::new(method)),
            Method::Dop853 => DOP853.get_or_init(|| Tableau::new(method)),
        }
    }

    pub fn new(method: Method) -> Self {
        match method {
            Method::Dopri5 => {
                let t = ButcherTableau::<f64, 7>::dopri5();
                let a = t.a.iter().flat_map(|r| r.iter().copied()).collect();
                let bi = t.bi.expect("DOPRI5 has dense output");
                Tableau {
                    method,
                    stages: 7,
                    c: t.c.to_vec(),
                    a,
                    total: 7,
                    b: t.b.to_vec(),
                    er: t.er.expect("DOPRI5 has an error estimate").to_vec(),
                    bh: Vec::new(),
                    d: vec![bi[0].to_vec()],
                    expo: 1.0 / 5.0,
                    rows: Vec::new(),
                    b_terms: Vec::new(),
                    e3: Vec::new(),
                    d_terms: Vec::new(),
                    fsal: 6,
                    dense_stages: 7,
                    ncont: 5,
                    order: 5.0,
                }
                .with_rows()
            }
            Method::Dop853 => {
                let t = ButcherTableau::<f64, 12, 16>::dop853();
                let a = t.a.iter().flat_map(|r| r.iter().copied()).collect();
                let bi = t.bi.expect("DOP853 has dense output");
                Tableau {
                    method,
                    stages: 12,
                    c: t.c.to_vec(),
                    a,
                    total: 16,
                    b: t.b.to_vec(),
                    er: t.er.expect("DOP853 has an error estimate").to_vec(),
                    bh: t.bh.expect("DOP853 has a 3rd-order estimate").to_vec(),
                    d: (4..8).map(|i| bi[i].to_vec()).collect(),
                    expo: 1.0 / 8.0,
                    rows: Vec::new(),
                    b_terms: Vec::new(),
                    e3: Vec::new(),
                    d_terms: Vec::new(),
                    fsal: 12,
                    dense_stages: 16,
                    ncont: 8,
                    order: 8.0,
                }
                .with_rows()
            }
        }
    }

    fn with_rows(mut self) -> Self {
        self.rows = (0..self.total)
            .map(|i| {
                (0..i)
                    .filter_map(|j| {
                        let a = self.a[i * self.total + j];
                        (a != 0.0).then_some((j, a))
                    })
                    .collect()
            })
            .collect();
        let nonzero = |v: &[f64], len: usize| -> Vec<(usize, f64)> {
            v.iter()
                .copied()
                .enumerate()
                .take(len)
                .filter(|&(_, c)| c != 0.0)
                .collect()
        };
        self.b_terms = nonzero(&self.b, self.fsal.min(self.stages));
        self.e3 = self.b.iter().zip(&self.bh).map(|(b, bh)| b - bh).collect();
        self.d_terms = self
            .d
            .iter()
            .map(|row| nonzero(row, self.dense_stages))
            .collect();
        self
    }
}
