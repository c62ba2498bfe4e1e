//! The OpenFOAM case of a fracseal case, rendered from templates/openfoam/case/ with minijinja.
//!
//! The templates are compiled into the binary, so `fracseal generate` works from any folder.
//! Every number is written in Rust's shortest round-trip form, so blockMesh sees exactly the
//! corner vertices of the native [`Mesh`] and the OpenFOAM cell centres and volumes equal the
//! native mesh's to rounding.
//!
//! Any mesh the native side builds works ([`write_mesh_case`]): the wedge of a case
//! ([`Mesh::wedge`], what [`write_case`] writes) and the validation boxes ([`Mesh::cuboid`]).
//! Both are one straight-edged block whose points are the trilinear interpolation of its eight
//! corners, which is what blockMesh makes of a `hex` with uniform grading.
//!
//! Decisions:
//! - the block's vertices are the mesh's eight corners in blockMesh order (0-3 at k = 0:
//!   (i, j) = (0, 0), (nx, 0), (nx, ny), (0, ny); 4-7 the same at k = nz), so its cells are
//!   numbered i + nx (j + ny k) like the native mesh;
//! - patches: the six sides grouped by their kind ([`PatchKind`]), one OpenFOAM patch per kind,
//!   named `inlet`, `outlet` and `walls` (the names the solver's flow report looks for), in
//!   that order, each listing its sides in [`Side`] order. For the wedge that is `inlet`
//!   (x = 0), `outlet` (x = length) and one `walls` patch for both fracture faces, the bottom
//!   and the top;
//! - boundary conditions per kind, as the native solver sets them (src/fluid/native/mod.rs):
//!   inlet: U fixedValue (the fluid properties' inlet velocity), p_rgh zeroGradient, or with
//!   `inlet.mode = "pressure"` p_rgh fixedValue (the case's pressure at t = 0, kinematic) and
//!   U zeroGradient (the coupler sets either value every step); outlet:
//!   p_rgh fixedValue 0, U inletOutlet (0 where fluid enters); walls: U noSlip, p_rgh
//!   zeroGradient; the coupling fields zeroGradient everywhere;
//! - gravity `constant/g` is the fluid properties' gravity vector: it drops out of the fluid
//!   equations (p_rgh) and only sets the post-processing field p = p_rgh + g.x;
//! - convection `Gauss upwind`, gradients `Gauss linear`, laplacians `Gauss linear
//!   uncorrected`, Euler in time, and the solver settings (PCG/DIC to 1e-10, PBiCGStab/DILU to
//!   1e-9, 2 PISO correctors): the ones the native solver documents (src/fluid/native/mod.rs).

use crate::case::Case;
use crate::fluid::FluidProperties;
use crate::geometry::mesh::{PatchKind, Side};
use crate::geometry::Mesh;
use crate::Vec3;
use anyhow::{bail, Context, Result};
use minijinja::{context, Environment, UndefinedBehavior, Value};
use std::path::{Path, PathBuf};

/// The template files, by their path inside the case.
const TEMPLATES: &[(&str, &str)] = &[
    (
        "system/blockMeshDict",
        include_str!("../../../templates/openfoam/case/system/blockMeshDict"),
    ),
    CONTROL_DICT,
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

/// system/controlDict: the times of the case and the time the solver starts from
/// ([`Controls`]); rendered again on a restart ([`write_controls`]).
const CONTROL_DICT: (&str, &str) = (
    "system/controlDict",
    include_str!("../../../templates/openfoam/case/system/controlDict"),
);

/// system/decomposeParDict, written only for a decomposed case
/// (`external.openfoam_processes` > 1): a serial case's files stay as they were.
const DECOMPOSE_TEMPLATE: (&str, &str) = (
    "system/decomposeParDict",
    include_str!("../../../templates/openfoam/case/system/decomposeParDict"),
);

/// The case key that sets the number of OpenFOAM processes.
pub const PROCESSES_KEY: &str = "external.openfoam_processes";

/// How `simple` decomposition splits `mesh` into `processes` parts: parts (a, b, c) along x,
/// y and z with a b c = `processes`, at most one part per cell layer, and the fewest faces
/// between parts ((a - 1) ny nz + (b - 1) nx nz + (c - 1) nx ny; on a tie the most parts
/// along x, then y). An error names the key where no such split exists.
pub fn decomposition_split(mesh: &Mesh, processes: usize) -> Result<[usize; 3]> {
    let (nx, ny, nz) = (mesh.nx, mesh.ny, mesh.nz);
    let mut best: Option<(usize, [usize; 3])> = None;
    for a in (1..=processes.min(nx)).filter(|a| processes.is_multiple_of(*a)) {
        let rest = processes / a;
        for b in (1..=rest.min(ny)).filter(|b| rest.is_multiple_of(*b)) {
            let c = rest / b;
            if c > nz {
                continue;
            }
            let faces = (a - 1) * ny * nz + (b - 1) * nx * nz + (c - 1) * nx * ny;
            // a and b ascend: on a tie the later split has more parts along x (or as many
            // along x and more along y).
            if best.is_none_or(|(f, _)| faces <= f) {
                best = Some((faces, [a, b, c]));
            }
        }
    }
    best.map(|(_, split)| split).ok_or_else(|| {
        anyhow::anyhow!(
            "`{PROCESSES_KEY}` = {processes}: the mesh of {nx} x {ny} x {nz} cells cannot be split into {processes} parts along its axes (at least one cell layer per part; decomposition `simple`)"
        )
    })
}

/// Exchange folders the solver keeps on disk behind the current step.
pub const KEEP_TIMES: usize = 3;

/// The convection scheme of div(phi,U), shared with the native solver.
pub const CONVECTION: &str = "upwind";

/// Shortest form that parses back to the same double.
fn num(v: f64) -> String {
    format!("{v:?}")
}

/// endTime of a case without a natural end (no inflow: the validation boxes). endTime only
/// bounds a run by hand; the coupler steps the solver and ends it.
const NO_END: f64 = 1e30;

/// The eight corners of a mesh, in blockMesh order.
pub fn block_vertices(mesh: &Mesh) -> [Vec3; 8] {
    let (nx, ny, nz) = (mesh.nx, mesh.ny, mesh.nz);
    let p = |i: usize, j: usize, k: usize| mesh.points[i + (nx + 1) * (j + (ny + 1) * k)];
    [
        p(0, 0, 0),
        p(nx, 0, 0),
        p(nx, ny, 0),
        p(0, ny, 0),
        p(0, 0, nz),
        p(nx, 0, nz),
        p(nx, ny, nz),
        p(0, ny, nz),
    ]
}

/// The block face of a side, as blockMesh vertex numbers (pointing out of the block).
fn side_face(side: Side) -> [usize; 4] {
    match side {
        Side::XMin => [0, 4, 7, 3],
        Side::XMax => [1, 2, 6, 5],
        Side::YMin => [0, 1, 5, 4],
        Side::YMax => [3, 7, 6, 2],
        Side::ZMin => [0, 3, 2, 1],
        Side::ZMax => [4, 5, 6, 7],
    }
}

const SIDES: [Side; 6] = [
    Side::XMin,
    Side::XMax,
    Side::YMin,
    Side::YMax,
    Side::ZMin,
    Side::ZMax,
];

/// One OpenFOAM patch: every side of one kind.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FoamPatch {
    /// `inlet`, `outlet` or `walls`.
    pub name: &'static str,
    /// blockMesh's patch type: `patch` or `wall`.
    #[serde(rename = "type")]
    pub patch_type: &'static str,
    /// `inlet`, `outlet` or `wall`: selects the boundary conditions in the templates.
    pub kind: &'static str,
    /// The block faces, each as four vertex numbers.
    pub faces: Vec<String>,
}

/// The mesh's sides grouped into OpenFOAM patches (module docs). An error when no side is an
/// outlet: the outlet fixes the pressure level.
pub fn foam_patches(mesh: &Mesh) -> Result<Vec<FoamPatch>> {
    let mut out = Vec::new();
    for (kind, name, patch_type, kind_name) in [
        (PatchKind::Inlet, "inlet", "patch", "inlet"),
        (PatchKind::Outlet, "outlet", "patch", "outlet"),
        (PatchKind::Wall, "walls", "wall", "wall"),
    ] {
        let faces: Vec<String> = SIDES
            .iter()
            .filter(|s| mesh.patch(**s).kind == kind)
            .map(|s| {
                let f = side_face(*s);
                format!("{} {} {} {}", f[0], f[1], f[2], f[3])
            })
            .collect();
        if !faces.is_empty() {
            out.push(FoamPatch {
                name,
                patch_type,
                kind: kind_name,
                faces,
            });
        }
    }
    if !out.iter().any(|p| p.kind == "outlet") {
        bail!("the OpenFOAM case needs an outlet patch (it fixes the pressure level); the mesh has none");
    }
    Ok(out)
}

/// What system/controlDict is rendered from: the case's times, and where the solver starts.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Controls {
    /// The case file, named in the generated files' banners.
    case_file: String,
    end_time: String,
    delta_t: String,
    write_interval: String,
    keep_times: usize,
    /// The time folder the solver starts from: `0`, or a checkpoint's time on a restart.
    start_time: String,
    /// A restart from a checkpoint: `fracsealRestart yes;`, so that the solver takes the
    /// checkpoint's void fraction as the first step's old time level.
    restart: bool,
}

impl Controls {
    /// The controls of `case` from time 0; `source` names the case file in the banners.
    pub fn of_case(case: &Case, source: &str) -> Controls {
        let end = case.derived().end_time_s;
        let end_time = if end.is_finite() && end > 0.0 {
            end
        } else {
            NO_END
        };
        Controls {
            case_file: source.to_string(),
            end_time: num(end_time),
            delta_t: num(case.time.cfd_step),
            write_interval: num(case.output.field_interval),
            keep_times: KEEP_TIMES,
            start_time: "0".to_string(),
            restart: false,
        }
    }

    /// The same controls for a restart from the checkpoint's time folder `time` (the solver's
    /// own name of it).
    pub fn restarted_at(&self, time: &str) -> Controls {
        Controls {
            start_time: time.to_string(),
            restart: true,
            ..self.clone()
        }
    }
}

/// The template environment: a missing value is an error, and the files keep their last
/// newline.
fn environment() -> Environment<'static> {
    let mut env = Environment::new();
    env.set_undefined_behavior(UndefinedBehavior::Strict);
    env.set_keep_trailing_newline(true);
    env
}

/// system/controlDict of `controls`.
pub fn render_controls(controls: &Controls) -> Result<String> {
    let mut env = environment();
    let (name, text) = CONTROL_DICT;
    env.add_template(name, text)
        .with_context(|| format!("template {name} does not parse"))?;
    env.get_template(name)?
        .render(controls)
        .with_context(|| format!("rendering {name}"))
}

/// Write system/controlDict of `controls` into the case `dir`, through a temporary file and a
/// rename (a restart rewrites it in a case the solver has read).
pub fn write_controls(dir: &Path, controls: &Controls) -> Result<()> {
    let text = render_controls(controls)?;
    crate::io::write_atomic(&dir.join(CONTROL_DICT.0), text.as_bytes())
}

/// Whether the OpenFOAM case of `case` on `mesh` has a pressure inlet (p_rgh fixedValue, U
/// zeroGradient): `inlet.mode = "pressure"` on a mesh with an inlet. Modes `velocity` and
/// `rate` give a velocity inlet whose value the coupler sets each step.
pub fn pressure_inlet(case: &Case, mesh: &Mesh) -> bool {
    case.inlet.mode == crate::case::InletMode::Pressure
        && SIDES
            .iter()
            .any(|s| mesh.patch(*s).kind == PatchKind::Inlet)
}

/// Write the OpenFOAM case of `case`'s wedge into `dir` (created if needed) and return `dir`.
/// `source` names the case file in the generated files' banners.
pub fn write_case(case: &Case, source: &str, dir: &Path) -> Result<PathBuf> {
    write_mesh_case(
        case,
        &Mesh::wedge(case),
        &FluidProperties::of_case(case),
        source,
        dir,
    )
}

/// Write the OpenFOAM case of `mesh` (any mesh the native side builds: one block, sides with
/// patch kinds) with the fluid `props` into `dir`. The times (CFD step, end, output
/// interval) come from `case`.
pub fn write_mesh_case(
    case: &Case,
    mesh: &Mesh,
    props: &FluidProperties,
    source: &str,
    dir: &Path,
) -> Result<PathBuf> {
    let mut env = environment();
    for (name, text) in TEMPLATES {
        env.add_template(name, text)
            .with_context(|| format!("template {name} does not parse"))?;
    }
    let vertices: Vec<Vec<String>> = block_vertices(mesh)
        .iter()
        .map(|v| v.iter().map(|x| num(*x)).collect())
        .collect();
    let vector = |v: &Vec3| format!("({} {} {})", num(v.x), num(v.y), num(v.z));
    let ctx = context! {
        vertices => vertices,
        nx => mesh.nx,
        ny => mesh.ny,
        nz => mesh.nz,
        patches => foam_patches(mesh)?,
        convection => CONVECTION,
        nu => num(props.viscosity / props.density),
        rho => num(props.density),
        g => vector(&props.gravity),
        u_in => vector(&props.inlet_velocity),
        inlet_mode => if pressure_inlet(case, mesh) { "pressure" } else { "velocity" },
        // Kinematic, as every pressure in the case.
        p_in => num(case.inlet.pressure_at(0.0).unwrap_or(0.0) / props.density),
        ..Value::from_serialize(Controls::of_case(case, source))
    };
    let processes = case.external.openfoam_processes;
    let mut names: Vec<&str> = TEMPLATES.iter().map(|(name, _)| *name).collect();
    let mut ctx = ctx;
    if processes > 1 {
        let split = decomposition_split(mesh, processes)?;
        env.add_template(DECOMPOSE_TEMPLATE.0, DECOMPOSE_TEMPLATE.1)
            .context("template system/decomposeParDict does not parse")?;
        ctx = context! {
            processes => processes,
            split => format!("({} {} {})", split[0], split[1], split[2]),
            ..ctx
        };
        names.push(DECOMPOSE_TEMPLATE.0);
    }
    for name in names {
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
    fn vertices_are_the_wedge_corners() {
        let case = Case::default();
        let f = &case.fracture;
        let (l, h, a, b) = (
            f.length,
            f.height,
            0.5 * f.inlet_width,
            0.5 * f.outlet_width,
        );
        let expected = [
            [0.0, -a, 0.0],
            [l, -b, 0.0],
            [l, b, 0.0],
            [0.0, a, 0.0],
            [0.0, -a, h],
            [l, -b, h],
            [l, b, h],
            [0.0, a, h],
        ];
        for (v, e) in block_vertices(&Mesh::wedge(&case)).iter().zip(expected) {
            for d in 0..3 {
                assert!((v[d] - e[d]).abs() <= 1e-15 * l, "{v:?} vs {e:?}");
            }
        }
    }

    #[test]
    fn patches_group_the_sides_by_kind() {
        let wedge = foam_patches(&Mesh::wedge(&Case::default())).unwrap();
        let names: Vec<&str> = wedge.iter().map(|p| p.name).collect();
        assert_eq!(names, ["inlet", "outlet", "walls"]);
        assert_eq!(wedge[0].faces, ["0 4 7 3"]);
        assert_eq!(wedge[1].faces, ["1 2 6 5"]);
        assert_eq!(wedge[2].faces, ["0 1 5 4", "3 7 6 2", "0 3 2 1", "4 5 6 7"]);
        // The settling box: walls and an outlet on top, no inlet.
        let patches = Mesh::walls_with_outlet_on_top();
        let settling = Mesh::cuboid(Vec3::zeros(), Vec3::new(1.0, 1.0, 10.0), 2, 2, 20, patches);
        let p = foam_patches(&settling).unwrap();
        let names: Vec<&str> = p.iter().map(|p| p.name).collect();
        assert_eq!(names, ["outlet", "walls"]);
        assert_eq!(p[0].faces, ["4 5 6 7"]);
        assert_eq!(p[1].faces.len(), 5);
        // No outlet: refused, naming the reason.
        let closed = Mesh::cuboid(
            Vec3::zeros(),
            Vec3::new(1.0, 1.0, 1.0),
            1,
            1,
            1,
            Mesh::all_walls(),
        );
        let e = foam_patches(&closed).unwrap_err().to_string();
        assert!(e.contains("outlet"), "{e}");
    }

    #[test]
    fn decomposition_splits_the_axes_with_the_most_cells_per_part() {
        let mut case = Case::default();
        let wedge = Mesh::wedge(&case); // 50 x 1 x 13
        assert_eq!(decomposition_split(&wedge, 1).unwrap(), [1, 1, 1]);
        assert_eq!(decomposition_split(&wedge, 2).unwrap(), [2, 1, 1]);
        assert_eq!(decomposition_split(&wedge, 8).unwrap(), [4, 1, 2]);
        assert_eq!(decomposition_split(&wedge, 26).unwrap(), [13, 1, 2]);
        assert_eq!(decomposition_split(&wedge, 13).unwrap(), [13, 1, 1]);
        assert_eq!(decomposition_split(&wedge, 650).unwrap(), [50, 1, 13]);
        case.mesh.nx = 5;
        case.mesh.nz = 3;
        let ci = Mesh::wedge(&case);
        assert_eq!(decomposition_split(&ci, 2).unwrap(), [2, 1, 1]);
        assert_eq!(decomposition_split(&ci, 6).unwrap(), [3, 1, 2]);
        for n in [0, 7, 16, 4096] {
            let e = decomposition_split(&ci, n).unwrap_err().to_string();
            assert!(e.contains("external.openfoam_processes"), "{e}");
        }
    }

    #[test]
    fn a_decomposed_case_gets_its_decompose_par_dict() {
        let dir = tempfile::tempdir().unwrap();
        let mut case = Case::default();
        write_case(&case, "test", dir.path()).unwrap();
        assert!(!dir.path().join("system/decomposeParDict").exists());
        case.external.openfoam_processes = 8;
        write_case(&case, "test", dir.path()).unwrap();
        let d = std::fs::read_to_string(dir.path().join("system/decomposeParDict")).unwrap();
        assert!(d.contains("numberOfSubdomains 8;"), "{d}");
        assert!(d.contains("method          simple;"), "{d}");
        assert!(d.contains("(4 1 2)"), "{d}");
        assert!(!d.contains("{{"), "{d}");
    }

    /// What the restart wrote before it rendered the template: the case's controlDict with
    /// its `startTime` line set to the checkpoint's time and `fracsealRestart yes;` appended.
    fn controls_edited_by_line(text: &str, time: &str) -> String {
        let mut out: String = text
            .lines()
            .filter(|l| l.split_whitespace().next() != Some("fracsealRestart"))
            .map(|l| {
                if l.split_whitespace().next() == Some("startTime") {
                    format!("startTime       {time};\n")
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        out.push_str("fracsealRestart yes;\n");
        out
    }

    #[test]
    fn a_restart_renders_the_controls_the_line_edit_wrote() {
        let dir = tempfile::tempdir().unwrap();
        let case = Case::default();
        write_case(&case, "cases/x.toml", dir.path()).unwrap();
        let written = std::fs::read_to_string(dir.path().join("system/controlDict")).unwrap();
        let fresh = Controls::of_case(&case, "cases/x.toml");
        assert_eq!(render_controls(&fresh).unwrap(), written);
        assert!(written.contains("\nstartTime       0;\n"), "{written}");
        assert!(!written.contains("fracsealRestart"), "{written}");
        for time in ["0.00012", "1e-05", "0.5"] {
            let restart = render_controls(&fresh.restarted_at(time)).unwrap();
            assert_eq!(restart, controls_edited_by_line(&written, time), "{time}");
            // A second restart starts from the first one's file, not from both.
            let again = render_controls(&fresh.restarted_at(time).restarted_at("0.75")).unwrap();
            assert_eq!(again, controls_edited_by_line(&restart, "0.75"));
        }
        write_controls(dir.path(), &fresh.restarted_at("0.001")).unwrap();
        let on_disk = std::fs::read_to_string(dir.path().join("system/controlDict")).unwrap();
        assert!(on_disk.contains("\nstartFrom       startTime;\nstartTime       0.001;\n"));
        assert!(on_disk.ends_with("runTimeModifiable false;\nfracsealRestart yes;\n"));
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
