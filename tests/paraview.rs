//! A results folder opens in the programs researchers use: every VTK file loads with VTK's
//! own XML readers (Debian's python3-vtk9) and holds every array the table of outputs lists
//! for it; the folder's view.py renders offscreen in Debian's ParaView (pvbatch on an Xvfb, and
//! with no display at all, where it starts its own)
//! and writes a screenshot that shows something. scripts/setup-paraview.sh (called by the
//! test command) installs both; a missing program fails these tests, it does not skip them.

use fracseal::run::outputs::{File, OUTPUTS};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The system Python with Debian's VTK (not a user's Python on PATH).
const PYTHON: &str = "/usr/bin/python3";

/// One short CI run shared by the tests (0.3 fracture volumes: particles in the fracture).
fn run_folder() -> &'static Path {
    static DIR: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let case = dir.path().join("ci.toml");
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/wedge-ci.toml"),
        )
        .unwrap()
        .replace("fracture_volumes = 6.0", "fracture_volumes = 0.3");
        std::fs::write(&case, text).unwrap();
        let out = dir.path().join("run");
        let o = Command::new(env!("CARGO_BIN_EXE_fracseal"))
            .arg("run")
            .arg(&case)
            .arg("--out")
            .arg(&out)
            .arg("--quiet")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (dir, out)
    })
    .1
}

const READ_ALL: &str = r#"
import sys, glob, os, re
import vtk
folder = sys.argv[1]
want = {"vtp": sys.argv[2].split(","), "vtu": sys.argv[3].split(",")}
seen = 0
for pvd in ["particles.pvd", "fluid.pvd"]:
    text = open(os.path.join(folder, "vtk", pvd)).read()
    files = re.findall(r'file="([^"]+)"', text)
    assert files, pvd + " lists no files"
    for f in files:
        path = os.path.join(folder, "vtk", f)
        ext = f.rsplit(".", 1)[1]
        r = vtk.vtkXMLPolyDataReader() if ext == "vtp" else vtk.vtkXMLUnstructuredGridReader()
        r.SetFileName(path)
        r.Update()
        out = r.GetOutput()
        data = out.GetPointData() if ext == "vtp" else out.GetCellData()
        names = [data.GetArrayName(i) for i in range(data.GetNumberOfArrays())]
        n = out.GetNumberOfPoints() if ext == "vtp" else out.GetNumberOfCells()
        for w in want[ext]:
            assert w in names, "%s: no array %s (has %s)" % (f, w, names)
            assert data.GetArray(w).GetNumberOfTuples() == n, "%s: %s length" % (f, w)
        if ext == "vtu":
            assert n > 0, f + ": no cells"
        seen += 1
w = vtk.vtkXMLPolyDataReader()
w.SetFileName(os.path.join(folder, "vtk", "walls.vtp"))
w.Update()
assert w.GetOutput().GetNumberOfCells() >= 2, "walls.vtp: no faces"
print("read", seen, "files")
"#;

/// The arrays the table lists for `file`, except those only the native DEM writes (all are
/// here: this run is native).
fn arrays(file: File) -> String {
    OUTPUTS
        .iter()
        .filter(|o| o.file == file)
        .map(|o| o.name)
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn every_vtk_file_loads_with_vtk_and_holds_every_documented_array() {
    let out = run_folder();
    let o = Command::new(PYTHON)
        .args(["-c", READ_ALL])
        .arg(out)
        .arg(arrays(File::ParticlesVtk))
        .arg(arrays(File::FluidVtk))
        .output()
        .expect("/usr/bin/python3 (scripts/setup-paraview.sh installs python3-vtk9)");
    let err = String::from_utf8_lossy(&o.stderr);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "VTK readers: {stdout}{err}");
    println!("{stdout}");
    assert!(stdout.contains("read "));
}

const PIXELS: &str = r#"
import sys
import vtk
r = vtk.vtkPNGReader()
r.SetFileName(sys.argv[1])
r.Update()
img = r.GetOutput()
dims = img.GetDimensions()
s = img.GetPointData().GetScalars()
n = s.GetNumberOfTuples()
distinct = set()
dark = 0
for i in range(0, n, 7):
    t = tuple(int(v) for v in s.GetTuple(i)[:3])
    distinct.add(t)
    if sum(t) < 150:
        dark += 1
print(dims[0], dims[1], len(distinct), dark)
"#;

/// PIXELS's figures of a PNG: width, height, distinct colours, dark pixels (and the line).
fn pixels(png: &Path) -> (Vec<usize>, String) {
    let p = Command::new(PYTHON)
        .args(["-c", PIXELS])
        .arg(png)
        .output()
        .unwrap();
    let line = String::from_utf8_lossy(&p.stdout).to_string();
    let f = line
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    (f, line)
}

#[test]
fn view_script_renders_the_run_offscreen() {
    let out = run_folder();
    let png = out.join("view.png");
    // An X server of this test's own (Debian's ParaView renders through X): started here,
    // stopped at the end. `-displayfd 1` has Xvfb pick a free display and write its number
    // once it accepts connections; `-noreset` keeps it from regenerating when its last client
    // disconnects. pvbatch failed now and then with "bad X server connection" on this loaded
    // machine, with the old wait for the socket file and without -noreset.
    let mut xvfb = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-noreset",
            "-screen",
            "0",
            "1280x1024x24",
        ])
        .args(["-nolisten", "tcp"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("Xvfb (scripts/setup-paraview.sh installs xvfb)");
    let (tx, rx) = std::sync::mpsc::channel();
    let mut ready = std::io::BufReader::new(xvfb.stdout.take().unwrap());
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = std::io::BufRead::read_line(&mut ready, &mut line);
        let _ = tx.send(line);
        // Keep reading to the end: a closed pipe would kill Xvfb at its next write (SIGPIPE).
        let _ = std::io::copy(&mut ready, &mut std::io::sink());
    });
    let display = rx
        .recv_timeout(std::time::Duration::from_secs(30))
        .expect("Xvfb did not report a display within 30 s");
    let display: u32 = display
        .trim()
        .parse()
        .unwrap_or_else(|_| panic!("Xvfb reported {display:?}, not a display number"));
    let o = Command::new("pvbatch")
        .arg(out.join("view.py"))
        .arg("--screenshot")
        .arg(&png)
        .args(["--size", "800x300"])
        .env("DISPLAY", format!(":{display}"))
        .output();
    let _ = xvfb.kill();
    let _ = xvfb.wait();
    let o = o.expect("pvbatch (scripts/setup-paraview.sh installs paraview)");
    assert!(
        o.status.success() && png.is_file(),
        "view.py: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let (f, line) = pixels(&png);
    assert_eq!((f[0], f[1]), (800, 300), "the asked size: {line}");
    // Particles coloured by speed on white, walls grey: many colours, some dark pixels.
    assert!(f[2] > 20, "a blank picture ({} colours)", f[2]);
    assert!(f[3] > 0, "no particle drawn: {line}");
}

/// Where there is no X display at all (a batch node), `pvbatch --force-offscreen-rendering
/// view.py --screenshot` works as the script's header says: Debian's ParaView would abort
/// with "bad X server connection", so the script starts itself again under xvfb-run and says
/// so; the picture takes the fracture's aspect (1600 wide). Run beside the test above, whose
/// own Xvfb starts at the same moment (`xvfb-run -a` raced it for the display).
#[test]
fn view_script_renders_without_any_display() {
    let out = run_folder();
    let png = out.join("view-nodisplay.png");
    let o = Command::new("pvbatch")
        .arg("--force-offscreen-rendering")
        .arg(out.join("view.py"))
        .arg("--screenshot")
        .arg(&png)
        .env_remove("DISPLAY")
        .env_remove("FRACSEAL_VIEW_UNDER_XVFB")
        .output()
        .expect("pvbatch (scripts/setup-paraview.sh installs paraview)");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && png.is_file(),
        "view.py without a display: {}{err}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(err.contains("rendering on a virtual one"), "{err}");
    let (f, line) = pixels(&png);
    // The CI wedge's walls are 12 mm (the 2 mm inlet channel with the 10 mm fracture) x 5 mm:
    // 1600 x (1.1 * 0.8 * 1600 * 5 / 12) px.
    assert_eq!((f[0], f[1]), (1600, 586), "{line}");
    assert!(f[2] > 20, "a blank picture ({} colours)", f[2]);
}
