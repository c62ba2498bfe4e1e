//! Contacts seen from the particle state alone (positions and radii), so every backend gets
//! the same definition: the coordination number of a particle is the number of other
//! particles it overlaps (|x_i - x_j| < r_i + r_j). Wall contacts do not count.

use crate::particles::ParticleState;
use std::collections::HashMap;

/// Every pair of particles (i < j) in the same or neighbouring cells of a hash grid as wide
/// as the largest diameter (every overlapping pair among them), each once: O(n).
fn near_pairs(p: &ParticleState, mut f: impl FnMut(usize, usize)) {
    let n = p.len();
    let r_max = p.radius.iter().copied().fold(0.0, f64::max);
    if n < 2 || r_max <= 0.0 || !r_max.is_finite() {
        return;
    }
    let h = 2.0 * r_max;
    let key = |i: usize| {
        let x = p.position[i];
        [
            (x.x / h).floor() as i64,
            (x.y / h).floor() as i64,
            (x.z / h).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for i in 0..n {
        grid.entry(key(i)).or_default().push(i);
    }
    for i in 0..n {
        let c = key(i);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(cell) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                        continue;
                    };
                    for &j in cell.iter().filter(|&&j| j > i) {
                        f(i, j);
                    }
                }
            }
        }
    }
}

/// The coordination number of every particle, in the state's order ([`near_pairs`]).
pub fn coordination_numbers(p: &ParticleState) -> Vec<u32> {
    let mut count = vec![0u32; p.len()];
    near_pairs(p, |i, j| {
        if (p.position[i] - p.position[j]).norm() < p.radius[i] + p.radius[j] {
            count[i] += 1;
            count[j] += 1;
        }
    });
    count
}

/// The largest overlaps of a particle state in the wedge `fracture`: between two particles
/// and of a particle with a wall (the fracture faces at y = +-w(x)/2, their angle to x
/// neglected (0.19 degrees in the paper's wedge), the inlet channel's at w = W_fi for x < 0,
/// the bottom z = 0 and the top z = H).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct LargestOverlaps {
    /// Largest r_i + r_j - |x_i - x_j|, m, and the smaller radius of that pair.
    pub pair: f64,
    pub pair_radius: f64,
    /// Largest r - (distance to a wall), m, and that particle's radius.
    pub wall: f64,
    pub wall_radius: f64,
}

impl LargestOverlaps {
    /// The largest Hertz peak contact pressure of these overlaps, Pa: p0 = (2 E* / pi)
    /// sqrt(delta / R*), with E* = E / (2 (1 - nu^2)) for two spheres (and a wall) of the
    /// particles' material, R* = r / 2 for a pair of equal spheres (the smaller radius of
    /// the pair taken) and r at a wall.
    pub fn peak_contact_pressure(&self, youngs_modulus: f64, poisson_ratio: f64) -> f64 {
        let e_star = youngs_modulus / (2.0 * (1.0 - poisson_ratio * poisson_ratio));
        let p0 = |delta: f64, r_star: f64| {
            if delta > 0.0 && r_star > 0.0 {
                2.0 * e_star / std::f64::consts::PI * (delta / r_star).sqrt()
            } else {
                0.0
            }
        };
        p0(self.pair, 0.5 * self.pair_radius).max(p0(self.wall, self.wall_radius))
    }
}

/// [`LargestOverlaps`] of `p` in `fracture` (the pairs from [`near_pairs`]).
pub fn largest_overlaps(p: &ParticleState, fracture: &crate::case::Fracture) -> LargestOverlaps {
    let mut out = LargestOverlaps::default();
    let n = p.len();
    for i in 0..n {
        let (x, r) = (p.position[i], p.radius[i]);
        let w = if x.x < 0.0 {
            fracture.inlet_width
        } else {
            fracture.aperture(x.x.min(fracture.length))
        };
        let gap = (0.5 * w - x.y.abs()).min(x.z).min(fracture.height - x.z);
        if r - gap > out.wall {
            (out.wall, out.wall_radius) = (r - gap, r);
        }
    }
    near_pairs(p, |i, j| {
        let d = p.radius[i] + p.radius[j] - (p.position[i] - p.position[j]).norm();
        if d > out.pair {
            (out.pair, out.pair_radius) = (d, p.radius[i].min(p.radius[j]));
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    /// A touching chain of three (overlap 1 % of r) and one loner: 1, 2, 1, 0.
    #[test]
    fn a_chain_has_coordination_one_two_one() {
        let r = 1e-3;
        let s = 2.0 * r * 0.99;
        let pos = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(s, 0.0, 0.0),
            Vec3::new(2.0 * s, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 10.0 * r),
        ];
        let zeros = [Vec3::zeros(); 4];
        let state = ParticleState {
            component: &[],
            id: &[1, 2, 3, 4],
            position: &pos,
            velocity: &zeros,
            omega: &zeros,
            radius: &[r; 4],
        };
        assert_eq!(coordination_numbers(&state), vec![1, 2, 1, 0]);
    }

    /// The chain's pair overlap (2 % of r) and a wall overlap set by hand, and Hertz's peak
    /// pressure against its force form: p0 = 3 F / (2 pi a^2), F = (4/3) E* sqrt(R*) d^1.5,
    /// a^2 = R* d.
    #[test]
    fn the_largest_overlaps_and_their_hertz_pressure() {
        let fracture = crate::case::Fracture {
            length: 0.1,
            ..Default::default()
        };
        let r = 1.5e-4;
        let s = 2.0 * r * 0.99;
        let w = fracture.aperture(0.05);
        let pos = [
            Vec3::new(0.05, 0.0, 1e-3),
            Vec3::new(0.05 + s, 0.0, 1e-3),
            Vec3::new(0.07, 0.0, 2e-3),
            // 1 um into the upper fracture face.
            Vec3::new(0.05, 0.5 * w - r + 1e-6, 5e-3),
        ];
        let zeros = [Vec3::zeros(); 4];
        let state = ParticleState {
            component: &[],
            id: &[1, 2, 3, 4],
            position: &pos,
            velocity: &zeros,
            omega: &zeros,
            radius: &[r; 4],
        };
        let o = largest_overlaps(&state, &fracture);
        assert!((o.pair - 0.02 * r).abs() < 1e-12 * r, "{o:?}");
        assert!((o.wall - 1e-6).abs() < 1e-12, "{o:?}");
        let (e, nu) = (70e9, 0.25);
        let e_star = e / (2.0 * (1.0 - nu * nu));
        let hertz = |d: f64, r_star: f64| {
            let f = 4.0 / 3.0 * e_star * r_star.sqrt() * d.powf(1.5);
            3.0 * f / (2.0 * std::f64::consts::PI * r_star * d)
        };
        let want = hertz(o.pair, 0.5 * r).max(hertz(o.wall, r));
        let got = o.peak_contact_pressure(e, nu);
        assert!((got / want - 1.0).abs() < 1e-12, "{got} against {want}");
    }
}
