//! Passive stability over running speed: the creep terms scale with 1/V, so the passive vehicle's
//! modes move with speed; above the critical speed a mode (hunting) goes unstable.
use super::assemble::{assemble, AssemblyError, AssemblyOptions};
use super::modes::{passive_modes, EigenError, Mode};
use crate::model::Vehicle;

/// Failure of a stability evaluation.
#[derive(Debug, thiserror::Error)]
pub enum StabilityError {
    /// The model could not be assembled at a speed.
    #[error(transparent)]
    Assembly(#[from] AssemblyError),
    /// An eigenvalue decomposition failed.
    #[error(transparent)]
    Eigen(#[from] EigenError),
}

/// The least stable vibration mode at speed `v` (integrating actuator states excluded).
pub fn least_stable_mode(
    vehicle: &Vehicle,
    opts: &AssemblyOptions,
    v: f64,
) -> Result<Option<Mode>, StabilityError> {
    let ss = assemble(
        vehicle,
        &AssemblyOptions {
            speed: Some(v),
            ..*opts
        },
    )?;
    let modes = passive_modes(&ss)?;
    Ok(modes
        .into_iter()
        .filter(|m| !m.integrator)
        .max_by(|a, b| a.re.partial_cmp(&b.re).unwrap_or(std::cmp::Ordering::Equal)))
}

/// Lowest speed in [v_lo, v_hi] at which a passive mode becomes unstable (Re λ > 0), located on a
/// log grid of 120 speeds and refined by bisection to 1e-6 relative; `None` when stable up to v_hi.
pub fn critical_speed(
    vehicle: &Vehicle,
    opts: &AssemblyOptions,
    v_lo: f64,
    v_hi: f64,
) -> Result<Option<f64>, StabilityError> {
    let unstable = |v: f64| -> Result<bool, StabilityError> {
        Ok(least_stable_mode(vehicle, opts, v)?.is_some_and(|m| m.re > 0.0))
    };
    let n = 120;
    let mut prev = v_lo;
    if unstable(v_lo)? {
        return Ok(Some(v_lo));
    }
    for i in 1..=n {
        let v = v_lo * (v_hi / v_lo).powf(i as f64 / n as f64);
        if unstable(v)? {
            let (mut a, mut b) = (prev, v);
            while (b - a) > 1e-6 * b {
                let m = 0.5 * (a + b);
                if unstable(m)? {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Ok(Some(b));
        }
        prev = v;
    }
    Ok(None)
}
