//! Rigid bodies with small-angle kinematics and the Jacobians of force elements.
//!
//! A point P of a body whose centre of gravity is G moves, for small translations t and small
//! rotations θ = (roll, pitch, yaw), by u(P) = t + θ × r with r = P − G. The deflection of an
//! element acting along the unit vector n is therefore nᵀu = nᵀt + θᵀ(r × n): its Jacobian with
//! respect to the body's six coordinates (x, y, z, roll, pitch, yaw) is the row [n, r × n]. A
//! torsional element about the axis n sees nᵀθ, the row [0, n]. An element's stiffness k then adds
//! k·JᵀJ to the stiffness matrix and its damping c adds c·JᵀJ to the damping matrix, so both are
//! symmetric by construction (DESIGN.md: "element Jacobians give M, K, C").
use nalgebra::Vector3;

/// Jacobian row of a translational element at point `p` along unit `n` for a body with centre
/// of gravity `g`, over the coordinates (x, y, z, roll, pitch, yaw).
pub fn point_jacobian(g: Vector3<f64>, p: Vector3<f64>, n: Vector3<f64>) -> [f64; 6] {
    let r = p - g;
    let m = r.cross(&n);
    [n.x, n.y, n.z, m.x, m.y, m.z]
}

/// Jacobian row of a torsional element about unit axis `n` (rotations only).
pub fn rotation_jacobian(n: Vector3<f64>) -> [f64; 6] {
    [0.0, 0.0, 0.0, n.x, n.y, n.z]
}

/// Unit vector of a direction given in a file (validated non-zero).
pub fn unit(d: [f64; 3]) -> Vector3<f64> {
    Vector3::new(d[0], d[1], d[2]).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Jacobian row reproduces the exact small-rotation displacement t + θ × r.
    #[test]
    fn jacobian_is_directional_derivative_of_point_motion() {
        let g = Vector3::new(0.3, -0.2, 1.8);
        let p = Vector3::new(1.1, 1.0, 0.83);
        let n = Vector3::new(0.2, 0.9, -0.3).normalize();
        let q = [1e-3, -2e-3, 5e-4, 2e-3, -1e-3, 3e-3];
        let t = Vector3::new(q[0], q[1], q[2]);
        let th = Vector3::new(q[3], q[4], q[5]);
        let u = t + th.cross(&(p - g));
        let j = point_jacobian(g, p, n);
        let lin: f64 = (0..6).map(|i| j[i] * q[i]).sum();
        assert!((lin - n.dot(&u)).abs() < 1e-15);
    }

    /// Under a positive roll a point below the centre of gravity moves to +y: y_P = y + φ·(z_G − z_P).
    #[test]
    fn roll_moves_a_low_point_the_right_way() {
        let g = Vector3::new(0.0, 0.0, 1.8);
        let p = Vector3::new(0.0, 0.0, 0.83);
        let j = point_jacobian(g, p, Vector3::y());
        assert!((j[3] - 0.97).abs() < 1e-12, "d y_P / d roll = {}", j[3]);
    }
}
