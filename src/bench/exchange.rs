//! The LIGGGHTS backend's exchange overhead (`fracseal bench exchange`, and the
//! `external_overhead` test): per coupling step, the time spent writing the coupling data, in
//! the handshake and reading the state, against LIGGGHTS's own loop, on a bed packed at the
//! bottom of the baseline wedge (native fluid, no injection), on the first step (which creates
//! the bed in LIGGGHTS), on plain steps, and on steps that each insert one particle.

use super::{cpu_model, logical_cpus};
use crate::case::Case;
use crate::coupling::Coupler;
use crate::particles::packing::wedge_packing;
use crate::particles::NewParticle;
use crate::run::{Backends, FluidBackend, ParticleBackend};
use crate::timing::ExchangeTiming;
use crate::Vec3;
use anyhow::{Context, Result};
use serde::Serialize;

/// What [`exchange`] measures.
#[derive(Debug, Clone)]
pub struct ExchangeSpec {
    /// Spheres packed at the bottom of the wedge.
    pub count: usize,
    /// Coupling steps timed without insertion (after the first, which creates the bed).
    pub steps: usize,
    /// Coupling steps timed that each insert one particle in the inlet channel.
    pub insert_steps: usize,
}

/// The seed of the bed's packing.
const BED_SEED: u64 = 3;

/// One stretch of coupling steps, per step.
#[derive(Debug, Serialize)]
pub struct ExchangeFigures {
    pub steps: u64,
    pub liggghts_loop_ms: f64,
    pub write_ms: f64,
    pub handshake_ms: f64,
    pub read_ms: f64,
    pub exchange_ms: f64,
    pub exchange_over_loop: f64,
}

impl ExchangeFigures {
    fn new(t: &ExchangeTiming) -> Self {
        let per = |x: f64| 1e3 * x / t.steps.max(1) as f64;
        ExchangeFigures {
            steps: t.steps,
            liggghts_loop_ms: per(t.solver_s),
            write_ms: per(t.write_s),
            handshake_ms: per(t.handshake_s),
            read_ms: per(t.read_s),
            exchange_ms: per(t.exchange_s()),
            exchange_over_loop: t.exchange_s() / t.solver_s,
        }
    }
}

/// The figures of [`exchange`].
#[derive(Debug, Serialize)]
pub struct ExchangeReport {
    /// Particles in the coupler at the end.
    pub particles: usize,
    pub dem_steps_per_coupling_step: usize,
    /// The first step, which creates the bed in LIGGGHTS (one-off).
    pub first_step: ExchangeFigures,
    pub without_insertion: ExchangeFigures,
    pub with_insertion: ExchangeFigures,
    pub liggghts_version: Option<String>,
    pub cpu: String,
    pub logical_cpus: usize,
    /// Spheres in the packed bed, and particles inserted in the inlet channel afterwards.
    #[serde(skip)]
    pub bed: usize,
    #[serde(skip)]
    pub inserted: usize,
}

/// Measure the exchange (module docs), LIGGGHTS running in a scratch folder removed
/// afterwards.
pub fn exchange(spec: &ExchangeSpec) -> Result<ExchangeReport> {
    anyhow::ensure!(spec.count > 0, "--count must be at least 1");
    anyhow::ensure!(
        spec.steps > 0 && spec.insert_steps > 0,
        "--steps and --insert-steps must be at least 1"
    );
    // The baseline case without injection: the bed is the only source of particles.
    let case = Case::from_toml("[injection]\nconcentration = 0.0\n", "bench exchange")?;
    let dir = std::env::temp_dir().join(format!("fracseal-bench-exchange-{}", std::process::id()));
    let result = (|| {
        let backends = Backends::new(FluidBackend::Native, ParticleBackend::Liggghts, &dir);
        let c = backends.coupler(&case, "bench exchange")?;
        measure(c, &case, spec)
    })();
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// Run the bed's first step, `spec.steps` plain ones, then `spec.insert_steps` inserting ones.
fn measure(mut c: Coupler, case: &Case, spec: &ExchangeSpec) -> Result<ExchangeReport> {
    let r = case.particles.radius();
    let bed = wedge_packing(&case.fracture, r, spec.count, BED_SEED)?;
    c.insert_particles(&bed)?;
    let timing = |c: &Coupler| {
        c.particle_solver()
            .external()
            .map(|e| e.exchange)
            .context("the LIGGGHTS backend reports no exchange timing")
    };
    let zero = ExchangeTiming::default();
    c.step()?;
    let first = timing(&c)?;
    for _ in 0..spec.steps {
        c.step()?;
    }
    let plain = timing(&c)?;
    // Insertions in the inlet channel (DEM-only, upstream of the bed), one per step, on a
    // column of slots 0.5 mm apart that the previous ones have left by the time it wraps.
    let slots = ((case.fracture.height - 2.0 * r) / 0.5e-3).floor().max(1.0) as u64;
    for k in 0..spec.insert_steps as u64 {
        c.insert_particles(&[NewParticle {
            component: 0,
            id: 1 << 40 | k,
            position: Vec3::new(
                -0.75 * case.fracture.inlet_channel_length,
                0.0,
                r + (k % slots) as f64 * 0.5e-3,
            ),
            velocity: Vec3::new(case.inlet.velocity, 0.0, 0.0),
            radius: r,
        }])?;
        c.step()?;
    }
    let inserting = timing(&c)?;
    Ok(ExchangeReport {
        particles: c.state().particles.len(),
        dem_steps_per_coupling_step: c.derived().dem_steps_per_coupling,
        first_step: ExchangeFigures::new(&(first - zero)),
        without_insertion: ExchangeFigures::new(&(plain - first)),
        with_insertion: ExchangeFigures::new(&(inserting - plain)),
        liggghts_version: c.particle_solver().external().and_then(|e| e.version),
        cpu: cpu_model(),
        logical_cpus: logical_cpus(),
        bed: bed.len(),
        inserted: spec.insert_steps,
    })
}
