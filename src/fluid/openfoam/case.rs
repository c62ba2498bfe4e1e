//! The OpenFOAM case of a fracseal case, rendered from templates/openfoam/case/ with minijinja.
//!
//! The templates are compiled into the binary, so `fracseal generate` works from any folder.
//! Every number is written in Rust's shortest round-trip form, so blockMesh sees exactly the
//! vertices of [`Mesh::wedge`](crate::geometry::Mesh::wedge) and the OpenFOAM cell centres and
//! volumes equal the native mesh's to rounding.
//!
//! Decisions:
//! - the block's vertices are the wedge's eight corners in blockMesh order (0-3 at z = 0:
//!   inlet -y, outlet -y, outlet +y, inlet +y; 4-7 the same at z = height), so its cells are
//!   numbered i + nx (j + ny k) like the native mesh;
//! - patches: `inlet` (x = 0), `outlet` (x = length) and one `walls` patch for both fracture
//!   faces, the bottom and the top (all no-slip);
//! - convection `Gauss upwind`, gradients `Gauss linear`, laplacians `Gauss linear
//!   uncorrected`, Euler in time, and the solver settings (PCG/DIC to 1e-10, PBiCGStab/DILU to
//!   1e-9, 2 PISO correctors): the ones the native solver documents (src/fluid/native/mod.rs).

use crate::case::Case;
use anyhow::{Context, Result};
use minijinja::{context, Environment, UndefinedBehavior};
use std::path::{Path, PathBuf};

/// The template files, by their path inside the case.
const TEMPLATES: &[(&str, &str)] = &[
    (
        "system/blockMeshDict",
        include_str!("../../../templates/openfoam/case/system/blockMeshDict"),
    ),
    (
        "system/controlDict",
        include_str!("../../../templates/openfoam/case/system/controlDict"),
    ),
    (
        "system/fvSchemes",
        include_str!("../../../templates/openfoam/case/system/fvSchemes"),
    ),
    (
        "system/fvSolution",
        include_str!("../../../templates/openfoam/case/system/fvSolution"),
    ),
    (
        "constant/transportProperties",
        include_str!("../../../templates/openfoam/case/constant/transportProperties"),
    ),
    (
        "constant/turbulenceProperties",
        include_str!("../../../templates/openfoam/case/constant/turbulenceProperties"),
    ),
    (
        "constant/g",
        include_str!("../../../templates/openfoam/case/constant/g"),
    ),
    ("0/U", include_str!("../../../templates/openfoam/case/0/U")),
    (
        "0/p_rgh",
        include_str!("../../../templates/openfoam/case/0/p_rgh"),
    ),
    ("0/p", include_str!("../../../templates/openfoam/case/0/p")),
    (
        "0/voidfraction",
        include_str!("../../../templates/openfoam/case/0/voidfraction"),
    ),
    (
        "0/Ksl",
        include_str!("../../../templates/openfoam/case/0/Ksl"),
    ),
    (
        "0/Us",
        include_str!("../../../templates/openfoam/case/0/Us"),
    ),
];

/// Exchange folders the solver keeps on disk behind the current step.
pub const KEEP_TIMES: usize = 3;

/// The convection scheme of div(phi,U), shared with the native solver.
pub const CONVECTION: &str = "upwind";

/// Shortest form that parses back to the same double.
fn num(v: f64) -> String {
    format!("{v:?}")
}

/// The eight block vertices of the wedge, in blockMesh order.
pub fn block_vertices(case: &Case) -> [[f64; 3]; 8] {
    let f = &case.fracture;
    let (l, h) = (f.length, f.height);
    // The same arithmetic as Mesh::wedge_from at i = nx: w_in + (w_out - w_in) x / L.
    let w_out = f.inlet_width + (f.outlet_width - f.inlet_width) * l / l;
    let (a, b) = (0.5 * f.inlet_width, 0.5 * w_out);
    [
        [0.0, -a, 0.0],
        [l, -b, 0.0],
        [l, b, 0.0],
        [0.0, a, 0.0],
        [0.0, -a, h],
        [l, -b, h],
        [l, b, h],
        [0.0, a, h],
    ]
}

/// Write the OpenFOAM case of `case` into `dir` (created if needed) and return `dir`.
/// `source` names the case file in the generated files' banners.
pub fn write_case(case: &Case, source: &str, dir: &Path) -> Result<PathBuf> {
    let mut env = Environment::new();
    env.set_undefined_behavior(UndefinedBehavior::Strict);
    env.set_keep_trailing_newline(true);
    for (name, text) in TEMPLATES {
        env.add_template(name, text)
            .with_context(|| format!("template {name} does not parse"))?;
    }
    let vertices: Vec<Vec<String>> = block_vertices(case)
        .iter()
        .map(|v| v.iter().map(|x| num(*x)).collect())
        .collect();
    let fl = &case.fluid;
    let ctx = context! {
        case_file => source,
        vertices => vertices,
        nx => case.mesh.nx,
        ny => case.mesh.ny,
        nz => case.mesh.nz,
        end_time => num(case.derived().end_time_s),
        delta_t => num(case.time.cfd_step),
        write_interval => num(case.output.field_interval),
        keep_times => KEEP_TIMES,
        convection => CONVECTION,
        nu => num(fl.viscosity / fl.density),
        rho => num(fl.density),
        g => vec![num(0.0), num(0.0), num(-fl.gravity)],
        u_in => num(case.inlet.velocity),
    };
    for (name, _) in TEMPLATES {
        let text = env
            .get_template(name)?
            .render(&ctx)
            .with_context(|| format!("rendering {name}"))?;
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("cannot create {}", parent.display()))?;
        }
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(dir.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Mesh;

    #[test]
    fn vertices_are_the_native_mesh_corners() {
        let case = Case::default();
        let m = Mesh::wedge(&case);
        let (nx, ny, nz) = (m.nx, m.ny, m.nz);
        let p = |i: usize, j: usize, k: usize| m.points[i + (nx + 1) * (j + (ny + 1) * k)];
        let corners = [
            p(0, 0, 0),
            p(nx, 0, 0),
            p(nx, ny, 0),
            p(0, ny, 0),
            p(0, 0, nz),
            p(nx, 0, nz),
            p(nx, ny, nz),
            p(0, ny, nz),
        ];
        for (v, c) in block_vertices(&case).iter().zip(corners) {
            for d in 0..3 {
                assert_eq!(v[d], c[d], "{v:?} vs {c:?}");
            }
        }
    }

    #[test]
    fn renders_every_file() {
        let dir = tempfile::tempdir().unwrap();
        let case = Case::default();
        write_case(&case, "test", dir.path()).unwrap();
        let block = std::fs::read_to_string(dir.path().join("system/blockMeshDict")).unwrap();
        assert!(block.contains("(50 1 13)"), "{block}");
        assert!(block.contains("(0.1 -0.00017 0.0)"), "{block}");
        let tp = std::fs::read_to_string(dir.path().join("constant/transportProperties")).unwrap();
        assert!(tp.contains(&format!("{:?}", 0.01 / 1700.0)));
        for (name, _) in TEMPLATES {
            let t = std::fs::read_to_string(dir.path().join(name)).unwrap();
            assert!(!t.contains("{{"), "{name} left a placeholder");
        }
    }
}
