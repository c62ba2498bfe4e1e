//! Reference formulas the validation compares against (DESIGN.md section 3):
//! terminal settling velocity for any drag curve, Concha's drag curve and closed form, and
//! Ergun's packed-bed pressure drop.

use std::f64::consts::PI;

/// Concha's drag coefficient C_d = 0.28 (1 + 9.06 / sqrt(Re))^2.
pub fn concha_cd(re: f64) -> f64 {
    0.28 * (1.0 + 9.06 / re.sqrt()).powi(2)
}

/// Terminal velocity of a sphere of diameter `d` in unbounded fluid for a drag curve
/// `cd(Re)`: the root u of (pi/6) d^3 (rho_p - rho_f) g = C_d(Re) (pi/8) rho_f d^2 u^2 with
/// Re = rho_f u d / mu. Solved by bisection on log u (the residual is monotone for the
/// monotone drag curves used here), to 1e-12 relative.
// `!(r > 0)`: a NaN residual counts as "not above", as the bisection needs.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn terminal_velocity(
    d: f64,
    rho_p: f64,
    rho_f: f64,
    mu: f64,
    g: f64,
    cd: impl Fn(f64) -> f64,
) -> f64 {
    let weight = super::sphere_volume(0.5 * d) * (rho_p - rho_f).abs() * g;
    let residual = |u: f64| {
        let re = rho_f * u * d / mu;
        cd(re) * PI / 8.0 * rho_f * d * d * u * u - weight
    };
    let (lo, hi) = (1e-14_f64, 1e3_f64);
    debug_assert!(residual(lo) < 0.0 && residual(hi) > 0.0);
    super::bisect(lo, hi, super::Midpoint::Geometric, 1e-13, 200, |u| {
        !(residual(u) > 0.0)
    })
}

/// Concha's closed form for the terminal velocity:
/// u* = (20.52 / d*) ((1 + 0.0921 d*^1.5)^0.5 - 1)^2 with
/// d* = d ((4/3) (rho_p - rho_f) rho_f g / mu^2)^(1/3) and
/// u* = u (3 rho_f^2 / (4 mu (rho_p - rho_f) g))^(1/3).
pub fn concha_terminal_velocity(d: f64, rho_p: f64, rho_f: f64, mu: f64, g: f64) -> f64 {
    let drho = rho_p - rho_f;
    let d_star = d * (4.0 / 3.0 * drho * rho_f * g / (mu * mu)).cbrt();
    let u_star = 20.52 / d_star * ((1.0 + 0.0921 * d_star.powf(1.5)).sqrt() - 1.0).powi(2);
    u_star / (3.0 * rho_f * rho_f / (4.0 * mu * drho * g)).cbrt()
}

/// Ergun's pressure drop per length through a packed bed, Pa/m, at superficial velocity `u`:
/// 150 mu U (1-eps)^2 / (eps^3 d^2) + 1.75 rho U^2 (1-eps) / (eps^3 d).
pub fn ergun_dp_dl(u: f64, eps: f64, d: f64, rho: f64, mu: f64) -> f64 {
    150.0 * mu * u * (1.0 - eps).powi(2) / (eps.powi(3) * d * d)
        + 1.75 * rho * u * u * (1.0 - eps) / (eps.powi(3) * d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stokes_limit_of_the_root_solve() {
        // C_d = 24/Re gives Stokes: u = (rho_p - rho_f) g d^2 / (18 mu).
        let (d, rp, rf, mu) = (0.2e-3, 2700.0, 1000.0, 1.0);
        let u = terminal_velocity(d, rp, rf, mu, 9.81, |re| 24.0 / re);
        let stokes = (rp - rf) * 9.81 * d * d / (18.0 * mu);
        assert!((u / stokes - 1.0).abs() < 1e-10);
    }

    #[test]
    fn ergun_by_hand() {
        // U = 1 mm/s, eps 0.42, d 1 mm, rho 1000, mu 0.015:
        // 150 * 0.015 * 1e-3 * 0.58^2 / (0.074088 * 1e-6) = 10216.2; inertial 1.75*1000*1e-6*0.58/(0.074088e-3) = 13.70
        let v = ergun_dp_dl(1e-3, 0.42, 1e-3, 1000.0, 0.015);
        assert!((v - (10216.2 + 13.70)).abs() < 1.0, "{v}");
    }
}
