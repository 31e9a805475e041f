//! `sin(C·atan(w))` in one step: [`SinCAtanTable`] (the fit, the range, the caches) and
//! [`sin_c_atan_f64`].

use super::{atan_f64, sin_f64, table_eval, TABLE_HALF, TABLE_MAX, TABLE_MIN};
use std::cell::{Cell, RefCell};
use std::sync::{Arc, RwLock};

/// Intervals of the table: `atan_f64`'s.
const ROWS: usize = 192;
const _: () = assert!(
    ROWS == super::ATAN_TABLE.len()
        && (TABLE_MAX.to_bits() >> 48) - (TABLE_MIN.to_bits() >> 48) == ROWS as u64
);
/// Chebyshev nodes per interval (more than the degree needs: the fit also averages the
/// reference's own rounding, about half an ulp at each node).
const NODES: usize = 64;
/// The largest shape factor with a table: with `C ≤ 2`, `C·atan|w| < π` and `g` keeps the
/// sign of `w` (no zero inside the range, where a relative error would be unbounded).
pub const C_MAX: f64 = 2.0;
/// Tables kept by the process (15 KB each).
pub const CACHE_SIZE: usize = 64;

/// `g(w) = sin(C·atan(w))`, the Magic Formula's outer part, as one function: a table built
/// once for each shape factor `C` on `atan_f64`'s own intervals, so that the tyre's chain
/// `atan` → `atan` → `sin` becomes `atan` → this: one table polynomial instead of a
/// polynomial, a product and a reduced `sin` one after the other. (Written here: no crate
/// evaluates this composition, and the gain is the shorter chain. The MCS sweep's run:
/// 140.2–145.8 µs → 119.2–125.2 µs, `docs/performance.md`, session 13.)
///
/// For `2⁻⁶ ≤ |w| < 2⁶` and `0 < C ≤ 2` (a lateral Magic Formula's shape factor is about
/// 1.3; with `C ≤ 2`, `C·atan|w| < π` and `g` has no zero inside the range, where a relative
/// error could not be bounded): on each of the 192 intervals about a midpoint `c`,
/// `g(c + t) = H + (L + t Q(t))` with `Q` of degree 7, the shape of `atan_f64`'s rows. `H` is
/// the reference `sin(p) + cos(p)·p_lo` at `p + p_lo = C·atan(c)` (musl's `atan`, `sin`,
/// `cos` from the `libm` crate, the same on every platform; the product's rounding carried); `L` and `Q` are the Chebyshev series, to
/// degree 8, of the interpolant of `g − H` at 64 nodes (more than the degree needs: the
/// series also averages the reference's own rounding at the nodes, `H`'s included, which is
/// what `L` corrects). Elsewhere — small or huge `|w|`, NaN, `C` outside `(0, 2]` — it is the
/// composition `sin_f64(atan_f64(w)·C)`, as before.
///
/// A table is built the first time its `C` is used in a process (0.46 ms on the 2-core
/// machine) and kept in a cache of [`CACHE_SIZE`] tables shared by the threads, each thread
/// keeping its last four at hand; a table pushed out is built again, identically, when its `C`
/// comes back, so a value never depends on what was evaluated before.
///
/// The table of one shape factor holds, per interval, `[H, L, q₀ … q₇]`.
#[derive(Debug)]
pub struct SinCAtanTable {
    c: f64,
    rows: Box<[[f64; 10]; ROWS]>,
}

/// The reference `sin(C·atan(x))`: the product's rounding error carried as `p_lo`; musl's
/// `atan`, `sin` and `cos` (the `libm` crate), so that a table has the same bits on every
/// platform.
fn reference(c: f64, x: f64) -> f64 {
    let th = libm::atan(x);
    let p = c * th;
    let p_lo = c.mul_add(th, -p);
    libm::sin(p) + libm::cos(p) * p_lo
}

/// `d/dx sin(C·atan(x)) = C cos(C·atan x)/(1 + x²)` (to carry a node's value a rounding
/// away).
fn derivative(c: f64, x: f64) -> f64 {
    c * libm::cos(c * libm::atan(x)) / (1.0 + x * x)
}

impl SinCAtanTable {
    /// The table for shape factor `c` (`None` outside `0 < c ≤ C_MAX` or not finite).
    pub fn new(c: f64) -> Option<Self> {
        if !(c > 0.0 && c <= C_MAX) {
            return None;
        }
        let mut rows = Box::new([[0.0; 10]; ROWS]);
        let key0 = TABLE_MIN.to_bits() >> 48;
        // Chebyshev nodes on [−1, 1].
        let s: [f64; NODES] =
            std::array::from_fn(|k| (std::f64::consts::PI * (k as f64 + 0.5) / NODES as f64).cos());
        for (i, row) in rows.iter_mut().enumerate() {
            let lo = f64::from_bits((key0 + i as u64) << 48);
            let mid = f64::from_bits(((key0 + i as u64) << 48) | TABLE_HALF);
            // The half-width, a power of two.
            let h = mid - lo;
            let g0 = reference(c, mid);
            // r(σ) = g(mid + h σ) − g(mid) at the nodes.
            let mut a = [0.0; 9];
            for &sk in &s {
                // The node rounds to x; r is carried from x to the exact node by r′ (the
                // discrete orthogonality below holds at the exact nodes only: at the rounded
                // ones the fit picked up coefficients of 10⁻¹⁵ where the function has none).
                let x = mid + h * sk;
                let dx = h * sk - (x - mid);
                let r = (reference(c, x) - g0) + derivative(c, x) * dx;
                // Σ r T_j(σ_k): T_j by the recurrence at the node.
                let sigma = sk;
                let (mut t0, mut t1) = (1.0, sigma);
                a[0] += r;
                a[1] += r * t1;
                for aj in a.iter_mut().skip(2) {
                    let t2 = 2.0 * sigma * t1 - t0;
                    *aj += r * t2;
                    (t0, t1) = (t1, t2);
                }
            }
            for (j, aj) in a.iter_mut().enumerate() {
                *aj *= if j == 0 { 1.0 } else { 2.0 } / NODES as f64;
            }
            // Σ a_j T_j(σ) in powers of σ (T_j's coefficients by the same recurrence).
            let mut mono = [0.0; 9];
            let (mut tm1, mut tj) = ([0.0; 9], [0.0; 9]);
            tj[0] = 1.0;
            for (j, &aj) in a.iter().enumerate() {
                if j == 1 {
                    tm1 = tj;
                    tj = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
                } else if j >= 2 {
                    let mut next = [0.0; 9];
                    for k in 0..9 {
                        next[k] = -tm1[k] + if k > 0 { 2.0 * tj[k - 1] } else { 0.0 };
                    }
                    tm1 = tj;
                    tj = next;
                }
                for k in 0..9 {
                    mono[k] += aj * tj[k];
                }
            }
            // In powers of t = h σ (h a power of two: exact). The constant is the fit's r at
            // the midpoint: the reference's error at the midpoint, which every r shares, less
            // the average of the others' — g(c) = H + L with H the reference's g(mid).
            row[0] = g0;
            row[1] = mono[0];
            let mut scale = 1.0;
            for k in 1..9 {
                scale /= h;
                row[k + 1] = mono[k] * scale;
            }
        }
        Some(Self { c, rows })
    }

    /// The shape factor.
    pub fn c(&self) -> f64 {
        self.c
    }

    /// `sin(C·atan(w))`.
    #[inline(always)]
    pub fn eval(&self, w: f64) -> f64 {
        let a = w.abs();
        if !(TABLE_MIN..TABLE_MAX).contains(&a) {
            return sin_f64(atan_f64(w) * self.c);
        }
        // g is odd: w's sign bit is the value's (g > 0 for w > 0 with C <= 2).
        // SAFETY: TABLE_MIN <= a < TABLE_MAX, checked above.
        unsafe { table_eval(&self.rows, a, w) }
    }
}

/// The process's tables, oldest first.
static CACHE: RwLock<Vec<Arc<SinCAtanTable>>> = RwLock::new(Vec::new());

thread_local! {
    /// This thread's last tables, the last used first (a car's two axles, and the axles of a
    /// controller's design car): their shape factors' bits and pointers to them, read on every
    /// call (a copy of eight words, beside the argument's chain, so that the table's
    /// polynomial inlines into the caller)...
    static RECENT: Cell<[(u64, *const SinCAtanTable); SLOTS]> = const { Cell::new(EMPTY) };
    /// ... and the tables themselves, kept alive here while `RECENT` points to them (touched
    /// on a miss only).
    static HELD: RefCell<Held> = const { RefCell::new(Held([None, None, None, None])) };
}

/// Tables at hand per thread.
const SLOTS: usize = 4;

/// No table: a null pointer (never read) in every slot.
const EMPTY: [(u64, *const SinCAtanTable); SLOTS] = [(0, std::ptr::null()); SLOTS];

/// The tables `RECENT` points to. Dropped with the thread, it empties `RECENT` first (which
/// has no destructor and outlives it), so that a late call takes the slow path instead of
/// following a pointer to a freed table.
struct Held([Option<Arc<SinCAtanTable>>; SLOTS]);

impl Drop for Held {
    fn drop(&mut self) {
        let _ = RECENT.try_with(|r| r.set(EMPTY));
    }
}

/// The table for `c` from the cache, built and cached if missing (`None` where there is none:
/// see [`SinCAtanTable::new`]).
fn shared_table(c: f64) -> Option<Arc<SinCAtanTable>> {
    if let Ok(cache) = CACHE.read() {
        if let Some(t) = cache.iter().find(|t| t.c.to_bits() == c.to_bits()) {
            return Some(t.clone());
        }
    }
    let t = Arc::new(SinCAtanTable::new(c)?);
    if let Ok(mut cache) = CACHE.write() {
        if let Some(old) = cache.iter().find(|o| o.c.to_bits() == c.to_bits()) {
            return Some(old.clone());
        }
        if cache.len() >= CACHE_SIZE {
            cache.remove(0);
        }
        cache.push(t.clone());
    }
    Some(t)
}

/// `sin(c·atan(w))` for `f64` (see the module docs): the table for `c`, else the composition.
#[inline(always)]
pub fn sin_c_atan_f64(w: f64, c: f64) -> f64 {
    // No table for this C (beside the argument's chain, like the lookup).
    if !(c > 0.0 && c <= C_MAX) {
        return sin_f64(atan_f64(w) * c);
    }
    let key = c.to_bits();
    let recent = RECENT.with(Cell::get);
    let mut table = std::ptr::null();
    for (k, t) in recent {
        if k == key {
            table = t;
        }
    }
    if table.is_null() {
        return sin_c_atan_slow(w, c);
    }
    // SAFETY: a non-null pointer in `RECENT` points to the table that the same slot of `HELD`
    // keeps alive: both change together, in `sin_c_atan_slow`, on this thread only (nothing
    // between the read above and this use runs it), and `HELD`'s drop empties `RECENT`.
    unsafe { &*table }.eval(w)
}

/// The miss of [`sin_c_atan_f64`]: the table from the shared cache into this thread's.
#[cold]
#[inline(never)]
fn sin_c_atan_slow(w: f64, c: f64) -> f64 {
    let Some(t) = shared_table(c) else {
        return sin_f64(atan_f64(w) * c);
    };
    let v = t.eval(w);
    // During the thread's teardown `HELD` may be gone: then the table is used this once.
    let _ = HELD.try_with(|held| {
        let mut held = held.borrow_mut();
        // Every slot moves down one; the last one's table is let go.
        let mut recent = RECENT.with(Cell::get);
        recent.rotate_right(1);
        recent[0] = (c.to_bits(), Arc::as_ptr(&t));
        held.0.rotate_right(1);
        held.0[0] = Some(t);
        RECENT.with(|r| r.set(recent));
    });
    v
}

/// The largest error of [`sin_c_atan_f64`] found by [`sin_c_atan_accuracy`] for one `C`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SinCAtanWorst {
    /// The shape factor.
    pub c: f64,
    /// The largest distance from the reference, in ulps of the reference.
    pub max_ulps: f64,
    /// Where it occurred.
    pub at: f64,
    /// The largest error in units of what rounding `atan` alone (half an ulp of `θ`, which any
    /// evaluation through `θ = atan w` carries, the reference too) and the result (one ulp)
    /// account for: `|g − ref| / (ulp(ref) + ½ C |cos Cθ| ulp(θ))`. A distance of several
    /// ulps where `g` is small beside `∂g/∂θ` (`C` near 2, large `w`) is that conditioning, not
    /// the table.
    pub max_conditioned: f64,
    /// Where that occurred.
    pub at_conditioned: f64,
}

/// The spacing of doubles at `|x|` (above it).
fn ulp(x: f64) -> f64 {
    let a = x.abs();
    f64::from_bits(a.to_bits() + 1) - a
}

/// How far [`sin_c_atan_f64`] is from the reference `sin(p) + cos(p)·p_lo` at `p + p_lo =
/// C·atan(w)` (musl's functions from the `libm` crate, the product's rounding carried) for shape factor
/// `c`, over `n` arguments from `seed` (half log-uniform in magnitude over `2⁻⁸ … 2⁸`, past
/// both ends of the table, a quarter uniform on `[−8, 8]`, a quarter random bit patterns) and
/// the 64 doubles on either side of every interval's edge.
pub fn sin_c_atan_accuracy(n: u64, seed: u64, c: f64) -> SinCAtanWorst {
    let mut worst = SinCAtanWorst {
        c,
        max_ulps: 0.0,
        at: 0.0,
        max_conditioned: 0.0,
        at_conditioned: 0.0,
    };
    let mut check = |w: f64| {
        let g = sin_c_atan_f64(w, c);
        let r = reference(c, w);
        let e = super::ulps(g, r);
        let th = libm::atan(w);
        let scale = ulp(r) + 0.5 * c * libm::cos(c * th).abs() * ulp(th);
        let k = if g == r || (g.is_nan() && r.is_nan()) {
            0.0
        } else {
            (g - r).abs() / scale
        };
        if e.is_nan() || e > worst.max_ulps {
            (worst.max_ulps, worst.at) = (e, w);
        }
        if k.is_nan() || k > worst.max_conditioned {
            (worst.max_conditioned, worst.at_conditioned) = (k, w);
        }
    };
    let mut state = seed | 1;
    for j in 0..n {
        let (r, unit) = super::next_random(&mut state);
        let sign = if r & 1 == 0 { 1.0 } else { -1.0 };
        let w = match j % 4 {
            0 | 1 => sign * (unit * 16.0 - 8.0).exp2(),
            2 => (unit - 0.5) * 16.0,
            _ => f64::from_bits(r),
        };
        check(w);
    }
    for k in 0..=ROWS {
        let edge = TABLE_MIN * (1.0 + (k % 16) as f64 / 16.0) * ((k / 16) as f64).exp2();
        let (mut up, mut down) = (edge, edge);
        for _ in 0..64 {
            for w in [up, -up, down, -down] {
                check(w);
            }
            up = f64::from_bits(up.to_bits() + 1);
            down = f64::from_bits(down.to_bits() - 1);
        }
    }
    worst
}
