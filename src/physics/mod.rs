//! Closure laws shared by every backend. Each formula lives here once.

pub mod contact;
pub mod drag;
pub mod flow_reference;
pub mod materials;
pub mod reference;
pub mod size_distribution;

use std::f64::consts::PI;

/// Volume of a sphere of radius `radius`: 4/3 pi r^3, computed as (4/3 pi) r^3.
///
/// The one definition. pi/6 d^3 with d = 2 r gives the same bits (the constants 4/3 pi and
/// 8 (pi/6) round to the same double, and d^3 = 8 r^3 exactly), so callers holding a diameter
/// pass `0.5 * d`.
#[inline]
pub fn sphere_volume(radius: f64) -> f64 {
    4.0 / 3.0 * PI * radius.powi(3)
}

/// The same volume multiplied out left to right, ((4/3 pi) r) r r: the order the coupling
/// kernels (the void fraction, the exchange forces, the removed volume) have always used. It
/// can differ from [`sphere_volume`] in the last bit (for r = 0.05 mm and 0.1 mm, not for the
/// baseline 0.165 mm), and the settling validation's results depend on it bit for bit, so
/// both orders stay until a change of results is accepted; no other caller should use this.
#[inline]
pub fn sphere_volume_stepwise(radius: f64) -> f64 {
    4.0 / 3.0 * PI * radius * radius * radius
}

/// Mass of a sphere of `density` and `radius`: rho 4/3 pi r^3.
///
/// Evaluated left to right as rho * 4 / 3 * pi * r^3 (not rho times [`sphere_volume`], which
/// can differ in the last bit): the order every DEM backend and the contact law have used, so
/// that the runs stay bit for bit the same.
#[inline]
pub fn sphere_mass(density: f64, radius: f64) -> f64 {
    density * 4.0 / 3.0 * PI * radius.powi(3)
}

/// How [`bisect`] halves its bracket.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Midpoint {
    /// (lo + hi) / 2; converged when hi - lo <= tolerance * hi.
    Arithmetic,
    /// sqrt(lo hi), bisection on log x for brackets spanning decades (lo > 0); converged when
    /// hi / lo - 1 < tolerance.
    Geometric,
}

/// The one bisection: the root of a monotone predicate in the bracket [lo, hi].
///
/// `below(x)` is true where x lies below the root (it moves the lower end up). Stops after
/// `max_iterations` halvings or once the bracket is within the relative `tolerance` (0: run
/// all the halvings, or until the bracket is a single number) and returns its midpoint.
pub fn bisect(
    mut lo: f64,
    mut hi: f64,
    midpoint: Midpoint,
    tolerance: f64,
    max_iterations: usize,
    below: impl Fn(f64) -> bool,
) -> f64 {
    let mid = |lo: f64, hi: f64| match midpoint {
        Midpoint::Arithmetic => 0.5 * (lo + hi),
        Midpoint::Geometric => (lo * hi).sqrt(),
    };
    for _ in 0..max_iterations {
        let m = mid(lo, hi);
        if below(m) {
            lo = m;
        } else {
            hi = m;
        }
        let converged = match midpoint {
            Midpoint::Arithmetic => hi - lo <= tolerance * hi,
            Midpoint::Geometric => hi / lo - 1.0 < tolerance,
        };
        if converged {
            break;
        }
    }
    mid(lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_volume_by_radius_and_by_diameter_agree_bit_for_bit() {
        for &d in &[0.33e-3, 1e-3, 3e-3, 0.2, 7.0] {
            assert_eq!(sphere_volume(0.5 * d), PI / 6.0 * d.powi(3));
        }
        assert!((sphere_volume(1.0) - 4.18879020478639).abs() < 1e-12);
    }

    #[test]
    fn bisect_finds_square_roots_both_ways() {
        let lin = bisect(0.0, 4.0, Midpoint::Arithmetic, 1e-14, 200, |x| x * x < 2.0);
        assert!((lin - 2f64.sqrt()).abs() < 1e-13);
        let log = bisect(1e-9, 1e9, Midpoint::Geometric, 1e-13, 200, |x| x * x < 2.0);
        assert!((log - 2f64.sqrt()).abs() < 1e-12);
        // A fixed number of halvings with no tolerance.
        let fixed = bisect(0.0, 1.0, Midpoint::Arithmetic, 0.0, 3, |_| true);
        assert_eq!(fixed, 0.9375);
    }
}
