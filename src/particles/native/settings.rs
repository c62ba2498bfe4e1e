//! The native DEM's settings: the material, the friction coefficients, gravity, the skin, the
//! walls and sleeping, read from a case or set by a test, and their checks.

use super::contact::MAX_WALLS;
use super::SleepSettings;
use crate::case::Case;
use crate::geometry::walls::wedge_walls;
use crate::geometry::Plane;
use crate::physics::contact::Material;
use crate::physics::materials::MaterialTable;
use crate::Vec3;
use anyhow::{ensure, Result};

/// Settings of the native DEM.
#[derive(Debug, Clone, PartialEq)]
pub struct NativeDemSettings {
    pub material: Material,
    /// Particle-particle friction coefficient.
    pub friction: f64,
    /// Particle-wall friction coefficient.
    pub wall_friction: f64,
    /// Rolling friction coefficient (constant-torque model); 0 = off.
    pub rolling_friction: f64,
    /// Gravitational acceleration, m/s2.
    pub gravity: Vec3,
    /// Verlet skin, m.
    pub skin: f64,
    /// Plane walls (at most 8).
    pub walls: Vec<Plane>,
    /// Hold every angular velocity at zero.
    pub lock_rotation: bool,
    /// Resting particles sleep, with these thresholds (sleep.rs); None: off.
    pub sleep: Option<SleepSettings>,
    /// A blend's materials (or walls of their own material): every pair's properties
    /// (physics::materials); None: one material, the fields above.
    pub blend: Option<MaterialTable>,
}

impl NativeDemSettings {
    /// The paper's friction (0.6 particle and wall), no rolling friction, no gravity, no walls,
    /// a 0.1 mm skin (for the tests' own beds; a case's run takes
    /// [`crate::particles::SKIN_PER_DIAMETER`] through [`NativeDemSettings::from_case`]).
    pub fn new(material: Material) -> NativeDemSettings {
        NativeDemSettings {
            material,
            friction: 0.6,
            wall_friction: 0.6,
            rolling_friction: 0.0,
            gravity: Vec3::zeros(),
            skin: 0.1e-3,
            walls: Vec::new(),
            lock_rotation: false,
            sleep: None,
            blend: None,
        }
    }

    /// Settings for a case: its material, friction, gravity (down z), the wedge walls, and a
    /// skin of [`crate::particles::SKIN_PER_DIAMETER`] particle diameters.
    pub fn from_case(case: &Case) -> NativeDemSettings {
        let d = crate::particles::DemCase::of(case);
        NativeDemSettings {
            material: d.material,
            friction: d.friction,
            wall_friction: d.wall_friction,
            rolling_friction: d.rolling_friction,
            gravity: d.gravity,
            skin: d.skin,
            walls: wedge_walls(&case.fracture),
            lock_rotation: false,
            sleep: d.sleep,
            blend: d.blend,
        }
    }

    /// The materials and pair properties the contact laws are built from.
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

    pub(super) fn validate(&self) -> Result<()> {
        for m in self.materials().materials.iter() {
            Self::validate_material(m)?;
        }
        self.validate_rest()
    }

    fn validate_material(m: &Material) -> Result<()> {
        ensure!(
            m.youngs_modulus > 0.0 && m.youngs_modulus.is_finite(),
            "Young's modulus must be positive, got {}",
            m.youngs_modulus
        );
        ensure!(
            m.poisson_ratio > -1.0 && m.poisson_ratio <= 0.5,
            "Poisson's ratio must lie in (-1, 0.5], got {}",
            m.poisson_ratio
        );
        ensure!(
            m.restitution > 0.0 && m.restitution <= 1.0,
            "restitution must lie in (0, 1], got {}",
            m.restitution
        );
        ensure!(
            m.density > 0.0 && m.density.is_finite(),
            "density must be positive, got {}",
            m.density
        );
        Ok(())
    }

    fn validate_rest(&self) -> Result<()> {
        for (name, v) in [
            ("friction", self.friction),
            ("wall friction", self.wall_friction),
            ("rolling friction", self.rolling_friction),
        ] {
            ensure!(v >= 0.0 && v.is_finite(), "{name} must be >= 0, got {v}");
        }
        ensure!(
            self.skin > 0.0 && self.skin.is_finite(),
            "skin must be positive, got {}",
            self.skin
        );
        ensure!(
            self.gravity.iter().all(|g| g.is_finite()),
            "gravity must be finite"
        );
        if let Some(sl) = &self.sleep {
            for (name, v) in [
                ("sleep speed", sl.speed),
                ("sleep time", sl.time),
                ("wake tolerance", sl.wake_tolerance),
                ("wake fluid tolerance", sl.wake_fluid_tolerance),
            ] {
                ensure!(v >= 0.0 && v.is_finite(), "{name} must be >= 0, got {v}");
            }
        }
        ensure!(
            self.walls.len() <= MAX_WALLS,
            "at most {MAX_WALLS} walls, got {}",
            self.walls.len()
        );
        Ok(())
    }
}
