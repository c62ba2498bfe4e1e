//! Contacts seen from the particle state alone (positions and radii), so every backend gets
//! the same definition: the coordination number of a particle is the number of other
//! particles it overlaps (|x_i - x_j| < r_i + r_j). Wall contacts do not count.

use crate::particles::ParticleState;
use std::collections::HashMap;

/// The coordination number of every particle, in the state's order. A hash grid of cells as
/// wide as the largest diameter: O(n).
pub fn coordination_numbers(p: &ParticleState) -> Vec<u32> {
    let n = p.len();
    let mut count = vec![0u32; n];
    let r_max = p.radius.iter().copied().fold(0.0, f64::max);
    if n < 2 || r_max <= 0.0 || !r_max.is_finite() {
        return count;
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
                    for &j in cell {
                        if j != i
                            && (p.position[i] - p.position[j]).norm() < p.radius[i] + p.radius[j]
                        {
                            count[i] += 1;
                        }
                    }
                }
            }
        }
    }
    count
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
            id: &[1, 2, 3, 4],
            position: &pos,
            velocity: &zeros,
            omega: &zeros,
            radius: &[r; 4],
        };
        assert_eq!(coordination_numbers(&state), vec![1, 2, 1, 0]);
    }
}
