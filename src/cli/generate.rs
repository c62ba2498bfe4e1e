//! `fracseal generate CASE --out DIR`: the external programs' cases of a fracseal case.
//!
//! DIR/openfoam/ is a complete OpenFOAM v1912 case for fracsealFoam (and, for a check, for
//! Debian's stock simpleFoam): run `blockMesh -case DIR/openfoam` to mesh it.
//! DIR/liggghts/ holds the LIGGGHTS 3.8.0 inputs (in.setup, in.coupling, STL meshes) and a
//! DEM-only in.standalone with LIGGGHTS's own insertion: `cd DIR/liggghts && liggghts -in
//! in.standalone`.

use anyhow::{Context, Result};
use fracseal::case::Case;
use fracseal::fluid::openfoam::case::write_case;
use std::path::Path;

pub fn run(case_path: &Path, out: &Path) -> Result<()> {
    let case = Case::load(case_path)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let dir = write_case(
        &case,
        &case_path.display().to_string(),
        &out.join("openfoam"),
    )?;
    println!("wrote the OpenFOAM case {}", dir.display());
    println!(
        "  mesh it: WM_PROJECT_DIR=/usr/share/openfoam blockMesh -case {}",
        dir.display()
    );
    let lig = fracseal::particles::liggghts::generate(&case, out)?;
    println!("wrote the LIGGGHTS inputs {}", lig.display());
    println!(
        "  DEM-only run: cd {} && liggghts -in in.standalone",
        lig.display()
    );
    Ok(())
}
