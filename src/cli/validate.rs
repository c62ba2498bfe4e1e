//! `fracseal validate [settling|ergun|all]`: the paper's validation (section 3.4) from one
//! command. The set-ups live in `fracseal::validation`; this prints the tables, writes CSV and
//! SVG figures into `--out`, and prints JSON with `--json`.
//!
//! Backends: the native pair by default. `--fluid openfoam` runs the fluid in fracsealFoam on
//! the same box mesh (generated case in OUT/openfoam), `--particles liggghts` the particle side
//! in LIGGGHTS (closed box walls, OUT/liggghts): the one factory, `fracseal::run::Backends`.

use anyhow::{Context, Result};
use clap::ValueEnum;
use fracseal::physics::drag::DragLaw;
use fracseal::run::{Backends, FluidBackend, ParticleBackend};
use fracseal::validation::ergun::{self, ErgunSettings};
use fracseal::validation::figures;
use fracseal::validation::settling::{self, SettlingResult, SettlingSettings};
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum What {
    Settling,
    Ergun,
    All,
}

#[derive(clap::Args)]
pub struct ValidateArgs {
    /// Which part.
    #[arg(value_enum, default_value = "all")]
    pub what: What,
    /// Folder for the CSV files and figures.
    #[arg(long, default_value = "validation")]
    pub out: PathBuf,
    /// Print the tables as JSON.
    #[arg(long)]
    pub json: bool,
    /// Fluid backend (openfoam: fracsealFoam on the same box meshes, in OUT/openfoam).
    #[arg(long, value_parser = super::backends::fluid(), default_value = "native")]
    pub fluid: FluidBackend,
    /// Particle backend (liggghts: closed box walls, in OUT/liggghts).
    #[arg(long, value_parser = super::backends::particles(), default_value = "native")]
    pub particles: ParticleBackend,
}

fn settling_csv(rows: &[SettlingResult]) -> String {
    let mut s = String::from("diameter_m,particle_density,fluid_density,viscosity_pa_s,reynolds,simulated_m_s,simulated_uncorrected_m_s,di_felice_m_s,concha_m_s,error_di_felice_pct,error_di_felice_uncorrected_pct,error_concha_pct,di_felice_vs_concha_pct,eps_at_particle,drift_pct,steps,cfd_step_s\n");
    for r in rows {
        let c = &r.case;
        let _ = writeln!(
            s,
            "{},{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.4},{:.4},{:.4},{:.4},{:.6},{:.4},{},{:.4e}",
            c.diameter, c.particle_density, c.fluid_density, c.viscosity, r.reynolds,
            r.corrected.velocity, r.uncorrected.velocity, r.drag_law_velocity, r.concha_velocity,
            r.error_drag_law, r.error_drag_law_uncorrected, r.error_concha, r.drag_law_vs_concha,
            r.corrected.eps, 100.0 * r.corrected.drift, r.corrected.steps, r.corrected.cfd_step
        );
    }
    s
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

pub fn run(args: ValidateArgs) -> Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let backends = Backends::new(args.fluid, args.particles, &args.out);
    let pair = format!("{}+{}", args.fluid.name(), args.particles.name());
    let mut json_out = serde_json::Map::new();
    json_out.insert("backends".into(), json!(pair));
    if matches!(args.what, What::Settling | What::All) {
        let s = SettlingSettings::default();
        let mut rows = Vec::new();
        for c in settling::cases() {
            if !args.json {
                eprintln!("settling: {} ({pair})", c.label());
            }
            let r = settling::validate(&c, &s, &backends)?;
            if !args.json {
                eprintln!(
                    "  {:.1} s wall for {} + {} coupling steps",
                    r.corrected.seconds + r.uncorrected.seconds,
                    r.corrected.steps,
                    r.uncorrected.steps
                );
            }
            rows.push(r);
        }
        write(&args.out.join("settling.csv"), &settling_csv(&rows))?;
        figures::settling(&args.out.join("settling.svg"), &rows)?;
        let (sim, law) = settling::mean_concha_gaps(&rows);
        if args.json {
            json_out.insert(
                "settling".into(),
                json!({
                    "note": "the box walls' own effect on settling is left out on purpose, as in the paper",
                    "rows": rows,
                    "mean_abs_gap_to_concha_pct": sim,
                    "drag_law_mean_abs_gap_to_concha_pct": law,
                    "paper_mean_gap_to_concha_pct": settling::PAPER_MEAN_CONCHA_ERROR,
                }),
            );
        } else {
            outln!("{}", settling::table(&rows));
        }
    }
    if matches!(args.what, What::Ergun | What::All) {
        if !args.json {
            eprintln!("packed bed: pouring, then Di Felice and Gidaspow drag on the same bed");
        }
        let results = ergun::validate_laws(
            &ErgunSettings::default(),
            &[DragLaw::DiFelice, DragLaw::Gidaspow],
            &backends,
        )?;
        if !args.json {
            for r in &results {
                outln!("{}", ergun::table(r));
            }
        }
        write(&args.out.join("ergun.csv"), &ergun::csv(&results))?;
        write(
            &args.out.join("ergun_columns.csv"),
            &ergun::columns_csv(&results),
        )?;
        figures::ergun(&args.out.join("ergun.svg"), &results[0])?;
        figures::ergun(&args.out.join("ergun_gidaspow.svg"), &results[1])?;
        if args.json {
            json_out.insert(
                "ergun".into(),
                json!({ "beds": results, "paper": "within 10 % of Ergun" }),
            );
        }
    }
    if args.json {
        super::print_json(&serde_json::Value::Object(json_out))?;
    } else {
        eprintln!("wrote CSV and SVG figures into {}", args.out.display());
    }
    Ok(())
}
