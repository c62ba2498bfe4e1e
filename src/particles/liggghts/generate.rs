//! Writing a LIGGGHTS case folder from a [`Setup`]: the input scripts rendered from
//! templates/liggghts/ with minijinja, and ASCII STL meshes of the walls.
//!
//! Files written into the folder:
//! - `in.setup`: box, materials, contact model, walls, integrator, gravity (no particles);
//! - `in.coupling`: the per-particle coupling force of the driven run (addforce + atomfile
//!   variables reading the pipes in `exchange/`);
//! - `in.standalone` (when the setup has one): `include in.setup` plus LIGGGHTS's own
//!   insertion and a run, for `liggghts -in in.standalone`;
//! - `meshes/<wall or group>.stl`: each mesh wall, its plane clipped to the box and to its
//!   x-range (a convex polygon, fanned into a few triangles), shrunk by a hair so that every
//!   vertex lies inside the simulation box, as LIGGGHTS requires; walls of one group (the
//!   channel wall and fracture face of one side) share a file;
//! - `post/`: where the standalone run dumps particles.
//!
//! Numbers are written with Rust's shortest round-trip formatting, so LIGGGHTS reads back the
//! very doubles fracseal holds.

use super::exchange::PIPES;
use super::setup::Setup;
use crate::case::Case;
use crate::geometry::Plane;
use crate::Vec3;
use anyhow::{bail, Context, Result};
use minijinja::{context, Environment, Value};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const SETUP_TEMPLATE: &str = include_str!("../../../templates/liggghts/setup.liggghts.j2");
const COUPLING_TEMPLATE: &str = include_str!("../../../templates/liggghts/coupling.liggghts.j2");
const STANDALONE_TEMPLATE: &str =
    include_str!("../../../templates/liggghts/standalone.liggghts.j2");

/// Exchange folder, relative to the LIGGGHTS folder.
pub const EXCHANGE_DIR: &str = "exchange";

/// `fracseal generate`'s LIGGGHTS part: writes DIR/liggghts/ for the case's wedge fracture.
/// Returns the folder written.
pub fn generate(case: &Case, dir: &Path) -> Result<PathBuf> {
    let setup = Setup::from_case(case)?;
    let out = dir.join("liggghts");
    write_inputs(&setup, &out)?;
    Ok(out)
}

/// A double as LIGGGHTS should read it: shortest round-trip form.
pub fn num(x: f64) -> String {
    format!("{x:e}")
}

fn vec3(v: &Vec3) -> [String; 3] {
    [num(v.x), num(v.y), num(v.z)]
}

#[derive(Serialize)]
struct PrimitiveCtx {
    name: String,
    kind: &'static str,
    coord: String,
}

#[derive(Serialize)]
struct MeshCtx {
    name: String,
    file: String,
}

#[derive(Serialize)]
struct PipeCtx {
    var: &'static str,
    file: String,
}

/// A file-name-safe version of a wall name ("face+" -> "face_plus").
fn safe_name(name: &str) -> String {
    name.replace('+', "_plus")
        .replace('-', "_minus")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The axis of a plane whose normal is along x, y or z.
fn axis_of(plane: &Plane) -> Option<usize> {
    (0..3).find(|&k| (plane.normal[k].abs() - 1.0).abs() < 1e-12)
}

/// The set-up input that resumes a checkpoint: [`write_inputs`]'s `in.setup` with
/// `read_restart` in place of the box (templates/liggghts/setup.liggghts.j2).
pub const RESUME_INPUT: &str = "in.resume";

/// Write the input scripts and meshes of `setup` into `dir` (created if missing).
pub fn write_inputs(setup: &Setup, dir: &Path) -> Result<()> {
    write_inputs_with(setup, dir, None)
}

/// [`write_inputs`], plus [`RESUME_INPUT`] reading the restart file `restart` (a path
/// relative to `dir`, without blanks, quotes, `$` or `#`, which LIGGGHTS's parser would
/// take apart).
pub fn write_resume_inputs(setup: &Setup, dir: &Path, restart: &str) -> Result<()> {
    if restart.is_empty()
        || restart
            .chars()
            .any(|c| c.is_whitespace() || "\"'$#&".contains(c))
    {
        bail!("the restart file name `{restart}` cannot be given to LIGGGHTS");
    }
    write_inputs_with(setup, dir, Some(restart))
}

fn write_inputs_with(setup: &Setup, dir: &Path, restart: Option<&str>) -> Result<()> {
    setup.check()?;
    for sub in ["", "meshes", "post"] {
        let d = dir.join(sub);
        std::fs::create_dir_all(&d)
            .with_context(|| format!("cannot create the LIGGGHTS folder {}", d.display()))?;
    }
    let mut primitives = Vec::new();
    let mut meshes = Vec::new();
    // Clip meshes to a box a hair inside the simulation box.
    let shrink = 1e-6 * (setup.box_hi - setup.box_lo);
    let (clip_lo, clip_hi) = (setup.box_lo + shrink, setup.box_hi - shrink);
    // Mesh walls by file: a group shares one file, an ungrouped wall has its own.
    let mut files: Vec<(String, String)> = Vec::new(); // (name, STL text of its facets)
    for (i, wall) in setup.walls.iter().enumerate() {
        let name = format!("{}{}", safe_name(wall.plane.name), i);
        match (axis_of(&wall.plane), wall.mesh) {
            (Some(k), false) => primitives.push(PrimitiveCtx {
                name,
                kind: ["xplane", "yplane", "zplane"][k],
                coord: num(wall.plane.point[k]),
            }),
            _ => {
                let mut poly = clip_plane_to_box(&wall.plane, &clip_lo, &clip_hi);
                if let Some((lo, hi)) = wall.x_range {
                    poly = clip_x(&clip_x(&poly, lo, true), hi, false);
                }
                if poly.len() < 3 {
                    bail!(
                        "wall `{}` does not cross the LIGGGHTS box {:?} .. {:?}",
                        wall.plane.name,
                        setup.box_lo,
                        setup.box_hi
                    );
                }
                let file_name = wall.group.map(str::to_string).unwrap_or(name);
                let facets = stl_facets(&poly, &wall.plane.normal);
                match files.iter_mut().find(|(n, _)| *n == file_name) {
                    Some((_, text)) => text.push_str(&facets),
                    None => files.push((file_name, facets)),
                }
            }
        }
    }
    for (name, facets) in files {
        let file = format!("meshes/{name}.stl");
        let path = dir.join(&file);
        std::fs::write(&path, format!("solid {name}\n{facets}endsolid {name}\n"))
            .with_context(|| format!("cannot write {}", path.display()))?;
        meshes.push(MeshCtx { name, file });
    }

    let m = &setup.material;
    let table = setup.materials();
    let types = TypeLists::of(&table);
    let g = setup.gravity.norm();
    let gdir = if g > 0.0 {
        setup.gravity / g
    } else {
        Vec3::new(0.0, 0.0, -1.0)
    };
    let env = Environment::new();
    let setup_ctx = context! {
        title => setup.title.replace('\n', " "),
        hard_particles => table.materials.iter().chain([&table.wall]).any(|m| m.youngs_modulus > 1e9),
        n_types => table.len() + 1,
        wall_type => WALL_TYPE,
        components => Value::from_serialize(&types.components),
        box_lo => vec3(&setup.box_lo),
        box_hi => vec3(&setup.box_hi),
        skin => num(setup.skin),
        youngs => types.youngs,
        poisson => types.poisson,
        restitution => types.restitution,
        friction => types.friction,
        rolling_friction => table.rolling().then_some(types.rolling_friction),
        dt => num(setup.dt),
        primitives => Value::from_serialize(&primitives),
        meshes => Value::from_serialize(&meshes),
        gravity_magnitude => g,
        gravity => num(g),
        gravity_dir => vec3(&gdir),
        restart => Value::from(()),
    };
    if let Some(file) = restart {
        let ctx = context! { restart => file, ..setup_ctx.clone() };
        render(&env, SETUP_TEMPLATE, ctx, &dir.join(RESUME_INPUT))?;
    }
    render(&env, SETUP_TEMPLATE, setup_ctx, &dir.join("in.setup"))?;

    let pipes: Vec<PipeCtx> = PIPES
        .iter()
        .map(|&var| PipeCtx {
            var,
            file: format!("{EXCHANGE_DIR}/{var}.pipe"),
        })
        .collect();
    let coupling_ctx =
        context! { pipes => Value::from_serialize(&pipes), next_list => PIPES.join(" ") };
    render(
        &env,
        COUPLING_TEMPLATE,
        coupling_ctx,
        &dir.join("in.coupling"),
    )?;

    if let Some(s) = &setup.standalone {
        let one = [crate::particles::liggghts::setup::Template {
            component: 0,
            density: m.density,
            radius: s.radius,
            mass_fraction: 1.0,
        }];
        let list = if s.templates.is_empty() {
            &one[..]
        } else {
            &s.templates[..]
        };
        // LIGGGHTS wants each template's seed a distinct prime above 10,000.
        let mut seed = 15_485_862u64;
        let templates: Vec<TemplateCtx> = list
            .iter()
            .map(|t| {
                seed = next_prime(seed + 1);
                TemplateCtx {
                    seed,
                    atom_type: component_type(t.component),
                    density: num(t.density),
                    radius: num(t.radius),
                    fraction: num(t.mass_fraction),
                }
            })
            .collect();
        let ctx = context! {
            templates => Value::from_serialize(&templates),
            ins_lo => vec3(&s.region_lo),
            ins_hi => vec3(&s.region_hi),
            velocity => vec3(&s.velocity),
            volume_fraction => num(s.volume_fraction),
            steps => s.steps,
            check_every => (s.steps / 10).max(1),
            thermo_every => (s.steps / 10).max(1),
            dump_every => (s.steps / 10).max(1),
        };
        render(&env, STANDALONE_TEMPLATE, ctx, &dir.join("in.standalone"))?;
    }
    Ok(())
}

/// One `particletemplate/sphere` of the standalone input.
#[derive(serde::Serialize)]
struct TemplateCtx {
    seed: u64,
    atom_type: usize,
    density: String,
    radius: String,
    fraction: String,
}

/// The smallest prime at least `n` (trial division: a handful of seeds near 1.5e7).
fn next_prime(n: u64) -> u64 {
    let prime = |k: u64| {
        k >= 2
            && (2..)
                .take_while(|d| d * d <= k)
                .all(|d| !k.is_multiple_of(d))
    };
    (n..).find(|&k| prime(k)).expect("primes do not run out")
}

/// The LIGGGHTS atom type of the walls. Type 1: LIGGGHTS refuses a run whose smallest type
/// present is not 1 ("Atom types must start from 1 for granular simulations"), which a blend
/// whose first particles are all of a later component would be; the walls are always there.
pub const WALL_TYPE: usize = 1;

/// The LIGGGHTS atom type of blend component `k` (after the walls').
pub fn component_type(k: u8) -> usize {
    k as usize + 2
}

/// The `peratomtype` and `peratomtypepair` lists of a run's materials: type 1 the walls,
/// types 2..n+1 the components; pair matrices row by row. The walls' own pair (never in
/// contact) repeats the first component's wall pair.
struct TypeLists {
    youngs: String,
    poisson: String,
    restitution: String,
    friction: String,
    rolling_friction: String,
    components: Vec<String>,
}

impl TypeLists {
    fn of(t: &crate::physics::materials::MaterialTable) -> TypeLists {
        let n = t.len();
        // Index 0 the walls, k + 1 component k.
        let mats: Vec<_> = [&t.wall].into_iter().chain(&t.materials).collect();
        let join = |v: Vec<String>| v.join(" ");
        let pair = |a: usize, b: usize| match (a, b) {
            (0, 0) => t.wall_pairs[0],
            (0, b) => t.wall_pairs[b - 1],
            (a, 0) => t.wall_pairs[a - 1],
            (a, b) => *t.pair(a - 1, b - 1),
        };
        let matrix = |f: &dyn Fn(&crate::physics::materials::PairProperties) -> f64| {
            let mut v = vec![(n + 1).to_string()];
            for a in 0..=n {
                for b in 0..=n {
                    v.push(num(f(&pair(a, b))));
                }
            }
            join(v)
        };
        TypeLists {
            youngs: join(mats.iter().map(|m| num(m.youngs_modulus)).collect()),
            poisson: join(mats.iter().map(|m| num(m.poisson_ratio)).collect()),
            restitution: matrix(&|p| p.restitution),
            friction: matrix(&|p| p.friction),
            rolling_friction: matrix(&|p| p.rolling_friction),
            components: t
                .names
                .iter()
                .enumerate()
                .map(|(k, name)| format!("{}: {name}", component_type(k as u8)))
                .collect(),
        }
    }
}

fn render(env: &Environment, template: &str, ctx: Value, path: &Path) -> Result<()> {
    let text = env
        .render_str(template, ctx)
        .with_context(|| format!("cannot render the LIGGGHTS template for {}", path.display()))?;
    std::fs::write(path, text + "\n").with_context(|| format!("cannot write {}", path.display()))
}

/// The convex polygon where `plane` cuts the box [lo, hi], corners in order around it.
pub fn clip_plane_to_box(plane: &Plane, lo: &Vec3, hi: &Vec3) -> Vec<Vec3> {
    let corner = |m: usize| {
        Vec3::new(
            if m & 1 == 0 { lo.x } else { hi.x },
            if m & 2 == 0 { lo.y } else { hi.y },
            if m & 4 == 0 { lo.z } else { hi.z },
        )
    };
    let mut pts: Vec<Vec3> = Vec::new();
    // The 12 edges join corners that differ in one bit.
    for a in 0..8usize {
        for bit in [1usize, 2, 4] {
            let b = a | bit;
            if b == a {
                continue;
            }
            let (pa, pb) = (corner(a), corner(b));
            let (da, db) = (plane.distance(&pa), plane.distance(&pb));
            if (da <= 0.0 && db > 0.0) || (da > 0.0 && db <= 0.0) {
                let t = da / (da - db);
                let p = pa + (pb - pa) * t;
                if !pts
                    .iter()
                    .any(|q| (q - p).norm() < 1e-12 * (hi - lo).norm())
                {
                    pts.push(p);
                }
            }
        }
    }
    if pts.len() < 3 {
        return pts;
    }
    let centre = pts.iter().sum::<Vec3>() / pts.len() as f64;
    let n = plane.normal;
    let u = (pts[0] - centre).normalize();
    let v = n.cross(&u);
    pts.sort_by(|a, b| {
        let (pa, pb) = (a - centre, b - centre);
        let ta = pa.dot(&v).atan2(pa.dot(&u));
        let tb = pb.dot(&v).atan2(pb.dot(&u));
        ta.total_cmp(&tb)
    });
    pts
}

/// Clip a convex polygon to x >= a (`keep_above`) or x <= a (Sutherland-Hodgman).
pub fn clip_x(poly: &[Vec3], a: f64, keep_above: bool) -> Vec<Vec3> {
    if !a.is_finite() || poly.is_empty() {
        return poly.to_vec();
    }
    let inside = |p: &Vec3| if keep_above { p.x >= a } else { p.x <= a };
    let mut out = Vec::with_capacity(poly.len() + 1);
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        if inside(&p) {
            out.push(p);
        }
        if inside(&p) != inside(&q) {
            let t = (a - p.x) / (q.x - p.x);
            let mut c = p + (q - p) * t;
            c.x = a;
            out.push(c);
        }
    }
    out
}

/// ASCII STL facets of a convex polygon, fanned from its first corner.
pub fn stl_facets(poly: &[Vec3], normal: &Vec3) -> String {
    let mut s = String::new();
    let p = |v: &Vec3| format!("{} {} {}", num(v.x), num(v.y), num(v.z));
    for i in 1..poly.len() - 1 {
        let _ = writeln!(s, "  facet normal {}", p(normal));
        s.push_str("    outer loop\n");
        for v in [&poly[0], &poly[i], &poly[i + 1]] {
            let _ = writeln!(s, "      vertex {}", p(v));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inclined_plane_clips_to_a_quadrilateral_on_the_plane() {
        let plane = Plane::new(Vec3::new(0.0, 0.5, 0.0), Vec3::new(-0.1, -1.0, 0.0), "f");
        let (lo, hi) = (Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 2.0));
        let poly = clip_plane_to_box(&plane, &lo, &hi);
        assert_eq!(poly.len(), 4);
        for p in &poly {
            assert!(plane.distance(p).abs() < 1e-12);
            assert!((0..3).all(|k| p[k] >= lo[k] - 1e-12 && p[k] <= hi[k] + 1e-12));
        }
        // The fan covers the polygon: area = 2 (x extent) * sqrt(1 + 0.1^2) * 2 (z extent).
        let area: f64 = (1..poly.len() - 1)
            .map(|i| 0.5 * (poly[i] - poly[0]).cross(&(poly[i + 1] - poly[0])).norm())
            .sum();
        let expected = 2.0 * (1.0f64 + 0.01).sqrt() * 2.0;
        assert!((area / expected - 1.0).abs() < 1e-12, "area {area}");
    }

    #[test]
    fn numbers_round_trip() {
        for x in [0.1, 1.0 / 3.0, 70e9, -1.65e-4, 5e-324] {
            assert_eq!(num(x).parse::<f64>().unwrap(), x);
        }
    }
}
