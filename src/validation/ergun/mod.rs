//! The Ergun packed bed (the paper's section 3.4, Fig. 4): a random bed of equal spheres is
//! poured with the particle solver into a square duct of side `width_d` diameters, settled and
//! frozen; fluid is then pushed through it at several superficial velocities (Re < 1).
//!
//! Decisions:
//! - **Pour.** The spheres start at random non-overlapping positions (random sequential
//!   addition, `particles::packing::random_box_packing`) at a volume fraction of 0.3 in a box as
//!   wide as the duct, and fall under `pour_gravity_g` (5) times gravity (down z) onto its
//!   floor, through the [`Backends`](crate::run::Backends) particle solver. The pour only makes a bed, so its material
//!   is chosen for that: restitution 0.1 (strong normal damping, the contact law's own), friction
//!   0.1 (it packs the bed to the paper's eps of 0.42; at 0.3 and 0.5 the bed is looser, 0.445
//!   and 0.46), Young's modulus 0.1 GPa (the softest of the paper's sweep: the overlaps under the
//!   bed's own weight at 5 g stay below 0.1 % of d, and the DEM step, 0.2 Rayleigh times with no
//!   1e-7 s cap since there is no fluid, is 2.5 us). The bed is at rest when its fastest sphere is
//!   below 1 % of sqrt(g d) (2.2 mm/s), after at least one fall time; a bed not at rest within 8
//!   fall times is an error. 2,500 spheres settle in about 0.1 s of pour (about 40,000 steps).
//!   The frozen bed is then turned so that its floor lies in the plane x = 0 and the flow runs
//!   along +x.
//! - **Freeze.** [`FrozenBed`] is a particle solver that holds the spheres where they are:
//!   the coupler computes eps, Ksl and Us from it through its production code path (divided
//!   void fraction, the case's drag law), and the bed does not move.
//! - **Mesh.** A box duct with cells of width / `cells_across` (3.3 d by default, as the paper's
//!   3-5 d); two clear cell columns upstream of the bed (x < 0) carry the plug inlet (U there is
//!   the superficial velocity); the outlet lies inside the bed, at least 2 d below its top
//!   (spheres wholly past it are removed by the coupler, as in production; the part inside the
//!   mesh of those that straddle it counts in eps, as everywhere). Walls on
//!   the four sides: their channelling is in the measured eps field, so in both the simulation
//!   and the drag law's value.
//! - **Measured section.** The bed columns after the first [`ENTRY_COLUMNS`] (2) up to the
//!   outlet. The drag acts on the collocated solver's cell-centred velocity, which answers the
//!   central pressure gradient (the mean of the cell's two face gradients), not the face flux:
//!   where the resistance changes from one column to the next, a column's cell velocity is off
//!   by about the change (eps 0.414 against 0.422 is 11 % in resistance, and the columns' cell
//!   velocities were 0.95 and 1.04 U). At the jump from clear fluid to bed it is about 0.77 U in
//!   the first bed column and 1.03-1.07 U in the second; the pour's floor also leaves a
//!   wall-ordered layer in the first. Those two columns are the entrance, left out of both the
//!   simulation's and the drag law's value. Inside the section the columns' own drops scatter by
//!   up to 5 % about the drag law's (the column CSV), but these errors alternate and cancel in
//!   the section's mean.
//! - **Simulated dp/L.** Per column, the drop between its two faces over its length, with the face
//!   pressures the finite volumes balance the drag with (the mean of the two neighbouring
//!   columns' mean p_rgh, and p_rgh = 0 on the outlet face); dp/L is the mean over the measured
//!   columns = (p_face_in - p_out) / L. Steady state: it changes by less than 1e-7 in 10 steps.
//! - **Drag-law implied value, cell by cell.** Per column, the cells act as parallel channels
//!   under one pressure gradient G: the superficial velocity U_c of each cell solves
//!   `DragLaw::bed_gradient(d, eps_c, rho, mu, U_c) = G` (for Di Felice the full C_d(Re_p) and chi(Re_p),
//!   `physics::drag::di_felice_bed_gradient`, model A: G = F / (eps V)), and G is the one for
//!   which the mean of U_c over the column is U. The implied dp/L is the mean of G over the
//!   measured columns. It uses the measured eps field alone, not the simulated flow. It neglects
//!   viscous shear between cells and at the walls (mu / h^2 is about 1e-3 of Ksl / eps here), and
//!   it lets the flow redistribute freely between columns: by the minimum-dissipation principle
//!   that is a lower bound on the pressure drop of the eps field, so the simulation sits about
//!   1 % above it where eps varies from cell to cell along the flow.
//! - **Ergun** at the mean eps of the measured columns (the mean of their cells' eps). The
//!   Gidaspow drag law (Ergun's form below eps 0.8) shows the same measurement against a law
//!   whose implied value for a uniform bed is Ergun itself; its gap to Ergun is the eps field's
//!   heterogeneity.

use super::percent;
use crate::case::{Case, DemStep};
use crate::coupling::Coupler;
use crate::fluid::FluidProperties;
use crate::fluid::FluidSolver;
use crate::geometry::Mesh;
use crate::particles::{CouplingForces, NewParticle, ParticleSolver, ParticleState};
use crate::physics::drag::DragLaw;
use crate::physics::reference::ergun_dp_dl;
use crate::physics::{bisect, Midpoint};
use crate::run::Backends;
use crate::steady::{relative_change_within, run_to_steady};
use crate::Vec3;
use anyhow::{ensure, Context, Result};
use serde::Serialize;

mod bed;
mod pour;
mod report;

pub use bed::{measure, FrozenBed, ENTRY_COLUMNS};
pub use pour::{pour, PourRecord};
pub use report::{columns_csv, csv, table};

/// Settings of the packed-bed validation (SI units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErgunSettings {
    pub diameter: f64,
    pub particles: usize,
    /// Duct side in diameters.
    pub width_d: f64,
    pub cells_across: usize,
    pub particle_density: f64,
    pub youngs_modulus: f64,
    pub friction: f64,
    /// Restitution during the pour (only to make a bed: low, so that it comes to rest soon).
    pub pour_restitution: f64,
    pub pour_gravity_g: f64,
    /// The bed is at rest when its fastest sphere is below this fraction of sqrt(g d).
    pub rest_fraction: f64,
    pub fluid_density: f64,
    pub viscosity: f64,
    /// Superficial velocities, m/s.
    pub velocities: Vec<f64>,
    pub drag_law: DragLaw,
    pub seed: u64,
    /// A second, smaller size in the bed (a blend of two sizes); None: one size.
    pub fines: Option<Fines>,
}

/// The second size of a two-size bed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fines {
    /// Its diameter, m.
    pub diameter: f64,
    /// Its share of the solid volume.
    pub volume_fraction: f64,
}

impl ErgunSettings {
    /// The Sauter mean diameter d32 of the bed, m (Ergun's diameter of a mixture): the
    /// diameter of a one-size bed.
    pub fn sauter_diameter(&self) -> f64 {
        match self.fines {
            None => self.diameter,
            Some(f) => {
                1.0 / ((1.0 - f.volume_fraction) / self.diameter + f.volume_fraction / f.diameter)
            }
        }
    }

    /// The radii of the bed's spheres, the coarse first: `particles` in all, split by count so
    /// that the fines hold their share of the volume (n_f / n_c = phi / (1 - phi) (d / d_f)^3).
    pub fn radii(&self) -> Vec<f64> {
        let r = 0.5 * self.diameter;
        match self.fines {
            None => vec![r; self.particles],
            Some(f) => {
                let per = |phi: f64, d: f64| phi / d.powi(3);
                let (wc, wf) = (
                    per(1.0 - f.volume_fraction, self.diameter),
                    per(f.volume_fraction, f.diameter),
                );
                let n_f = (self.particles as f64 * wf / (wc + wf)).round() as usize;
                let mut radii = vec![r; self.particles - n_f];
                radii.extend(std::iter::repeat_n(0.5 * f.diameter, n_f));
                radii
            }
        }
    }
}

impl Default for ErgunSettings {
    /// 2,500 glass spheres of 1 mm in a 10 mm duct, the paper's 15 mPa s fluid, Re 0.07 to
    /// 0.33; the pour's material as in the module docs.
    fn default() -> Self {
        ErgunSettings {
            diameter: 1e-3,
            particles: 2500,
            width_d: 10.0,
            cells_across: 3,
            particle_density: 2500.0,
            youngs_modulus: 1e8,
            friction: 0.1,
            pour_restitution: 0.1,
            pour_gravity_g: 5.0,
            rest_fraction: 0.01,
            fluid_density: 1000.0,
            viscosity: 0.015,
            velocities: vec![1e-3, 2e-3, 3.5e-3, 5e-3],
            drag_law: DragLaw::DiFelice,
            seed: 1,
            fines: None,
        }
    }
}

/// One velocity of the bed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErgunPoint {
    pub superficial_velocity: f64,
    /// rho U d / mu.
    pub reynolds: f64,
    /// Simulated dp/L, Pa/m.
    pub simulated: f64,
    /// The drag law's value for the measured eps field, Pa/m (the bed's own drag law: Di
    /// Felice, or Gidaspow where chosen). Named `law_implied` (it holds Gidaspow's values on a
    /// Gidaspow bed); the JSON key stays `di_felice_implied` so that results files compare.
    #[serde(rename = "di_felice_implied")]
    pub law_implied: f64,
    /// Ergun at the mean eps (and the Sauter mean diameter of a two-size bed), Pa/m.
    pub ergun: f64,
    pub error_implied: f64,
    pub error_ergun: f64,
    /// The implied value's own gap to Ergun, %.
    pub implied_vs_ergun: f64,
    pub steps: usize,
}

/// One measured cell column (at one velocity).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ColumnRecord {
    /// Centre along the flow, m (the bed's floor at 0).
    pub x: f64,
    /// Mean eps of its cells.
    pub eps: f64,
    /// Simulated dp/L across the column (face to face), Pa/m.
    pub simulated: f64,
    /// The drag law's value for its cells' eps, Pa/m.
    pub implied: f64,
    /// Mean over its cells of the cell-centred superficial velocity eps u, over U.
    pub cell_superficial: f64,
}

/// The whole bed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErgunResult {
    pub drag_law: DragLaw,
    pub particles: usize,
    pub diameter: f64,
    pub fluid_density: f64,
    pub viscosity: f64,
    /// The Sauter mean diameter d32 (the diameter for a one-size bed), m: Ergun's.
    pub sauter_diameter: f64,
    /// The fines' share of the solid volume (0 for one size).
    pub fines_fraction: f64,
    /// Mean eps of the measured columns.
    pub mean_eps: f64,
    /// Length over which dp/L is measured, m.
    pub measured_length: f64,
    pub pour_seconds: f64,
    pub pour: PourRecord,
    /// The measured columns at the highest velocity, along the flow.
    pub columns: Vec<ColumnRecord>,
    pub points: Vec<ErgunPoint>,
}

impl ErgunResult {
    pub fn ergun_at(&self, u: f64) -> f64 {
        ergun_dp_dl(
            u,
            self.mean_eps,
            self.sauter_diameter,
            self.fluid_density,
            self.viscosity,
        )
    }
}

pub(super) fn base_case(s: &ErgunSettings) -> Case {
    let mut case = Case {
        title: "ergun".into(),
        ..Case::default()
    };
    case.particles.diameter = s.diameter;
    if let Some(f) = s.fines {
        // The fines set the DEM step.
        case.particles.size_distribution = crate::case::SizeKind::Discrete;
        case.particles.diameters = vec![f.diameter, s.diameter];
        case.particles.volume_fractions = vec![f.volume_fraction, 1.0 - f.volume_fraction];
    }
    case.particles.density = s.particle_density;
    case.particles.youngs_modulus = s.youngs_modulus;
    case.particles.friction = s.friction;
    case.fracture.inlet_width = s.diameter.max(case.fracture.inlet_width);
    case.fluid.density = s.fluid_density;
    case.fluid.viscosity = s.viscosity;
    case.injection.concentration = 0.0;
    case.coupling.drag_law = s.drag_law;
    case.coupling.undisturbed_velocity = false;
    case
}

/// Pour, freeze, and measure every velocity (module docs).
pub fn validate(s: &ErgunSettings, backends: &Backends) -> Result<ErgunResult> {
    let t0 = std::time::Instant::now();
    let (bed, pour_record) = pour(s, backends)?;
    let pour_seconds = t0.elapsed().as_secs_f64();
    measure(s, &bed, pour_record, pour_seconds, backends)
}

/// Pour one bed and measure it with each drag law in `laws` (the other settings from `s`).
pub fn validate_laws(
    s: &ErgunSettings,
    laws: &[DragLaw],
    backends: &Backends,
) -> Result<Vec<ErgunResult>> {
    let t0 = std::time::Instant::now();
    let (bed, pour_record) = pour(s, backends)?;
    let pour_seconds = t0.elapsed().as_secs_f64();
    laws.iter()
        .map(|&law| {
            let s = ErgunSettings {
                drag_law: law,
                ..s.clone()
            };
            measure(&s, &bed, pour_record, pour_seconds, backends)
                .with_context(|| format!("the packed bed with {law:?} drag"))
        })
        .collect()
}
