//! Dense packings of equal spheres in the wedge fracture, reproducible from a seed (for the DEM
//! benchmark and for tests that need a packed bed).
//!
//! Method: sequential placement from the bottom up over candidate sites of close-packed layers
//! (a hexagonal lattice in the x-z plane with spacing d (1 + 1e-5), stacked across the
//! aperture every d sqrt(2/3) with the usual offset), as many layers as the local aperture
//! holds. Each candidate gets a random jitter (from the seed) and is accepted when it clears
//! the walls and every sphere already placed. Where the number of layers changes along the
//! wedge the lattice breaks up and the acceptance test resolves the conflicts, so the result
//! is dense (close-packed where the aperture allows) but not a perfect crystal. The gaps are
//! nanometres: a short settle under gravity closes them into contacts.
//!
//! [`random_box_packing`] is the loose random start of a poured bed (the Ergun validation):
//! random sequential addition of non-overlapping spheres in a box, uniform over the room their
//! centres have. It is random by construction (no lattice), and at a volume fraction of 0.3 or
//! so (the jamming limit of random sequential addition is about 0.38) it places spheres in a
//! few attempts each, so a pour from it only has to fall a fraction of the bed's height.

use crate::case::Fracture;
use crate::geometry::walls::wedge_walls;
use crate::particles::NewParticle;
use crate::Vec3;
use anyhow::{bail, ensure, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Relative gap of the lattice (spacing d (1 + GAP)).
const GAP: f64 = 1e-5;

/// `n` spheres of `radius` packed from the bottom of the wedge (without its inlet channel),
/// ids 1..=n, at rest.
pub fn wedge_packing(f: &Fracture, radius: f64, n: usize, seed: u64) -> Result<Vec<NewParticle>> {
    ensure!(radius > 0.0, "radius must be positive, got {radius}");
    let d = 2.0 * radius;
    ensure!(
        d <= f.outlet_width.min(f.inlet_width),
        "spheres of diameter {d} m do not fit the narrowest aperture {} m",
        f.outlet_width.min(f.inlet_width)
    );
    let walls = wedge_walls(&Fracture {
        inlet_channel_length: 0.0,
        ..f.clone()
    });
    let a = d * (1.0 + GAP);
    let jitter = 0.25 * GAP * d;
    let clearance = radius * (1.0 + 0.1 * GAP);
    let row_dz = a * 3f64.sqrt() / 2.0;
    let layer_dy = a * (2.0f64 / 3.0).sqrt();
    let layer_off = Vec3::new(0.5 * a, 0.0, a / (2.0 * 3f64.sqrt()));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);

    // A cell grid of accepted spheres (cells of one diameter) for the overlap test.
    let h = a;
    let nx = (f.length / h).ceil() as usize + 1;
    let ny = (f.inlet_width / h).ceil() as usize + 1;
    let nz = (f.height / h).ceil() as usize + 1;
    let y0 = -0.5 * f.inlet_width;
    let cell = |p: &Vec3| -> (usize, usize, usize) {
        (
            ((p.x / h).max(0.0) as usize).min(nx - 1),
            (((p.y - y0) / h).max(0.0) as usize).min(ny - 1),
            ((p.z / h).max(0.0) as usize).min(nz - 1),
        )
    };
    // More spheres than fill the wedge's bounding box cannot fit: say so before allocating.
    let bound =
        (f.length * f.inlet_width * f.height / crate::physics::sphere_volume(radius)).ceil();
    ensure!(
        (n as f64) <= bound,
        "at most {bound:.0} spheres of radius {radius} m fit the wedge's bounding box, {n} asked"
    );
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); nx * ny * nz];
    let mut placed: Vec<Vec3> = Vec::with_capacity(n);

    let mut row = 0usize;
    while placed.len() < n {
        let z_row = radius * (1.0 + GAP) + row as f64 * row_dz;
        if z_row > f.height - radius {
            bail!(
                "only {} spheres of radius {radius} m fit the wedge, {n} asked",
                placed.len()
            );
        }
        let x_shift = if row % 2 == 1 { 0.5 * a } else { 0.0 };
        let mut i = 0usize;
        loop {
            let x = radius + x_shift + i as f64 * a;
            if x > f.length - radius {
                break;
            }
            i += 1;
            // Layers across the aperture at this x (the narrower side of the sphere).
            let half_room = 0.5 * f.aperture(x + radius) - clearance * 1.0001;
            if half_room < 0.0 {
                continue;
            }
            let n_layers = 1 + (2.0 * half_room / layer_dy).floor() as usize;
            for l in 0..n_layers {
                let y = (l as f64 - 0.5 * (n_layers - 1) as f64) * layer_dy;
                let mut p = Vec3::new(x, y, z_row);
                if l % 2 == 1 {
                    p += layer_off;
                }
                // Random jitter inside a ball of radius `jitter`.
                let dir = loop {
                    let v = Vec3::new(
                        rng.gen_range(-1.0..1.0),
                        rng.gen_range(-1.0..1.0),
                        rng.gen_range(-1.0..1.0),
                    );
                    if v.norm_squared() <= 1.0 {
                        break v;
                    }
                };
                p += dir * jitter;
                if walls.iter().any(|w| w.distance(&p) < clearance) || p.x > f.length - radius {
                    continue;
                }
                let (cx, cy, cz) = cell(&p);
                let mut clear = true;
                'search: for zz in cz.saturating_sub(1)..(cz + 2).min(nz) {
                    for yy in cy.saturating_sub(1)..(cy + 2).min(ny) {
                        for xx in cx.saturating_sub(1)..(cx + 2).min(nx) {
                            for &k in &grid[xx + nx * (yy + ny * zz)] {
                                if (placed[k as usize] - p).norm_squared() < d * d {
                                    clear = false;
                                    break 'search;
                                }
                            }
                        }
                    }
                }
                if clear {
                    grid[cx + nx * (cy + ny * cz)].push(placed.len() as u32);
                    placed.push(p);
                    if placed.len() == n {
                        break;
                    }
                }
            }
            if placed.len() == n {
                break;
            }
        }
        row += 1;
    }
    Ok(at_rest(placed, radius))
}

/// `n` spheres of `radius` at random non-overlapping positions in the box [0, size] (random
/// sequential addition, module docs), ids 1..=n, at rest, clear of the walls and of each other
/// by 1e-3 radius. An error when they do not fit within 1000 attempts per sphere.
pub fn random_box_packing(
    size: Vec3,
    radius: f64,
    n: usize,
    seed: u64,
) -> Result<Vec<NewParticle>> {
    random_box_packing_of(size, &vec![radius; n], seed)
}

/// [`random_box_packing`] of spheres of the given radii, placed in the order given (the
/// largest first packs best), ids 1..=n. For equal radii it draws what
/// [`random_box_packing`] always drew.
pub fn random_box_packing_of(size: Vec3, radii: &[f64], seed: u64) -> Result<Vec<NewParticle>> {
    let n = radii.len();
    let r_max = radii.iter().copied().fold(0.0, f64::max);
    ensure!(
        radii.iter().all(|r| *r > 0.0 && r.is_finite()),
        "radius must be positive, got {:?}",
        radii.iter().find(|r| !(**r > 0.0 && r.is_finite()))
    );
    // Grid cells of the largest diameter: a sphere's partners lie in the 27 around it.
    let d = 2.0 * r_max;
    let clear_of = |r: f64| r * (1.0 + 1e-3);
    ensure!(
        size.iter().all(|&s| s > 2.0 * clear_of(r_max)),
        "spheres of diameter {d} m do not fit a box of {size:?} m"
    );
    let dims = size.map(|s| (s / d).ceil().max(1.0) as usize);
    let cell = |p: &Vec3| -> [usize; 3] {
        [0, 1, 2].map(|a| ((p[a] / d).max(0.0) as usize).min(dims[a] - 1))
    };
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
    let mut placed: Vec<Vec3> = Vec::with_capacity(n);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let max_attempts = 1000 * n as u64 + 1000;
    let mut attempts = 0u64;
    while placed.len() < n {
        attempts += 1;
        let (r, clear) = (radii[placed.len()], clear_of(radii[placed.len()]));
        if attempts > max_attempts {
            let volume: f64 = radii[..placed.len()]
                .iter()
                .map(|r| crate::physics::sphere_volume(*r))
                .sum();
            bail!(
                "only {} of {n} spheres of radius {r} m fit the box {size:?} m by random sequential addition (volume fraction {:.3}): make the box larger",
                placed.len(),
                volume / (size.x * size.y * size.z)
            );
        }
        let p = Vec3::new(
            rng.gen_range(clear..size.x - clear),
            rng.gen_range(clear..size.y - clear),
            rng.gen_range(clear..size.z - clear),
        );
        let c = cell(&p);
        let mut free = true;
        'search: for zz in c[2].saturating_sub(1)..(c[2] + 2).min(dims[2]) {
            for yy in c[1].saturating_sub(1)..(c[1] + 2).min(dims[1]) {
                for xx in c[0].saturating_sub(1)..(c[0] + 2).min(dims[0]) {
                    for &k in &grid[xx + dims[0] * (yy + dims[1] * zz)] {
                        // clear + clear is exactly 2 clear: equal radii test as they did.
                        let reach = clear + clear_of(radii[k as usize]);
                        if (placed[k as usize] - p).norm_squared() < reach * reach {
                            free = false;
                            break 'search;
                        }
                    }
                }
            }
        }
        if free {
            grid[c[0] + dims[0] * (c[1] + dims[1] * c[2])].push(placed.len() as u32);
            placed.push(p);
        }
    }
    Ok(at_rest_sized(placed, radii))
}

/// Volume fraction of spheres of `radius` in the wedge below the top of the packing.
pub fn packing_fraction(f: &Fracture, particles: &[NewParticle]) -> f64 {
    let top = particles
        .iter()
        .map(|p| p.position.z + p.radius)
        .fold(0.0, f64::max);
    let v: f64 = particles
        .iter()
        .map(|p| crate::physics::sphere_volume(p.radius))
        .sum();
    v / (f.length * top * 0.5 * (f.inlet_width + f.outlet_width))
}

/// Spheres at rest at `positions`, numbered from 1.
fn at_rest(positions: Vec<Vec3>, radius: f64) -> Vec<NewParticle> {
    let radii = vec![radius; positions.len()];
    at_rest_sized(positions, &radii)
}

/// Spheres at `positions` with the given radii, at rest, ids 1..=n.
fn at_rest_sized(positions: Vec<Vec3>, radii: &[f64]) -> Vec<NewParticle> {
    positions
        .into_iter()
        .zip(radii)
        .enumerate()
        .map(|(k, (p, &radius))| NewParticle {
            component: 0,
            id: k as u64 + 1,
            position: p,
            velocity: Vec3::zeros(),
            radius,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packing_is_reproducible_and_overlap_free() {
        let f = Fracture::default();
        let r = 0.165e-3;
        let a = wedge_packing(&f, r, 2000, 5).unwrap();
        let b = wedge_packing(&f, r, 2000, 5).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.len(), 2000);
        let walls = wedge_walls(&f);
        for (i, p) in a.iter().enumerate() {
            assert!(walls.iter().all(|w| w.distance(&p.position) >= r));
            for q in &a[i + 1..] {
                assert!((p.position - q.position).norm() >= 2.0 * r);
            }
        }
        let phi = packing_fraction(&f, &a);
        assert!(phi > 0.4, "packing fraction {phi}");
    }

    #[test]
    fn random_box_packing_is_reproducible_random_and_overlap_free() {
        let (r, size) = (0.5e-3, Vec3::new(10e-3, 10e-3, 30e-3));
        let a = random_box_packing(size, r, 1000, 3).unwrap();
        assert_eq!(a, random_box_packing(size, r, 1000, 3).unwrap());
        assert_ne!(a, random_box_packing(size, r, 1000, 4).unwrap());
        for (i, p) in a.iter().enumerate() {
            assert!((0..3).all(|k| p.position[k] >= r && p.position[k] <= size[k] - r));
            for q in &a[i + 1..] {
                assert!((p.position - q.position).norm() >= 2.0 * r);
            }
        }
        // Uniform: each half of the box holds about half the spheres (binomial sd ~16).
        let low = a.iter().filter(|p| p.position.z < 0.5 * size.z).count();
        assert!(
            (low as i64 - 500).abs() < 80,
            "{low} of 1000 in the lower half"
        );
        // Too many for random sequential addition (fraction 0.5 > 0.38) is an error.
        let e = random_box_packing(Vec3::new(5e-3, 5e-3, 5e-3), r, 120, 1).unwrap_err();
        assert!(e.to_string().contains("make the box larger"), "{e}");
    }

    #[test]
    fn too_many_spheres_is_an_error() {
        let f = Fracture {
            height: 1e-3,
            ..Fracture::default()
        };
        let e = wedge_packing(&f, 0.165e-3, 100_000, 1).unwrap_err();
        assert!(e.to_string().contains("fit the wedge"), "{e}");
    }
}
