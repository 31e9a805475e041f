//! The adaptive stepper, its dense output and event location.
//!
//! Written here rather than driving `differential-equations`' own solver: its DOP853 took
//! 43.8 µs and 336 RHS evaluations (1.7× the bare RHS cost) for the benchmark problem, against
//! the target of ≤ 30 µs and ≤ 1.3×. This stepper follows Hairer's DOPRI5/DOP853 (error norms,
//! dense output, step control) with buffers allocated once per run.

use crate::tableau::{Method, Tableau};

/// States combined at a time in [`combine`] and the error sums (one AVX register of `f64`).
const LANES: usize = 4;

/// `out[m] = base[m] + Σ (c h) k_j[m]` over the `(j, c)` of `terms`, in their order, with
/// `k_j = k[j n .. (j + 1) n]` and `n = out.len()` (`base` absent: from 0).
///
/// Each state's sum is the left-to-right sum of the axpy form (`out = base`, then
/// `out += (c h) k_j` term by term), so the results are the same to the bit; but the partial
/// sums of up to four states stay in registers instead of going through memory once per term
/// (the axpy form was a chain of store-to-load dependences, most of the stepper's own cost),
/// and in the lanes each term's `c h` is formed once for them.
#[inline(always)]
fn combine(out: &mut [f64], base: Option<&[f64]>, k: &[f64], terms: &[(usize, f64)], h: f64) {
    let n = out.len();
    if n < LANES {
        // A small system (the car's two states) is all chain: a stage's input waits for the
        // last stage's output, which the right-hand side stores state by state. Loaded back
        // one state at a time, each load can be forwarded from its store (a wide load across
        // several stores cannot, and waits for them to reach the cache: the likely cause, not
        // confirmed by counters, which this machine lacks, of what was measured). Lanes are for
        // larger systems, as before: the two states as one pair of lanes made the open-loop
        // benchmark 5 % slower (`skidpad bench`, 19.9 -> 20.9 us).
        for m in 0..n {
            let mut acc = base.map_or(0.0, |b| b[m]);
            for &(j, c) in terms {
                acc += c * h * k[j * n + m];
            }
            out[m] = acc;
        }
        return;
    }
    // Larger systems: four states at a time, the rest (1 to 3 states) together (the MCS
    // loop's ten states: 112.0 us against 113.5 us with the rest one at a time).
    let mut m0 = 0;
    while m0 < n {
        match n - m0 {
            1 => combine_lanes::<1>(out, base, k, terms, h, m0),
            2 => combine_lanes::<2>(out, base, k, terms, h, m0),
            3 => combine_lanes::<3>(out, base, k, terms, h, m0),
            _ => combine_lanes::<LANES>(out, base, k, terms, h, m0),
        }
        m0 += (n - m0).min(LANES);
    }
}

/// [`combine`] for the `W` states from `m0`.
#[inline(always)]
fn combine_lanes<const W: usize>(
    out: &mut [f64],
    base: Option<&[f64]>,
    k: &[f64],
    terms: &[(usize, f64)],
    h: f64,
    m0: usize,
) {
    let n = out.len();
    let mut acc = [0.0; W];
    if let Some(b) = base {
        acc.copy_from_slice(&b[m0..m0 + W]);
    }
    for &(j, c) in terms {
        let a = c * h;
        let kj = &k[j * n + m0..j * n + m0 + W];
        for l in 0..W {
            acc[l] += a * kj[l];
        }
    }
    out[m0..m0 + W].copy_from_slice(&acc);
}

/// Mutable state of the stepper.
#[derive(Debug)]
pub(crate) struct Stepper {
    pub tab: &'static Tableau,
    pub n: usize,
    pub t: f64,
    pub y: Vec<f64>,
    /// `k[i*n..(i+1)*n]` = stage `i`; `k[0]` holds `f(t, y)` (FSAL).
    pub k: Vec<f64>,
    pub h: f64,
    ynew: Vec<f64>,
    ystage: Vec<f64>,
    /// Dense output coefficients of the last accepted step (`ncont × n`).
    cont: Vec<f64>,
    ncont: usize,
    /// Whether `cont` is up to date for the last step.
    pub dense_ready: bool,
    pub t_old: f64,
    pub h_old: f64,
    y_old: Vec<f64>,
    pub rhs_evals: u64,
    pub accepted: u64,
    pub rejected: u64,
    rtol: f64,
    atol: f64,
    reject_last: bool,
}

/// Outcome of one attempted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum StepResult {
    Accepted,
    Rejected,
    NonFinite,
}

impl Stepper {
    pub fn new(method: Method, n: usize, t0: f64, y0: &[f64], rtol: f64, atol: f64) -> Self {
        let tab = Tableau::cached(method);
        let ncont = tab.ncont;
        Self {
            n,
            t: t0,
            y: y0.to_vec(),
            k: vec![0.0; tab.total * n],
            h: 0.0,
            ynew: vec![0.0; n],
            ystage: vec![0.0; n],
            cont: vec![0.0; ncont * n],
            ncont,
            dense_ready: false,
            t_old: t0,
            h_old: 0.0,
            y_old: y0.to_vec(),
            rhs_evals: 0,
            accepted: 0,
            rejected: 0,
            rtol,
            atol,
            reject_last: false,
            tab,
        }
    }

    #[inline]
    fn sk(&self, a: f64, b: f64) -> f64 {
        self.atol + self.rtol * a.abs().max(b.abs())
    }

    /// Evaluates `f(t, y)` into stage 0 (after a restart or at the start).
    pub fn init_derivative(&mut self, f: &mut impl FnMut(f64, &[f64], &mut [f64])) {
        let n = self.n;
        f(self.t, &self.y, &mut self.k[..n]);
        self.rhs_evals += 1;
    }

    /// Hairer's initial step-size guess.
    pub fn initial_step(
        &mut self,
        f: &mut impl FnMut(f64, &[f64], &mut [f64]),
        h_max: f64,
        dir: f64,
    ) -> f64 {
        let n = self.n;
        let order = self.tab.order;
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..n {
            let sk = self.atol + self.rtol * self.y[i].abs();
            dnf += (self.k[i] / sk).powi(2);
            dny += (self.y[i] / sk).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            (dny / dnf).sqrt() * 0.01
        };
        h = h.min(h_max);
        let mut f1 = vec![0.0; n];
        // Hairer's guess caps the step at 100 times its explicit-Euler probe. From a state at
        // rest (y = 0, the usual start of a manoeuvre) the probe is 1e-6 and the cap binds:
        // the first steps then crawl up from 1e-4 by the growth limit (three steps, 36
        // evaluations of DOP853, to reach 0.04 s). While the cap binds, probe again at the
        // capped step (one evaluation each, at most three more). A probe whose derivative is
        // not finite (the model blows up out there) ends the search with the step of the last
        // finite probe (the first probe's own step if it is the one); a failed step is then
        // quartered by the driver.
        let mut good = h;
        for _probe in 0..4 {
            for i in 0..n {
                self.ynew[i] = self.y[i] + dir * h * self.k[i];
            }
            f(self.t + dir * h, &self.ynew, &mut f1);
            self.rhs_evals += 1;
            let mut der2 = 0.0;
            for i in 0..n {
                let sk = self.atol + self.rtol * self.y[i].abs();
                der2 += ((f1[i] - self.k[i]) / sk).powi(2);
            }
            let der2 = der2.sqrt() / h;
            if !der2.is_finite() {
                return good;
            }
            good = h;
            let der12 = der2.max(dnf.sqrt());
            let h1 = if der12 <= 1e-15 {
                (1e-6_f64).max(h * 1e-3)
            } else {
                (0.01 / der12).powf(1.0 / order)
            };
            let next = (100.0 * h).min(h1).min(h_max);
            if next.is_nan() || next <= 0.0 {
                return good;
            }
            if next < 100.0 * h {
                return next;
            }
            h = next;
        }
        // Still capped after the last probe: its capped step.
        h
    }

    /// Attempts one step of size `self.h` (signed). On acceptance, advances `t`, `y` and
    /// stage 0, and proposes the next `h`; on rejection, shrinks `h`.
    pub fn step(&mut self, f: &mut impl FnMut(f64, &[f64], &mut [f64]), h_max: f64) -> StepResult {
        let n = self.n;
        let h = self.h;
        // Stages 1..s (stage 0 = f(t, y)).
        // Stages computed before the new solution (the FSAL stage follows it).
        let last = self.tab.fsal;
        for i in 1..last {
            combine(
                &mut self.ystage,
                Some(&self.y),
                &self.k,
                &self.tab.rows[i],
                h,
            );
            let (_, tail) = self.k.split_at_mut(i * n);
            f(self.t + self.tab.c[i] * h, &self.ystage, &mut tail[..n]);
        }
        self.rhs_evals += (last - 1) as u64;
        // New solution.
        // The non-zero weights (a filter on `b_j h != 0`, as before, would differ only for a
        // step of 0 or a subnormal one, which the driver never tries).
        combine(&mut self.ynew, Some(&self.y), &self.k, &self.tab.b_terms, h);
        let t_new = self.t + h;
        // f(t+h, y_new): DOPRI5's 7th stage (FSAL), DOP853's 13th stage.
        let fsal = self.tab.fsal;
        {
            let (head, tail) = self.k.split_at_mut(fsal * n);
            let _ = head;
            f(t_new, &self.ynew, &mut tail[..n]);
        }
        self.rhs_evals += 1;
        if !self
            .ynew
            .iter()
            .chain(&self.k[fsal * n..fsal * n + n])
            .all(|v| v.is_finite())
        {
            return StepResult::NonFinite;
        }
        // Error estimate.
        let err = match self.tab.method {
            Method::Dopri5 => {
                let mut e2 = 0.0;
                for m in 0..n {
                    let mut acc = 0.0;
                    for j in 0..7 {
                        acc += self.tab.er[j] * self.k[j * n + m];
                    }
                    e2 += (h * acc / self.sk(self.y[m], self.ynew[m])).powi(2);
                }
                (e2 / n as f64).sqrt()
            }
            Method::Dop853 => {
                let (mut err5, mut err3) = (0.0, 0.0);
                // The two error sums of a state, four states at a time in registers (each
                // state's sums in the order of the stages, as one state at a time would).
                let (er, e3w) = (&self.tab.er, &self.tab.e3);
                let mut m0 = 0;
                while m0 < n {
                    let (mut e5, mut e3) = ([0.0; LANES], [0.0; LANES]);
                    let w = if m0 + LANES <= n {
                        for j in 0..12 {
                            let kj = &self.k[j * n + m0..j * n + m0 + LANES];
                            let (c5, c3) = (er[j], e3w[j]);
                            for l in 0..LANES {
                                e5[l] += c5 * kj[l];
                                e3[l] += c3 * kj[l];
                            }
                        }
                        LANES
                    } else {
                        for j in 0..12 {
                            let kj = self.k[j * n + m0];
                            e5[0] += er[j] * kj;
                            e3[0] += e3w[j] * kj;
                        }
                        1
                    };
                    for l in 0..w {
                        let sk = self.sk(self.y[m0 + l], self.ynew[m0 + l]);
                        err5 += (e5[l] / sk).powi(2);
                        err3 += (e3[l] / sk).powi(2);
                    }
                    m0 += w;
                }
                let mut deno = err5 + 0.01 * err3;
                if deno <= 0.0 {
                    deno = 1.0;
                }
                h.abs() * err5 * (1.0 / (n as f64 * deno)).sqrt()
            }
        };
        if !err.is_finite() {
            return StepResult::NonFinite;
        }
        let fac = (0.9 * err.max(1e-10).powf(-self.tab.expo)).clamp(0.2, 10.0);
        if err <= 1.0 {
            // Accept: keep the old step for dense output.
            self.t_old = self.t;
            self.h_old = h;
            self.y_old.copy_from_slice(&self.y);
            self.y.copy_from_slice(&self.ynew);
            self.t = t_new;
            // Move f(t_new) into stage 0 but keep the step's stages for dense output: the
            // old stage 0 is saved in `cont` row 0 scratch first.
            self.dense_ready = false;
            self.accepted += 1;
            let fac = if self.reject_last { fac.min(1.0) } else { fac };
            self.reject_last = false;
            self.h = (h * fac).abs().min(h_max) * h.signum();
            StepResult::Accepted
        } else {
            self.rejected += 1;
            self.reject_last = true;
            self.h = h * fac.min(1.0);
            StepResult::Rejected
        }
    }

    /// Finishes an accepted step: computes the dense output (if `dense`) and moves
    /// `f(t, y)` into stage 0 for the next step.
    pub fn finish_step(&mut self, f: &mut impl FnMut(f64, &[f64], &mut [f64]), dense: bool) {
        if dense {
            self.compute_dense(f);
        }
        let n = self.n;
        let fsal = self.tab.fsal;
        self.k.copy_within(fsal * n..fsal * n + n, 0);
    }

    fn compute_dense(&mut self, f: &mut impl FnMut(f64, &[f64], &mut [f64])) {
        let n = self.n;
        let h = self.h_old;
        let fsal = self.tab.fsal;
        if self.tab.method == Method::Dop853 {
            // Three extra stages 13..15 at the old step (axpy form over the non-zero a_ij).
            for i in 13..16 {
                combine(
                    &mut self.ystage,
                    Some(&self.y_old),
                    &self.k,
                    &self.tab.rows[i],
                    h,
                );
                let (_, tail) = self.k.split_at_mut(i * n);
                f(self.t_old + self.tab.c[i] * h, &self.ystage, &mut tail[..n]);
            }
            self.rhs_evals += 3;
        }
        for m in 0..n {
            let y0 = self.y_old[m];
            let ydiff = self.y[m] - y0;
            let bspl = h * self.k[m] - ydiff;
            self.cont[m] = y0;
            self.cont[n + m] = ydiff;
            self.cont[2 * n + m] = bspl;
            self.cont[3 * n + m] = ydiff - h * self.k[fsal * n + m] - bspl;
        }
        for (r, row) in self.tab.d_terms.iter().enumerate() {
            combine(
                &mut self.cont[(4 + r) * n..(5 + r) * n],
                None,
                &self.k,
                row,
                h,
            );
        }
        self.dense_ready = true;
    }

    /// Ensures the dense output of the last accepted step exists (before `finish_step`).
    pub fn ensure_dense(&mut self, f: &mut impl FnMut(f64, &[f64], &mut [f64])) {
        if !self.dense_ready {
            self.compute_dense(f);
        }
    }

    /// Dense output at `t` within the last accepted step (Hairer's CONTD5 / CONTD8).
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        let n = self.n;
        let s = (t - self.t_old) / self.h_old;
        let s1 = 1.0 - s;
        let c = &self.cont;
        for m in 0..n {
            let inner = if self.ncont == 5 {
                c[3 * n + m] + s1 * c[4 * n + m]
            } else {
                let conpar =
                    c[4 * n + m] + s * (c[5 * n + m] + s1 * (c[6 * n + m] + s * c[7 * n + m]));
                c[3 * n + m] + s1 * conpar
            };
            out[m] = c[m] + s * (c[n + m] + s1 * (c[2 * n + m] + s * inner));
        }
    }
}
