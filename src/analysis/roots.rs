//! Scalar root finding and 1-D optimisation used to refine grid crossings and peaks.

/// Brent's method (R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973, ch. 4):
/// a zero of `f` in `[a, b]` given `f(a)`, `f(b)` of opposite signs (or one of them zero).
/// Terminates when the bracket is below `2·(4ε|x| + tol_abs)`. Returns `None` when the end
/// values do not bracket or `f` is not finite.
pub(crate) fn brent_zero(
    f: &dyn Fn(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
    tol_abs: f64,
) -> Option<f64> {
    if !(fa.is_finite() && fb.is_finite()) || fa * fb > 0.0 {
        return None;
    }
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    let eps = f64::EPSILON;
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * eps * b.abs() + 0.5 * tol_abs;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Some(b);
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            // Interpolation: secant or inverse quadratic.
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b);
        if !fb.is_finite() {
            return None;
        }
    }
    Some(b)
}

/// Golden-section search for a maximum of `f` on `[a, b]`; returns `(x, f(x))` of the best point
/// seen. Stops when the bracket is below `4ε·|x|` (relative) or after 200 steps.
pub(crate) fn golden_max(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let mut f1 = f(x1);
    let mut f2 = f(x2);
    let mut best = if f1 >= f2 { (x1, f1) } else { (x2, f2) };
    for _ in 0..200 {
        if (b - a).abs() <= 4.0 * f64::EPSILON * (a.abs() + b.abs()) {
            break;
        }
        if f1 >= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = f(x2);
        }
        for (x, fx) in [(x1, f1), (x2, f2)] {
            if fx > best.1 {
                best = (x, fx);
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn brent_finds_cube_root_of_two() {
        let f = |x: f64| x * x * x - 2.0;
        let r = brent_zero(&f, 0.0, 2.0, f(0.0), f(2.0), 0.0).unwrap();
        let want = 2f64.cbrt();
        let tol = 8.0 * f64::EPSILON * want;
        assert!(
            (r - want).abs() <= tol,
            "root {r}, expected {want}, tol {tol:e}"
        );
    }
    #[test]
    fn golden_finds_parabola_peak() {
        let f = |x: f64| -(x - 0.3).powi(2);
        let (x, _) = golden_max(&f, -1.0, 2.0);
        // A flat maximum is only located to about sqrt(ε) relative.
        let tol = 4.0 * f64::EPSILON.sqrt();
        assert!(
            (x - 0.3).abs() <= tol,
            "argmax {x}, expected 0.3, tol {tol:e}"
        );
    }
}
