//! The exchange of one coupling step (module docs of [`super`]): `step`, the coupler's fields
//! written into the solver's time folder, `go`, the solver's results read back in the native
//! cell order and SI dynamic units.

use super::decomposition::processor_dir;
use super::OpenFoamFluid;
use crate::fluid::{CouplingFields, FluidStepReport, InletBoundary};
use crate::io::foam::{self, dims, Boundary, Format};
use crate::Vec3;
use anyhow::{anyhow, bail, Context, Result};
use std::path::Path;
use std::time::Instant;

/// Whether the solver's time name `time` (`want TIME`) can name a time folder of the case:
/// one path component that is not `.` or `..`, which would put the exchange files in the case
/// folder or above it.
pub fn is_time_name(time: &str) -> bool {
    !(time.is_empty() || time.contains(['/', '\0']) || time == "." || time == "..")
}

impl OpenFoamFluid {
    /// One coupling step of `dt` with the coupler's `fields` ([`crate::fluid::FluidSolver::step`]).
    pub(super) fn exchange(&mut self, dt: f64, fields: &CouplingFields) -> Result<FluidStepReport> {
        if !(dt.is_finite() && dt > 0.0) {
            bail!("the CFD step must be positive, got {dt}");
        }
        self.check_fields(fields)?;
        let t0 = Instant::now();
        let next = self.inlet_next.take();
        let command = match next {
            None => format!("step {dt:?}"),
            Some(InletBoundary::Velocity(u)) => {
                format!("step {dt:?} inlet-velocity {:?} {:?} {:?}", u.x, u.y, u.z)
            }
            // Kinematic, as every pressure in the case.
            Some(InletBoundary::Pressure(p)) => {
                format!("step {dt:?} inlet-pressure {:?}", p / self.props.density)
            }
        };
        self.process.send(&command)?;
        if next.is_some() {
            self.inlet_sent = next;
        }
        let time = self
            .process
            .expect("want", self.timeouts.step)?
            .trim()
            .to_string();
        if !is_time_name(&time) {
            return Err(self.process.failure(&format!(
                "bad time name `{time}` (not a time folder's name)"
            )));
        }
        let t1 = Instant::now();
        self.write_coupling_fields(&time, fields)?;
        let t2 = Instant::now();
        self.process.send("go")?;
        let done = self.process.expect("done", self.timeouts.step)?;
        let parts: Vec<&str> = done.split_whitespace().collect();
        let report = (|| -> Option<FluidStepReport> {
            if parts.len() != 5 || parts[0] != time {
                return None;
            }
            Some(FluidStepReport {
                inlet_flow: parts[1].parse().ok()?,
                outlet_flow: parts[2].parse().ok()?,
                continuity_error: parts[3].parse().ok()?,
                pressure_iterations: parts[4].parse().ok()?,
            })
        })()
        .ok_or_else(|| anyhow!("malformed answer `done {done}` to the step to {time}"))?;

        let t3 = Instant::now();
        self.read_results(&time)?;
        let t4 = Instant::now();
        self.timing.steps += 1;
        self.timing.handshake_s += (t1 - t0).as_secs_f64();
        self.timing.write_s += (t2 - t1).as_secs_f64();
        self.timing.solver_s += (t3 - t2).as_secs_f64();
        self.timing.read_s += (t4 - t3).as_secs_f64();
        // Divergence: a NaN or infinity in what the solver returned ends the run.
        let bad = |v: &[f64]| v.iter().position(|x| !x.is_finite());
        let bad3 = |v: &[Vec3]| v.iter().position(|x| !x.iter().all(|c| c.is_finite()));
        for (name, cell) in [
            ("U", bad3(&self.velocity)),
            ("p_rgh", bad(&self.pressure)),
            ("gradp_rgh", bad3(&self.pressure_gradient)),
            ("divTau", bad3(&self.div_tau)),
        ] {
            if let Some(c) = cell {
                return Err(self.process.failure(&format!(
                    "diverged: {name} is not finite in cell {c} at time {time}"
                )));
            }
        }
        if !(report.inlet_flow.is_finite() && report.outlet_flow.is_finite()) {
            return Err(self.process.failure(&format!(
                "diverged: non-finite flows `done {done}` at time {time}"
            )));
        }
        self.time_name = time;
        Ok(report)
    }

    fn check_fields(&self, fields: &CouplingFields) -> Result<()> {
        fields.check(self.mesh.n_cells())
    }

    /// Write the coupler's fields of the step to `time`: into `<case>/<time>/` on one
    /// process; on several, each processor's cells into `<case>/processorK/<time>/`.
    fn write_coupling_fields(&self, time: &str, fields: &CouplingFields) -> Result<()> {
        let write = |folder: &Path, eps: &[f64], ksl: &[f64], us: &[Vec3], b: Boundary| {
            std::fs::create_dir_all(folder)
                .with_context(|| format!("cannot create {}", folder.display()))?;
            foam::write_scalar_field_with(
                &folder.join("voidfraction"),
                "voidfraction",
                time,
                dims::NONE,
                eps,
                Format::Binary,
                b,
            )?;
            foam::write_scalar_field_with(
                &folder.join("Ksl"),
                "Ksl",
                time,
                dims::KSL,
                ksl,
                Format::Binary,
                b,
            )?;
            foam::write_vector_field_with(
                &folder.join("Us"),
                "Us",
                time,
                dims::VELOCITY,
                us,
                Format::Binary,
                b,
            )
        };
        match &self.decomposition {
            None => write(
                &self.dir.join(time),
                &fields.void_fraction,
                &fields.ksl,
                &fields.us,
                Boundary::ZeroGradient,
            ),
            Some(d) => (0..d.cells.len()).try_for_each(|k| {
                write(
                    &processor_dir(&self.dir, k).join(time),
                    &d.local(k, &fields.void_fraction),
                    &d.local(k, &fields.ksl),
                    &d.local(k, &fields.us),
                    Boundary::Decomposed,
                )
            }),
        }
    }

    /// Read the solver's results of `time` (from `<case>/<time>/`, or every
    /// `<case>/processorK/<time>/`) in the native cell order, in SI dynamic units.
    fn read_results(&mut self, time: &str) -> Result<()> {
        let rho = self.props.density;
        let n = self.mesh.n_cells();
        match &self.decomposition {
            None => {
                let folder = self.dir.join(time);
                self.velocity = foam::read_vector_field(&folder.join("U"), n)?;
                self.pressure = foam::read_scalar_field(&folder.join("p_rgh"), n)?;
                self.pressure_gradient = foam::read_vector_field(&folder.join("gradp_rgh"), n)?;
                self.div_tau = foam::read_vector_field(&folder.join("divTau"), n)?;
            }
            Some(d) => {
                for k in 0..d.cells.len() {
                    let folder = processor_dir(&self.dir, k).join(time);
                    let m = d.cells[k].len();
                    let u = foam::read_vector_field(&folder.join("U"), m)?;
                    d.put(k, &u, &mut self.velocity);
                    let p = foam::read_scalar_field(&folder.join("p_rgh"), m)?;
                    d.put(k, &p, &mut self.pressure);
                    let g = foam::read_vector_field(&folder.join("gradp_rgh"), m)?;
                    d.put(k, &g, &mut self.pressure_gradient);
                    let t = foam::read_vector_field(&folder.join("divTau"), m)?;
                    d.put(k, &t, &mut self.div_tau);
                }
            }
        }
        self.pressure.iter_mut().for_each(|p| *p *= rho);
        self.pressure_gradient.iter_mut().for_each(|g| *g *= rho);
        self.div_tau.iter_mut().for_each(|g| *g *= rho);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn time_names_stay_inside_the_case() {
        for t in ["0.001", "1e-05", "0"] {
            assert!(super::is_time_name(t), "{t}");
        }
        for t in ["", ".", "..", "../x", "/tmp", "a\0b"] {
            assert!(!super::is_time_name(t), "{t:?}");
        }
    }
}
