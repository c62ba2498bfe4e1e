//! Checkpoints and `fracseal run --resume DIR` with the OpenFOAM fluid (issue 14, point 1):
//! a run of the CI case on `--fluid openfoam` killed with SIGKILL after a checkpoint and
//! resumed on another thread count gives the timeseries.csv of the run that never stopped,
//! byte for byte. The checkpoint holds fracsealFoam's U, p_rgh and phi of its step (the
//! solver's `write` command) and the coupler's fields of that step; the resume restarts the
//! solver at that time, whose first step keeps the checkpoint's void fraction as its old
//! level (`fracsealRestart`). Needs scripts/setup-openfoam.sh (fails, saying so, without it).

use rand::{Rng, SeedableRng};
use std::path::Path;

mod support;
use support::openfoam::require_openfoam;
use support::resume::*;
use support::seed::{replay, test_seed, NamedOnFailure};

/// The lines of the run's timeseries.csv so far.
fn rows(out: &Path) -> usize {
    std::fs::read_to_string(out.join("timeseries.csv")).map_or(0, |t| t.lines().count())
}

#[test]
fn openfoam_run_killed_after_a_checkpoint_resumes_byte_identical() {
    require_openfoam();
    let dir = tempfile::tempdir().unwrap();
    let case = ci_case(dir.path(), 1.0);
    let (reference, out) = (dir.path().join("reference"), dir.path().join("killed"));
    let openfoam = ["--fluid", "openfoam"];
    // The run that never stops, beside the one that is killed (one core each).
    let mut whole = start(&case, &reference, "1", &openfoam);
    let mut killed = start(&case, &out, "1", &openfoam);
    wait_for_run(&mut killed, &out, "the first checkpoint", 900, || {
        out.join("checkpoint/manifest.json").is_file()
    });
    // A moment after it, drawn from the seed, so that the kill lands anywhere between
    // checkpoints: that many more rows of the time series.
    let seed = test_seed("openfoam_run_killed_after_a_checkpoint_resumes_byte_identical");
    let _named = NamedOnFailure(seed);
    let more = rand_chacha::ChaCha8Rng::seed_from_u64(seed).gen_range(0..150);
    let at = rows(&out) + more;
    wait_for_run(
        &mut killed,
        &out,
        &format!("{more} more rows, {}", replay(seed)),
        900,
        || rows(&out) >= at,
    );
    killed.kill().unwrap();
    killed.wait().unwrap();
    let step = checkpoint_step(&out);
    assert!(step > 0);
    let fluid = out.join("checkpoint/fluid");
    for f in [
        "U",
        "p_rgh",
        "phi",
        "voidfraction",
        "Ksl",
        "Us",
        "openfoam.bin",
    ] {
        assert!(fluid.join(f).is_file(), "the checkpoint lacks fluid/{f}");
    }
    assert!(
        whole.wait().unwrap().success(),
        "the uninterrupted run failed"
    );
    let o = resume(&out, "2");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same_as_reference(&out, &reference);
    // The solver's log keeps both parts (the resume appends to it).
    let log = std::fs::read_to_string(out.join("openfoam/log.fracsealFoam")).unwrap();
    assert!(
        log.matches("FRACSEAL ready").count() >= 2,
        "one solver start in the log"
    );
}
