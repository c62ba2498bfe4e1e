//! What a LIGGGHTS run needs to know, independent of the case file: the box, the material,
//! the walls, gravity and the step. [`Setup::from_case`] builds it for the wedge fracture;
//! tests build boxes directly.

use crate::case::{Case, Derived};
use crate::geometry::walls::{box_walls, wedge_walls};
use crate::geometry::Plane;
use crate::physics::contact::Material;
use crate::physics::materials::MaterialTable;
use crate::Vec3;
use anyhow::{bail, Result};

/// A wall of the particle region. LIGGGHTS gets an axis-aligned `primitive` plane (exact and
/// cheap) or an ASCII STL mesh of the plane clipped to the box (any orientation).
#[derive(Debug, Clone, PartialEq)]
pub struct Wall {
    pub plane: Plane,
    /// Write it as a mesh even where a primitive would do.
    pub mesh: bool,
    /// Clip the mesh to lo <= x <= hi (a finite face), else to the box.
    pub x_range: Option<(f64, f64)>,
    /// Mesh walls with the same group go into one STL file, so LIGGGHTS sees their shared
    /// edges as inner edges of one surface (one contact where a sphere touches both faces).
    pub group: Option<&'static str>,
}

/// LIGGGHTS's own insertion, for the standalone input only.
#[derive(Debug, Clone, PartialEq)]
pub struct Standalone {
    /// Insertion region (an axis-aligned block inside the walls), m.
    pub region_lo: Vec3,
    pub region_hi: Vec3,
    /// Particle volume fraction filled into the region once.
    pub volume_fraction: f64,
    pub radius: f64,
    /// The particle templates LIGGGHTS draws from (a blend's components and sizes); empty:
    /// one template of `radius` and the material's density, component 0.
    pub templates: Vec<Template>,
    /// Initial particle velocity, m/s.
    pub velocity: Vec3,
    /// DEM steps to run.
    pub steps: usize,
}

/// One particle template of the standalone insertion: a component and one of its sizes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Template {
    pub component: u8,
    pub density: f64,
    pub radius: f64,
    /// Its share of the inserted mass (LIGGGHTS's `particledistribution/discrete` takes
    /// mass fractions).
    pub mass_fraction: f64,
}

/// A blend's templates: each component's discrete sizes, or a log-normal's five volume
/// quintiles' medians (D10, D30, D50, D70, D90, a fifth of the volume each), weighted by
/// the component's share and density.
fn templates(case: &Case) -> Vec<Template> {
    use crate::physics::size_distribution::SizeDistribution as S;
    let p = &case.particles;
    if p.components.is_empty() && p.sizes().is_monodisperse() {
        return Vec::new();
    }
    let shares: Vec<f64> = if p.components.is_empty() {
        vec![1.0]
    } else {
        p.components.iter().map(|c| c.volume_fraction).collect()
    };
    let mut out = Vec::new();
    for (k, (view, share)) in p.component_views().iter().zip(shares).enumerate() {
        let sizes: Vec<(f64, f64)> = match view.sizes() {
            S::Monodisperse { diameter } => vec![(diameter, 1.0)],
            S::Discrete {
                diameters,
                volume_fractions,
            } => diameters.into_iter().zip(volume_fractions).collect(),
            d => [0.1, 0.3, 0.5, 0.7, 0.9]
                .iter()
                .map(|q| (d.volume_percentile(*q), 0.2))
                .collect(),
        };
        for (d, f) in sizes {
            out.push(Template {
                component: k as u8,
                density: view.density,
                radius: 0.5 * d,
                mass_fraction: share * f * view.density,
            });
        }
    }
    let total: f64 = out.iter().map(|t| t.mass_fraction).sum();
    for t in &mut out {
        t.mass_fraction /= total;
    }
    out
}

/// The particle-side description of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    pub title: String,
    pub material: Material,
    /// Particle-particle friction coefficient.
    pub friction: f64,
    /// Particle-wall friction coefficient.
    pub wall_friction: f64,
    /// Rolling friction coefficient (LIGGGHTS `rolling_friction cdt`); 0 = off.
    pub rolling_friction: f64,
    /// Gravitational acceleration vector, m/s2.
    pub gravity: Vec3,
    /// Simulation box. Particles leaving it are dropped (and reported as lost).
    pub box_lo: Vec3,
    pub box_hi: Vec3,
    pub walls: Vec<Wall>,
    /// DEM step, s.
    pub dt: f64,
    /// Neighbour-list skin, m.
    pub skin: f64,
    pub standalone: Option<Standalone>,
    /// A blend's materials, or walls of their own material (atom types 1..n and n+1);
    /// None: one material, the fields above.
    pub blend: Option<MaterialTable>,
}

impl Setup {
    /// The materials and pair properties the generated input declares.
    pub fn materials(&self) -> MaterialTable {
        self.blend.clone().unwrap_or_else(|| {
            MaterialTable::single(
                self.material,
                self.friction,
                self.wall_friction,
                self.rolling_friction,
            )
        })
    }
}

/// Default neighbour skin as a fraction of the particle diameter (about 0.1 mm at the baseline).
pub use crate::particles::SKIN_PER_DIAMETER;

/// Coulomb friction coefficients, named so the particle and wall values cannot be swapped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Particle-particle.
    pub particle: f64,
    /// Particle-wall.
    pub wall: f64,
}

impl Setup {
    /// The wedge fracture of a case with its inlet channel: bottom and top as primitive planes;
    /// on each side the channel wall (x <= 0) and the fracture face (x >= 0) as one STL mesh
    /// (`side_plus`, `side_minus`), joined at the inlet bend. Two separate infinite walls there
    /// would push a particle at the bend twice (measured: a contact 24 % shorter). The box
    /// reaches two diameters beyond the walls and beyond the inlet and outlet, where the
    /// coupler removes particles.
    pub fn from_case(case: &Case) -> Result<Setup> {
        let f = &case.fracture;
        let p = &case.particles;
        // Room for the largest particle.
        let d = p.largest_diameter();
        let margin = 2.0 * d;
        let half = 0.5 * f.inlet_width;
        let box_lo = Vec3::new(-f.inlet_channel_length - margin, -half - margin, -margin);
        let box_hi = Vec3::new(f.length + margin, half + margin, f.height + margin);
        let walls = wedge_walls(f)
            .into_iter()
            .map(|plane| {
                let (x_range, group) = match plane.name {
                    "face+" => (Some((0.0, f64::INFINITY)), Some("side_plus")),
                    "face-" => (Some((0.0, f64::INFINITY)), Some("side_minus")),
                    "channel+" => (Some((f64::NEG_INFINITY, 0.0)), Some("side_plus")),
                    "channel-" => (Some((f64::NEG_INFINITY, 0.0)), Some("side_minus")),
                    _ => (None, None),
                };
                Wall {
                    mesh: group.is_some(),
                    plane,
                    x_range,
                    group,
                }
            })
            .collect();
        let derived = Derived::of(case);
        let channel = f.inlet_channel_length.max(2.0 * d);
        let r = p.radius();
        // The region keeps the largest particle clear of the walls (one size: its own).
        let rm = 0.5 * p.largest_diameter();
        let standalone = Standalone {
            region_lo: Vec3::new(-channel, -half + 1.01 * rm, 1.01 * rm),
            region_hi: Vec3::new(-1.01 * rm, half - 1.01 * rm, f.height - 1.01 * rm),
            volume_fraction: case.injection.concentration.max(0.01),
            radius: r,
            templates: templates(case),
            velocity: Vec3::new(case.inlet.velocity, 0.0, 0.0),
            steps: 20_000,
        };
        let dem = crate::particles::DemCase::of(case);
        let setup = Setup {
            title: format!("fracseal wedge fracture: {}", case.title),
            material: dem.material,
            friction: dem.friction,
            wall_friction: dem.wall_friction,
            rolling_friction: dem.rolling_friction,
            gravity: dem.gravity,
            box_lo,
            box_hi,
            walls,
            dt: derived.dem_step_s,
            skin: dem.skin,
            standalone: Some(standalone),
            blend: dem.blend,
        };
        setup.check()?;
        Ok(setup)
    }

    /// A closed axis-aligned box (all six walls as primitives), for validation runs: no
    /// friction and no gravity until [`Setup::with_friction`] and [`Setup::with_gravity`]
    /// set them.
    pub fn closed_box(
        origin: Vec3,
        size: Vec3,
        material: Material,
        dt: f64,
        diameter: f64,
    ) -> Setup {
        let (friction, wall_friction, gravity) = (0.0, 0.0, Vec3::zeros());
        // The LIGGGHTS box sits slightly outside the walls so that a particle touching a wall
        // stays inside it.
        let margin = 0.5 * diameter;
        Setup {
            title: "fracseal box".into(),
            material,
            friction,
            wall_friction,
            rolling_friction: 0.0,
            gravity,
            box_lo: origin - Vec3::repeat(margin),
            box_hi: origin + size + Vec3::repeat(margin),
            walls: box_walls(origin, size)
                .into_iter()
                .map(|plane| Wall {
                    plane,
                    mesh: false,
                    x_range: None,
                    group: None,
                })
                .collect(),
            dt,
            skin: SKIN_PER_DIAMETER * diameter,
            standalone: None,
            blend: None,
        }
    }

    /// The particle-particle and particle-wall friction coefficients.
    pub fn with_friction(mut self, friction: Friction) -> Setup {
        self.friction = friction.particle;
        self.wall_friction = friction.wall;
        self
    }

    /// The gravity vector, m/s2.
    pub fn with_gravity(mut self, gravity: Vec3) -> Setup {
        self.gravity = gravity;
        self
    }

    /// Refuse what LIGGGHTS would reject or misread.
    pub fn check(&self) -> Result<()> {
        let m = &self.material;
        let positive = [
            ("Young's modulus", m.youngs_modulus),
            ("density", m.density),
            ("DEM step", self.dt),
            ("neighbour skin", self.skin),
        ];
        for (what, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                bail!("LIGGGHTS set-up: {what} must be positive, got {v}");
            }
        }
        if !(m.restitution > 0.0 && m.restitution <= 1.0) {
            bail!(
                "LIGGGHTS set-up: restitution must lie in (0, 1], got {}",
                m.restitution
            );
        }
        for (what, v) in [
            ("friction", self.friction),
            ("wall friction", self.wall_friction),
            ("rolling friction", self.rolling_friction),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                bail!("LIGGGHTS set-up: {what} must be zero or positive, got {v}");
            }
        }
        for k in 0..3 {
            if self.box_hi[k].partial_cmp(&self.box_lo[k]) != Some(std::cmp::Ordering::Greater) {
                bail!("LIGGGHTS set-up: the box is empty along axis {k}");
            }
        }
        Ok(())
    }

    /// Is `p` inside the simulation box (where LIGGGHTS can create a particle)?
    pub fn in_box(&self, p: &Vec3) -> bool {
        (0..3).all(|k| p[k] > self.box_lo[k] && p[k] < self.box_hi[k])
    }
}
