//! Fuzzing the readers of files fracseal did not write itself this run (issue 14 point 6):
//! OpenFOAM field files (ASCII and binary, as the solver writes them), LIGGGHTS's binary state
//! dump and its log lines, the OpenFOAM log's build line, timeseries.csv, and summary.json
//! with the whole results folder as `compare` reads it.
//!
//! Each property starts from a valid file (made by fracseal's own writer, or laid out as the
//! other program writes it), applies one to four mutations (truncation, flipped, replaced,
//! inserted or deleted bytes, syntax tokens, duplicated, deleted or swapped lines, a number
//! replaced by NaN, infinity, a huge or negative count, and forged counts in the binary
//! dump's header and chunks) and checks that the reader either returns a sane value (counts
//! that match, the bounds the reader promises) or an error that names the file (or, for the
//! readers of bytes in memory, the problem and its line). A panic fails the case (proptest
//! catches it and shrinks the input); an allocation from a forged count would abort the
//! process; a case that never ends trips a watchdog that prints it and aborts.
//!
//! Short run (the test suite): 2,000 cases per reader. Long run:
//! `PROPTEST_CASES=100000 cargo test --profile release-test --test reader_fuzz -- --nocapture`
//! (figures in BENCHMARKS.md). Each reader's seed is printed and named by a failure;
//! `FRACSEAL_TEST_SEED=N` replays it.

mod support;

use fracseal::analysis::compare::{self, difference, label_by_differences, load_run, spread};
use fracseal::analysis::sealing::SealingCriteria;
use fracseal::analysis::timeseries::{read_csv, sliding_mean, summarize, CsvWriter, Row};
use fracseal::case::Case;
use fracseal::io::foam::{self, Format, Values};
use fracseal::particles::liggghts::{bench, exchange, process};
use fracseal::Vec3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use support::seed::{replay, test_seed};

/// A place in a collection of any size, as proptest's `Index` (which tests cannot build):
/// a fraction of the size in 64-bit fixed point, so it shrinks towards the start.
type Ix = usize;

trait Pick {
    fn index(&self, size: usize) -> usize;
}

impl Pick for usize {
    fn index(&self, size: usize) -> usize {
        ((size as u128 * *self as u128) >> 64) as usize
    }
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000)
}

// ---------------------------------------------------------------------------------------
// Mutations of bytes, shared by every reader.

/// Values a number in a file is replaced by: the non-finite ones, extremes, counts that
/// overflow a label, an i64 or a usize, and a negative count.
const NUMBERS: &[&str] = &[
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "1e400",
    "-1e308",
    "1e-320",
    "-0",
    "0",
    "-1",
    "1",
    "2147483648",
    "4294967296",
    "1000000000000000000",
    "9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999999",
    "0.5",
    "1e",
    "--1",
    "0x10",
];

/// Syntax a field file, a CSV line or JSON may break on.
const TOKENS: &[&[u8]] = &[
    b"(",
    b")",
    b"{",
    b"}",
    b"[",
    b"]",
    b";",
    b",",
    b":",
    b"\"",
    b"\n",
    b"\r\n",
    b" ",
    b"/*",
    b"*/",
    b"//",
    b"\0",
    b"\xff\xfe",
    b"\xc3",
    b"\xe2\x82\xac",
    b"uniform",
    b"nonuniform",
    b"List<scalar>",
    b"List<vector>",
    b"FoamFile",
    b"internalField",
    b"dimensions",
    b"null",
    b"true",
    b"{\"a\":",
    b"[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[",
];

#[derive(Debug, Clone)]
enum Mutation {
    /// Cut the file at a byte.
    Truncate(Ix),
    /// Flip one bit.
    Flip(Ix, u8),
    /// Replace a byte.
    Replace(Ix, u8),
    /// Insert random bytes.
    Insert(Ix, Vec<u8>),
    /// Insert a syntax token.
    Token(Ix, usize),
    /// Delete up to 64 bytes.
    Delete(Ix, u8),
    DuplicateLine(Ix),
    DeleteLine(Ix),
    SwapLines(Ix, Ix),
    /// Replace one of the numbers written in the text with one of [`NUMBERS`].
    Number(Ix, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        2 => any::<usize>().prop_map(Mutation::Truncate),
        2 => (any::<usize>(), 0u8..8).prop_map(|(i, b)| Mutation::Flip(i, b)),
        2 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Replace(i, b)),
        1 => (any::<usize>(), prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
        2 => (any::<usize>(), 0..TOKENS.len()).prop_map(|(i, t)| Mutation::Token(i, t)),
        1 => (any::<usize>(), 1u8..64).prop_map(|(i, n)| Mutation::Delete(i, n)),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        4 => (any::<usize>(), 0..NUMBERS.len()).prop_map(|(i, n)| Mutation::Number(i, n)),
    ]
}

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(mutation(), 1..5)
}

/// Byte ranges of the lines of `b`, each with its newline.
fn lines(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b'\n' {
            out.push((start, i + 1));
            start = i + 1;
        }
    }
    if start < b.len() {
        out.push((start, b.len()));
    }
    out
}

/// Byte ranges of the numbers written in the text of `b` (runs of digits with the signs,
/// points and exponents around them).
fn numbers(b: &[u8]) -> Vec<(usize, usize)> {
    let is_part = |c: u8| c.is_ascii_digit() || b".eE+-".contains(&c);
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            let start = i;
            while i < b.len() && is_part(b[i]) {
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

fn apply(b: &mut Vec<u8>, m: &Mutation) {
    // An index into `len + 1` places (the end included).
    let at = |i: &Ix, len: usize| i.index(len + 1);
    match m {
        Mutation::Truncate(i) => {
            let n = at(i, b.len());
            b.truncate(n);
        }
        Mutation::Flip(i, bit) if !b.is_empty() => {
            let n = i.index(b.len());
            b[n] ^= 1 << bit;
        }
        Mutation::Replace(i, v) if !b.is_empty() => {
            let n = i.index(b.len());
            b[n] = *v;
        }
        Mutation::Insert(i, bytes) => {
            let n = at(i, b.len());
            b.splice(n..n, bytes.iter().copied());
        }
        Mutation::Token(i, t) => {
            let n = at(i, b.len());
            b.splice(n..n, TOKENS[*t].iter().copied());
        }
        Mutation::Delete(i, k) if !b.is_empty() => {
            let n = i.index(b.len());
            let end = (n + *k as usize).min(b.len());
            b.drain(n..end);
        }
        Mutation::DuplicateLine(i) => {
            let l = lines(b);
            if !l.is_empty() {
                let (s, e) = l[i.index(l.len())];
                let line = b[s..e].to_vec();
                b.splice(e..e, line);
            }
        }
        Mutation::DeleteLine(i) => {
            let l = lines(b);
            if !l.is_empty() {
                let (s, e) = l[i.index(l.len())];
                b.drain(s..e);
            }
        }
        Mutation::SwapLines(x, y) => {
            let l = lines(b);
            if l.len() > 1 {
                let (p, q) = (x.index(l.len()), y.index(l.len()));
                let (p, q) = (p.min(q), p.max(q));
                if p != q {
                    let (a, c) = (l[p], l[q]);
                    let mut out = b[..a.0].to_vec();
                    out.extend_from_slice(&b[c.0..c.1]);
                    out.extend_from_slice(&b[a.1..c.0]);
                    out.extend_from_slice(&b[a.0..a.1]);
                    out.extend_from_slice(&b[c.1..]);
                    *b = out;
                }
            }
        }
        Mutation::Number(i, k) => {
            let nums = numbers(b);
            if !nums.is_empty() {
                let (s, e) = nums[i.index(nums.len())];
                b.splice(s..e, NUMBERS[*k].bytes());
            }
        }
        _ => {}
    }
}

fn mutated(base: &[u8], ms: &[Mutation]) -> Vec<u8> {
    let mut b = base.to_vec();
    for m in ms {
        apply(&mut b, m);
    }
    b
}

// ---------------------------------------------------------------------------------------
// The harness: a runner per reader, a watchdog against a case that never ends, a tally.

/// Aborts the process, printing the case, when a case has run for `limit`.
struct Watchdog {
    started_ms: Arc<AtomicU64>,
    case: Arc<Mutex<String>>,
    t0: Instant,
}

impl Watchdog {
    fn new(name: &'static str, seed: u64, limit: Duration) -> Self {
        let started_ms = Arc::new(AtomicU64::new(u64::MAX));
        let case = Arc::new(Mutex::new(String::new()));
        let t0 = Instant::now();
        let (s, c) = (started_ms.clone(), case.clone());
        std::thread::spawn(move || loop {
            std::thread::sleep(Duration::from_millis(500));
            let started = s.load(Ordering::Relaxed);
            if started == u64::MAX - 1 {
                return;
            }
            let now = t0.elapsed().as_millis() as u64;
            if started != u64::MAX && now.saturating_sub(started) > limit.as_millis() as u64 {
                eprintln!(
                    "{name}: a case has run for more than {limit:?} (a reader that hangs; {}):\n{}",
                    replay(seed),
                    c.lock().unwrap()
                );
                std::process::abort();
            }
        });
        Watchdog {
            started_ms,
            case,
            t0,
        }
    }
    fn start(&self, describe: impl FnOnce() -> String) {
        *self.case.lock().unwrap() = describe();
        self.started_ms
            .store(self.t0.elapsed().as_millis() as u64, Ordering::Relaxed);
    }
    fn end(&self) {
        self.started_ms.store(u64::MAX, Ordering::Relaxed);
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.started_ms.store(u64::MAX - 1, Ordering::Relaxed);
    }
}

/// Run `check` over `cases()` inputs; it returns whether the reader accepted the input.
/// Prints the figures (cases, accepted, refused, wall time) for BENCHMARKS.md.
fn fuzz<S: Strategy>(
    name: &'static str,
    strategy: S,
    check: impl Fn(&S::Value) -> Result<bool, String>,
) where
    S::Value: std::fmt::Debug,
{
    let seed = test_seed(name);
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        ..Config::default()
    });
    let dog = Watchdog::new(name, seed, Duration::from_secs(60));
    let (accepted, refused) = (AtomicU64::new(0), AtomicU64::new(0));
    let start = Instant::now();
    let result = runner.run(&strategy, |input| {
        dog.start(|| format!("{input:?}"));
        let outcome = check(&input);
        dog.end();
        match outcome {
            Ok(true) => accepted.fetch_add(1, Ordering::Relaxed),
            Ok(false) => refused.fetch_add(1, Ordering::Relaxed),
            Err(msg) => return Err(TestCaseError::fail(msg)),
        };
        Ok(())
    });
    println!(
        "{name}: {} cases in {:.1} s; accepted {}, refused {}",
        cases(),
        start.elapsed().as_secs_f64(),
        accepted.into_inner(),
        refused.into_inner()
    );
    if let Err(e) = result {
        panic!("{name}: {e} ({})", replay(seed));
    }
}

/// An error message, as the CLI prints it (every context).
fn message(e: &anyhow::Error) -> String {
    format!("{e:#}")
}

// ---------------------------------------------------------------------------------------
// OpenFOAM field files.

/// A real, any f64 (NaN, infinities, subnormals) or an ordinary value.
fn real() -> impl Strategy<Value = f64> {
    prop_oneof![3 => -1e3f64..1e3, 1 => any::<f64>()]
}

#[derive(Debug, Clone)]
enum FoamBase {
    /// Written by fracseal's writer: vector or scalar, binary or ASCII, the values.
    Written(bool, bool, Vec<f64>),
    /// One of [`FOAM_LITERALS`] (forms OpenFOAM writes: comments, `uniform`, `N{v}`).
    Literal(usize),
}

const FOAM_LITERALS: &[(&str, usize, bool)] = &[
    (
        "/*--------------------------------*- C++ -*----------------------------------*\\\n| =========                 |                                                 |\n\\*---------------------------------------------------------------------------*/\nFoamFile\n{\n    version     2.0;\n    format      ascii;\n    class       volScalarField;\n    location    \"0.001\";\n    object      p_rgh;\n}\n// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //\n\ndimensions      [0 2 -2 0 0 0 0];\n\ninternalField   nonuniform List<scalar> \n4\n(\n0.5\n-1.25e-05\n3\n0\n)\n;\n\nboundaryField\n{\n    inlet\n    {\n        type            zeroGradient;\n    }\n    outlet\n    {\n        type            fixedValue;\n        value           uniform 0;\n    }\n}\n",
        4,
        false,
    ),
    (
        "FoamFile { version 2.0; format ascii; class volVectorField; object U; }\ndimensions [0 1 -1 0 0 0 0];\ninternalField uniform (0.1 0 -2e-3);\nboundaryField { \".*\" { type zeroGradient; } }\n",
        3,
        true,
    ),
    (
        "FoamFile { format ascii; class volScalarField; object Ksl; }\ndimensions [1 -3 -1 0 0];\ninternalField nonuniform List<scalar> 5{2.5};\n",
        5,
        false,
    ),
    (
        "FoamFile { format ascii; class volVectorField; object divTau; }\ndimensions [0 1 -2 0 0 0 0];\ninternalField nonuniform List<vector> 3((1 2 3) (4 5 6) (-7 8e-300 9));\n",
        3,
        true,
    ),
];

fn foam_base() -> impl Strategy<Value = FoamBase> {
    prop_oneof![
        3 => (any::<bool>(), any::<bool>(), prop::collection::vec(real(), 0..24))
            .prop_map(|(v, b, x)| FoamBase::Written(v, b, x)),
        1 => (0..FOAM_LITERALS.len()).prop_map(FoamBase::Literal),
    ]
}

/// The bytes, the cell count and whether it is a vector field.
fn foam_bytes(base: &FoamBase, path: &Path) -> (Vec<u8>, usize, bool) {
    match base {
        FoamBase::Written(vector, binary, x) => {
            let format = if *binary {
                Format::Binary
            } else {
                Format::Ascii
            };
            if *vector {
                let v: Vec<Vec3> = x
                    .chunks(3)
                    .map(|c| Vec3::new(c[0], c[c.len() / 2], c[c.len() - 1]))
                    .collect();
                foam::write_vector_field(path, "U", "0.001", foam::dims::VELOCITY, &v, format)
                    .unwrap();
                (std::fs::read(path).unwrap(), v.len(), true)
            } else {
                foam::write_scalar_field(path, "p_rgh", "0.001", foam::dims::NONE, x, format)
                    .unwrap();
                (std::fs::read(path).unwrap(), x.len(), false)
            }
        }
        FoamBase::Literal(i) => {
            let (text, n, vector) = FOAM_LITERALS[*i];
            (text.as_bytes().to_vec(), n, vector)
        }
    }
}

/// The error of a reader of bytes in memory names where it stopped: `line N: ...`.
fn names_a_line(msg: &str, bytes: &[u8]) -> Result<(), String> {
    let lines = 1 + bytes.iter().filter(|&&c| c == b'\n').count();
    let n: Option<usize> = msg
        .strip_prefix("line ")
        .and_then(|r| r.split(':').next())
        .and_then(|n| n.parse().ok());
    match n {
        Some(n) if (1..=lines).contains(&n) && msg.len() > "line 1: ".len() => Ok(()),
        _ => Err(format!("the error names no line of the {lines}: {msg:?}")),
    }
}

#[test]
fn openfoam_fields_give_the_cells_or_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (src, file) = (dir.path().join("written"), dir.path().join("0.001_U"));
    let shown = file.display().to_string();
    let strategy = (
        foam_base(),
        mutations(),
        prop_oneof![4 => Just(None), 1 => (0usize..30).prop_map(Some)],
    );
    fuzz("openfoam fields", strategy, |(base, ms, cells)| {
        let (bytes, n, vector) = foam_bytes(base, &src);
        let n = cells.unwrap_or(n);
        // The unmutated file reads back.
        foam::parse_field(&bytes).map_err(|e| format!("the valid file is refused: {e:#}"))?;
        let b = mutated(&bytes, ms);
        // In memory: a sane field, or an error naming the line.
        match foam::parse_field(&b) {
            Ok(f) => {
                let len = match &f.values {
                    Values::Scalars(v) => v.len(),
                    Values::Vectors(v) => v.len(),
                };
                let sane = if f.uniform {
                    len == 1
                } else {
                    f.size == Some(len)
                };
                if !sane {
                    return Err(format!(
                        "accepted, but {len} values for size {:?} (uniform {})",
                        f.size, f.uniform
                    ));
                }
            }
            Err(e) => names_a_line(&message(&e), &b)?,
        }
        // From the file, as the OpenFOAM backend reads it: n cells, or an error naming it.
        std::fs::write(&file, &b).unwrap();
        let read = if vector {
            foam::read_vector_field(&file, n).map(|v| v.len())
        } else {
            foam::read_scalar_field(&file, n).map(|v| v.len())
        };
        match read {
            Ok(len) if len == n => Ok(true),
            Ok(len) => Err(format!("accepted with {len} values for {n} cells")),
            Err(e) => {
                let msg = message(&e);
                if msg.contains(&shown) {
                    Ok(false)
                } else {
                    Err(format!("the error does not name the file: {msg}"))
                }
            }
        }
    });
}

// ---------------------------------------------------------------------------------------
// LIGGGHTS: the binary state dump, log lines.

const NCOLS: usize = 11;
const HEADER_BYTES: usize = 8 + 8 + 4 + 24 + 48 + 4 + 4;

/// A dump laid out as LIGGGHTS 3.8.0 writes it (as `exchange`'s unit test has it): the
/// header, then per writing process the count of doubles and the doubles.
fn dump(rows: &[[f64; NCOLS]], chunks: usize) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend(5i64.to_ne_bytes());
    b.extend((rows.len() as i64).to_ne_bytes());
    b.extend(0i32.to_ne_bytes());
    for _ in 0..6 {
        b.extend(1i32.to_ne_bytes());
    }
    for x in [0.0f64, 1.0, 0.0, 1.0, 0.0, 1.0] {
        b.extend(x.to_ne_bytes());
    }
    b.extend((NCOLS as i32).to_ne_bytes());
    b.extend((chunks as i32).to_ne_bytes());
    let per = rows.len().div_ceil(chunks);
    for k in 0..chunks {
        let part = &rows[(k * per).min(rows.len())..((k + 1) * per).min(rows.len())];
        b.extend(((part.len() * NCOLS) as i32).to_ne_bytes());
        for r in part {
            for x in r {
                b.extend(x.to_ne_bytes());
            }
        }
    }
    b
}

/// Mutations of the dump's binary layout, besides the byte mutations.
#[derive(Debug, Clone)]
enum DumpMutation {
    Bytes(Vec<Mutation>),
    /// The header's atom count.
    Atoms(i64),
    /// The header's values per atom.
    SizeOne(i32),
    /// The header's chunk count.
    Chunks(i32),
    /// The triclinic flag.
    Triclinic(i32),
    /// The count of doubles of the first chunk.
    ChunkSize(i32),
    /// A double of the body (an id, a position, a radius) set to a value.
    Value(Ix, f64),
    /// The id of one row set to another row's.
    DuplicateId(Ix, Ix),
}

fn count_i64() -> impl Strategy<Value = i64> {
    prop_oneof![
        Just(-1i64),
        Just(0),
        0i64..64,
        Just(1_000_000_000_000_000_000),
        Just(i64::MAX),
        Just(i64::MIN),
        Just(i64::MAX / 88),
        any::<i64>(),
    ]
}

fn count_i32() -> impl Strategy<Value = i32> {
    prop_oneof![
        Just(-1i32),
        Just(0),
        0i32..64,
        Just(i32::MAX),
        Just(i32::MIN),
        any::<i32>(),
    ]
}

fn dump_mutation() -> impl Strategy<Value = DumpMutation> {
    prop_oneof![
        3 => mutations().prop_map(DumpMutation::Bytes),
        2 => count_i64().prop_map(DumpMutation::Atoms),
        1 => prop_oneof![Just(NCOLS as i32), count_i32()].prop_map(DumpMutation::SizeOne),
        1 => count_i32().prop_map(DumpMutation::Chunks),
        1 => prop_oneof![Just(1i32), any::<i32>()].prop_map(DumpMutation::Triclinic),
        1 => count_i32().prop_map(DumpMutation::ChunkSize),
        2 => (any::<usize>(), prop_oneof![
            Just(f64::NAN), Just(f64::INFINITY), Just(-1.0), Just(0.0), Just(1.5),
            Just(1e300), Just(9007199254740993.0), any::<f64>()
        ]).prop_map(|(i, v)| DumpMutation::Value(i, v)),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| DumpMutation::DuplicateId(a, b)),
    ]
}

fn apply_dump(b: &mut Vec<u8>, rows: usize, m: &DumpMutation) {
    let put = |b: &mut Vec<u8>, at: usize, bytes: &[u8]| {
        if b.len() >= at + bytes.len() {
            b[at..at + bytes.len()].copy_from_slice(bytes);
        }
    };
    match m {
        DumpMutation::Bytes(ms) => ms.iter().for_each(|m| apply(b, m)),
        DumpMutation::Atoms(n) => put(b, 8, &n.to_ne_bytes()),
        DumpMutation::Triclinic(t) => put(b, 16, &t.to_ne_bytes()),
        DumpMutation::SizeOne(s) => put(b, HEADER_BYTES - 8, &s.to_ne_bytes()),
        DumpMutation::Chunks(c) => put(b, HEADER_BYTES - 4, &c.to_ne_bytes()),
        DumpMutation::ChunkSize(c) => put(b, HEADER_BYTES, &c.to_ne_bytes()),
        DumpMutation::Value(i, v) if rows > 0 => {
            // Doubles of the first chunk only (its layout is known): row r, column c.
            let k = i.index(rows.min(8) * NCOLS);
            put(b, HEADER_BYTES + 4 + 8 * k, &v.to_ne_bytes());
        }
        DumpMutation::DuplicateId(x, y) if rows > 1 => {
            let (p, q) = (x.index(rows.min(8)), y.index(rows.min(8)));
            let at = |r: usize| HEADER_BYTES + 4 + 8 * NCOLS * r;
            if b.len() >= at(p.max(q)) + 8 {
                let id: [u8; 8] = b[at(p)..at(p) + 8].try_into().unwrap();
                put(b, at(q), &id);
            }
        }
        _ => {}
    }
}

fn dump_rows() -> impl Strategy<Value = Vec<[f64; NCOLS]>> {
    prop::collection::vec(prop::array::uniform10(real()), 0..20).prop_map(|rows| {
        rows.into_iter()
            .enumerate()
            .map(|(i, r)| {
                let mut row = [0.0; NCOLS];
                // Unique whole ids from 1, unsorted as several processes write them.
                row[0] = (((i * 7919) % 1009) + 1) as f64;
                row[1..10].copy_from_slice(&r[..9]);
                row[10] = 1e-4 * (1.0 + r[9].abs().min(1e3));
                row
            })
            .collect()
    })
}

#[test]
fn liggghts_state_dumps_give_whole_rows_or_an_error_naming_the_file() {
    let file = Path::new("/run/fracseal-fuzz/state.bin");
    let strategy = (
        dump_rows(),
        1usize..4,
        prop::collection::vec(dump_mutation(), 1..4),
        any::<usize>(),
    );
    fuzz(
        "liggghts state dump",
        strategy,
        |(rows, chunks, ms, cut)| {
            let bytes = dump(rows, *chunks);
            let good = exchange::parse_dump(&bytes, file)
                .map_err(|e| format!("the valid dump is refused: {e:#}"))?;
            if good.len() != rows.len() || exchange::dump_size(&bytes) != Some(bytes.len()) {
                return Err("the valid dump reads wrong".into());
            }
            let mut b = bytes.clone();
            for m in ms {
                apply_dump(&mut b, rows.len(), m);
            }
            // The pipe reader's view: the size the header announces, from any prefix.
            let head = &b[..cut.index(b.len() + 1)];
            match exchange::dump_size(head) {
                None if head.len() >= HEADER_BYTES => {
                    return Err(format!(
                        "no size from a whole header ({} bytes)",
                        head.len()
                    ))
                }
                Some(s) if s < HEADER_BYTES => {
                    return Err(format!("a size {s} below the header's"))
                }
                _ => {}
            }
            match exchange::parse_dump(&b, file) {
                Ok(got) => {
                    let n = i64::from_ne_bytes(b[8..16].try_into().unwrap());
                    let mut tags: Vec<u64> = got.iter().map(|r| r.tag).collect();
                    tags.sort_unstable();
                    tags.dedup();
                    if n < 0 || got.len() as i64 != n {
                        return Err(format!("accepted {} rows, the header says {n}", got.len()));
                    }
                    if tags.len() != got.len() || tags.first() == Some(&0) {
                        return Err("accepted with a repeated or zero id".into());
                    }
                    if got
                        .iter()
                        .any(|r| !(r.radius > 0.0 && r.radius.is_finite()))
                    {
                        return Err("accepted with a radius that is not positive".into());
                    }
                    if exchange::dump_size(&b) != Some(b.len()) {
                        return Err(format!(
                            "accepted, but the pipe reader would stop at {:?} of {} bytes",
                            exchange::dump_size(&b),
                            b.len()
                        ));
                    }
                    Ok(true)
                }
                Err(e) => {
                    let msg = message(&e);
                    if msg.starts_with(&format!("{}: ", file.display())) && msg.len() > 30 {
                        Ok(false)
                    } else {
                        Err(format!("the error does not name the file: {msg}"))
                    }
                }
            }
        },
    );
}

/// The log lines fracseal reads: LIGGGHTS's banner and loop times, OpenFOAM's build line.
const LOG: &str = "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled 2020-05-07-10:17:56 by root, git commit unknown)\nSetting up run at Wed Dec 16 17:38:37 2026\nLoop time of 0.000157288 on 1 procs for 400 steps with 2 atoms, finish\nERROR: Lost atoms: original 2 current 1 (../thermo.cpp:348)\nBuild  : OPENFOAM=1912 patch=200626\nArch   : \"LSB;label=32;scalar=64\"\nLoop time of 1.5 on 1 procs for 12 steps with 5000 atoms\n";

#[test]
fn log_lines_give_a_value_or_none() {
    fuzz("log lines", mutations(), |ms| {
        let b = mutated(LOG.as_bytes(), ms);
        let text = String::from_utf8_lossy(&b);
        let mut found = false;
        if let Some((t, n)) = bench::parse_loop_time(&text) {
            // From the last `Loop time of` line, its fields as written.
            let line = text
                .lines()
                .rev()
                .find(|l| l.starts_with("Loop time of "))
                .unwrap();
            let f: Vec<&str> = line.split_whitespace().collect();
            if f[3].parse::<f64>().ok().map(f64::to_bits) != Some(t.to_bits())
                || f[8].parse::<usize>().ok() != Some(n)
            {
                return Err(format!("loop time ({t}, {n}) is not the line's {line:?}"));
            }
            found = true;
        }
        for line in text.lines() {
            if let Some(v) = process::parse_version(line) {
                if !line.contains(&v) {
                    return Err(format!("version {v:?} is not in {line:?}"));
                }
                found = true;
            }
        }
        if let Some(v) = fracseal::fluid::openfoam::parse_build_line(&text) {
            if !v.starts_with("OpenFOAM v") {
                return Err(format!("build {v:?}"));
            }
            found = true;
        }
        Ok(found)
    });
}

// ---------------------------------------------------------------------------------------
// timeseries.csv and the results folder `compare` reads.

fn row() -> impl Strategy<Value = Row> {
    (
        (0.0f64..1e-3, real(), real(), real(), real(), real()),
        (0usize..5000, 0usize..5000, 0usize..40),
        (
            real(),
            real(),
            real(),
            prop_oneof![Just("none"), Just("dual"), Just("single")],
            prop::option::of(0usize..50),
            prop::option::of(real()),
        ),
    )
        .prop_map(
            |((dt, v, dp, qi, qo, loss), (p, im, cl), (a, b, e, br, nb, xb))| Row {
                time_s: dt,
                injected_fracture_volumes: v,
                pressure_difference_pa: dp,
                inlet_flow_m3_s: qi,
                outlet_flow_m3_s: qo,
                cumulative_loss_m3: loss,
                particles_in_fracture: p,
                immobile_in_fracture: im,
                closed_slices: cl,
                seal_start_m: a,
                seal_depth_m: b,
                seal_porosity: e,
                bridge: br.into(),
                particle_bridges: nb,
                deepest_bridge_m: xb,
                // Its own draw would make the tuple too long for proptest: the bridge count's.
                particles_asleep: nb,
            },
        )
}

/// Rows in time order (each row's `time_s` is its step from the one before).
fn rows() -> impl Strategy<Value = Vec<Row>> {
    prop::collection::vec(row(), 0..30).prop_map(|mut rows| {
        let mut t = 0.0;
        for r in &mut rows {
            t += r.time_s;
            r.time_s = t;
        }
        rows
    })
}

fn csv_bytes(rows: &[Row]) -> Vec<u8> {
    let mut buf = Vec::new();
    {
        let mut w = CsvWriter::new(&mut buf).unwrap();
        rows.iter().for_each(|r| w.write(r).unwrap());
    }
    buf
}

/// What `compare` computes from the rows: no panic, whatever they hold.
fn compare_rows(rows: &[Row], other: &[Row]) {
    let m = summarize(rows, &SealingCriteria::default(), 0.5e-3, None);
    let _ = compare::metric_table(&m);
    let _ = sliding_mean(rows, 0.5e-3, |r| r.pressure_difference_pa);
    for (_, f) in compare::SERIES {
        let _ = difference(rows, other, f);
        let _ = difference(other, rows, f);
    }
}

#[test]
fn timeseries_give_rows_in_time_order_or_an_error_naming_the_line() {
    fuzz("timeseries.csv", (rows(), mutations()), |(rows, ms)| {
        let bytes = csv_bytes(rows);
        let back =
            read_csv(&bytes[..]).map_err(|e| format!("the valid series is refused: {e:#}"))?;
        if back.len() != rows.len() {
            return Err("the valid series reads wrong".into());
        }
        let b = mutated(&bytes, ms);
        match read_csv(&b[..]) {
            Ok(got) => {
                // Lines end with `\n`, and the csv crate also ends a record at a lone `\r`.
                let complete = b
                    .iter()
                    .enumerate()
                    .filter(|&(i, &c)| c == b'\n' || (c == b'\r' && b.get(i + 1) != Some(&b'\n')))
                    .count();
                if got.len() + 1 > complete {
                    return Err(format!("{} rows from {complete} complete lines", got.len()));
                }
                if got.windows(2).any(|w| w[1].time_s < w[0].time_s)
                    || got.iter().any(|r| !r.time_s.is_finite())
                {
                    return Err("accepted with times out of order".into());
                }
                compare_rows(&got, rows);
                Ok(true)
            }
            Err(e) => {
                let msg = message(&e);
                if msg.starts_with("time series") && msg.len() > "time series: ".len() {
                    Ok(false)
                } else {
                    Err(format!("the error names no line: {msg}"))
                }
            }
        }
    });
}

/// A summary.json as `ResultsFolder::finish` writes it.
fn summary_json(rows: &[Row], status: &str) -> Vec<u8> {
    let m = summarize(rows, &SealingCriteria::default(), 0.5e-3, Some(1.2e4));
    let mut s = serde_json::to_value(m).unwrap();
    let extra = serde_json::json!({
        "status": status,
        "reason": "interrupted (SIGTERM)",
        "heartbeat_utc": "2026-12-16T17:38:37Z",
        "fluid_backend": "native",
        "particle_backend": "native",
        "wall_time_s": 12.5,
        "pid": 4242,
        "threads": 2,
        "fluid_exchange": {"steps": 3, "read_s": 0.5},
    });
    s.as_object_mut()
        .unwrap()
        .extend(extra.as_object().unwrap().clone());
    serde_json::to_vec_pretty(&s).unwrap()
}

/// Mutations of a results folder: its summary.json, its timeseries.csv, or both.
#[derive(Debug, Clone)]
enum FolderMutation {
    Summary(Vec<Mutation>),
    Series(Vec<Mutation>),
    Both(Vec<Mutation>, Vec<Mutation>),
    /// summary.json deleted.
    NoSummary,
}

#[test]
fn results_folders_load_for_compare_or_an_error_naming_the_folder() {
    let dir = tempfile::tempdir().unwrap();
    let (run, base) = (dir.path().join("run"), dir.path().join("base"));
    let case = Case::default().to_toml();
    for d in [&run, &base] {
        std::fs::create_dir_all(d).unwrap();
        std::fs::write(d.join("case.toml"), &case).unwrap();
    }
    let base_rows: Vec<Row> = (0..50)
        .map(|i| Row {
            time_s: i as f64 * 1e-4,
            injected_fracture_volumes: i as f64 * 0.02,
            pressure_difference_pa: 1.2e4 + 100.0 * i as f64,
            closed_slices: (i > 30) as usize,
            bridge: "none".into(),
            ..Row::default()
        })
        .collect();
    std::fs::write(base.join("timeseries.csv"), csv_bytes(&base_rows)).unwrap();
    std::fs::write(
        base.join("summary.json"),
        summary_json(&base_rows, "complete"),
    )
    .unwrap();
    let base_run = load_run(&base).unwrap();
    let strategy = (
        rows(),
        prop_oneof![Just("complete"), Just("partial"), Just("running")],
        prop_oneof![
            3 => mutations().prop_map(FolderMutation::Summary),
            2 => mutations().prop_map(FolderMutation::Series),
            1 => (mutations(), mutations()).prop_map(|(a, b)| FolderMutation::Both(a, b)),
            1 => Just(FolderMutation::NoSummary),
        ],
        // One case in eight draws the overlay figure `compare` draws.
        prop::bool::weighted(0.125),
    );
    let shown = run.display().to_string();
    let figure = dir.path().join("overlay.svg");
    fuzz(
        "results folder (summary.json, timeseries.csv)",
        strategy,
        |(rows, status, m, draw)| {
            let (mut csv, mut json) = (csv_bytes(rows), summary_json(rows, status));
            match m {
                FolderMutation::Summary(ms) => json = mutated(&json, ms),
                FolderMutation::Series(ms) => csv = mutated(&csv, ms),
                FolderMutation::Both(a, b) => {
                    json = mutated(&json, a);
                    csv = mutated(&csv, b);
                }
                FolderMutation::NoSummary => {}
            }
            std::fs::write(run.join("timeseries.csv"), &csv).unwrap();
            let summary = run.join("summary.json");
            match m {
                FolderMutation::NoSummary => {
                    let _ = std::fs::remove_file(&summary);
                }
                _ => std::fs::write(&summary, &json).unwrap(),
            }
            match load_run(&run) {
                Ok(r) => {
                    if !(r.summary.is_object() || r.summary.is_null()) {
                        return Err(format!("accepted a summary that is {}", r.summary));
                    }
                    // What `compare` does with two runs, short of the figure.
                    let mut runs = vec![base_run.clone(), r];
                    let _ = label_by_differences(&mut runs);
                    let _ = spread(&runs);
                    compare_rows(&runs[1].rows, &runs[0].rows);
                    if *draw {
                        let svg = fracseal::analysis::plots::overlay(&runs, "fuzz", "runs differ")
                            .map_err(|e| format!("the overlay figure fails: {e:#}"))?;
                        std::fs::write(&figure, svg).unwrap();
                    }
                    Ok(true)
                }
                Err(e) => {
                    let msg = message(&e);
                    if msg.contains(&shown) {
                        Ok(false)
                    } else {
                        Err(format!("the error does not name the folder: {msg}"))
                    }
                }
            }
        },
    );
}

/// The mutations change what they say (a check of the harness, not of a reader).
#[test]
fn mutations_change_the_bytes() {
    let base = b"a 12\nb (3.5e-2)\nc -7;\n".to_vec();
    let m = |x: Mutation| mutated(&base, &[x]);
    let ix = |i: usize| i;
    assert_eq!(numbers(&base), vec![(2, 4), (8, 14), (18, 20)]);
    assert_eq!(
        m(Mutation::Number(ix(0), 14)),
        b"a 1000000000000000000\nb (3.5e-2)\nc -7;\n"
    );
    assert_eq!(m(Mutation::Truncate(ix(0))), b"");
    assert_eq!(m(Mutation::DeleteLine(ix(0))), b"b (3.5e-2)\nc -7;\n");
    assert_eq!(
        m(Mutation::DuplicateLine(ix(0))),
        b"a 12\na 12\nb (3.5e-2)\nc -7;\n"
    );
    assert_eq!(
        m(Mutation::SwapLines(ix(0), ix(usize::MAX))),
        b"c -7;\nb (3.5e-2)\na 12\n"
    );
    assert_ne!(m(Mutation::Flip(ix(3), 0)), base);
}
