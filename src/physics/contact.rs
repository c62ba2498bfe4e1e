//! Hertz-Mindlin contact parameters with tangential history, as LIGGGHTS
//! `pair_style gran model hertz tangential history` computes them (DESIGN.md section 3).
//!
//! Walls are of the particle's own material (LIGGGHTS with one material type), so a wall
//! contact uses E* = E / (2 (1 - nu^2)), R* = R and m* = m.

use std::f64::consts::PI;

/// The elastic and dissipative properties of one granular material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio nu.
    pub poisson_ratio: f64,
    /// Coefficient of restitution e (0 < e <= 1).
    pub restitution: f64,
    /// Particle density, kg/m3.
    pub density: f64,
}

impl Material {
    /// A placeholder of unit properties, for building a material field by field.
    pub const UNIT: Material = Material {
        youngs_modulus: 1.0,
        poisson_ratio: 0.0,
        restitution: 1.0,
        density: 1.0,
    };

    /// Shear modulus G = E / (2 (1 + nu)).
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Effective Young's modulus of two bodies of this material (also a particle on a wall):
    /// 1/E* = 2 (1 - nu^2) / E.
    pub fn effective_youngs(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 - self.poisson_ratio * self.poisson_ratio))
    }

    /// Effective shear modulus: 1/G* = 2 * 2 (2 - nu)(1 + nu) / E.
    pub fn effective_shear(&self) -> f64 {
        let nu = self.poisson_ratio;
        self.youngs_modulus / (4.0 * (2.0 - nu) * (1.0 + nu))
    }

    /// beta = ln(e) / sqrt(ln(e)^2 + pi^2); zero for e = 1 (no damping).
    pub fn damping_beta(&self) -> f64 {
        let ln_e = self.restitution.ln();
        ln_e / (ln_e * ln_e + PI * PI).sqrt()
    }

    /// Mass of a sphere of this material.
    pub fn sphere_mass(&self, radius: f64) -> f64 {
        super::sphere_mass(self.density, radius)
    }

    /// Rayleigh time pi R sqrt(rho/G) / (0.1631 nu + 0.8766).
    pub fn rayleigh_time(&self, radius: f64) -> f64 {
        PI * radius * (self.density / self.shear_modulus()).sqrt()
            / (0.1631 * self.poisson_ratio + 0.8766)
    }
}

/// Contact coefficients at normal overlap `dn` for effective radius `r_eff`, effective mass
/// `m_eff`, effective moduli `e_eff`, `g_eff` and damping `beta`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzMindlin {
    /// Normal stiffness k_n = 4/3 E* sqrt(R* dn), N/m.
    pub kn: f64,
    /// Tangential stiffness k_t = S_t = 8 G* sqrt(R* dn), N/m.
    pub kt: f64,
    /// Normal damping gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), kg/s.
    pub gamma_n: f64,
    /// Tangential damping gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*), kg/s.
    pub gamma_t: f64,
}

/// sqrt(5/6), the factor LIGGGHTS's Hertz damping carries.
const SQRT_5_6: f64 = 0.912_870_929_175_276_8;

impl HertzMindlin {
    #[inline]
    pub fn at_overlap(dn: f64, r_eff: f64, m_eff: f64, e_eff: f64, g_eff: f64, beta: f64) -> Self {
        let sqrt_rd = (r_eff * dn).sqrt();
        let sn = 2.0 * e_eff * sqrt_rd;
        let st = 8.0 * g_eff * sqrt_rd;
        HertzMindlin {
            kn: 4.0 / 3.0 * e_eff * sqrt_rd,
            kt: st,
            gamma_n: -2.0 * SQRT_5_6 * beta * (sn * m_eff).sqrt(),
            gamma_t: -2.0 * SQRT_5_6 * beta * (st * m_eff).sqrt(),
        }
    }
}

/// Hertz's elastic contact duration for a head-on impact at relative normal speed `v`:
/// 2.87 (m*^2 / (R* E*^2 v))^(1/5).
pub fn hertz_contact_time(m_eff: f64, r_eff: f64, e_eff: f64, v: f64) -> f64 {
    2.87 * (m_eff * m_eff / (r_eff * e_eff * e_eff * v)).powf(0.2)
}

/// Effective radius and mass of a particle pair (1/R* = 1/R1 + 1/R2, 1/m* = 1/m1 + 1/m2).
pub fn pair_effective(r1: f64, r2: f64, m1: f64, m2: f64) -> (f64, f64) {
    (r1 * r2 / (r1 + r2), m1 * m2 / (m1 + m2))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn baseline() -> Material {
        Material {
            youngs_modulus: 70e9,
            poisson_ratio: 0.3,
            restitution: 0.5,
            density: 2700.0,
        }
    }

    #[test]
    fn effective_moduli_match_two_body_sums() {
        let m = baseline();
        let (e, nu) = (m.youngs_modulus, m.poisson_ratio);
        let inv_e = 2.0 * (1.0 - nu * nu) / e;
        let inv_g = 2.0 * (2.0 * (2.0 - nu) * (1.0 + nu) / e);
        assert!((m.effective_youngs() * inv_e - 1.0).abs() < 1e-14);
        assert!((m.effective_shear() * inv_g - 1.0).abs() < 1e-14);
    }

    #[test]
    fn baseline_rayleigh_time_is_near_1_77e_7() {
        // DESIGN.md: the paper's 1e-7 s is about 56 % of the baseline's Rayleigh time.
        let t = baseline().rayleigh_time(0.165e-3);
        assert!((1e-7 / t - 0.56).abs() < 0.01, "t_R = {t}");
    }

    #[test]
    fn no_damping_for_elastic_material() {
        let mut m = baseline();
        m.restitution = 1.0;
        assert_eq!(m.damping_beta(), 0.0);
        assert!(baseline().damping_beta() < 0.0);
    }
}
