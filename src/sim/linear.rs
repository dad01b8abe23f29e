//! Frequency response of the 1-DOF carbody with the ideal active law (thesis eq 2.2.6), the exact
//! reference for the simulator when no nonlinearity is engaged.
//!
//! (M + K₁) Ÿ_c + K₂ Ẏ_c + C (Ẏ_c − Ẏ_t) + K (Y_c − Y_t) = 0, so with D(s) = (M+K₁)s² + (K₂+C)s + K:
//! Y_c/Y_t = (Cs + K)/D, Ÿ_c/Y_t = s²(Cs + K)/D, stroke (Y_t − Y_c)/Y_t = ((M+K₁)s² + K₂ s)/D.
//! The passive case is K₁ = K₂ = 0.

/// A complex number as (re, im).
pub type Complex = (f64, f64);

fn mul(a: Complex, b: Complex) -> Complex {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}
fn div(a: Complex, b: Complex) -> Complex {
    let d = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
}

/// Responses of carbody acceleration and stroke to truck displacement at `omega` (rad/s), for
/// mass `m` (kg), stiffness `k` (N/m), damping `c` (N·s/m) and ideal-active gains `k1` (kg), `k2`
/// (N·s/m).
pub fn ideal_active_response(
    m: f64,
    k: f64,
    c: f64,
    k1: f64,
    k2: f64,
    omega: f64,
) -> (Complex, Complex) {
    let s: Complex = (0.0, omega);
    let s2 = mul(s, s);
    let den = (-(m + k1) * omega * omega + k, (k2 + c) * omega);
    let num_c = (k, c * omega);
    let acc = div(mul(s2, num_c), den);
    let stroke = div(((m + k1) * s2.0, k2 * omega), den);
    (acc, stroke)
}

/// |z|².
pub fn norm2(z: Complex) -> f64 {
    z.0 * z.0 + z.1 * z.1
}
