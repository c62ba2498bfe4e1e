//! The frozen bed in the duct: the particle solver that holds it, the flow at each velocity,
//! the simulated and the drag law's dp/L (module docs of [`super`]).

use super::*;

/// A particle solver that holds its spheres fixed (module docs).
pub struct FrozenBed {
    id: Vec<u64>,
    position: Vec<Vec3>,
    velocity: Vec<Vec3>,
    omega: Vec<Vec3>,
    radius: Vec<f64>,
}

impl FrozenBed {
    pub fn new(p: &[NewParticle]) -> FrozenBed {
        FrozenBed {
            id: p.iter().map(|p| p.id).collect(),
            position: p.iter().map(|p| p.position).collect(),
            velocity: vec![Vec3::zeros(); p.len()],
            omega: vec![Vec3::zeros(); p.len()],
            radius: p.iter().map(|p| p.radius).collect(),
        }
    }
}

impl ParticleSolver for FrozenBed {
    fn name(&self) -> &'static str {
        "frozen"
    }
    fn insert(&mut self, p: &[NewParticle]) -> Result<()> {
        ensure!(p.is_empty(), "a frozen bed takes no new particles");
        Ok(())
    }
    fn remove(&mut self, ids: &[u64]) -> Result<()> {
        let keep: Vec<bool> = self.id.iter().map(|i| !ids.contains(i)).collect();
        let mut k = keep.iter();
        self.id.retain(|_| *k.next().unwrap_or(&true));
        for v in [&mut self.position, &mut self.velocity, &mut self.omega] {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&true));
        }
        let mut k = keep.iter();
        self.radius.retain(|_| *k.next().unwrap_or(&true));
        Ok(())
    }
    fn set_coupling(&mut self, _forces: &CouplingForces) -> Result<()> {
        Ok(())
    }
    fn advance(&mut self, _dt: f64, _steps: usize) -> Result<()> {
        Ok(())
    }
    fn state(&self) -> ParticleState<'_> {
        ParticleState {
            component: &[],
            id: &self.id,
            position: &self.position,
            velocity: &self.velocity,
            omega: &self.omega,
            radius: &self.radius,
        }
    }
}

/// Invert a monotone increasing f: the x with f(x) = y, x in (0, hi].
fn invert(f: impl Fn(f64) -> f64, y: f64, mut hi: f64) -> f64 {
    // Bounded: a cell without resistance (eps = 1) takes any flow.
    for _ in 0..2000 {
        if f(hi) >= y || !hi.is_finite() {
            break;
        }
        hi *= 2.0;
    }
    bisect(0.0, hi, Midpoint::Arithmetic, 0.0, 100, |x| f(x) < y)
}

/// Clear cell columns upstream of the bed (the plug inlet).
const CLEAR_COLUMNS: usize = 2;

/// Bed columns at the entry left out of the measured section (module docs).
pub const ENTRY_COLUMNS: usize = 2;

/// Mean of `f` over the cross-section cells of column `i`.
fn column_mean(m: &Mesh, i: usize, f: impl Fn(usize) -> f64) -> f64 {
    let mut sum = 0.0;
    for k in 0..m.nz {
        for j in 0..m.ny {
            sum += f(m.cell(i, j, k));
        }
    }
    sum / (m.ny * m.nz) as f64
}

/// The pressure drop per length of each measured column, from the face pressures the finite
/// volumes balance the drag with: the linear interpolation of the column-mean p_rgh between
/// neighbouring columns, and p_rgh = 0 on the outlet face.
fn column_drops(m: &Mesh, pressure: &[f64], first: usize, h: f64) -> Vec<f64> {
    let p: Vec<f64> = (0..m.nx)
        .map(|i| column_mean(m, i, |c| pressure[c]))
        .collect();
    let face = |i: usize| {
        if i == m.nx {
            0.0
        } else {
            0.5 * (p[i - 1] + p[i])
        }
    };
    (first..m.nx).map(|i| (face(i) - face(i + 1)) / h).collect()
}

/// The drag law's pressure gradient for the columns of a measured eps field at superficial
/// velocity `u` (module docs: parallel cells under one gradient per column).
///
/// A cell of a two-size bed holding the share `fines[c]` of its solid volume in fines has the
/// gradient of each size's bed at its eps weighted by their shares: with per-particle drag
/// (model A) the force per unit volume is the sum over sizes of n_k F_k, n_k = phi_k (1 - eps)
/// / V_k, each size at its own Re_p.
fn implied_column_gradient(s: &ErgunSettings, eps: &[f64], fines: &[f64], u: f64) -> f64 {
    let (d, rho, mu) = (s.diameter, s.fluid_density, s.viscosity);
    let cell_gradient = |c: usize, x: f64| match s.fines {
        None => s.drag_law.bed_gradient(d, eps[c], rho, mu, x),
        Some(f) => {
            (1.0 - fines[c]) * s.drag_law.bed_gradient(d, eps[c], rho, mu, x)
                + fines[c] * s.drag_law.bed_gradient(f.diameter, eps[c], rho, mu, x)
        }
    };
    let mean_u = |gr: f64| {
        (0..eps.len())
            .map(|c| invert(|x| cell_gradient(c, x), gr, u))
            .sum::<f64>()
            / eps.len() as f64
    };
    invert(mean_u, u, s.drag_law.bed_gradient(d, 0.4, rho, mu, u))
}

/// Each cell's share of its solid volume in fines (spheres of `fines_radius`), by the cell
/// of each sphere's centre; zeros for a one-size bed, and for a cell without spheres.
fn fines_by_cell(m: &Mesh, bed: &[NewParticle], fines_radius: Option<f64>) -> Vec<f64> {
    let mut fines = vec![0.0; m.n_cells()];
    let Some(rf) = fines_radius else {
        return fines;
    };
    let mut total = vec![0.0; m.n_cells()];
    for p in bed {
        if let Some(c) = m.locate(&p.position) {
            let v = p.radius.powi(3);
            total[c] += v;
            if p.radius == rf {
                fines[c] += v;
            }
        }
    }
    for (f, t) in fines.iter_mut().zip(&total) {
        if *t > 0.0 {
            *f /= t;
        }
    }
    fines
}

/// Fluid through a settled bed (floor at z = 0) at every velocity of `s` (module docs).
pub fn measure(
    s: &ErgunSettings,
    bed: &[NewParticle],
    pour_record: PourRecord,
    pour_seconds: f64,
    backends: &Backends,
) -> Result<ErgunResult> {
    ensure!(
        !s.velocities.is_empty() && s.velocities.iter().all(|u| *u > 0.0 && u.is_finite()),
        "the packed bed needs positive superficial velocities, got {:?}",
        s.velocities
    );
    ensure!(s.cells_across >= 1, "cells_across must be at least 1");
    let d = s.diameter;
    let w = s.width_d * d;
    let h = w / s.cells_across as f64;
    let top = bed.iter().map(|p| p.position.z).fold(0.0, f64::max);
    let n_bed = ((top - 2.0 * d) / h).floor() as usize;
    ensure!(
        n_bed >= ENTRY_COLUMNS + 2,
        "the bed ({top:.3e} m high) is too short for {} cell columns of {h:.3e} m ({ENTRY_COLUMNS} entry columns and two measured): pour more spheres",
        ENTRY_COLUMNS + 2
    );
    // Turn the bed: floor at x = 0, flow along +x.
    let turned: Vec<NewParticle> = bed
        .iter()
        .map(|p| NewParticle {
            component: 0,
            position: Vec3::new(p.position.z, p.position.y, w - p.position.x),
            ..*p
        })
        .collect();
    let nx = CLEAR_COLUMNS + n_bed;
    let origin = Vec3::new(-(CLEAR_COLUMNS as f64) * h, 0.0, 0.0);
    let size = Vec3::new(nx as f64 * h, w, w);
    let patches = Mesh::duct_patches();
    let (rho, mu) = (s.fluid_density, s.viscosity);
    // The measured columns: every bed column after the entry.
    let first = CLEAR_COLUMNS + ENTRY_COLUMNS;
    let n_measured = nx - first;
    let measured_length = n_measured as f64 * h;
    let mut points = Vec::new();
    let mut mean_eps = 0.0;
    let mut columns = Vec::new();
    for &u in &s.velocities {
        let mut case = base_case(s);
        case.inlet.velocity = u;
        // Pseudo-time steps of a fraction of the fluid's drag relaxation.
        let dt = 2e-4;
        case.time.cfd_step = dt;
        case.time.dem_step = DemStep::Fixed(dt);
        let mesh = Mesh::cuboid(origin, size, nx, s.cells_across, s.cells_across, patches);
        let fluid: Box<dyn FluidSolver> =
            backends.box_fluid(&case, mesh, FluidProperties::of_case(&case))?;
        let mut cp = Coupler::new(
            case,
            fluid,
            Box::new(FrozenBed::new(&turned)),
            backends.probe(),
        )?;
        let simulated_of = |cp: &Coupler| {
            let st = cp.state();
            column_drops(st.mesh, st.pressure, first, h)
                .iter()
                .sum::<f64>()
                / n_measured as f64
        };
        let steady = run_to_steady(
            &mut cp,
            5000,
            10,
            |cp, n| {
                cp.step()
                    .with_context(|| format!("packed bed at U = {u} m/s, step {}", n + 1))?;
                Ok(())
            },
            |cp| {
                let simulated = simulated_of(cp);
                ensure!(simulated.is_finite(), "the bed flow diverged at U = {u}");
                Ok(simulated)
            },
            relative_change_within(1e-7),
        )?;
        let (simulated, previous, steps) = (steady.value, steady.previous, steady.steps);
        ensure!(
            (simulated - previous).abs() <= 1e-5 * simulated.abs(),
            "the bed flow at U = {u} m/s did not reach a steady state in {steps} steps"
        );
        // The drag law's value for the measured eps field, column by column.
        let st = cp.state();
        let m = st.mesh;
        let eps = &st.fields.void_fraction;
        let fines_share = fines_by_cell(m, &turned, s.fines.map(|f| 0.5 * f.diameter));
        let drops = column_drops(m, st.pressure, first, h);
        columns = (first..nx)
            .zip(&drops)
            .map(|(i, &sim)| {
                let ids: Vec<usize> = (0..m.nz)
                    .flat_map(|k| (0..m.ny).map(move |j| m.cell(i, j, k)))
                    .collect();
                let cells: Vec<f64> = ids.iter().map(|&c| eps[c]).collect();
                let fines: Vec<f64> = ids.iter().map(|&c| fines_share[c]).collect();
                ColumnRecord {
                    x: origin.x + (i as f64 + 0.5) * h,
                    eps: cells.iter().sum::<f64>() / cells.len() as f64,
                    simulated: sim,
                    implied: implied_column_gradient(s, &cells, &fines, u),
                    cell_superficial: column_mean(m, i, |c| eps[c] * st.velocity[c].x) / u,
                }
            })
            .collect();
        mean_eps = columns.iter().map(|c| c.eps).sum::<f64>() / n_measured as f64;
        let implied = columns.iter().map(|c| c.implied).sum::<f64>() / n_measured as f64;
        let ergun = ergun_dp_dl(u, mean_eps, s.sauter_diameter(), rho, mu);
        points.push(ErgunPoint {
            superficial_velocity: u,
            reynolds: rho * u * d / mu,
            simulated,
            law_implied: implied,
            ergun,
            error_implied: percent(simulated, implied),
            error_ergun: percent(simulated, ergun),
            implied_vs_ergun: percent(implied, ergun),
            steps,
        });
    }
    Ok(ErgunResult {
        drag_law: s.drag_law,
        particles: bed.len(),
        diameter: d,
        fluid_density: rho,
        viscosity: mu,
        sauter_diameter: s.sauter_diameter(),
        fines_fraction: s.fines.map_or(0.0, |f| f.volume_fraction),
        mean_eps,
        measured_length,
        pour_seconds,
        pour: pour_record,
        columns,
        points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::drag::di_felice_bed_gradient;

    #[test]
    fn implied_gradient_of_a_uniform_column_is_the_drag_law_value() {
        let s = ErgunSettings::default();
        let (u, e) = (2e-3, 0.42);
        let g = implied_column_gradient(&s, &[e; 9], &[0.0; 9], u);
        let own = di_felice_bed_gradient(s.diameter, e, s.fluid_density, s.viscosity, u);
        assert!((g / own - 1.0).abs() < 1e-9, "{g} vs {own}");
    }

    #[test]
    fn a_uniform_two_size_column_weighs_each_size_by_its_share() {
        // Per-particle drag: the force per unit volume sums over the sizes, so a uniform
        // column of half fines has the mean of the two one-size gradients.
        let s = ErgunSettings {
            fines: Some(super::super::Fines {
                diameter: 0.5e-3,
                volume_fraction: 0.5,
            }),
            ..ErgunSettings::default()
        };
        let (u, e) = (2e-3, 0.4);
        let g = implied_column_gradient(&s, &[e; 4], &[0.5; 4], u);
        let (rho, mu) = (s.fluid_density, s.viscosity);
        let coarse = di_felice_bed_gradient(1e-3, e, rho, mu, u);
        let fine = di_felice_bed_gradient(0.5e-3, e, rho, mu, u);
        assert!((g / (0.5 * (coarse + fine)) - 1.0).abs() < 1e-9, "{g}");
        // And a column of coarse cells only is the one-size value.
        let g1 = implied_column_gradient(&s, &[e; 4], &[0.0; 4], u);
        assert!((g1 / coarse - 1.0).abs() < 1e-9);
    }

    #[test]
    fn a_heterogeneous_column_lets_the_flow_channel() {
        // Parallel cells under one gradient: the open cells carry more, so G is below the
        // gradient at the mean eps, and the flows still average to U.
        let s = ErgunSettings::default();
        let u = 2e-3;
        let eps = [0.38, 0.42, 0.46];
        let g = implied_column_gradient(&s, &eps, &[0.0; 3], u);
        let at_mean = di_felice_bed_gradient(s.diameter, 0.42, s.fluid_density, s.viscosity, u);
        assert!(g < at_mean, "{g} vs {at_mean}");
        let (d, rho, mu) = (s.diameter, s.fluid_density, s.viscosity);
        let mean_u: f64 = eps
            .iter()
            .map(|&e| invert(|x| di_felice_bed_gradient(d, e, rho, mu, x), g, u))
            .sum::<f64>()
            / 3.0;
        assert!((mean_u / u - 1.0).abs() < 1e-9);
        // A cell without resistance takes any flow and does not hang the inversion.
        assert!(implied_column_gradient(&s, &[1.0, 0.42], &[0.0; 2], u).is_finite());
    }

    #[test]
    fn column_drops_use_face_pressures_and_the_outlet() {
        // p = G (L - x) sampled at the cell centres: every column drops G, the last one to
        // p = 0 on the outlet face.
        let (nx, h, g) = (5, 1e-3, 1234.0);
        let m = Mesh::cuboid(
            Vec3::zeros(),
            Vec3::new(nx as f64 * h, 2.0 * h, 2.0 * h),
            nx,
            2,
            2,
            Mesh::all_walls(),
        );
        let p: Vec<f64> = (0..m.n_cells())
            .map(|c| g * (nx as f64 - (c % nx) as f64 - 0.5) * h)
            .collect();
        for drop in column_drops(&m, &p, 2, h) {
            assert!((drop / g - 1.0).abs() < 1e-9, "{drop}");
        }
    }
}
