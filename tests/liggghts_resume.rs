//! Checkpoints of the LIGGGHTS backend (issue 14, point 1): `save_checkpoint` writes
//! LIGGGHTS's restart file and fracseal's side, and a backend started afresh for the same
//! set-up and given `load_checkpoint` goes on as the original does.
//!
//! The bed: 300 soft frictional spheres poured into a box whose x walls are STL meshes (the
//! others primitives), pushed along +x by a drag towards 0.05 m/s, so that at the checkpoint
//! they hold sticking and sliding contacts with each other, the floor and the mesh wall.
//! - Where the next run is a set-up anyway (particles were inserted or removed since the last
//!   run: LIGGGHTS sets up the first run after `read_restart` whatever it is told), the
//!   resumed backend gives the original's states bit for bit. That needs every history back:
//!   dropping the pair's, the primitive walls' or the mesh's histories changes the forces by
//!   15 to 160 % at the first step (the by-hand experiment in docs/checkpoints.md).
//! - Where the next run would have been `pre no`, the resumed one is a set-up all the same,
//!   which re-evaluates the velocity-dependent forces at the end-of-step velocities: the
//!   states differ, by far less than a particle radius after a run.
//! - A checkpoint of an empty box resumes too; a checkpoint of another box is refused.

mod support;
use support::liggghts::*;

use fracseal::particles::liggghts::{Friction, LiggghtsSolver, Setup};
use fracseal::particles::{CouplingForces, NewParticle, ParticleSolver};
use fracseal::Vec3;

const STEPS: usize = 200;

fn bed_setup() -> (Setup, support::liggghts::Pour) {
    let p = pour(300);
    let mut setup = Setup::closed_box(p.origin, p.size, p.material, p.dt, 2.0 * p.radius)
        .with_friction(Friction {
            particle: p.friction,
            wall: 0.5,
        })
        .with_gravity(Vec3::new(0.0, 0.0, -9.81));
    for w in &mut setup.walls {
        // The x walls as meshes: their histories live in the mesh's contact tracker.
        w.mesh = w.plane.normal.x != 0.0;
    }
    (setup, p)
}

/// The coupling of the bed: a drag K (u - v) towards u = 0.05 m/s along +x on every particle.
fn drive(s: &mut dyn ParticleSolver) {
    let n = s.state().len();
    let forces = CouplingForces {
        drag_coefficient: vec![1e-3; n],
        fluid_velocity: vec![Vec3::new(0.05, 0.0, 0.0); n],
        explicit_force: vec![Vec3::zeros(); n],
    };
    s.set_coupling(&forces).unwrap();
}

fn new_particle(id: u64, p: &support::liggghts::Pour) -> NewParticle {
    let x = p.origin + Vec3::new(0.5 * p.size.x, 0.5 * p.size.y, 0.9 * p.size.z);
    particle(id, x, Vec3::new(0.0, 0.0, -0.1), p.radius)
}

/// The next `runs` coupling steps of the bed: drive, advance, and insert a particle or
/// remove the highest id at the steps `churn` names.
fn go_on(s: &mut dyn ParticleSolver, p: &support::liggghts::Pour, runs: usize, next_id: &mut u64) {
    for k in 0..runs {
        drive(s);
        s.advance(p.dt, STEPS).unwrap();
        if k % 3 == 1 {
            s.insert(&[new_particle(*next_id, p)]).unwrap();
            *next_id += 1;
        }
        if k % 4 == 2 {
            let top = *s.state().id.iter().max().unwrap();
            s.remove(&[top]).unwrap();
        }
    }
}

/// Bit patterns of the state, by id.
fn bits(s: &dyn ParticleSolver) -> Vec<(u64, [u64; 10])> {
    let st = s.state();
    (0..st.len())
        .map(|i| {
            let (x, v, w) = (st.position[i], st.velocity[i], st.omega[i]);
            (
                st.id[i],
                [
                    x.x.to_bits(),
                    x.y.to_bits(),
                    x.z.to_bits(),
                    v.x.to_bits(),
                    v.y.to_bits(),
                    v.z.to_bits(),
                    w.x.to_bits(),
                    w.y.to_bits(),
                    w.z.to_bits(),
                    st.radius[i].to_bits(),
                ],
            )
        })
        .collect()
}

/// Largest position difference between two states of the same ids, m.
fn max_dx(a: &dyn ParticleSolver, b: &dyn ParticleSolver) -> f64 {
    let (a, b) = (a.state(), b.state());
    assert_eq!(a.id, b.id);
    (0..a.len())
        .map(|i| (a.position[i] - b.position[i]).norm())
        .fold(0.0, f64::max)
}

/// Particle-particle contacts (overlapping pairs) and particles touching the x+ mesh wall.
fn contacts(s: &dyn ParticleSolver, p: &support::liggghts::Pour) -> (usize, usize) {
    let st = s.state();
    let mut pairs = 0;
    for i in 0..st.len() {
        for j in i + 1..st.len() {
            if (st.position[i] - st.position[j]).norm() < st.radius[i] + st.radius[j] {
                pairs += 1;
            }
        }
    }
    let x_hi = p.origin.x + p.size.x;
    let wall = (0..st.len())
        .filter(|&i| st.position[i].x + st.radius[i] > x_hi)
        .count();
    (pairs, wall)
}

fn start(setup: &Setup) -> (LiggghtsSolver, tempfile::TempDir) {
    liggghts_on(setup)
}

/// The bed, poured and pushed against the x+ wall: 60 coupling steps of 200 sub-steps.
fn packed_bed(setup: &Setup, p: &support::liggghts::Pour) -> (LiggghtsSolver, tempfile::TempDir) {
    let (mut s, dir) = start(setup);
    s.insert(&p.particles).unwrap();
    for _ in 0..60 {
        drive(&mut s);
        s.advance(p.dt, STEPS).unwrap();
    }
    (s, dir)
}

#[test]
fn resumed_backend_continues_bit_for_bit_where_the_next_run_is_a_set_up() {
    let (setup, p) = bed_setup();
    let (mut a, _dir_a) = packed_bed(&setup, &p);
    let (pairs, wall) = contacts(&a, &p);
    println!("at the checkpoint: {pairs} particle contacts, {wall} particles on the x+ mesh wall");
    assert!(pairs > 300, "a packed bed: {pairs} contacts");
    assert!(wall > 10, "the bed leans on the mesh wall: {wall}");
    // An insertion and a removal since the last run: the next run is a set-up.
    let mut next_id = 1000;
    a.insert(&[new_particle(next_id, &p)]).unwrap();
    next_id += 1;
    a.remove(&[7]).unwrap();
    let ckpt = tempfile::tempdir().unwrap();
    a.save_checkpoint(ckpt.path()).unwrap();
    for f in ["liggghts.restart", "liggghts.bin"] {
        let len = std::fs::metadata(ckpt.path().join(f)).unwrap().len();
        assert!(len > 0, "{f} is empty");
    }

    let (mut b, _dir_b) = start(&setup);
    b.load_checkpoint(ckpt.path()).unwrap();
    assert_eq!(bits(&a), bits(&b), "the restored state");
    let mut ids = (next_id, next_id);
    go_on(&mut a, &p, 12, &mut ids.0);
    go_on(&mut b, &p, 12, &mut ids.1);
    let dx = max_dx(&a, &b);
    assert!(
        bits(&a) == bits(&b),
        "after 12 coupling steps the resumed backend differs (max |dx| {dx:.3e} m)"
    );
    // The log after the runs (LIGGGHTS flushes it at the end of a run; the pair's history
    // fix is made by the `run 0` of the resume).
    let log = std::fs::read_to_string(b.dir().join("log.liggghts")).unwrap();
    for fix in [
        "contacthistory",
        "history_wall_z_minus4",
        "tracker_mesh_x_plus1",
    ] {
        assert!(
            log.contains(&format!("Resetting per-atom state of Fix {fix} ")),
            "LIGGGHTS did not restore the per-atom data of fix {fix}:\n{log}"
        );
    }
}

#[test]
fn resumed_backend_differs_only_a_little_where_the_next_run_would_have_been_pre_no() {
    let (setup, p) = bed_setup();
    let (mut a, _dir_a) = packed_bed(&setup, &p);
    let ckpt = tempfile::tempdir().unwrap();
    a.save_checkpoint(ckpt.path()).unwrap();
    let (mut b, _dir_b) = start(&setup);
    b.load_checkpoint(ckpt.path()).unwrap();
    assert_eq!(bits(&a), bits(&b), "the restored state");
    for s in [&mut a as &mut dyn ParticleSolver, &mut b] {
        drive(s);
        s.advance(p.dt, STEPS).unwrap();
    }
    let dx = max_dx(&a, &b);
    println!(
        "after one run: max |dx| {dx:.3e} m ({:.2e} radii)",
        dx / p.radius
    );
    assert!(
        dx > 0.0,
        "the set-up after read_restart changes the first sub-step"
    );
    assert!(dx < 1e-3 * p.radius, "max |dx| {dx:.3e} m");
}

#[test]
fn empty_box_resumes_and_another_box_is_refused() {
    let (setup, p) = bed_setup();
    let (mut a, _dir_a) = start(&setup);
    // A particle that comes and goes: LIGGGHTS is empty again, at step 200.
    a.insert(&p.particles[50..51]).unwrap();
    a.advance(p.dt, STEPS).unwrap();
    a.remove(&[p.particles[50].id]).unwrap();
    a.advance(p.dt, STEPS).unwrap();
    assert_eq!(a.state().len(), 0);
    let ckpt = tempfile::tempdir().unwrap();
    a.save_checkpoint(ckpt.path()).unwrap();
    let (mut b, _dir_b) = start(&setup);
    b.load_checkpoint(ckpt.path()).unwrap();
    for s in [&mut a as &mut dyn ParticleSolver, &mut b] {
        s.insert(&p.particles[..20]).unwrap();
        drive(s);
        s.advance(p.dt, STEPS).unwrap();
    }
    assert!(bits(&a) == bits(&b), "an empty box resumed differs");

    let mut other = setup.clone();
    other.box_hi.z *= 2.0;
    let (mut c, _dir_c) = start(&other);
    let e = c.load_checkpoint(ckpt.path()).unwrap_err();
    let msg = format!("{e:#}");
    assert!(
        msg.contains("liggghts.bin") && msg.contains("box"),
        "the refusal names the file and the box: {msg}"
    );
}

/// `fracseal run` of the CI case with native fluid and LIGGGHTS particles, in its own process
/// group (as a job or a terminal runs it).
fn run_ci(case: &std::path::Path, out: &std::path::Path) -> std::process::Child {
    use std::os::unix::process::CommandExt;
    std::process::Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .arg("run")
        .arg(case)
        .args(["--fluid", "native", "--particles", "liggghts"])
        .args(["--threads", "1", "--quiet", "--out"])
        .arg(out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .process_group(0)
        .spawn()
        .unwrap()
}

fn summary(out: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

fn num(s: &serde_json::Value, k: &str) -> f64 {
    s[k].as_f64()
        .unwrap_or_else(|| panic!("summary key {k}: {}", s[k]))
}

/// The injected fracture volumes of timeseries.csv's last whole row (0 before the first).
fn injected(out: &std::path::Path) -> f64 {
    let Ok(text) = std::fs::read_to_string(out.join("timeseries.csv")) else {
        return 0.0;
    };
    let mut lines = text.split_inclusive('\n').filter(|l| l.ends_with('\n'));
    let Some(header) = lines.next() else {
        return 0.0;
    };
    let col = header
        .trim_end()
        .split(',')
        .position(|c| c == "injected_fracture_volumes")
        .expect("timeseries.csv has injected_fracture_volumes");
    lines
        .next_back()
        .and_then(|l| l.trim_end().split(',').nth(col)?.parse().ok())
        .unwrap_or(0.0)
}

/// The CI case (cases/wedge-ci.toml) on native fluid + LIGGGHTS particles, stopped by SIGTERM
/// to its whole process group at about 2 fracture volumes (before the seal forms, at about
/// 3.2), resumed with `fracseal run --resume`, completes inside the cross-check band of
/// tests/external_pairs.rs around the run that never stopped: sealed or not the same, seal
/// depth within 2 cells (the band's floor), the time-filtered maximum pressure difference
/// within 45 %. A resumed LIGGGHTS run is another trajectory from the checkpoint on (LIGGGHTS
/// does not resume bit for bit), so two runs differ as two seeds do: over 5 native seeds the
/// CI case's filtered maximum has a standard deviation of 11 % of its mean since the fluid
/// fix of issue 28 (8.6 % before), so a pair differs with about sqrt 2 x 11 = 16 %, and 45 %
/// is about 3 of those (20 % was 1.3: a resumed run came out +26 %). The rows before the
/// checkpoint are the uninterrupted run's, byte for byte (both runs are deterministic up to
/// there).
#[test]
fn ci_case_stopped_by_sigterm_resumes_inside_the_cross_check_band() {
    require_liggghts();
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/wedge-ci.toml"),
    )
    .unwrap();
    // Checkpoints only on a signal, so the one resumed from is the SIGTERM's.
    let case = tmp.path().join("ci.toml");
    std::fs::write(
        &case,
        text.replacen("[output]", "[output]\ncheckpoint_interval = 0", 1),
    )
    .unwrap();
    let (reference, stopped) = (tmp.path().join("reference"), tmp.path().join("stopped"));
    let t0 = std::time::Instant::now();
    let r = run_ci(&case, &reference);
    let mut child = run_ci(&case, &stopped);
    while injected(&stopped) < 2.0 {
        assert!(
            t0.elapsed().as_secs() < 900,
            "the run did not reach 2 fracture volumes in 15 minutes"
        );
        if let Some(st) = child.try_wait().unwrap() {
            panic!("the run ended ({st}) before it was stopped");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let pgid = format!("-{}", child.id());
    let st = std::process::Command::new("kill")
        .args(["-TERM", "--", &pgid])
        .status()
        .unwrap();
    assert!(st.success());
    let o = child.wait_with_output().unwrap();
    let stopped_after = t0.elapsed().as_secs_f64();
    assert_eq!(
        o.status.code(),
        Some(128 + 15),
        "exit 128 + SIGTERM:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = summary(&stopped);
    assert_eq!(s["status"], "partial", "{s}");
    let ckpt = stopped.join("checkpoint");
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(ckpt.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["particle_backend"], "liggghts");
    let step = m["coupling_steps"].as_u64().unwrap();
    assert_eq!(s["coupling_steps"].as_u64(), Some(step));
    for f in ["particles/liggghts.restart", "particles/liggghts.bin"] {
        assert!(ckpt.join(f).is_file(), "the checkpoint lacks {f}");
    }

    let t1 = std::time::Instant::now();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["run", "--quiet", "--threads", "1", "--resume"])
        .arg(&stopped)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resume_s = t1.elapsed().as_secs_f64();
    let o = r.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    println!(
        "stopped at step {step} after {stopped_after:.0} s, resumed part {resume_s:.0} s, all {:.0} s",
        t0.elapsed().as_secs_f64()
    );

    let (a, b) = (summary(&stopped), summary(&reference));
    assert_eq!(a["status"], "complete", "{a}");
    assert_eq!(b["status"], "complete", "{b}");
    assert_eq!(a["resumed_at_steps"], serde_json::json!([step]));
    // (Read aside: `m`, the stop's checkpoint, gives the time the rows are compared up to.)
    let final_manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(ckpt.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(
        final_manifest["final_step"], true,
        "a complete run keeps its final checkpoint: {final_manifest}"
    );
    let log = std::fs::read_to_string(stopped.join("liggghts/log.liggghts")).unwrap();
    for fix in ["contacthistory", "tracker_mesh_side_plus"] {
        assert!(
            log.contains(&format!("Resetting per-atom state of Fix {fix} ")),
            "the resumed LIGGGHTS did not restore fix {fix}"
        );
    }
    // The rows up to the checkpoint are the reference's.
    let rows = |out: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(out.join("timeseries.csv"))
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect()
    };
    let (ra, rb) = (rows(&stopped), rows(&reference));
    // (Their counts may differ: a run ends once its seal has held long enough.)
    // Rows (after the header) up to the checkpoint's time; time_s is the first column.
    let t_ckpt = m["time_s"].as_f64().unwrap();
    let head = 1 + rb[1..]
        .iter()
        .take_while(|l| l.split(',').next().and_then(|t| t.parse::<f64>().ok()) <= Some(t_ckpt))
        .count();
    assert!(head > 10, "rows before the checkpoint: {}", head - 1);
    assert_eq!(ra[..head], rb[..head], "the rows before the checkpoint");
    let same_after = ra[head..]
        .iter()
        .zip(&rb[head..])
        .take_while(|(x, y)| x == y)
        .count();
    println!(
        "rows: {} before the checkpoint, then {same_after} identical; {} and {} in all",
        head - 1,
        ra.len() - 1,
        rb.len() - 1
    );

    let case = fracseal::case::Case::from_toml(&text, "wedge-ci.toml").unwrap();
    let cell = case.fracture.length / case.mesh.nx as f64;
    assert_eq!(a["sealed"], b["sealed"], "sealed or not");
    let (da, db) = (num(&a, "seal_depth_m"), num(&b, "seal_depth_m"));
    let key = "max_pressure_difference_filtered_pa";
    let (pa, pb) = (num(&a, key), num(&b, key));
    println!(
        "resumed: sealed {}, depth {:.2} mm, max dp filtered {pa:.0} Pa; uninterrupted: depth {:.2} mm, {pb:.0} Pa ({:+.2} %)",
        a["sealed"],
        1e3 * da,
        1e3 * db,
        100.0 * (pa / pb - 1.0)
    );
    assert!(
        (da - db).abs() <= 2.0 * cell,
        "seal depth {da} outside {db} +- 2 cells"
    );
    assert!(
        (pa - pb).abs() <= 0.45 * pb,
        "max dp {pa} outside {pb} +- 45 %"
    );
}
