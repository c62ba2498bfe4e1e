//! The inlet's condition at every coupling step, from the case's `[inlet] mode`
//! (docs/case-files.md), for every fluid backend:
//!
//! - `velocity`: U = `inlet.velocity` along x on the inlet faces, every step the same (the
//!   flux in, eps_P U A, falls as the first cells pack, as in CFDEM);
//! - `rate`: a pump's fixed slurry rate Q_s. The solvers' flux through an inlet face is
//!   eps_P U . S, so a stock flow-rate condition (U A = Q) would give eps Q and halve once the
//!   inlet packs. Here the velocity is set before each step from the void fraction handed to
//!   that step: U = (1 - c) Q_s / sum_f eps_P(f) |S_f|, so the fluid flux is (1 - c) Q_s and,
//!   with the insertion's c / (1 - c) particles per fluid volume, the slurry rate is Q_s;
//! - `pressure`: p_rgh fixed on the inlet faces at the case's pressure at the end of the step
//!   (constant, ramp or table), U zeroGradient; the flow follows.
//!
//! A pressure test (`[pressure_test]`, src/run/pressure_test.rs) replaces the case's mode
//! from its start by a pressure rising from a start value at a set rate
//! ([`InletControl::start_ramp`]).
//!
//! The velocity that particles in the DEM-only inlet channel are dragged towards, and that new
//! particles get, is the inlet's interstitial velocity: the set one at a velocity inlet, the
//! mean over the inlet faces of the last step's (inflow over sum eps_P |S_f|) at a pressure
//! inlet.

use crate::case::{Case, InletMode};
use crate::fluid::InletBoundary;
use crate::geometry::mesh::PatchKind;
use crate::geometry::{Mesh, Side};
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// A rising inlet pressure that replaces the case's mode (a pressure test).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PressureRamp {
    /// Simulated time at which the ramp starts, s.
    pub start_time: f64,
    /// Inlet pressure at the start, Pa.
    pub start_pressure: f64,
    /// Rise, Pa/s.
    pub rate: f64,
}

impl PressureRamp {
    pub fn pressure_at(&self, t: f64) -> f64 {
        self.start_pressure + self.rate * (t - self.start_time)
    }
}

/// The inlet's condition, step by step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InletControl {
    inlet: crate::case::Inlet,
    /// Particle volume concentration c of the slurry.
    concentration: f64,
    /// The inlet faces: their cell and area, m2 (empty on a mesh without an inlet).
    faces: Vec<(usize, f64)>,
    /// The pressure test's ramp, once it started.
    ramp: Option<PressureRamp>,
}

impl InletControl {
    pub fn new(case: &Case, mesh: &Mesh) -> InletControl {
        let mut faces = Vec::new();
        if mesh.patch(Side::XMin).kind == PatchKind::Inlet {
            for k in 0..mesh.nz {
                for j in 0..mesh.ny {
                    let a = mesh.faces_x.area[mesh.face_x(0, j, k)].norm();
                    faces.push((mesh.cell(0, j, k), a));
                }
            }
        }
        InletControl {
            inlet: case.inlet.clone(),
            concentration: case.injection.concentration,
            faces,
            ramp: None,
        }
    }

    /// Whether the inlet is held at a velocity the whole run (mode `velocity`, no ramp): then
    /// nothing the inlet channel or the insertion use changes.
    pub fn fixed_velocity(&self) -> bool {
        self.inlet.mode == InletMode::Velocity && self.ramp.is_none()
    }

    /// Whether the mesh has an inlet (the validation boxes have none: nothing to set).
    pub fn has_inlet(&self) -> bool {
        !self.faces.is_empty()
    }

    /// The pressure test's ramp, once it started.
    pub fn ramp(&self) -> Option<PressureRamp> {
        self.ramp
    }

    /// Replace the case's mode by a pressure rising from `ramp.start_time` on.
    pub fn start_ramp(&mut self, ramp: PressureRamp) {
        self.ramp = Some(ramp);
    }

    /// sum over the inlet faces of eps_P |S_f|, m2.
    fn open_area(&self, eps: &[f64]) -> f64 {
        self.faces.iter().map(|&(c, a)| eps[c] * a).sum()
    }

    /// The condition of the fluid step that ends at `t_end`, with the void fraction `eps`
    /// handed to that step.
    pub fn boundary(&self, t_end: f64, eps: &[f64]) -> InletBoundary {
        if let Some(r) = self.ramp {
            return InletBoundary::Pressure(r.pressure_at(t_end));
        }
        match self.inlet.mode {
            InletMode::Velocity => {
                InletBoundary::Velocity(Vec3::new(self.inlet.velocity, 0.0, 0.0))
            }
            InletMode::Rate => {
                let q_fluid = (1.0 - self.concentration) * self.inlet.rate;
                let area = self.open_area(eps);
                let u = if area > 0.0 { q_fluid / area } else { 0.0 };
                InletBoundary::Velocity(Vec3::new(u, 0.0, 0.0))
            }
            InletMode::Pressure => {
                InletBoundary::Pressure(self.inlet.pressure_at(t_end).unwrap_or(0.0))
            }
        }
    }

    /// The inlet's interstitial velocity after a step with `boundary` that let `inflow`
    /// (m3/s) in through faces of void fraction `eps` (module docs).
    pub fn interstitial_velocity(&self, boundary: InletBoundary, inflow: f64, eps: &[f64]) -> Vec3 {
        match boundary {
            InletBoundary::Velocity(u) => u,
            InletBoundary::Pressure(_) => {
                let area = self.open_area(eps);
                let u = if area > 0.0 { inflow / area } else { 0.0 };
                Vec3::new(u, 0.0, 0.0)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quick() -> (Case, Mesh) {
        let mut case = Case::default();
        case.fracture.length = 0.01;
        case.fracture.height = 0.01;
        case.fracture.outlet_width = 0.34e-3;
        case.mesh.nx = 5;
        case.mesh.nz = 5;
        let mesh = Mesh::wedge(&case);
        (case, mesh)
    }

    #[test]
    fn a_rate_inlet_sets_the_fluid_flux_whatever_the_void_fraction() {
        let (mut case, mesh) = quick();
        case.inlet.mode = InletMode::Rate;
        case.inlet.rate = 2e-5;
        case.injection.concentration = 0.1;
        let inlet = InletControl::new(&case, &mesh);
        let mut eps = vec![1.0; mesh.n_cells()];
        for (n, &(c, _)) in inlet.faces.iter().enumerate() {
            eps[c] = 0.3 + 0.1 * n as f64 % 0.7;
        }
        let InletBoundary::Velocity(u) = inlet.boundary(0.0, &eps) else {
            panic!("a rate inlet is a velocity inlet")
        };
        // The fluid flux the solvers compute, sum eps_P U . S, is (1 - c) Q_s.
        let flux: f64 = inlet.faces.iter().map(|&(c, a)| eps[c] * u.x * a).sum();
        assert!((flux / (0.9 * 2e-5) - 1.0).abs() < 1e-14, "{flux}");
        assert_eq!(
            inlet.interstitial_velocity(InletBoundary::Velocity(u), 0.0, &eps),
            u
        );
    }

    #[test]
    fn a_pressure_inlet_follows_its_schedule_and_a_ramp_replaces_it() {
        let (mut case, mesh) = quick();
        case.inlet.mode = InletMode::Pressure;
        case.inlet.pressure_table = vec![[0.0, 1e3], [1e-3, 3e3], [2e-3, 3e3]];
        let mut inlet = InletControl::new(&case, &mesh);
        let eps = vec![1.0; mesh.n_cells()];
        assert_eq!(inlet.boundary(5e-4, &eps), InletBoundary::Pressure(2e3));
        assert_eq!(inlet.boundary(1.0, &eps), InletBoundary::Pressure(3e3));
        assert!(!inlet.fixed_velocity());
        inlet.start_ramp(PressureRamp {
            start_time: 1e-3,
            start_pressure: 5e3,
            rate: 1e6,
        });
        assert_eq!(inlet.boundary(2e-3, &eps), InletBoundary::Pressure(6e3));
        // The mean interstitial velocity over the open inlet area.
        let area: f64 = inlet.faces.iter().map(|f| f.1).sum();
        let u = inlet.interstitial_velocity(InletBoundary::Pressure(6e3), 2.0 * area, &eps);
        assert!((u.x - 2.0).abs() < 1e-12, "{u:?}");
    }
}
