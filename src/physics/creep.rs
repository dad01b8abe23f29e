//! Kalker's simplified linear creep of a rigid truck (Sasaki eqs 1–2, derived here per contact).
//!
//! The truck's wheelsets are fixed in its frame laterally and in yaw ("rigid truck", Sasaki
//! ref \[3\]); vertically they follow the track. Contacts j = 1..4 sit at (x_j, y_j) = (±l, ±d0)
//! from the truck centre. For truck lateral displacement y, yaw ψ, track alignment y0, running
//! speed V, conicity λ and rolling radius r0, the creepages of contact j are (spin neglected)
//!
//! ```text
//!   lateral       ξ_y,j = (ẏ + x_j ψ̇)/V − ψ
//!   longitudinal  ξ_x,j = −y_j ψ̇/V − s_j λ (y − y0)/r0,     s_j = sign(y_j)
//! ```
//!
//! (a lateral shift to the left enlarges the left wheel's rolling radius by λ(y − y0), so the left
//! wheel runs ahead of rolling and creeps backwards). Kalker's linear law gives F_x,j = −f11 ξ_x,j
//! and F_y,j = −f22 ξ_y,j with f11 = G a b C11, f22 = G a b C22 (Kalker 1967/1979; G is the
//! SHEAR modulus — the OCR of Sasaki's h-coefficients reads "2E·a·b·C22"). The generalised forces
//! on the truck are F_y = Σ F_y,j and M_z = Σ (x_j F_y,j − y_j F_x,j), which sum to
//!
//! ```text
//!   F_y = −4 f22 (ẏ/V − ψ)
//!   M_z = −4 f11 d0 λ (y − y0)/r0 − 4 (f11 d0² + f22 l²) ψ̇/V
//! ```
//!
//! This is the structure of Sasaki's eqs (1)–(2), f0y = −h1 ẏ1 + h2 ψ1 and
//! T0y = −h3 (y1 − y0) − h4 ψ̇1, with h1 = 4f22/V, h2 = 4f22, h3 = 4 f11 d0 λ/r0,
//! h4 = 4 (f11 d0² + f22 l²)/V: the OCR's "2E a b C22" is the per-axle factor 2·f22; per truck
//! it is 4·f22, and the "(1 + …)" of h4 is (1 + C22 l²/(C11 d0²)). The sum over contacts here
//! settles the factor that the OCR cannot.
use crate::model::vehicle::CreepFile;

/// Linear creep forces of a rigid truck as coefficients on (y, ψ, ẏ, ψ̇, y0).
///
/// `force_y = fy[0] y + fy[1] ψ + fy[2] ẏ + fy[3] ψ̇ + fy[4] y0`, and likewise `moment_z`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CreepCoefficients {
    /// Lateral force coefficients on (y, ψ, ẏ, ψ̇, y0).
    pub fy: [f64; 5],
    /// Yaw moment coefficients on (y, ψ, ẏ, ψ̇, y0).
    pub mz: [f64; 5],
}

/// One contact's creep contribution, summed by [`rigid_truck`].
#[allow(clippy::too_many_arguments)]
fn contact(
    c: &mut CreepCoefficients,
    xj: f64,
    yj: f64,
    v: f64,
    lambda: f64,
    r0: f64,
    f11: f64,
    f22: f64,
) {
    let sj = yj.signum();
    // ξy = ẏ/V + x_j ψ̇/V − ψ  (coefficients on y, ψ, ẏ, ψ̇, y0)
    let xi_y = [0.0, -1.0, 1.0 / v, xj / v, 0.0];
    // ξx = −y_j ψ̇/V − s_j λ (y − y0)/r0
    let xi_x = [-sj * lambda / r0, 0.0, 0.0, -yj / v, sj * lambda / r0];
    for i in 0..5 {
        let fyj = -f22 * xi_y[i];
        let fxj = -f11 * xi_x[i];
        c.fy[i] += fyj;
        c.mz[i] += xj * fyj - yj * fxj;
    }
}

/// Creep coefficients of the rigid truck described by `p` at speed `v` (m/s, > 0).
pub fn rigid_truck(p: &CreepFile, v: f64) -> CreepCoefficients {
    let mut c = CreepCoefficients {
        fy: [0.0; 5],
        mz: [0.0; 5],
    };
    let (l, d0) = (p.half_wheelbase.value, p.half_contact_distance.value);
    for (xj, yj) in [(l, d0), (l, -d0), (-l, d0), (-l, -d0)] {
        contact(
            &mut c,
            xj,
            yj,
            v,
            p.conicity.value,
            p.rolling_radius.value,
            p.f11(),
            p.f22(),
        );
    }
    c
}

/// The four contacts (x_j, y_j) of a rigid truck, m from its centre: leading left, leading right,
/// trailing left, trailing right.
pub fn contact_points(p: &CreepFile) -> [(f64, f64); 4] {
    let (l, d0) = (p.half_wheelbase.value, p.half_contact_distance.value);
    [(l, d0), (l, -d0), (-l, d0), (-l, -d0)]
}

/// Kalker's linear creep forces (F_x,j, F_y,j) of each contact ([`contact_points`] order), N, for
/// the truck's lateral displacement y, yaw ψ, their rates, the track alignment y0 and speed v
/// (module docs); summed as F_y = Σ F_y,j, M_z = Σ (x_j F_y,j − y_j F_x,j) they are exactly the
/// linear coefficients of [`rigid_truck`].
pub fn contact_forces(
    p: &CreepFile,
    v: f64,
    [y, psi, ydot, psidot, y0]: [f64; 5],
) -> [(f64, f64); 4] {
    let (lambda, r0) = (p.conicity.value, p.rolling_radius.value);
    let (f11, f22) = (p.f11(), p.f22());
    contact_points(p).map(|(xj, yj)| {
        let xi_y = (ydot + xj * psidot) / v - psi;
        let xi_x = -yj * psidot / v - yj.signum() * lambda * (y - y0) / r0;
        (-f11 * xi_x, -f22 * xi_y)
    })
}

/// Saturation of a contact's creep force at the adhesion limit μN: the cubic of Johnson and
/// Vermeulen as used by Shen, Hedrick & Elkins ("A comparison of alternative creep force models
/// for rail vehicle dynamic analysis", Vehicle System Dynamics 12(1–3):79–83, 1983):
///
/// ```text
///   β = |F_lin| / (μN)
///   |F| = μN (β − β²/3 + β³/27)   for β ≤ 3,      |F| = μN   for β > 3
/// ```
///
/// applied to the resultant of the linear (Kalker) longitudinal and lateral forces, both
/// components scaled by the same factor ε = |F|/|F_lin|, which is returned (1 at F_lin = 0; ε ≤ 1
/// and |F| ≤ μN always; the law is C¹ at β = 3, and |F_lin| − |F| ≤ μN β²/3, a relative
/// deviation ≤ β/3 from the linear law). A limit ≤ 0 or NaN means no adhesion (ε = 0).
pub fn saturation_factor(f_lin: f64, limit: f64) -> f64 {
    if limit.is_nan() || limit <= 0.0 {
        return 0.0;
    }
    let beta = f_lin.abs() / limit;
    if beta.is_nan() {
        return 0.0;
    }
    if beta >= 3.0 {
        return 1.0 / beta;
    }
    1.0 - beta / 3.0 + beta * beta / 27.0
}

/// Klingel's kinematic wavelength of a rigid bogie, L_b = 2π √((r0 d0/λ)(1 + (f22/f11)(l/d0)²))
/// (Wickens 2003; with f22 = f11 the classic form). The massless truck's kinematic oscillation
/// has angular frequency 2πV/L_b.
pub fn klingel_bogie_wavelength(p: &CreepFile) -> f64 {
    let (l, d0, r0, lam) = (
        p.half_wheelbase.value,
        p.half_contact_distance.value,
        p.rolling_radius.value,
        p.conicity.value,
    );
    2.0 * std::f64::consts::PI
        * ((r0 * d0 / lam) * (1.0 + (p.f22() / p.f11()) * (l / d0).powi(2))).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::vehicle::q;

    fn creep() -> CreepFile {
        CreepFile {
            name: "c".into(),
            body: "truck".into(),
            track: "track".into(),
            half_wheelbase: q(1.28, "m", "t"),
            half_contact_distance: q(0.75, "m", "t"),
            rolling_radius: q(0.46, "m", "t"),
            conicity: q(0.05, "1", "t"),
            shear_modulus: q(82e9, "Pa", "t"),
            semi_axis_a: q(5.8e-3, "m", "t"),
            semi_axis_b: q(4.4e-3, "m", "t"),
            c11: q(4.12, "1", "t"),
            c22: q(3.67, "1", "t"),
        }
    }

    /// The per-contact sum equals the closed-form rigid-bogie expressions (railway.md §2).
    #[test]
    fn contact_sum_matches_rigid_bogie_closed_form() {
        let p = creep();
        let v = 30.0;
        let c = rigid_truck(&p, v);
        let (f11, f22, l, d0, r0, lam) = (p.f11(), p.f22(), 1.28, 0.75, 0.46, 0.05);
        let tol = 1e-9 * f11;
        let want_fy = [0.0, 4.0 * f22, -4.0 * f22 / v, 0.0, 0.0];
        let want_mz = [
            -4.0 * f11 * d0 * lam / r0,
            0.0,
            0.0,
            -4.0 * (f11 * d0 * d0 + f22 * l * l) / v,
            4.0 * f11 * d0 * lam / r0,
        ];
        for i in 0..5 {
            assert!(
                (c.fy[i] - want_fy[i]).abs() < tol,
                "fy[{i}] {} vs {}",
                c.fy[i],
                want_fy[i]
            );
            assert!(
                (c.mz[i] - want_mz[i]).abs() < tol,
                "mz[{i}] {} vs {}",
                c.mz[i],
                want_mz[i]
            );
        }
    }

    /// The per-contact forces sum to the linear coefficients of `rigid_truck`.
    #[test]
    fn contact_forces_sum_to_the_linear_coefficients() {
        let p = creep();
        let v = 25.0;
        let c = rigid_truck(&p, v);
        let s = [2e-3, -1e-3, 0.05, 0.02, 1.5e-3];
        let f = contact_forces(&p, v, s);
        let fy: f64 = f.iter().map(|c| c.1).sum();
        let mz: f64 = contact_points(&p)
            .iter()
            .zip(&f)
            .map(|(&(xj, yj), &(fx, fy))| xj * fy - yj * fx)
            .sum();
        let lin = |k: &[f64; 5]| (0..5).map(|i| k[i] * s[i]).sum::<f64>();
        assert!((fy - lin(&c.fy)).abs() < 1e-9 * p.f22() * 1e-3);
        assert!((mz - lin(&c.mz)).abs() < 1e-9 * p.f11() * 1e-3);
    }

    /// The saturated force never exceeds μN, grows monotonically with the linear force, and
    /// deviates from it by at most β/3 relative (Shen–Hedrick–Elkins cubic).
    #[test]
    fn saturation_is_bounded_monotone_and_linear_for_small_forces() {
        let lim = 1.0e4;
        let mut prev = 0.0;
        for i in 0..=2000 {
            let f = i as f64 * 25.0; // 0 … 5 μN
            let fs = f * saturation_factor(f, lim);
            assert!(fs <= lim * (1.0 + 1e-12), "{f}: {fs}");
            assert!(fs >= prev - 1e-9, "monotone at {f}");
            let beta = f / lim;
            assert!(f - fs <= f * beta / 3.0 + 1e-9, "deviation at β = {beta}");
            prev = fs;
        }
        assert_eq!(saturation_factor(0.0, lim), 1.0);
        assert_eq!(saturation_factor(1.0, 0.0), 0.0);
        assert_eq!(saturation_factor(f64::NAN, lim), 0.0);
        // continuity at β = 3
        let a = 3.0 * lim * saturation_factor(3.0 * lim * (1.0 - 1e-9), lim);
        assert!((a - lim).abs() < 1e-4);
    }

    /// Klingel wavelengths quoted in railway.md §2 for the Manchester geometry (λ = 0.05: L_b
    /// 32.7 m with f22 = f11). Three digits are quoted, so 0.1 m is the tolerance.
    #[test]
    fn klingel_wavelength_matches_reference() {
        let mut p = creep();
        p.c22 = p.c11.clone();
        assert!(
            (klingel_bogie_wavelength(&p) - 32.7).abs() < 0.1,
            "{}",
            klingel_bogie_wavelength(&p)
        );
    }
}
