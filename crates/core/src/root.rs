//! One bracketing root finder for every "where does this function cross zero" question of the
//! engines: test functions along a branch, event functions along a trajectory.
//!
//! Illinois iteration (modified regula falsi): superlinear like the secant method, but the
//! root stays bracketed, so it cannot diverge. Written here rather than taken from a crate
//! because the callers' function evaluations are fallible and expensive (a corrector solve or
//! a dense-output interpolation), and each caller has its own notion of "narrow enough".

/// The result of [`illinois`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Root {
    /// The function vanished at `x`, or the bracket around `x` became narrow enough.
    Located {
        /// The root (the last point evaluated).
        x: f64,
        /// Function evaluations spent.
        iterations: usize,
    },
    /// The iteration budget ran out first; the root lies in `[lo, hi]` (in either order) and
    /// `x` is the last point evaluated.
    Bracketed {
        /// Last point evaluated.
        x: f64,
        /// One end of the bracket.
        lo: f64,
        /// The other end.
        hi: f64,
        /// Function evaluations spent.
        iterations: usize,
    },
}

impl Root {
    /// The best estimate of the root, located or not.
    pub fn x(&self) -> f64 {
        match *self {
            Root::Located { x, .. } | Root::Bracketed { x, .. } => x,
        }
    }

    /// Function evaluations spent.
    pub fn iterations(&self) -> usize {
        match *self {
            Root::Located { iterations, .. } | Root::Bracketed { iterations, .. } => iterations,
        }
    }

    /// Whether the root was located (not only bracketed).
    pub fn is_located(&self) -> bool {
        matches!(self, Root::Located { .. })
    }
}

/// Finds a zero of `f` between `a` and `b`, where `f(a) = fa` and `f(b) = fb` have opposite
/// signs (or one is zero).
///
/// `narrow(width, x)` tells when a bracket of `width` around the last point `x` is narrow
/// enough; it is checked on the bracket before and after each update. An error of `f` ends the
/// search and is returned.
pub fn illinois<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    (a, b): (f64, f64),
    (fa, fb): (f64, f64),
    narrow: impl Fn(f64, f64) -> bool,
    max_iter: usize,
) -> Result<Root, E> {
    let (mut xa, mut fa, mut xb, mut fb) = (a, fa, b, fb);
    let mut side = 0i32;
    let mut x = b;
    for it in 0..max_iter {
        x = if fb != fa {
            xb - fb * (xb - xa) / (fb - fa)
        } else {
            0.5 * (xa + xb)
        };
        let fx = f(x)?;
        if fx == 0.0 || narrow((xb - xa).abs(), x) {
            return Ok(Root::Located {
                x,
                iterations: it + 1,
            });
        }
        if (fx > 0.0) == (fb > 0.0) {
            xb = x;
            fb = fx;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            xa = x;
            fa = fx;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
        if narrow((xb - xa).abs(), x) {
            return Ok(Root::Located {
                x,
                iterations: it + 1,
            });
        }
    }
    Ok(Root::Bracketed {
        x,
        lo: xa,
        hi: xb,
        iterations: max_iter,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_cube_root_of_two_to_round_off() {
        let r = illinois::<()>(
            |x| Ok(x * x * x - 2.0),
            (0.0, 2.0),
            (-2.0, 6.0),
            |w, x| w <= 4.0 * f64::EPSILON * x.abs(),
            100,
        )
        .unwrap();
        assert!(r.is_located());
        assert!((r.x() - 2f64.cbrt()).abs() <= 4e-16, "{r:?}");
        assert!(r.iterations() < 20, "{r:?}");
    }

    #[test]
    fn a_budget_too_small_reports_the_bracket() {
        let r = illinois::<()>(
            |x| Ok(x.tanh()),
            (-1.0, 3.0),
            ((-1f64).tanh(), 3f64.tanh()),
            |w, _| w < 1e-300,
            2,
        )
        .unwrap();
        match r {
            Root::Bracketed { lo, hi, .. } => assert!(lo.min(hi) <= 0.0 && lo.max(hi) >= 0.0),
            _ => panic!("{r:?}"),
        }
    }

    #[test]
    fn errors_of_the_function_end_the_search() {
        // The first secant point is 0.6 (f < 0); the next lies in (0.6, 1), where f fails.
        let f = |x: f64| {
            if x > 0.61 {
                Err("boom")
            } else {
                Ok(x * x * x - 0.6)
            }
        };
        let r = illinois(f, (-1.0, 1.0), (-1.6, 0.4), |_, _| false, 50);
        assert_eq!(r, Err("boom"));
    }
}
