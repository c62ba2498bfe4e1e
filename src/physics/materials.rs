//! The materials of a blend and of the walls, and the properties of every pair of them: what
//! the native DEM's contact laws and the generated LIGGGHTS input's `peratomtype` and
//! `peratomtypepair` properties are both built from (DESIGN.md section 3).
//!
//! - **Elastic** properties are per material. A pair's effective moduli follow Hertz-Mindlin:
//!   1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b and 1/G* = 2 (2 - nu_a)(1 + nu_a)/E_a +
//!   2 (2 - nu_b)(1 + nu_b)/E_b, as LIGGGHTS computes them from `youngsModulus` and
//!   `poissonsRatio peratomtype`. A pair of one material uses that material's own closed form
//!   ([`Material::effective_youngs`]), bit for bit what a one-material case has always used.
//! - **Dissipative** properties (friction, restitution, rolling friction) belong to a pair of
//!   materials, an explicit symmetric matrix as LIGGGHTS's `peratomtypepair`. A pair the case
//!   does not list is filled by the mixing rule [`mix`]: the arithmetic mean of the two
//!   materials' own values (the value itself for a material with itself). Each material's
//!   pair with the wall takes its `wall_friction`, and its own restitution and rolling
//!   friction, unless the case lists that pair.

use super::contact::Material;

/// The dissipative properties of one pair of materials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairProperties {
    pub friction: f64,
    pub restitution: f64,
    pub rolling_friction: f64,
}

impl PairProperties {
    /// beta = ln(e) / sqrt(ln(e)^2 + pi^2) of this pair's restitution (zero for e = 1).
    pub fn damping_beta(&self) -> f64 {
        Material {
            restitution: self.restitution,
            ..Material::UNIT
        }
        .damping_beta()
    }
}

/// The mixing rule for a pair of two materials' own values: their arithmetic mean. It is
/// symmetric and gives a material's own value back for a pair of it with itself.
pub fn mix(a: f64, b: f64) -> f64 {
    if a == b {
        a
    } else {
        0.5 * (a + b)
    }
}

/// The materials of a run: the particles' (one per component, in component order; type k+1
/// in LIGGGHTS) and the walls' (the last LIGGGHTS type), with the properties of every pair.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialTable {
    /// Component names, for messages and the generated inputs' comments.
    pub names: Vec<String>,
    /// Each component's material (its density sets its particles' mass).
    pub materials: Vec<Material>,
    /// The walls' material: only its Young's modulus and Poisson's ratio are used.
    pub wall: Material,
    /// Pair properties of components a and b at `a * n + b` (symmetric).
    pub pairs: Vec<PairProperties>,
    /// Pair properties of component a with the walls.
    pub wall_pairs: Vec<PairProperties>,
}

impl MaterialTable {
    /// One material for every particle and the walls, its particle-particle friction
    /// `friction`, its particle-wall friction `wall_friction`: a one-material case.
    pub fn single(
        material: Material,
        friction: f64,
        wall_friction: f64,
        rolling_friction: f64,
    ) -> MaterialTable {
        let pair = PairProperties {
            friction,
            restitution: material.restitution,
            rolling_friction,
        };
        MaterialTable {
            names: vec!["particles".into()],
            materials: vec![material],
            wall: material,
            pairs: vec![pair],
            wall_pairs: vec![PairProperties {
                friction: wall_friction,
                ..pair
            }],
        }
    }

    /// The number of particle materials.
    pub fn len(&self) -> usize {
        self.materials.len()
    }

    pub fn is_empty(&self) -> bool {
        self.materials.is_empty()
    }

    /// The properties of the pair of components a and b.
    pub fn pair(&self, a: usize, b: usize) -> &PairProperties {
        &self.pairs[a * self.len() + b]
    }

    /// Effective Young's modulus E* of a contact between materials a and b.
    pub fn effective_youngs(a: &Material, b: &Material) -> f64 {
        if same_elastic(a, b) {
            return a.effective_youngs();
        }
        let t = |m: &Material| (1.0 - m.poisson_ratio * m.poisson_ratio) / m.youngs_modulus;
        1.0 / (t(a) + t(b))
    }

    /// Effective shear modulus G* of a contact between materials a and b.
    pub fn effective_shear(a: &Material, b: &Material) -> f64 {
        if same_elastic(a, b) {
            return a.effective_shear();
        }
        let t = |m: &Material| {
            let nu = m.poisson_ratio;
            2.0 * (2.0 - nu) * (1.0 + nu) / m.youngs_modulus
        };
        1.0 / (t(a) + t(b))
    }

    /// Any pair with rolling friction (LIGGGHTS then needs `rolling_friction cdt` on the pair
    /// style and the walls).
    pub fn rolling(&self) -> bool {
        self.pairs
            .iter()
            .chain(&self.wall_pairs)
            .any(|p| p.rolling_friction > 0.0)
    }
}

fn same_elastic(a: &Material, b: &Material) -> bool {
    a.youngs_modulus == b.youngs_modulus && a.poisson_ratio == b.poisson_ratio
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calcite() -> Material {
        Material {
            youngs_modulus: 70e9,
            poisson_ratio: 0.3,
            restitution: 0.5,
            density: 2700.0,
        }
    }

    #[test]
    fn two_materials_combine_as_hertz_sums() {
        let a = calcite();
        let b = Material {
            youngs_modulus: 10e9,
            poisson_ratio: 0.2,
            ..a
        };
        let e = MaterialTable::effective_youngs(&a, &b);
        let want = 1.0 / ((1.0 - 0.09) / 70e9 + (1.0 - 0.04) / 10e9);
        assert!((e / want - 1.0).abs() < 1e-14);
        // Symmetric, and the one-material form is the two-body sum of equal bodies.
        assert_eq!(e, MaterialTable::effective_youngs(&b, &a));
        let g_aa = 1.0 / (2.0 * (2.0 * 1.7 * 1.3 / 70e9));
        assert!((MaterialTable::effective_shear(&a, &a) / g_aa - 1.0).abs() < 1e-14);
        let g_ab = 1.0 / (2.0 * 1.7 * 1.3 / 70e9 + 2.0 * 1.8 * 1.2 / 10e9);
        assert!((MaterialTable::effective_shear(&a, &b) / g_ab - 1.0).abs() < 1e-14);
    }

    #[test]
    fn mixing_is_symmetric_and_keeps_a_material_own_value() {
        assert_eq!(mix(0.6, 0.6), 0.6);
        assert_eq!(mix(0.2, 0.6), mix(0.6, 0.2));
        assert!((mix(0.2, 0.6) - 0.4).abs() < 1e-15);
    }
}
