//! The first Lyapunov coefficient of a Hopf point (Kuznetsov, *Elements of Applied Bifurcation
//! Theory*, Eq. (3.20); the convention of MATCONT, with `⟨q, q⟩ = 1`, `⟨p, q⟩ = 1`):
//!
//! ```text
//! l₁ = 1/(2ω) Re[ ⟨p, C(q,q,q̄)⟩ − 2⟨p, B(q, A⁻¹B(q,q̄))⟩ + ⟨p, B(q̄, (2iω − A)⁻¹B(q,q))⟩ ]
//! ```
//!
//! `l₁ < 0`: supercritical (a stable cycle is born), `l₁ > 0`: subcritical. `B` and `C` are the
//! second and third derivatives of `F` in `x`, by hyper-dual and hyper-hyper-dual numbers.

use num_dual::HyperHyperDual64;
use skidpad_core::linalg::{state_block, Lu};
use skidpad_core::{Evaluator, System};

type C = (f64, f64);

/// Solves the complex system `(X + iY) u = b` through its real form.
fn csolve(x: &[f64], y: &[f64], n: usize, br: &[f64], bi: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
    let m = 2 * n;
    let mut a = vec![0.0; m * m];
    for i in 0..n {
        for j in 0..n {
            a[i * m + j] = x[i * n + j];
            a[i * m + n + j] = -y[i * n + j];
            a[(n + i) * m + j] = y[i * n + j];
            a[(n + i) * m + n + j] = x[i * n + j];
        }
    }
    let mut rhs = br.to_vec();
    rhs.extend_from_slice(bi);
    let s = Lu::new(a, m).solve(&rhs)?;
    Some((s[..n].to_vec(), s[n..].to_vec()))
}

/// A null vector of `X + iY` (rank n − 1): one row at a time is replaced by a normalisation.
fn cnull(x: &[f64], y: &[f64], n: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    let mut best: Option<(f64, Vec<f64>, Vec<f64>)> = None;
    for k in (0..n).rev() {
        let (mut xx, mut yy) = (x.to_vec(), y.to_vec());
        for j in 0..n {
            xx[k * n + j] = if j == k { 1.0 } else { 0.0 };
            yy[k * n + j] = 0.0;
        }
        let mut br = vec![0.0; n];
        br[k] = 1.0;
        let Some((ur, ui)) = csolve(&xx, &yy, n, &br, &vec![0.0; n]) else {
            continue;
        };
        // residual of the original system
        let mut res = 0.0_f64;
        for i in 0..n {
            let (mut rr, mut ri) = (0.0, 0.0);
            for j in 0..n {
                rr += x[i * n + j] * ur[j] - y[i * n + j] * ui[j];
                ri += x[i * n + j] * ui[j] + y[i * n + j] * ur[j];
            }
            res = res.max(rr.hypot(ri));
        }
        let nrm = ur.iter().chain(&ui).map(|v| v * v).sum::<f64>().sqrt();
        let rel = res / nrm.max(f64::MIN_POSITIVE);
        if best.as_ref().is_none_or(|b| rel < b.0) {
            best = Some((rel, ur, ui));
        }
    }
    let (rel, ur, ui) = best?;
    (rel < 1e-6).then_some((ur, ui))
}

fn inner(p: (&[f64], &[f64]), v: (&[f64], &[f64])) -> C {
    // ⟨p, v⟩ = Σ conj(p) v
    let (mut re, mut im) = (0.0, 0.0);
    for i in 0..p.0.len() {
        re += p.0[i] * v.0[i] + p.1[i] * v.1[i];
        im += p.0[i] * v.1[i] - p.1[i] * v.0[i];
    }
    (re, im)
}

/// First Lyapunov coefficient at the Hopf point `z = (x, p)` with frequency `omega`; `None`
/// when the eigenvectors or the linear solves fail.
pub fn first_lyapunov<M: System>(ev: &mut Evaluator<'_, M>, z: &[f64], omega: f64) -> Option<f64> {
    let n = ev.n();
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * (n + 1)];
    ev.f_jac(z, &mut f, &mut jac);
    let a = state_block(&jac, n);
    let mut eye = vec![0.0; n * n];
    for i in 0..n {
        eye[i * n + i] = 1.0;
    }
    let scaled = |k: f64| eye.iter().map(|v| v * k).collect::<Vec<f64>>();
    let at = skidpad_core::linalg::transpose(&a, n);
    // A q = iω q  and  Aᵀ p = −iω p.
    let (mut qr, mut qi) = cnull(&a, &scaled(-omega), n)?;
    let (mut pr, mut pi) = cnull(&at, &scaled(omega), n)?;
    let nq = qr.iter().chain(&qi).map(|v| v * v).sum::<f64>().sqrt();
    qr.iter_mut().chain(qi.iter_mut()).for_each(|v| *v /= nq);
    // scale p by λ = 1/conj(⟨p, q⟩) so that ⟨p, q⟩ = 1
    let (sr, si) = inner((&pr, &pi), (&qr, &qi));
    let d = sr * sr + si * si;
    let (lr, li) = (sr / d, si / d); // 1/conj(s) = s/|s|²
    for i in 0..n {
        let (x, y) = (pr[i], pi[i]);
        pr[i] = lr * x - li * y;
        pi[i] = lr * y + li * x;
    }
    let ext = |v: &[f64]| {
        let mut e = v.to_vec();
        e.push(0.0);
        e
    };
    let mut b = |u: &[f64], v: &[f64]| {
        let mut out = vec![0.0; n];
        ev.d2(z, &ext(u), &ext(v), &mut out);
        out
    };
    // B(q, q̄) (real) and B(q, q) (complex)
    let (baa, bbb, bab) = (b(&qr, &qr), b(&qi, &qi), b(&qr, &qi));
    let h11: Vec<f64> = (0..n).map(|i| baa[i] + bbb[i]).collect();
    let h20r: Vec<f64> = (0..n).map(|i| baa[i] - bbb[i]).collect();
    let h20i: Vec<f64> = (0..n).map(|i| 2.0 * bab[i]).collect();
    let r1 = Lu::new(a.clone(), n).solve(&h11)?;
    let neg_a: Vec<f64> = a.iter().map(|v| -v).collect();
    let (r2r, r2i) = csolve(&neg_a, &scaled(2.0 * omega), n, &h20r, &h20i)?;
    // B(q, r1) with r1 real
    let (b1r, b1i) = (b(&qr, &r1), b(&qi, &r1));
    // B(q̄, r2), q̄ = a − ib, r2 = c + id: B(a,c) + B(b,d) + i(B(a,d) − B(b,c))
    let (bac, bbd, bad, bbc) = (b(&qr, &r2r), b(&qi, &r2i), b(&qr, &r2i), b(&qi, &r2r));
    let b2r: Vec<f64> = (0..n).map(|i| bac[i] + bbd[i]).collect();
    let b2i: Vec<f64> = (0..n).map(|i| bad[i] - bbc[i]).collect();
    // C(q, q, q̄) = [T(a,a,a) + T(a,b,b)] + i [T(a,a,b) + T(b,b,b)]
    let mut t = |u: &[f64], v: &[f64], w: &[f64]| third(ev, z, u, v, w);
    let (taaa, tabb, taab, tbbb) = (
        t(&qr, &qr, &qr),
        t(&qr, &qi, &qi),
        t(&qr, &qr, &qi),
        t(&qi, &qi, &qi),
    );
    let cr: Vec<f64> = (0..n).map(|i| taaa[i] + tabb[i]).collect();
    let ci: Vec<f64> = (0..n).map(|i| taab[i] + tbbb[i]).collect();
    let p = (&pr[..], &pi[..]);
    let c1 = inner(p, (&cr, &ci));
    let c2 = inner(p, (&b1r, &b1i));
    let c3 = inner(p, (&b2r, &b2i));
    let l1 = (c1.0 - 2.0 * c2.0 + c3.0) / (2.0 * omega);
    l1.is_finite().then_some(l1)
}

/// Third directional derivative `D³F[u, v, w]` in the state, by hyper-hyper-dual numbers.
fn third<M: System>(
    ev: &mut Evaluator<'_, M>,
    z: &[f64],
    u: &[f64],
    v: &[f64],
    w: &[f64],
) -> Vec<f64> {
    let n = ev.n();
    let sys = ev.system();
    let params = ev.params_at(z[n]);
    let x: Vec<HyperHyperDual64> = (0..n)
        .map(|i| HyperHyperDual64::new(z[i], u[i], v[i], w[i], 0.0, 0.0, 0.0, 0.0))
        .collect();
    let p: Vec<HyperHyperDual64> = params.iter().map(|&q| HyperHyperDual64::from(q)).collect();
    let mut f = vec![HyperHyperDual64::from(0.0); n];
    sys.rhs(&x, &p, &mut f);
    ev.counts.second_derivative_evals += 1;
    f.iter().map(|d| d.eps1eps2eps3).collect()
}

/// The speed at which the critical pair crosses the imaginary axis at the Hopf point
/// `z = (x, p)` with frequency `omega`: `d Re λ / dp` along the branch whose unit tangent is
/// `tangent` (`(ẋ, ṗ)`, length `n + 1`). With `A q = iω q`, `Aᵀ p = −iω p`, `⟨p, q⟩ = 1`,
/// `λ' = ⟨p, A' q⟩` where `A' q = D²F(z)[(q, 0), tangent]` (exact by hyper-duals). `None` when
/// the eigenvectors cannot be computed or the branch is vertical there (`ṗ = 0`).
pub fn hopf_transversality<M: System>(
    ev: &mut Evaluator<'_, M>,
    z: &[f64],
    omega: f64,
    tangent: &[f64],
) -> Option<f64> {
    let n = ev.n();
    if tangent.len() != n + 1 || tangent[n] == 0.0 {
        return None;
    }
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * (n + 1)];
    ev.f_jac(z, &mut f, &mut jac);
    let a = state_block(&jac, n);
    let mut shift = vec![0.0; n * n];
    for i in 0..n {
        shift[i * n + i] = -omega;
    }
    let (qr, qi) = cnull(&a, &shift, n)?;
    let at = skidpad_core::linalg::transpose(&a, n);
    shift.iter_mut().for_each(|v| *v = -*v);
    let (pr, pi) = cnull(&at, &shift, n)?;
    let ext = |v: &[f64]| {
        let mut e = v.to_vec();
        e.push(0.0);
        e
    };
    let (mut dr, mut di) = (vec![0.0; n], vec![0.0; n]);
    ev.d2(z, &ext(&qr), tangent, &mut dr);
    ev.d2(z, &ext(&qi), tangent, &mut di);
    let num = inner((&pr, &pi), (&dr, &di));
    let den = inner((&pr, &pi), (&qr, &qi));
    // Re(num / den)
    let d2 = den.0 * den.0 + den.1 * den.1;
    let re = (num.0 * den.0 + num.1 * den.1) / d2;
    let v = re / tangent[n];
    v.is_finite().then_some(v)
}
