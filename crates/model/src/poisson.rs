//! How far an evenly spaced plane sum can be from the integral, near the light.
//!
//! Evenly spaced samples of 1/(t² + h²), Δt apart and at any offset, sum (times Δt) to the exact π/h times
//! Σₘ qᵐ cos(mθ) over all m, q = e^{−2πh/Δt} (Poisson summation). Over all offsets θ that ratio spans
//! [tanh(πh/Δt), coth(πh/Δt)], so the relative error is at most coth(πh/Δt) − 1 ≈ 2 e^{−2πh/Δt}.

use std::f64::consts::PI;

/// The range (low, high) of (plane sum)/(exact) for a ray that passes `distance` h from the light, with planes
/// `spacing` Δt apart.
pub fn plane_sum_ratio_bounds(distance: f64, spacing: f64) -> (f64, f64) {
    let x = PI * distance.max(0.0) / spacing;
    if x.is_nan() || x <= 0.0 {
        return (0.0, f64::INFINITY);
    }
    let t = x.tanh();
    (t, 1.0 / t)
}

/// The worst relative error of the plane sum, coth(πh/Δt) − 1, computed without cancellation.
pub fn plane_sum_relative_error(distance: f64, spacing: f64) -> f64 {
    let x = PI * distance.max(0.0) / spacing;
    if x.is_nan() || x <= 0.0 {
        return f64::INFINITY;
    }
    // coth x − 1 = 2 / (e^{2x} − 1)
    2.0 / (2.0 * x).exp_m1()
}

/// The largest spacing Δt whose worst relative error, for rays passing `distance` from the light, is at most
/// `max_error`: Δt = πh / atanh(1 / (1 + ε)) = 2πh / ln(1 + 2/ε).
pub fn spacing_for_error(distance: f64, max_error: f64) -> f64 {
    2.0 * PI * distance / (2.0 / max_error).ln_1p()
}

/// The distance from the light beyond which planes `spacing` apart err by at most `max_error`.
pub fn distance_for_error(spacing: f64, max_error: f64) -> f64 {
    spacing * (2.0 / max_error).ln_1p() / (2.0 * PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice_sum(h: f64, dt: f64, offset: f64) -> f64 {
        // Σ Δt / (t_k² + h²), t_k = offset + k Δt; the tail beyond |t| = 1e5 Δt is below 1e-5 relative.
        let n = 200_000i64;
        (-n..=n)
            .map(|k| {
                let t = offset + k as f64 * dt;
                dt / (t * t + h * h)
            })
            .sum::<f64>()
    }

    #[test]
    fn bounds_hold_and_are_attained() {
        for &(h, dt) in &[(0.05, 0.07), (0.01, 0.07), (0.2, 0.1)] {
            let exact = PI / h;
            let (lo, hi) = plane_sum_ratio_bounds(h, dt);
            let through = lattice_sum(h, dt, 0.0) / exact;
            let between = lattice_sum(h, dt, 0.5 * dt) / exact;
            let tol = 1e-4;
            assert!((through - hi).abs() < tol * hi, "h={h}: {through} vs coth {hi}");
            assert!((between - lo).abs() < tol, "h={h}: {between} vs tanh {lo}");
            for i in 1..10 {
                let r = lattice_sum(h, dt, f64::from(i) * 0.05 * dt) / exact;
                assert!(r >= lo - tol && r <= hi + tol);
            }
        }
    }

    #[test]
    fn matches_the_notes_figures() {
        // model.md: ±2.3% at h = 0.05, Δt = 0.07; a factor 0.42 to 2.4 at h = 0.01.
        assert!((plane_sum_relative_error(0.05, 0.07) - 0.023).abs() < 0.001);
        let (lo, hi) = plane_sum_ratio_bounds(0.01, 0.07);
        assert!((lo - 0.42).abs() < 0.01 && (hi - 2.4).abs() < 0.05, "{lo} {hi}");
    }

    #[test]
    fn spacing_inverts_the_error() {
        let dt = spacing_for_error(0.1, 1e-3);
        assert!((plane_sum_relative_error(0.1, dt) - 1e-3).abs() < 1e-12);
        assert!((distance_for_error(dt, 1e-3) - 0.1).abs() < 1e-12);
    }
}
