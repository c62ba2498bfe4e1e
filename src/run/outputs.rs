//! Every output of a run, defined once: each column of timeseries.csv, each key of
//! summary.json and each VTK array, with its unit and meaning. The table in docs/outputs.md is
//! generated from this list (`fracseal explain --markdown`), `fracseal explain NAME` prints
//! one entry, and a test checks that a run emits nothing that is not here.

/// Where an output lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum File {
    Timeseries,
    Summary,
    ParticlesVtk,
    FluidVtk,
}

impl File {
    pub fn name(self) -> &'static str {
        match self {
            File::Timeseries => "timeseries.csv",
            File::Summary => "summary.json",
            File::ParticlesVtk => "vtk/particles_*.vtp",
            File::FluidVtk => "vtk/fluid_*.vtu",
        }
    }
}

/// One output: its file, name, unit ("-" for none) and meaning.
#[derive(Debug, Clone, Copy)]
pub struct Output {
    pub file: File,
    pub name: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
}

const fn o(file: File, name: &'static str, unit: &'static str, meaning: &'static str) -> Output {
    Output {
        file,
        name,
        unit,
        meaning,
    }
}

use File::{FluidVtk as F, ParticlesVtk as P, Summary as S, Timeseries as T};

/// Every output of a run.
pub const OUTPUTS: &[Output] = &[
    o(T, "time_s", "s", "simulated time"),
    o(T, "injected_fracture_volumes", "V_frac", "slurry (fluid + particles) entered, in fracture volumes"),
    o(T, "pressure_difference_pa", "Pa", "inlet minus outlet p_rgh (area-weighted patch means), mean over the sample interval"),
    o(T, "inlet_flow_m3_s", "m3/s", "fluid flux in through the inlet, eps U A (falls as the inlet packs), mean over the sample interval"),
    o(T, "outlet_flow_m3_s", "m3/s", "fluid flux out through the outlet, mean over the sample interval"),
    o(T, "cumulative_loss_m3", "m3", "fluid out of the outlet since the start"),
    o(T, "particles_in_fracture", "-", "particles with centres inside the fracture, 0 <= x <= L"),
    o(T, "immobile_in_fracture", "-", "immobile particles (docs/outputs.md: sealing definitions) inside the fracture, 0 <= x <= L"),
    o(T, "closed_slices", "-", "closed cross-sections, inlet channel and fracture"),
    o(T, "seal_start_m", "m", "upstream end of the sealing zone from the inlet (negative: in the inlet channel; NaN: no zone)"),
    o(T, "seal_depth_m", "m", "downstream end of the sealing zone from the inlet: its depth (NaN: no zone)"),
    o(T, "seal_porosity", "-", "porosity of the sealing zone (NaN: no zone)"),
    o(T, "bridge", "-", "bridge type in the most downstream closed slice: single, dual, multiple, or none (no closed slice)"),
    o(T, "particle_bridges", "-", "particle bridges in the fracture: immobile particles touching both faces plus touching immobile pairs with one on each face"),
    o(T, "deepest_bridge_m", "m", "the deepest particle bridge's x from the inlet (NaN: none)"),
    o(T, "particles_asleep", "-", "particles asleep at the sample (native DEM with `particles.sleep` on; empty otherwise)"),
    o(S, "status", "-", "running, complete or partial"),
    o(S, "reason", "-", "why a partial run stopped (absent when complete)"),
    o(S, "sealed", "bool", "a closed cross-section at the end and a final pressure difference at least the rise factor times the single-phase one and 3 filtered-noise standard deviations above it"),
    o(S, "bridging_time_s", "s", "first time a closed cross-section exists (null: none)"),
    o(S, "injected_fracture_volumes_at_bridging", "V_frac", "injected volume at the bridging time (null: none)"),
    o(S, "seal_depth_m", "m", "depth of the sealing zone at the end (null: none)"),
    o(S, "seal_length_m", "m", "length of the sealing zone at the end (null: none)"),
    o(S, "seal_porosity", "-", "porosity of the sealing zone at the end (null: none)"),
    o(S, "max_pressure_difference_raw_pa", "Pa", "largest single sample of the pressure difference, noise included (the filtered maximum is the headline)"),
    o(S, "max_pressure_difference_filtered_pa", "Pa", "largest sliding mean of the pressure difference over filter_window_s"),
    o(S, "pressure_noise_before_bridging_pa", "Pa", "standard deviation of the raw pressure difference about its sliding mean, from 0.1 fracture volumes to the first particle bridge (null: too few samples)"),
    o(S, "pressure_noise_filtered_before_bridging_pa", "Pa", "standard deviation of the sliding mean over the same stretch: the noise a filtered value keeps"),
    o(S, "seal_margin_over_noise", "-", "(final - single-phase pressure difference) over the filtered noise before bridging; sealed needs at least 3"),
    o(S, "filter_window_s", "s", "the sliding-mean window of the filtered maximum and of the final values"),
    o(S, "final_pressure_difference_pa", "Pa", "mean pressure difference over the last filter_window_s"),
    o(S, "single_phase_pressure_difference_pa", "Pa", "steady single-phase pressure difference the run started from"),
    o(S, "final_outlet_flow_m3_s", "m3/s", "mean outlet flow over the last filter_window_s"),
    o(S, "cumulative_loss_m3", "m3", "fluid out of the outlet over the run"),
    o(S, "loss_before_seal_m3", "m3", "fluid out of the outlet until the bridging time (the whole loss without one)"),
    o(S, "bridge_type", "-", "bridge type at the bridging time: single, dual, multiple or none"),
    o(S, "first_bridge_time_s", "s", "bridging initiation: the first time a particle bridge exists in the fracture, before any cross-section closes (null: none)"),
    o(S, "injected_fracture_volumes_at_first_bridge", "V_frac", "injected volume at the first particle bridge (null: none)"),
    o(S, "first_bridge_depth_m", "m", "the deepest particle bridge's x at the first particle bridge (null: none)"),
    o(S, "collapses", "-", "seal losses after the seal formed: no closed cross-section for filter_window_s, or the filtered hydraulic resistance (pressure difference over inflow) below half its maximum while the zone shrinks (analysis/sealing.rs)"),
    o(S, "seal_lost", "bool", "the seal was lost and had not re-formed at the end"),
    o(S, "seal_loss_times_s", "s", "when each loss happened"),
    o(S, "seal_bed_estimate_pa", "Pa", "Di Felice bed estimate of the final seal's pressure drop (zone, porosity, final outlet flow); absent without a zone"),
    o(S, "fluid_backend", "-", "native or openfoam"),
    o(S, "particle_backend", "-", "native or liggghts"),
    o(S, "fluid_version", "-", "the external fluid program's version (null: native)"),
    o(S, "particle_version", "-", "the external particle program's version (null: native)"),
    o(S, "fluid_exchange", "s", "per-step means of the OpenFOAM exchange phases (write, handshake, read, solver; null: native)"),
    o(S, "particle_exchange", "s", "per-step means of the LIGGGHTS exchange phases (null: native)"),
    o(S, "fracseal_version", "-", "fracseal's version"),
    o(S, "git_commit", "-", "the commit fracseal was built from (-dirty: with uncommitted changes; null: not built from a checkout)"),
    o(S, "case_file", "-", "the case file's path as given"),
    o(S, "case_hash", "-", "FNV-1a 64 of the resolved case (case.toml), output.checkpoint_interval left out"),
    o(S, "dem_step_s", "s", "the DEM step used"),
    o(S, "dem_steps_per_coupling", "-", "DEM sub-steps per coupling (CFD) step"),
    o(S, "cfd_step_s", "s", "the CFD (coupling) step"),
    o(S, "threads", "-", "worker threads of the native solvers"),
    o(S, "pid", "-", "the process id of the run"),
    o(S, "host", "-", "the machine the run ran on"),
    o(S, "started_utc", "UTC", "when the run started (RFC 3339)"),
    o(S, "heartbeat_utc", "UTC", "last refresh of the summary; a running summary refreshes every 10 s, so an old one belongs to a dead run"),
    o(S, "wall_time_s", "s", "wall time from the backends' start to the end (summed over the parts of a resumed run)"),
    o(S, "wall_time_per_step_s", "s", "wall time per coupling step"),
    o(S, "coupling_steps", "-", "coupling steps taken"),
    o(S, "simulated_time_s", "s", "simulated time at the end"),
    o(S, "injected_fracture_volumes", "V_frac", "slurry entered by the end, in fracture volumes"),
    o(S, "particles_created", "-", "particles inserted"),
    o(S, "particles_queued", "-", "particles waiting for room in the inlet channel at the end (not yet inserted)"),
    o(S, "particles_removed", "-", "particles removed past the outlet"),
    o(S, "particles_at_end", "-", "particles in the DEM at the end"),
    o(S, "injected_d10_m", "m", "D10 by volume of the particles injected (the diameter under which 10 % of their volume lies); null before the first"),
    o(S, "injected_d50_m", "m", "D50 by volume of the particles injected"),
    o(S, "injected_d90_m", "m", "D90 by volume of the particles injected"),
    o(S, "seal_d10_m", "m", "D10 by volume of the particles with centres in the sealing zone at the injection's end (the seal porosity's particles); null without a zone"),
    o(S, "seal_d50_m", "m", "D50 by volume of the sealing zone's particles"),
    o(S, "seal_d90_m", "m", "D90 by volume of the sealing zone's particles"),
    o(S, "first_bridge_diameter_m", "m", "mean diameter of the particles forming the particle bridges (single: the one, dual: the two) at the first sample with a bridge; null without one"),
    o(S, "seal_component_shares", "-", "a blend of several components: each one's share of the sealing zone's solid volume at the injection's end, by component name (absent for one material; null without a zone)"),
    o(S, "sleep", "-", "whether resting particles slept in this run (`particles.sleep` on the native DEM; false on LIGGGHTS, which does not sleep)"),
    o(S, "particle_steps_asleep_fraction", "-", "share of the particle sub-steps spent asleep (absent without sleeping)"),
    o(S, "particle_rows_skipped_fraction", "-", "share of the particle sub-steps whose contact row the DEM skipped: asleep with every list partner asleep (absent without sleeping)"),
    o(S, "resume", "-", "a stopped run: the step of its checkpoint and the command that continues it (absent once complete)"),
    o(S, "resumed_at_steps", "-", "the coupling steps at which the run was resumed from a checkpoint (absent: never)"),
    o(S, "changed_on_resume", "-", "the keys `run --resume --set` changed (sleeping's, docs/checkpoints.md), each with its coupling step and its old and new value, oldest first (absent: never changed)"),
    o(S, "previous_end_fracture_volumes", "-", "the end volumes the run had before `run --resume --fracture-volumes` moved them (up or down), oldest first (absent: never moved)"),
    o(S, "pressure_test_outcome", "-", "the pressure test's end (`[pressure_test]`; absent without one): resistance, extrusion or cross-section (the seal failed), held (to max_pressure), no-seal (no closed cross-section when it was to start), not-started or running (a run stopped before its end)"),
    o(S, "breakdown_pressure_pa", "Pa", "inlet pressure when the seal failed (null: held or not run); resolution ramp x window for a resistance failure"),
    o(S, "breakdown_time_s", "s", "when the seal failed (null: held or not run)"),
    o(S, "pressure_test_start_time_s", "s", "when the test started: the injection's end"),
    o(S, "pressure_test_start_pressure_pa", "Pa", "the inlet pressure the ramp started from: the last row's mean pressure difference"),
    o(S, "pressure_test_start_resistance_pa_s_m3", "Pa s/m3", "the seal's hydraulic resistance (pressure over inflow) in the test's first window: the failure's reference"),
    o(S, "pressure_test_end_resistance_ratio", "-", "the last window's resistance over the first's (under resistance_fraction: a resistance failure; above 1: the seal compacted)"),
    o(S, "pressure_test_ramp_pa_s", "Pa/s", "the test's rise of the inlet pressure"),
    o(S, "pressure_test_leaked_volume_m3", "m3", "fluid out of the outlet during the test"),
    o(S, "pressure_test_zone_at_start_m", "m", "the sealing zone (from, to) when the test started"),
    o(S, "pressure_test_zone_at_end_m", "m", "the sealing zone (from, to) at the last sample with a closed cross-section before the end"),
    o(S, "pressure_test_failure_place", "-", "outlet (an extrusion) or sealing zone (null: no failure)"),
    o(S, "max_contact_stress_pa", "Pa", "largest Hertz peak contact pressure at the end of a pressure test, from the largest pair and wall overlaps (beside the paper's rock UCS of 120 falling to 86 MPa)"),
    o(S, "max_overlap_pair_m", "m", "largest overlap of two particles at the end of a pressure test"),
    o(S, "max_overlap_wall_m", "m", "largest overlap of a particle with a wall at the end of a pressure test"),
    o(S, "pressure_test_note", "-", "what the model cannot show: rigid walls and unbreakable particles, so a seal fails only by rearrangement or extrusion"),
    o(P, "velocity", "m/s", "particle velocity"),
    o(P, "speed", "m/s", "|velocity|"),
    o(P, "omega", "rad/s", "angular velocity"),
    o(P, "radius", "m", "particle radius"),
    o(P, "diameter", "m", "particle diameter (2 radius)"),
    o(P, "id", "-", "particle id (insertion order)"),
    o(P, "component", "-", "the particle's blend component: its index in `[[particles.component]]` from 0 (0 for a case of one material)"),
    o(P, "immobile", "-", "1 where the sealing monitor called the particle immobile at its last sample"),
    o(P, "coordination", "-", "particles this one overlaps (|x_i - x_j| < r_i + r_j; walls not counted)"),
    o(P, "asleep", "-", "1 where the particle is asleep (native DEM only; 0 everywhere with `particles.sleep` off)"),
    o(P, "contact_force", "N", "contact + wall force of the last force evaluation, a vector (native DEM only)"),
    o(P, "fluid_force", "N", "the fluid's force on the particle, drag K (u - v) plus pressure gradient and viscous force, a vector (native DEM only)"),
    o(F, "voidfraction", "-", "void fraction eps handed to the fluid (CFDEM's name)"),
    o(F, "U_interstitial", "m/s", "interstitial fluid velocity (the superficial velocity is eps U)"),
    o(F, "p_rgh", "Pa", "dynamic pressure p - rho g.x, in Pa for both fluid backends (OpenFOAM's own p_rgh field is kinematic, m2/s2)"),
    o(F, "Us", "m/s", "drag-weighted mean particle velocity in the cell"),
    o(F, "Ksl", "kg m^-3 s^-1", "momentum exchange coefficient: the drag per unit volume on the fluid is Ksl (u - Us)"),
];

/// How the VTK arrays are named, printed by `fracseal explain` and in docs/outputs.md.
pub const VTK_CONVENTION: &str = "VTK arrays: a vector is one 3-component array named by its quantity (velocity, omega, contact_force, fluid_force, U_interstitial, Us; ParaView colours by its Magnitude); `speed` (|velocity|, the colour of the paper's snapshots) is the one magnitude written on its own. No name carries a unit: each unit is here, the same in both backends' output (SI; p_rgh in Pa).";

/// The entries named `name` (a name may live in two files, as `seal_depth_m`).
pub fn lookup(name: &str) -> Vec<&'static Output> {
    OUTPUTS.iter().filter(|o| o.name == name).collect()
}

/// The table of outputs in docs/outputs.md (Markdown), one row per output.
pub fn markdown() -> String {
    let mut s = String::from("| file | name | unit | meaning |\n|---|---|---|---|\n");
    for o in OUTPUTS {
        s.push_str(&format!(
            "| {} | `{}` | {} | {} |\n",
            o.file.name(),
            o.name,
            o.unit,
            o.meaning
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_timeseries_column_is_documented_in_order() {
        let documented: Vec<&str> = OUTPUTS
            .iter()
            .filter(|o| o.file == File::Timeseries)
            .map(|o| o.name)
            .collect();
        assert_eq!(crate::analysis::timeseries::header(), documented);
    }

    #[test]
    fn names_are_unique_within_a_file() {
        for (i, a) in OUTPUTS.iter().enumerate() {
            for b in &OUTPUTS[i + 1..] {
                assert!(!(a.file == b.file && a.name == b.name), "{} twice", a.name);
            }
        }
    }

    #[test]
    fn every_volatile_key_is_a_summary_key() {
        for k in super::super::results::VOLATILE_KEYS {
            assert!(
                lookup(k).iter().any(|o| o.file == File::Summary),
                "{k} undocumented"
            );
        }
    }

    #[test]
    fn the_outputs_guide_holds_the_generated_table() {
        let doc = include_str!("../../docs/outputs.md");
        assert!(
            doc.contains(&markdown()),
            "docs/outputs.md's table of outputs is stale: regenerate it with `fracseal explain --markdown`"
        );
    }
}
