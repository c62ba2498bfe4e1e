//! Fluid-particle drag laws, shared by every backend pair (DESIGN.md section 3).
//!
//! The coupler needs the drag as a coefficient K (kg/s) with drag = K (u - v), so that the
//! DEM can take it semi-implicitly. Every law here is written in a form without a division by
//! the slip speed, so K stays finite (the Stokes limit) when u = v.
//!
//! **Di Felice (1994)**, the default, for u the fluid velocity at the particle and v its velocity:
//! - Re_p = eps rho d |u - v| / mu
//! - C_d = (0.63 + 4.8 / sqrt(Re_p))^2
//! - chi = 3.7 - 0.65 exp(-(1.5 - log10 Re_p)^2 / 2)   (the paper prints 2.7: a typo)
//! - f = 0.5 C_d rho (pi d^2 / 4) |u - v| (u - v) eps^(2 - chi)
//!
//! With |u - v| = Re_p mu / (eps rho d), K = f / (u - v) becomes
//! K = (pi / 8) mu d (0.63 sqrt(Re_p) + 4.8)^2 eps^(1 - chi),
//! which at Re_p -> 0 tends to 2.88 pi mu d eps^(-2.7) (chi -> 3.7 since log10 Re_p -> -inf).
//!
//! **Gidaspow** (Ergun below eps = 0.8, Wen & Yu above), optional, as a per-particle K with
//! K = beta V_p / (1 - eps) (beta the two-fluid momentum exchange coefficient):
//! - eps < 0.8: K = V_p (150 (1 - eps) mu / (eps d^2) + 1.75 rho |u - v| / d), which in model A
//!   gives exactly Ergun's bed pressure drop;
//! - eps >= 0.8: K = 0.75 C_d rho |u - v| eps^(-1.65) V_p / d with Re = rho d |u - v| / mu,
//!   C_d = 24 / (eps Re) (1 + 0.15 (eps Re)^0.687) below eps Re = 1000, 0.44 above.

use crate::Vec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which drag law the coupler uses (case key `coupling.drag_law`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum DragLaw {
    /// Di Felice (1994), as in the paper.
    #[default]
    DiFelice,
    /// Gidaspow (1994): Ergun for eps < 0.8, Wen & Yu above.
    Gidaspow,
}

/// Particle Reynolds number of Di Felice, Re_p = eps rho d |u - v| / mu.
#[inline]
pub fn reynolds(eps: f64, density: f64, diameter: f64, slip_speed: f64, viscosity: f64) -> f64 {
    eps * density * diameter * slip_speed / viscosity
}

/// Di Felice's drag coefficient C_d = (0.63 + 4.8 / sqrt(Re))^2 (infinite at Re = 0).
#[inline]
pub fn di_felice_cd(re: f64) -> f64 {
    (0.63 + 4.8 / re.sqrt()).powi(2)
}

/// Di Felice's exponent chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2); 3.7 at Re = 0.
#[inline]
pub fn di_felice_chi(re: f64) -> f64 {
    if re <= 0.0 {
        return 3.7;
    }
    let a = 1.5 - re.log10();
    3.7 - 0.65 * (-0.5 * a * a).exp()
}

/// Di Felice drag coefficient K (kg/s), drag = K (u - v); finite at zero slip.
#[inline]
pub fn di_felice_coefficient(
    diameter: f64,
    eps: f64,
    density: f64,
    viscosity: f64,
    slip_speed: f64,
) -> f64 {
    let re = reynolds(eps, density, diameter, slip_speed, viscosity);
    let chi = di_felice_chi(re);
    PI / 8.0 * viscosity * diameter * (0.63 * re.sqrt() + 4.8).powi(2) * eps.powf(1.0 - chi)
}

/// Di Felice drag force on the particle, N, for slip `u - v`.
pub fn di_felice_force(diameter: f64, eps: f64, density: f64, viscosity: f64, slip: Vec3) -> Vec3 {
    di_felice_coefficient(diameter, eps, density, viscosity, slip.norm()) * slip
}

/// Pressure gradient (Pa/m) the Di Felice drag implies in a fixed bed of porosity `eps` at
/// superficial velocity `superficial` (model A, steady, particles at rest): the fluid balances
/// eps grad p = n f_drag with n = (1 - eps) / V_p particles per volume and interstitial
/// velocity U / eps. In the limit Re -> 0 this is 17.28 mu U (1-eps) eps^(-1-chi) / d^2.
pub fn di_felice_bed_gradient(
    diameter: f64,
    eps: f64,
    density: f64,
    viscosity: f64,
    superficial: f64,
) -> f64 {
    DragLaw::DiFelice.bed_gradient(diameter, eps, density, viscosity, superficial)
}

/// Gidaspow drag coefficient K (kg/s), drag = K (u - v); finite at zero slip.
pub fn gidaspow_coefficient(
    diameter: f64,
    eps: f64,
    density: f64,
    viscosity: f64,
    slip_speed: f64,
) -> f64 {
    let d = diameter;
    let v_p = super::sphere_volume(0.5 * d);
    if eps < 0.8 {
        v_p * (150.0 * (1.0 - eps) * viscosity / (eps * d * d) + 1.75 * density * slip_speed / d)
    } else {
        let re_e = eps * density * d * slip_speed / viscosity;
        // C_d |u - v|, written without dividing by the slip.
        let cd_w = if re_e < 1000.0 {
            24.0 * viscosity / (eps * density * d) * (1.0 + 0.15 * re_e.powf(0.687))
        } else {
            0.44 * slip_speed
        };
        0.75 * cd_w * density * eps.powf(-1.65) * v_p / d
    }
}

impl DragLaw {
    /// Drag coefficient K (kg/s) of this law, drag = K (u - v).
    #[inline]
    pub fn coefficient(
        self,
        diameter: f64,
        eps: f64,
        density: f64,
        viscosity: f64,
        slip_speed: f64,
    ) -> f64 {
        match self {
            DragLaw::DiFelice => {
                di_felice_coefficient(diameter, eps, density, viscosity, slip_speed)
            }
            DragLaw::Gidaspow => {
                gidaspow_coefficient(diameter, eps, density, viscosity, slip_speed)
            }
        }
    }

    /// Pressure gradient (Pa/m) this law implies in a fixed bed of porosity `eps` at
    /// superficial velocity `superficial` (see [`di_felice_bed_gradient`]).
    pub fn bed_gradient(
        self,
        diameter: f64,
        eps: f64,
        density: f64,
        viscosity: f64,
        superficial: f64,
    ) -> f64 {
        let u = superficial / eps;
        let v_p = super::sphere_volume(0.5 * diameter);
        (1.0 - eps) / v_p * self.coefficient(diameter, eps, density, viscosity, u.abs()) * u / eps
    }

    /// Terminal settling speed (m/s) of one sphere in fluid at rest at void fraction `eps`:
    /// the root of (pi/6) d^3 (rho_p - rho_f) g = K(w) w (the pressure gradient carries the
    /// buoyancy). Bisection: K(w) w rises monotonically in w.
    pub fn terminal_velocity(
        self,
        diameter: f64,
        particle_density: f64,
        fluid_density: f64,
        viscosity: f64,
        gravity: f64,
        eps: f64,
    ) -> f64 {
        let weight =
            super::sphere_volume(0.5 * diameter) * (particle_density - fluid_density) * gravity;
        let force = |w: f64| self.coefficient(diameter, eps, fluid_density, viscosity, w) * w;
        // Upper bound: every law's K is at least its zero-slip value.
        let mut hi = weight / self.coefficient(diameter, eps, fluid_density, viscosity, 0.0);
        while force(hi) < weight {
            hi *= 2.0;
        }
        super::bisect(0.0, hi, super::Midpoint::Arithmetic, 1e-14, 200, |w| {
            force(w) < weight
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a / b - 1.0).abs()
    }

    // All three cases: d = 1 mm, rho = 1000 kg/m3, mu = 1e-3 Pa s, so |u - v| = Re mu /
    // (eps rho d) = 1e-3 Re / eps m/s, and F = 0.5 C_d rho (pi d^2/4) w^2 eps^(2-chi)
    // = 3.92699e-4 C_d w^2 eps^(2-chi) N.

    #[test]
    fn re_1_eps_1() {
        // C_d = (0.63 + 4.8)^2 = 5.43^2 = 29.4849.
        // chi = 3.7 - 0.65 exp(-(1.5 - 0)^2/2) = 3.7 - 0.65 * 0.3246525 = 3.4889759.
        // w = 1e-3 m/s; eps^(2-chi) = 1;
        // F = 3.92699e-4 * 29.4849 * 1e-6 = 1.157869e-8 N; K = F / w = 1.157869e-5 kg/s.
        assert!(rel(di_felice_cd(1.0), 29.4849) < 1e-12);
        assert!((di_felice_chi(1.0) - 3.4889759).abs() < 1e-7);
        let w = 1e-3;
        assert!(rel(reynolds(1.0, 1000.0, 1e-3, w, 1e-3), 1.0) < 1e-12);
        let f = di_felice_force(1e-3, 1.0, 1000.0, 1e-3, Vec3::new(0.0, 0.0, w));
        assert!(rel(f.z, 1.157869e-8) < 1e-6, "{}", f.z);
        assert!(f.x == 0.0 && f.y == 0.0);
        let k = di_felice_coefficient(1e-3, 1.0, 1000.0, 1e-3, w);
        assert!(rel(k, 1.157869e-5) < 1e-6);
    }

    #[test]
    fn re_100_eps_half() {
        // C_d = (0.63 + 4.8/10)^2 = 1.11^2 = 1.2321.
        // chi = 3.7 - 0.65 exp(-(1.5 - 2)^2/2) = 3.7 - 0.65 exp(-0.125) = 3.7 - 0.65 * 0.8824969
        //     = 3.1263770.
        // eps^(2-chi) = 0.5^(-1.1263770) = 2.183098.
        // w = 1e-3 * 100 / 0.5 = 0.2 m/s;
        // F = 3.92699e-4 * 1.2321 * 0.04 * 2.183098 = 4.225121e-5 N; K = F / w = 2.112560e-4 kg/s.
        assert!((di_felice_chi(100.0) - 3.1263770).abs() < 1e-7);
        let k = di_felice_coefficient(1e-3, 0.5, 1000.0, 1e-3, 0.2);
        assert!(rel(k, 2.112560e-4) < 1e-6, "{k}");
        let f = di_felice_force(1e-3, 0.5, 1000.0, 1e-3, Vec3::new(-0.2, 0.0, 0.0));
        assert!(rel(-f.x, 4.225121e-5) < 1e-6);
    }

    #[test]
    fn re_001_eps_08() {
        // C_d = (0.63 + 4.8/0.1)^2 = 48.63^2 = 2364.8769.
        // chi = 3.7 - 0.65 exp(-(1.5 + 2)^2/2) = 3.7 - 0.65 exp(-6.125) = 3.7 - 0.65 * 2.187491e-3
        //     = 3.6985781.
        // eps^(2-chi) = 0.8^(-1.6985781) = 1.460862.
        // w = 1e-3 * 0.01 / 0.8 = 1.25e-5 m/s;
        // F = 3.92699e-4 * 2364.8769 * 1.5625e-10 * 1.460862 = 2.119814e-10 N;
        // K = F / w = 1.695851e-5 kg/s.
        assert!(rel(di_felice_cd(0.01), 2364.8769) < 1e-12);
        assert!((di_felice_chi(0.01) - 3.6985781).abs() < 1e-7);
        let k = di_felice_coefficient(1e-3, 0.8, 1000.0, 1e-3, 1.25e-5);
        assert!(rel(k, 1.695851e-5) < 1e-6, "{k}");
    }

    #[test]
    fn zero_slip_is_the_stokes_limit() {
        // K(0) = 2.88 pi mu d eps^(1 - 3.7) = 2.88 pi 1e-6 0.8^-2.7 = 1.652720e-5 kg/s.
        let k0 = di_felice_coefficient(1e-3, 0.8, 1000.0, 1e-3, 0.0);
        assert!(k0.is_finite());
        assert!(rel(k0, 1.652720e-5) < 1e-6, "{k0}");
        // Continuous: at Re = 1e-12 it differs by the 0.63 sqrt(Re) term and chi's tail only.
        let k_small = di_felice_coefficient(1e-3, 0.8, 1000.0, 1e-3, 1.25e-15);
        assert!(rel(k_small, k0) < 1e-6);
        assert_eq!(di_felice_chi(0.0), 3.7);
        let g0 = gidaspow_coefficient(1e-3, 1.0, 1000.0, 1e-3, 0.0);
        // Wen & Yu at eps = 1 and zero slip is Stokes, 3 pi mu d.
        assert!(rel(g0, 3.0 * PI * 1e-6) < 1e-12);
    }

    #[test]
    fn gidaspow_dense_branch_gives_ergun() {
        // Model A bed: eps grad p = Ksl u with Ksl = K (1 - eps) / V_p; U = eps u superficial.
        // Ergun: dP/L = 150 mu U (1-eps)^2 / (eps^3 d^2) + 1.75 rho U^2 (1-eps) / (eps^3 d).
        let (d, eps, rho, mu, u) = (1e-3, 0.42, 1000.0, 1e-3, 0.01);
        let v_p = crate::physics::sphere_volume(0.5 * d);
        let k = gidaspow_coefficient(d, eps, rho, mu, u);
        let dpdx = k * (1.0 - eps) / v_p * u / eps;
        let uu = eps * u;
        let ergun = 150.0 * mu * uu * (1.0 - eps).powi(2) / (eps.powi(3) * d * d)
            + 1.75 * rho * uu * uu * (1.0 - eps) / (eps.powi(3) * d);
        // Ergun's inertial term uses the superficial U; Gidaspow's uses the slip u = U / eps
        // with one eps less in the denominator: the same.
        assert!(rel(dpdx, ergun) < 1e-12, "{dpdx} {ergun}");
    }

    #[test]
    fn terminal_velocity_balances_the_weight() {
        // Stokes regime: at eps = 1, K = 2.88 pi mu d (1 + 0.63 sqrt(Re) / 4.8)^2 exactly, so
        // w (1 + 0.13125 sqrt(Re))^2 = weight / (2.88 pi mu d) (4 % above Stokes's speed).
        let (d, rp, rf, mu, g) = (0.2e-3, 2700.0, 1000.0, 1.0, 9.81);
        let w = DragLaw::DiFelice.terminal_velocity(d, rp, rf, mu, g, 1.0);
        let weight = crate::physics::sphere_volume(0.5 * d) * (rp - rf) * g;
        let re = reynolds(1.0, rf, d, w, mu);
        let a = 0.63 * re.sqrt() / 4.8;
        assert!(rel(w * (1.0 + a).powi(2), weight / (2.88 * PI * mu * d)) < 1e-10);
        // Re ~ 300: check the balance directly.
        let w = DragLaw::DiFelice.terminal_velocity(3e-3, 2500.0, 1000.0, 1e-3, g, 1.0);
        let f = di_felice_coefficient(3e-3, 1.0, 1000.0, 1e-3, w) * w;
        let weight = crate::physics::sphere_volume(1.5e-3) * 1500.0 * g;
        assert!(rel(f, weight) < 1e-10);
        assert!(w > 0.2 && w < 0.5, "{w}");
    }

    #[test]
    fn bed_gradient_has_the_stokes_limit() {
        // At Re_p ~ 1e-7 chi = 3.7 - 0.65 exp(-(1.5+7)^2/2) = 3.7 and C_d = 23.04/Re.
        let (d, eps, rho, mu, u): (f64, f64, f64, f64, f64) = (1e-3, 0.42, 1000.0, 0.015, 1e-7);
        let limit = 17.28 * mu * u * (1.0 - eps) * eps.powf(-1.0 - 3.7) / (d * d);
        let g = super::di_felice_bed_gradient(d, eps, rho, mu, u);
        assert!((g / limit - 1.0).abs() < 1e-3, "{g} vs {limit}");
        // DESIGN.md: about 0.87 x Ergun's viscous term at eps = 0.42.
        let ergun = 150.0 * mu * u * (1.0 - eps).powi(2) / (eps.powi(3) * d * d);
        assert!((g / ergun - 0.87).abs() < 0.01, "{}", g / ergun);
    }
}
