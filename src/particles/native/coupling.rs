//! The coupling input of the native DEM: the per-particle drag coefficient, fluid velocity and
//! explicit force the coupler sets between advances, checked and kept with the particles.

use super::NativeDem;
use crate::particles::CouplingForces;
use crate::Vec3;
use anyhow::{ensure, Result};

impl NativeDem {
    /// [`crate::particles::ParticleSolver::set_coupling`]: the arrays checked (one value per
    /// particle, or none for zero; finite, the drag coefficient >= 0), copied into the
    /// particles, and the asleep particles whose fluid force moved woken.
    pub(super) fn apply_coupling(&mut self, forces: &CouplingForces) -> Result<()> {
        let n = self.p.len();
        for (name, len) in [
            ("drag_coefficient", forces.drag_coefficient.len()),
            ("fluid_velocity", forces.fluid_velocity.len()),
            ("explicit_force", forces.explicit_force.len()),
        ] {
            ensure!(
                len == n || len == 0,
                "coupling {name} has {len} values for {n} particles"
            );
        }
        let bad = |i: usize, what: &str| {
            anyhow::anyhow!("coupling {what} of particle {} is not finite", self.p.id[i])
        };
        for (i, &k) in forces.drag_coefficient.iter().enumerate() {
            if !(k.is_finite() && k >= 0.0) {
                return Err(bad(i, "drag coefficient (finite, >= 0)"));
            }
        }
        for (i, u) in forces.fluid_velocity.iter().enumerate() {
            if !u.iter().all(|c| c.is_finite()) {
                return Err(bad(i, "fluid velocity"));
            }
        }
        for (i, f) in forces.explicit_force.iter().enumerate() {
            if !f.iter().all(|c| c.is_finite()) {
                return Err(bad(i, "explicit force"));
            }
        }
        let p = &mut self.p;
        if forces.drag_coefficient.is_empty() {
            p.drag_k.iter_mut().for_each(|k| *k = 0.0);
        } else {
            p.drag_k.copy_from_slice(&forces.drag_coefficient);
        }
        if forces.fluid_velocity.is_empty() {
            p.fluid_u.iter_mut().for_each(|u| *u = Vec3::zeros());
        } else {
            p.fluid_u.copy_from_slice(&forces.fluid_velocity);
        }
        if forces.explicit_force.is_empty() {
            p.f_ext.iter_mut().for_each(|f| *f = Vec3::zeros());
        } else {
            p.f_ext.copy_from_slice(&forces.explicit_force);
        }
        if let Some(sl) = &mut self.sleep {
            sl.wake_on_fluid(&mut self.p);
        }
        Ok(())
    }
}
