//! The test beds the native DEM's unit tests share: a jostling cluster, its state by id, and
//! a run on a pool of a given size.

use super::{NativeDem, NativeDemSettings};
use crate::particles::{NewParticle, ParticleSolver};
use crate::physics::contact::Material;
use crate::Vec3;
use rand::{Rng, SeedableRng};

/// The tests' stiff grains (E = 70 GPa, 2700 kg/m3).
pub(super) fn material() -> Material {
    Material {
        youngs_modulus: 70e9,
        poisson_ratio: 0.3,
        restitution: 0.5,
        density: 2700.0,
    }
}

/// A jostling cluster: random positions with slight overlaps and random velocities, so
/// that contacts form, slide, break and the lists are rebuilt.
pub(super) fn cluster(skin: f64, n: usize) -> NativeDem {
    let mut s = NativeDemSettings::new(material());
    s.skin = skin;
    let mut dem = NativeDem::new(s).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let r = 0.165e-3;
    // A cubic lattice with neighbours overlapping by 1e-4 d, jiggled by random velocities.
    let m = (n as f64).cbrt().ceil() as usize;
    let a = 2.0 * r * (1.0 - 1e-4);
    let ps: Vec<NewParticle> = (0..n)
        .map(|k| NewParticle {
            component: 0,
            id: 100 + k as u64,
            position: Vec3::new(
                (k % m) as f64 * a,
                ((k / m) % m) as f64 * a,
                (k / (m * m)) as f64 * a,
            ),
            velocity: Vec3::new(
                rng.gen_range(-0.5..0.5),
                rng.gen_range(-0.5..0.5),
                rng.gen_range(-0.5..0.5),
            ),
            radius: r,
        })
        .collect();
    dem.insert(&ps).unwrap();
    dem
}

/// Id, position, velocity and spin of every particle, by id.
pub(super) fn by_id(dem: &NativeDem) -> Vec<(u64, Vec3, Vec3, Vec3)> {
    let st = dem.state();
    let mut v: Vec<_> = (0..st.len())
        .map(|i| (st.id[i], st.position[i], st.velocity[i], st.omega[i]))
        .collect();
    v.sort_by_key(|e| e.0);
    v
}

/// `steps` steps of 2e-8 s on a pool of `threads` threads.
pub(super) fn run_on(dem: &mut NativeDem, threads: usize, steps: usize) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| dem.advance(2e-8, steps).unwrap());
}
