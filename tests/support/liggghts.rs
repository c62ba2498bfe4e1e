//! Shared by the tests/liggghts_*.rs files: starting LIGGGHTS on a box or the wedge, and
//! measurements written against the `ParticleSolver` trait, so the same code measures every
//! backend.
#![allow(dead_code)]

use fracseal::particles::liggghts::{process, Friction, LiggghtsSolver, Options, Setup};
use fracseal::particles::native::{NativeDem, NativeDemSettings};
use fracseal::particles::{NewParticle, ParticleSolver, ParticleState};
use fracseal::physics::contact::{hertz_contact_time, Material};
use fracseal::Vec3;

/// These tests need LIGGGHTS: fail (never skip) with the fix when it is missing.
pub fn require_liggghts() {
    assert!(
        process::available(),
        "LIGGGHTS (`liggghts`) is not installed or does not start: run scripts/setup-liggghts.sh"
    );
}

pub use super::{baseline, R};

/// The small closed box of the drag, exchange and failure tests: 4 mm around the origin, the
/// baseline material, friction 0.6 on particles and walls, DEM step `dt`, gravity `gravity`.
pub fn small_box(dt: f64, gravity: Vec3) -> Setup {
    Setup::closed_box(
        Vec3::repeat(-2e-3),
        Vec3::repeat(4e-3),
        baseline(),
        dt,
        2.0 * R,
    )
    .with_friction(Friction {
        particle: 0.6,
        wall: 0.6,
    })
    .with_gravity(gravity)
}

/// LIGGGHTS on a closed box, running in a fresh temporary folder (kept alive by the return).
pub fn liggghts_on(setup: &Setup) -> (LiggghtsSolver, tempfile::TempDir) {
    require_liggghts();
    let dir = tempfile::tempdir().expect("temporary folder");
    let s = LiggghtsSolver::start(setup, dir.path(), Options::default()).expect("LIGGGHTS starts");
    (s, dir)
}

/// The native DEM on the same set-up: material, friction, gravity, skin and the same walls
/// (as infinite planes).
pub fn native_on(setup: &Setup) -> NativeDem {
    let mut settings = NativeDemSettings::new(setup.material);
    settings.friction = setup.friction;
    settings.wall_friction = setup.wall_friction;
    settings.rolling_friction = setup.rolling_friction;
    settings.gravity = setup.gravity;
    settings.skin = setup.skin;
    settings.walls = setup.walls.iter().map(|w| w.plane).collect();
    settings.blend = setup.blend.clone();
    NativeDem::new(settings).expect("native DEM")
}

/// Index of particle `id` in a state (backends order particles differently).
pub fn index(st: &ParticleState, id: u64) -> usize {
    st.id
        .iter()
        .position(|&i| i == id)
        .unwrap_or_else(|| panic!("no particle {id}"))
}

pub fn particle(id: u64, x: Vec3, v: Vec3, r: f64) -> NewParticle {
    NewParticle {
        component: 0,
        id,
        position: x,
        velocity: v,
        radius: r,
    }
}

/// The result of an impact: contact start and end times (interpolated between advances),
/// and the state after it.
#[derive(Debug, Clone, Copy)]
pub struct Impact {
    pub contact_time: f64,
    pub velocity: [Vec3; 2],
    pub omega: [Vec3; 2],
}

/// Advance in chunks of `chunk` steps until `gap` (negative while in contact) has gone
/// negative and positive again; the crossing times are interpolated linearly.
pub fn measure_impact(
    s: &mut dyn ParticleSolver,
    dt: f64,
    chunk: usize,
    max_steps: usize,
    gap: &dyn Fn(&dyn ParticleSolver) -> f64,
) -> Impact {
    let mut t = 0.0;
    let mut g_prev = gap(s);
    assert!(g_prev > 0.0, "starts in contact");
    let (mut t_in, mut t_out) = (None, None);
    let mut steps = 0;
    while steps < max_steps {
        s.advance(dt, chunk).expect("advance");
        steps += chunk;
        let t_new = t + chunk as f64 * dt;
        let g = gap(s);
        if t_in.is_none() && g <= 0.0 {
            t_in = Some(t + (t_new - t) * g_prev / (g_prev - g));
        } else if t_in.is_some() && g > 0.0 {
            t_out = Some(t + (t_new - t) * g_prev / (g_prev - g));
            break;
        }
        t = t_new;
        g_prev = g;
    }
    let (Some(a), Some(b)) = (t_in, t_out) else {
        panic!("no complete contact within {max_steps} steps (t_in {t_in:?})");
    };
    let st = s.state();
    // Ids 1 and 2 (a single particle fills both slots).
    let pick = |k: usize| index(&st, if st.len() > 1 { k as u64 + 1 } else { st.id[0] });
    Impact {
        contact_time: b - a,
        velocity: [st.velocity[pick(0)], st.velocity[pick(1)]],
        omega: [st.omega[pick(0)], st.omega[pick(1)]],
    }
}

/// Two spheres of radius `r` closing head-on along x at relative speed `2 v`.
pub fn head_on(s: &mut dyn ParticleSolver, r: f64, v: f64, dt: f64) -> Impact {
    let gap0 = 0.02 * r;
    s.insert(&[
        particle(
            1,
            Vec3::new(-(r + 0.5 * gap0), 0.0, 0.0),
            Vec3::new(v, 0.0, 0.0),
            r,
        ),
        particle(
            2,
            Vec3::new(r + 0.5 * gap0, 0.0, 0.0),
            Vec3::new(-v, 0.0, 0.0),
            r,
        ),
    ])
    .expect("insert");
    let gap = move |s: &dyn ParticleSolver| {
        let st = s.state();
        (st.position[index(&st, 2)] - st.position[index(&st, 1)]).norm() - 2.0 * r
    };
    measure_impact(s, dt, 10, 20_000, &gap)
}

/// A sphere of radius `r` hitting the plane through `point` with inward unit normal `n`,
/// with normal speed `vn` and tangential velocity `vt` (perpendicular to n).
pub fn wall_impact(
    s: &mut dyn ParticleSolver,
    r: f64,
    point: Vec3,
    n: Vec3,
    vn: f64,
    vt: Vec3,
    dt: f64,
) -> Impact {
    let x0 = point + n * (r * 1.01);
    s.insert(&[particle(1, x0, -n * vn + vt, r)])
        .expect("insert");
    let gap = move |s: &dyn ParticleSolver| (s.state().position[0] - point).dot(&n) - r;
    measure_impact(s, dt, 10, 20_000, &gap)
}

/// The damped Hertz normal contact of DESIGN.md section 3, integrated with RK4: the normal
/// force F_n = k_n d - gamma_n d' is not clamped, and the contact ends when the overlap d
/// returns to 0. Returns (contact time, restitution, integral of |F_n| dt / m*).
pub fn hertz_normal_reference(
    m_eff: f64,
    r_eff: f64,
    e_eff: f64,
    beta: f64,
    v: f64,
) -> (f64, f64, f64) {
    let sqrt56 = (5.0f64 / 6.0).sqrt();
    let force = |d: f64, dd: f64| {
        let d = d.max(0.0);
        let sq = (r_eff * d).sqrt();
        let kn = 4.0 / 3.0 * e_eff * sq;
        let sn = 2.0 * e_eff * sq;
        let gamma_n = -2.0 * sqrt56 * beta * (sn * m_eff).sqrt();
        kn * d + gamma_n * dd
    };
    // State: overlap d and its rate dd (approach positive).
    let t_scale = hertz_contact_time(m_eff, r_eff, e_eff, v);
    let h = t_scale / 200_000.0;
    let (mut d, mut dd, mut t, mut imp) = (0.0f64, v, 0.0f64, 0.0f64);
    let acc = |d: f64, dd: f64| -force(d, dd) / m_eff;
    loop {
        let k1 = (dd, acc(d, dd));
        let k2 = (
            dd + 0.5 * h * k1.1,
            acc(d + 0.5 * h * k1.0, dd + 0.5 * h * k1.1),
        );
        let k3 = (
            dd + 0.5 * h * k2.1,
            acc(d + 0.5 * h * k2.0, dd + 0.5 * h * k2.1),
        );
        let k4 = (dd + h * k3.1, acc(d + h * k3.0, dd + h * k3.1));
        let d_new = d + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        let dd_new = dd + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        imp += 0.5 * h * (force(d, dd).abs() + force(d_new, dd_new).abs()) / m_eff;
        if d_new <= 0.0 && t > 0.0 {
            let frac = d / (d - d_new);
            return (t + frac * h, -(dd + frac * (dd_new - dd)) / v, imp);
        }
        d = d_new;
        dd = dd_new;
        t += h;
    }
}

/// The pour of the issue: `n` soft spheres (E = 10 MPa, d = 2 mm) on a jittered lattice in a
/// 20 mm x 20 mm x 80 mm box, the same for every backend (seeded).
pub struct Pour {
    pub material: Material,
    pub friction: f64,
    pub radius: f64,
    pub origin: Vec3,
    pub size: Vec3,
    pub dt: f64,
    pub particles: Vec<NewParticle>,
}

pub fn pour(n: usize) -> Pour {
    use rand::{Rng, SeedableRng};
    let material = Material {
        youngs_modulus: 10e6,
        poisson_ratio: 0.3,
        restitution: 0.5,
        density: 2700.0,
    };
    let radius = 1e-3;
    let size = Vec3::new(20e-3, 20e-3, 80e-3);
    let spacing = 2.4e-3;
    let per_row = 8;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let particles = (0..n)
        .map(|i| {
            let (ix, iy, iz) = (
                i % per_row,
                (i / per_row) % per_row,
                i / (per_row * per_row),
            );
            let jitter = |rng: &mut rand_chacha::ChaCha8Rng| rng.gen_range(-0.1e-3..0.1e-3);
            let x = Vec3::new(
                (ix as f64 + 0.5) * spacing + 0.4e-3 + jitter(&mut rng),
                (iy as f64 + 0.5) * spacing + 0.4e-3 + jitter(&mut rng),
                (iz as f64 + 0.5) * spacing + 0.2e-3,
            );
            let v = Vec3::new(
                rng.gen_range(-0.05..0.05),
                rng.gen_range(-0.05..0.05),
                rng.gen_range(-0.05..0.0),
            );
            particle(i as u64 + 1, x, v, radius)
        })
        .collect();
    // About 22 % of the Rayleigh time (9.0e-5 s).
    let dt = 2e-5;
    assert!(dt < 0.25 * material.rayleigh_time(radius));
    Pour {
        material,
        friction: 0.6,
        radius,
        origin: Vec3::zeros(),
        size,
        dt,
        particles,
    }
}

/// Volume of a sphere (centre height c, radius r) between the planes z = a and z = b.
pub fn sphere_slab_volume(c: f64, r: f64, a: f64, b: f64) -> f64 {
    let lo = a.max(c - r);
    let hi = b.min(c + r);
    if hi <= lo {
        return 0.0;
    }
    let prim = |z: f64| std::f64::consts::PI * (r * r * z - (z - c).powi(3) / 3.0);
    prim(hi) - prim(lo)
}

/// Bulk packing fraction of a settled bed over the whole cross-section, in the slab from two
/// diameters above the floor to two diameters below the surface (the 95th percentile of the
/// particle tops). Partial spheres are cut exactly, so there is no counting noise.
pub fn bulk_packing(s: &dyn ParticleSolver, p: &Pour) -> (f64, f64) {
    let st = s.state();
    let mut tops: Vec<f64> = (0..st.len())
        .map(|i| st.position[i].z + st.radius[i])
        .collect();
    tops.sort_by(f64::total_cmp);
    let surface = tops[(0.95 * tops.len() as f64) as usize];
    let d = 2.0 * p.radius;
    let (a, b) = (p.origin.z + 2.0 * d, surface - 2.0 * d);
    let solid: f64 = (0..st.len())
        .map(|i| sphere_slab_volume(st.position[i].z, st.radius[i], a, b))
        .sum();
    (solid / (p.size.x * p.size.y * (b - a)), surface)
}

/// Pour and settle for `duration` seconds; returns (packing fraction, surface height, mean
/// speed at the end, wall seconds).
pub fn run_pour(s: &mut dyn ParticleSolver, p: &Pour, duration: f64) -> (f64, f64, f64, f64) {
    let t0 = std::time::Instant::now();
    s.insert(&p.particles).expect("insert the pour");
    let chunk = 1000;
    let steps = (duration / p.dt).round() as usize;
    let mut done = 0;
    while done < steps {
        let n = chunk.min(steps - done);
        s.advance(p.dt, n).expect("advance the pour");
        done += n;
    }
    let st = s.state();
    assert_eq!(st.len(), p.particles.len(), "no particle lost");
    let mean_speed = st.velocity.iter().map(|v| v.norm()).sum::<f64>() / st.len() as f64;
    let (phi, surface) = bulk_packing(s, p);
    (phi, surface, mean_speed, t0.elapsed().as_secs_f64())
}
