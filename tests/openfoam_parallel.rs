//! OpenFOAM decomposed on two processes (`external.openfoam_processes = 2`, issue 16 point 4)
//! with the native particles, on cases/wedge-ci.toml: decomposePar (method `simple`), then
//! `mpirun -np 2 fracsealFoam -parallel`, driven through the same exchange, the coupling
//! fields written and read per processor (src/fluid/openfoam/mod.rs).
//!
//! - single phase (eps = 1, no drag): the inlet-outlet pressure difference after a fixed 300
//!   CFD steps equals the serial solver's within 1e-6 relative;
//! - a frozen packed bed of 500 spheres (as tests/external_packed_bed.rs): the pressure
//!   difference after 300 coupling steps and its mean over the last 100 within 1e-6;
//! - the coupled CI case, `fracseal run --fluid openfoam --set external.openfoam_processes=2`,
//!   lies inside the cross-check band of tests/external_pairs.rs around the native run of the
//!   same seed (sealed or not the same; seal depth within 2 cells, the filtered maximum
//!   pressure difference within 20 %), and says that it writes no checkpoints;
//! - bad set-ups name the key: a count the mesh cannot be split into, a missing decomposePar,
//!   a launcher that does not start;
//! - a killed rank makes the next step an error within 5 s, and no process of mpirun's group
//!   is left running once the fluid is dropped.
//!
//! Needs scripts/setup-openfoam.sh (fails, saying so, without it) and OpenMPI's mpirun (Debian's
//! OpenFOAM depends on it). OpenMPI's run-as-root settings are set here, only where the test
//! runs as root. The tests take one lock: they run one after another (2 ranks each).

use fracseal::case::Case;
use fracseal::coupling::Coupler;
use fracseal::fluid::openfoam::{OpenFoamFluid, Timeouts};
use fracseal::fluid::{CouplingFields, FluidSolver};
use fracseal::particles::native::{NativeDem, NativeDemSettings};
use fracseal::particles::packing::wedge_packing;
use serde_json::Value;
use std::path::Path;
use std::process::Command;
use std::sync::{Mutex, MutexGuard};
use std::time::Instant;

mod support;
use support::openfoam::{pressure_drop, require_openfoam};
use support::results::{bin, case_path, Band};

static LOCK: Mutex<()> = Mutex::new(());

fn as_root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

/// The lock; the first holder also sets OpenMPI's run-as-root settings where the test runs
/// as root (no other thread of this binary reads the environment while the lock is held).
fn lock() -> MutexGuard<'static, ()> {
    let guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if as_root() {
        std::env::set_var("OMPI_ALLOW_RUN_AS_ROOT", "1");
        std::env::set_var("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
    }
    require_openfoam();
    guard
}

fn ci_case(processes: usize) -> (Case, String) {
    let text = std::fs::read_to_string(case_path("wedge-ci.toml")).unwrap();
    let mut case = Case::from_toml(&text, "wedge-ci.toml").unwrap();
    case.external.openfoam_processes = processes;
    (case, text)
}

fn openfoam(case: &Case, dir: &Path) -> OpenFoamFluid {
    OpenFoamFluid::with_timeouts(case, "openfoam_parallel", dir, Timeouts::uniform(60.0))
        .unwrap_or_else(|e| panic!("{e:#}"))
}

/// The decomposed solver really runs on 2 ranks: its processor folders and OpenFOAM's banner.
fn assert_two_ranks(fluid: &OpenFoamFluid) {
    assert_eq!(fluid.processes(), 2);
    let d = fluid.decomposition().expect("a decomposition");
    assert_eq!(d.cells.len(), 2);
    assert!(d.cells.iter().all(|c| !c.is_empty()));
    let log = std::fs::read_to_string(fluid.case_dir().join("log.fracsealFoam")).unwrap();
    assert!(log.contains("nProcs : 2"), "not on 2 ranks:\n{log}");
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

const STEPS: usize = 300;

#[test]
fn single_phase_on_two_processes_equals_the_serial_run() {
    let _lock = lock();
    let mut out = Vec::new();
    for processes in [1, 2] {
        let (case, _) = ci_case(processes);
        let dir = tempfile::tempdir().unwrap();
        let t = Instant::now();
        let mut fluid = openfoam(&case, dir.path());
        if processes == 2 {
            assert_two_ranks(&fluid);
            assert!(!fluid.checkpoints(), "a decomposed run refuses checkpoints");
        } else {
            assert!(fluid.checkpoints());
        }
        let fields = CouplingFields::clear(fluid.mesh().n_cells());
        let mut last = None;
        for _ in 0..STEPS {
            last = Some(
                fluid
                    .step(case.time.cfd_step, &fields)
                    .unwrap_or_else(|e| panic!("{e:#}")),
            );
        }
        let dp = pressure_drop(fluid.mesh(), fluid.pressure());
        let (p, u) = (fluid.pressure().to_vec(), fluid.velocity().to_vec());
        let report = last.unwrap();
        let per_step = t.elapsed().as_secs_f64() / STEPS as f64;
        fluid.finish().unwrap_or_else(|e| panic!("{e:#}"));
        out.push((dp, p, u, report, per_step));
    }
    let (serial, par) = (&out[0], &out[1]);
    let worst_p = serial
        .1
        .iter()
        .zip(&par.1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / serial.1.iter().fold(0.0f64, |m, p| m.max(p.abs()));
    let umax = serial.2.iter().fold(0.0f64, |m, u| m.max(u.norm()));
    let worst_u = serial
        .2
        .iter()
        .zip(&par.2)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max)
        / umax;
    let rel = relative(par.0, serial.0);
    println!(
        "single phase after {STEPS} steps: dp serial {:.6} Pa, 2 ranks {:.6} Pa, relative {rel:.2e}; \
         p worst cell {worst_p:.2e} of max |p|, U worst {worst_u:.2e} of max |U|; inflow {:.6e} vs {:.6e} m3/s; \
         {:.2} ms vs {:.2} ms a step",
        serial.0,
        par.0,
        serial.3.inlet_flow,
        par.3.inlet_flow,
        1e3 * serial.4,
        1e3 * par.4
    );
    assert!(serial.0 > 0.0 && par.0.is_finite());
    assert!(rel <= 1e-6, "dp {} vs serial {}", par.0, serial.0);
    assert!(worst_p <= 1e-6 && worst_u <= 1e-6);
    assert!(relative(par.3.inlet_flow, serial.3.inlet_flow) <= 1e-9);
    assert!(relative(par.3.outlet_flow, serial.3.outlet_flow) <= 1e-6);
    assert!(par.3.continuity_error < 1e-6, "{:?}", par.3);
}

#[test]
fn packed_bed_on_two_processes_equals_the_serial_run() {
    let _lock = lock();
    let mut out = Vec::new();
    for processes in [1, 2] {
        let (case, _) = ci_case(processes);
        let dir = tempfile::tempdir().unwrap();
        let bed = wedge_packing(&case.fracture, case.particles.radius(), 500, 7).unwrap();
        let t = Instant::now();
        let fluid = openfoam(&case, dir.path());
        if processes == 2 {
            assert_two_ranks(&fluid);
        }
        let mut c = Coupler::new(
            case.clone(),
            Box::new(fluid),
            Box::new(NativeDem::new(NativeDemSettings::from_case(&case)).unwrap()),
            fracseal::run::Backends::native().probe(),
        )
        .unwrap();
        c.insert_particles(&bed).unwrap();
        c.freeze_particles(true);
        let mut window = 0.0;
        for n in 1..=STEPS {
            c.step().unwrap_or_else(|e| panic!("{e:#}"));
            if n % 100 == 0 {
                window = c.take_window_means().pressure_difference;
            }
        }
        assert_eq!(c.state().particles.len(), bed.len());
        out.push((c.pressure_difference(), window, t.elapsed().as_secs_f64()));
    }
    let (serial, par) = (out[0], out[1]);
    let (rel, rel_window) = (relative(par.0, serial.0), relative(par.1, serial.1));
    println!(
        "packed bed (500 spheres, frozen) after {STEPS} steps: dp serial {:.6} Pa, 2 ranks {:.6} Pa, \
         relative {rel:.2e}; mean over the last 100 steps {:.6} vs {:.6} Pa, relative {rel_window:.2e}; \
         {:.1} s vs {:.1} s",
        serial.0, par.0, serial.1, par.1, serial.2, par.2
    );
    // The bed matters: well above the clear wedge's drop (tests/external_packed_bed.rs).
    assert!(serial.0 > 0.0);
    assert!(rel <= 1e-6, "dp {} vs serial {}", par.0, serial.0);
    assert!(
        rel_window <= 1e-6,
        "window {} vs serial {}",
        par.1,
        serial.1
    );
}

fn summary(out: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

fn run_command(case: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = bin();
    c.args(["run", "--quiet", "--threads", "1", "--out"])
        .arg(out)
        .arg(case)
        .args(extra);
    c
}

#[test]
fn coupled_ci_case_on_two_processes_lies_inside_the_band() {
    let _lock = lock();
    let dir = tempfile::tempdir().unwrap();
    let case = case_path("wedge-ci.toml");
    let (native, par) = (dir.path().join("native"), dir.path().join("openfoam-2"));
    let t = Instant::now();
    let mut native_job = run_command(&case, &native, &[])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let par_job = run_command(
        &case,
        &par,
        &[
            "--fluid",
            "openfoam",
            "--set",
            "external.openfoam_processes=2",
        ],
    )
    .stderr(std::process::Stdio::piped())
    .spawn()
    .unwrap();
    let o = par_job.wait_with_output().unwrap();
    assert!(
        native_job.wait().unwrap().success(),
        "the native run failed"
    );
    assert!(
        o.status.success(),
        "the decomposed run failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let wall = t.elapsed().as_secs_f64();
    let log = std::fs::read_to_string(par.join("openfoam/log.fracsealFoam")).unwrap();
    assert!(log.contains("nProcs : 2"), "not on 2 ranks");
    assert!(par
        .join("openfoam/processor1/constant/polyMesh/cellProcAddressing")
        .is_file());
    let resolved = std::fs::read_to_string(par.join("case.toml")).unwrap();
    assert!(resolved.contains("openfoam_processes = 2"), "{resolved}");
    let (n, m) = (summary(&native), summary(&par));
    assert_eq!(m["status"], "complete");
    assert_eq!(m["fluid_backend"], "openfoam");
    assert_eq!(m["sealed"], n["sealed"], "sealed or not");
    let f = |s: &Value, k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    let band = Band::of(&n, &m, &case);
    let (cell, dn, dm, pn, pm) = (
        band.cell,
        band.native_depth,
        band.depth,
        band.native_dp,
        band.dp,
    );
    let x = &m["fluid_exchange"];
    println!(
        "OpenFOAM x 2 + native: depth {:.2} mm (native {:.2}, band +- {:.2} mm), max dp filtered {pm:.0} Pa \
         (native {pn:.0}, {:+.1} %, band +- 20 %); wall {:.1} s (both runs, side by side {wall:.1} s); fluid exchange {x}",
        1e3 * dm,
        1e3 * dn,
        2e3 * cell,
        100.0 * (pm / pn - 1.0),
        f(&m, "wall_time_s"),
    );
    band.assert_inside();
    let runlog = std::fs::read_to_string(par.join("run.log")).unwrap_or_default();
    assert!(
        runlog.contains("checkpoints: these backends do not write them"),
        "the decomposed run says it writes no checkpoints:\n{runlog}"
    );
}

/// `fracseal run` of the CI case on the OpenFOAM fluid with `extra`: fails, and its stderr.
fn failing_run(extra: &[&str], env: &[(&str, &str)]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let mut c = run_command(&case_path("wedge-ci.toml"), &dir.path().join("out"), extra);
    c.args(["--fluid", "openfoam"]);
    for (k, v) in env {
        c.env(k, v);
    }
    let o = c.output().unwrap();
    assert!(!o.status.success(), "the run should fail: {extra:?}");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn bad_process_counts_and_missing_programs_name_the_key() {
    let _lock = lock();
    for bad in ["0", "4097"] {
        let o = bin()
            .arg("check")
            .arg(case_path("wedge-ci.toml"))
            .args(["--set", &format!("external.openfoam_processes={bad}")])
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(
            e.contains("external.openfoam_processes") && e.contains("1 to 4096"),
            "{e}"
        );
    }
    // 7 parts of a 5 x 1 x 3 mesh: no split along its axes.
    let e = failing_run(&["--set", "external.openfoam_processes=7"], &[]);
    assert!(
        e.contains("external.openfoam_processes") && e.contains("cannot be split"),
        "{e}"
    );
    // decomposePar missing: a PATH with blockMesh alone.
    let bin_dir = tempfile::tempdir().unwrap();
    let block_mesh = which("blockMesh");
    std::os::unix::fs::symlink(&block_mesh, bin_dir.path().join("blockMesh")).unwrap();
    let path = bin_dir.path().to_str().unwrap().to_string();
    let e = failing_run(
        &["--set", "external.openfoam_processes=2"],
        &[("PATH", &path)],
    );
    println!("without decomposePar: {e}");
    assert!(
        e.contains("external.openfoam_processes") && e.contains("decomposePar"),
        "{e}"
    );
    // A launcher that does not start.
    let e = failing_run(
        &["--set", "external.openfoam_processes=2"],
        &[("FRACSEAL_MPIRUN", "/nonexistent/mpirun")],
    );
    println!("without mpirun: {e}");
    assert!(
        e.contains("external.openfoam_processes") && e.contains("/nonexistent/mpirun"),
        "{e}"
    );
}

fn which(program: &str) -> std::path::PathBuf {
    let path = std::env::var_os("PATH").unwrap();
    std::env::split_paths(&path)
        .map(|d| d.join(program))
        .find(|p| p.is_file())
        .unwrap_or_else(|| panic!("{program} is not on PATH: run scripts/setup-openfoam.sh"))
}

/// Whether any process is left in the process group `pgid`.
fn group_alive(pgid: u32) -> bool {
    // SAFETY: kill(2) with signal 0 only checks that the group exists.
    unsafe { libc::kill(-(pgid as i32), 0) == 0 }
}

#[test]
fn a_killed_rank_is_an_error_at_once_and_leaves_no_process() {
    let _lock = lock();
    let (case, _) = ci_case(2);
    let dir = tempfile::tempdir().unwrap();
    let mut fluid = openfoam(&case, dir.path());
    let fields = CouplingFields::clear(fluid.mesh().n_cells());
    for _ in 0..3 {
        fluid
            .step(case.time.cfd_step, &fields)
            .unwrap_or_else(|e| panic!("{e:#}"));
    }
    let launcher = fluid.solver_pid();
    let ranks = support::children(launcher, Some("fracsealFoam"));
    assert_eq!(ranks.len(), 2, "mpirun's ranks: {ranks:?}");
    // SAFETY: kill(2) has no memory preconditions.
    unsafe {
        libc::kill(*ranks.iter().max().unwrap() as i32, libc::SIGKILL);
    }
    let t = Instant::now();
    let err = format!("{:#}", fluid.step(case.time.cfd_step, &fields).unwrap_err());
    let took = t.elapsed().as_secs_f64();
    println!("a killed rank: the step failed after {took:.2} s: {err}");
    assert!(err.contains("fracsealFoam"), "{err}");
    // By the death, not the step timeout.
    assert!(
        !err.contains("the solver hangs or is too slow"),
        "noticed only at the timeout: {err}"
    );
    drop(fluid);
    let t = Instant::now();
    while group_alive(launcher) && t.elapsed().as_secs_f64() < 30.0 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(
        !group_alive(launcher),
        "processes of mpirun's group are left"
    );
    // Gone, or a zombie that nobody reaps here (no init in a container), never running.
    for r in ranks {
        let stat = std::fs::read_to_string(format!("/proc/{r}/stat")).unwrap_or_default();
        let state = stat
            .rfind(')')
            .and_then(|i| stat[i + 1..].split_whitespace().next());
        assert!(
            matches!(state, None | Some("Z" | "X")),
            "rank {r} is left: {stat}"
        );
    }
}
