//! The pour: spheres from a loose random start settle onto the duct's floor (module docs of
//! [`super`]).

use super::*;

/// What the pour did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PourRecord {
    /// Simulated time of the pour, s.
    pub simulated_s: f64,
    pub dem_step_s: f64,
    pub dem_steps: usize,
    /// Fastest sphere at the end, m/s, and the rest threshold it had to fall below.
    pub final_max_speed: f64,
    pub rest_speed: f64,
    /// Height of the loose random start and of the settled bed's top sphere centre, m.
    pub start_height: f64,
    pub bed_top: f64,
}

/// Volume fraction of the loose random start (random sequential addition, below its jamming
/// limit of about 0.38 so that placement takes few attempts).
const START_FRACTION: f64 = 0.3;

/// The longest pour, in fall times sqrt(2 H / g) from the start's height H.
const MAX_POUR_FALL_TIMES: f64 = 8.0;

/// Pour and settle the bed (module docs); positions with the floor at z = 0.
pub fn pour(s: &ErgunSettings, backends: &Backends) -> Result<(Vec<NewParticle>, PourRecord)> {
    let d = s.diameter;
    let r = 0.5 * d;
    let w = s.width_d * d;
    ensure!(s.width_d >= 2.0, "the duct is too narrow for the spheres");
    let radii = s.radii();
    // The solid volume (for one size as it always was computed: n v_p).
    let v: f64 = match s.fines {
        None => s.particles as f64 * crate::physics::sphere_volume(r),
        Some(_) => radii
            .iter()
            .map(|r| crate::physics::sphere_volume(*r))
            .sum(),
    };
    let height = v / (START_FRACTION * w * w) + d;
    let start =
        crate::particles::packing::random_box_packing_of(Vec3::new(w, w, height), &radii, s.seed)
            .context("placing the loose random start of the bed")?;
    let mut case = base_case(s);
    case.fluid.gravity = s.pour_gravity_g * 9.81;
    case.particles.restitution = s.pour_restitution;
    // No fluid in the pour: the step is the Rayleigh fraction alone, not the 1e-7 s cap.
    case.time.dem_step_max = 1.0;
    let dem_step = case.derived().dem_step_s;
    let mut dem =
        backends.box_particles(&case, Vec3::zeros(), Vec3::new(w, w, height), dem_step)?;
    dem.insert(&start)?;
    dem.set_coupling(&CouplingForces::default())?;
    let g = case.fluid.gravity;
    let chunk = (1e-3 / dem_step).ceil() as usize;
    let chunk_s = chunk as f64 * dem_step;
    let fall = (2.0 * height / g).sqrt();
    let max_chunks = (MAX_POUR_FALL_TIMES * fall / chunk_s).ceil() as usize;
    let rest_speed = s.rest_fraction * (g * d).sqrt();
    let mut vmax = f64::INFINITY;
    let mut n = 0;
    while n < max_chunks {
        dem.advance(dem_step, chunk).context("pouring the bed")?;
        n += 1;
        vmax = dem
            .state()
            .velocity
            .iter()
            .map(|v| v.norm())
            .fold(0.0, f64::max);
        ensure!(vmax.is_finite(), "the pour diverged");
        if n as f64 * chunk_s > fall && vmax < rest_speed {
            break;
        }
    }
    ensure!(
        vmax < rest_speed,
        "the bed did not come to rest within {:.0} ms ({MAX_POUR_FALL_TIMES} fall times): fastest sphere {vmax:.3e} m/s, rest below {rest_speed:.3e} m/s",
        max_chunks as f64 * chunk_s * 1e3
    );
    let st = dem.state();
    let bed: Vec<NewParticle> = (0..st.len())
        .map(|i| NewParticle {
            component: 0,
            id: st.id[i],
            position: st.position[i],
            velocity: Vec3::zeros(),
            radius: st.radius[i],
        })
        .collect();
    let record = PourRecord {
        simulated_s: n as f64 * chunk_s,
        dem_step_s: dem_step,
        dem_steps: n * chunk,
        final_max_speed: vmax,
        rest_speed,
        start_height: height,
        bed_top: bed.iter().map(|p| p.position.z).fold(0.0, f64::max),
    };
    Ok((bed, record))
}
