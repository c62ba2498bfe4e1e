//! OpenFOAM field files: volScalarField and volVectorField, ASCII or binary.
//!
//! What is written (and what OpenFOAM v1912 reads back, DESIGN.md appendix):
//!
//! ```text
//! FoamFile { version 2.0; format binary; arch "LSB;label=32;scalar=64";
//!            class volScalarField; location "0.001"; object voidfraction; }
//! dimensions      [0 0 0 0 0 0 0];
//! internalField   nonuniform List<scalar> 650 (<650 raw little-endian doubles>);
//! boundaryField { ".*" { type zeroGradient; } }
//! ```
//!
//! In ASCII the list holds one value per line (vectors as `(x y z)`) with 17 significant
//! digits, so both formats carry every bit of a double. Files are written atomically: a
//! temporary file beside the target, then a rename, so a reader never sees half a file.
//!
//! The reader takes what OpenFOAM writes: either format, `uniform` values, lists written as
//! `N{value}` (OpenFOAM's short form for a uniform list in ASCII), comments. It reads the
//! header, `dimensions` and `internalField` and ignores the boundary field.

use super::write_atomic;
use crate::Vec3;
use anyhow::{anyhow, bail, Context, Result};
use std::path::Path;

/// How the list of values is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Ascii,
    Binary,
}

/// The values of a field's internalField.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    Scalars(Vec<f64>),
    Vectors(Vec<Vec3>),
}

/// A field file as read: header entries, dimensions and the cell values.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldFile {
    pub format: Format,
    /// `volScalarField` or `volVectorField`.
    pub class: String,
    pub object: String,
    /// The seven SI exponents [kg m s K mol A cd].
    pub dimensions: [f64; 7],
    /// `internalField uniform V`, or a list written `N{V}`: `values` holds the one value (a
    /// forged `N` allocates nothing).
    pub uniform: bool,
    /// The list size the file states (`None` for `uniform V`).
    pub size: Option<usize>,
    pub values: Values,
}

/// Dimensions of the exchanged fields.
pub mod dims {
    pub const NONE: [f64; 7] = [0.0; 7];
    /// Ksl, kg m^-3 s^-1.
    pub const KSL: [f64; 7] = [1.0, -3.0, -1.0, 0.0, 0.0, 0.0, 0.0];
    /// Velocity, m/s.
    pub const VELOCITY: [f64; 7] = [0.0, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0];
    /// Kinematic pressure, m2/s2.
    pub const KINEMATIC_PRESSURE: [f64; 7] = [0.0, 2.0, -2.0, 0.0, 0.0, 0.0, 0.0];
    /// Acceleration (kinematic pressure gradient, kinematic stress divergence), m/s2.
    pub const ACCELERATION: [f64; 7] = [0.0, 1.0, -2.0, 0.0, 0.0, 0.0, 0.0];
}

/// The boundaryField of a written field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Boundary {
    /// `".*" { type zeroGradient; }`: every patch.
    ZeroGradient,
    /// The same, and `processor { type processor; }` for the processor patches of a
    /// decomposed case (`processor` is their patch group; a processor patch refuses any other
    /// type, and takes its value from the neighbouring rank).
    Decomposed,
}

impl Boundary {
    fn text(self) -> &'static str {
        match self {
            Boundary::ZeroGradient => BOUNDARY,
            Boundary::Decomposed => BOUNDARY_DECOMPOSED,
        }
    }
}

/// Write a volScalarField with zeroGradient on every patch.
pub fn write_scalar_field(
    path: &Path,
    object: &str,
    location: &str,
    dimensions: [f64; 7],
    values: &[f64],
    format: Format,
) -> Result<()> {
    write_scalar_field_with(
        path,
        object,
        location,
        dimensions,
        values,
        format,
        Boundary::ZeroGradient,
    )
}

/// Write a volScalarField with the boundary field `boundary`.
pub fn write_scalar_field_with(
    path: &Path,
    object: &str,
    location: &str,
    dimensions: [f64; 7],
    values: &[f64],
    format: Format,
    boundary: Boundary,
) -> Result<()> {
    let mut out = header(format, "volScalarField", object, location, dimensions);
    let n = values.len();
    match format {
        Format::Ascii => {
            out.extend_from_slice(
                format!("internalField   nonuniform List<scalar>\n{n}\n(\n").as_bytes(),
            );
            for v in values {
                out.extend_from_slice(format!("{}\n", ascii(*v)).as_bytes());
            }
            out.extend_from_slice(b")\n;\n\n");
        }
        Format::Binary => {
            out.extend_from_slice(
                format!("internalField   nonuniform List<scalar>\n{n}\n(").as_bytes(),
            );
            for v in values {
                out.extend_from_slice(&v.to_le_bytes());
            }
            out.extend_from_slice(b")\n;\n\n");
        }
    }
    out.extend_from_slice(boundary.text().as_bytes());
    write_atomic(path, &out)
}

/// Write a volVectorField with zeroGradient on every patch.
pub fn write_vector_field(
    path: &Path,
    object: &str,
    location: &str,
    dimensions: [f64; 7],
    values: &[Vec3],
    format: Format,
) -> Result<()> {
    write_vector_field_with(
        path,
        object,
        location,
        dimensions,
        values,
        format,
        Boundary::ZeroGradient,
    )
}

/// Write a volVectorField with the boundary field `boundary`.
pub fn write_vector_field_with(
    path: &Path,
    object: &str,
    location: &str,
    dimensions: [f64; 7],
    values: &[Vec3],
    format: Format,
    boundary: Boundary,
) -> Result<()> {
    let mut out = header(format, "volVectorField", object, location, dimensions);
    let n = values.len();
    match format {
        Format::Ascii => {
            out.extend_from_slice(
                format!("internalField   nonuniform List<vector>\n{n}\n(\n").as_bytes(),
            );
            for v in values {
                out.extend_from_slice(
                    format!("({} {} {})\n", ascii(v.x), ascii(v.y), ascii(v.z)).as_bytes(),
                );
            }
            out.extend_from_slice(b")\n;\n\n");
        }
        Format::Binary => {
            out.extend_from_slice(
                format!("internalField   nonuniform List<vector>\n{n}\n(").as_bytes(),
            );
            for v in values {
                for c in [v.x, v.y, v.z] {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
            out.extend_from_slice(b")\n;\n\n");
        }
    }
    out.extend_from_slice(boundary.text().as_bytes());
    write_atomic(path, &out)
}

/// Read a scalar field of `n` cells (a `uniform` value is expanded to `n`).
pub fn read_scalar_field(path: &Path, n: usize) -> Result<Vec<f64>> {
    let f = read_field(path)?;
    match f.values {
        Values::Scalars(v) if f.uniform && f.size.is_none_or(|s| s == n) => Ok(vec![v[0]; n]),
        Values::Scalars(_) if f.uniform => bail!(
            "{}: {} values, the mesh has {n} cells",
            path.display(),
            f.size.unwrap_or(1)
        ),
        Values::Scalars(v) if v.len() == n => Ok(v),
        Values::Scalars(v) => bail!(
            "{}: {} values, the mesh has {n} cells",
            path.display(),
            v.len()
        ),
        Values::Vectors(_) => bail!(
            "{}: a vector field, expected a scalar field",
            path.display()
        ),
    }
}

/// Read a vector field of `n` cells.
pub fn read_vector_field(path: &Path, n: usize) -> Result<Vec<Vec3>> {
    let f = read_field(path)?;
    match f.values {
        Values::Vectors(v) if f.uniform && f.size.is_none_or(|s| s == n) => Ok(vec![v[0]; n]),
        Values::Vectors(_) if f.uniform => bail!(
            "{}: {} values, the mesh has {n} cells",
            path.display(),
            f.size.unwrap_or(1)
        ),
        Values::Vectors(v) if v.len() == n => Ok(v),
        Values::Vectors(v) => bail!(
            "{}: {} values, the mesh has {n} cells",
            path.display(),
            v.len()
        ),
        Values::Scalars(_) => bail!(
            "{}: a scalar field, expected a vector field",
            path.display()
        ),
    }
}

/// Read a field file (header, dimensions, cell values).
pub fn read_field(path: &Path) -> Result<FieldFile> {
    let bytes = std::fs::read(path).with_context(|| {
        let gz = path.with_extension("gz");
        if gz.exists() {
            format!(
                "cannot read {} (compressed files are not read: set writeCompression off)",
                path.display()
            )
        } else {
            format!("cannot read the field file {}", path.display())
        }
    })?;
    parse_field(&bytes).with_context(|| format!("malformed field file {}", path.display()))
}

/// Parse the bytes of a field file. An error names the line where reading stopped.
pub fn parse_field(bytes: &[u8]) -> Result<FieldFile> {
    let mut s = Scanner { b: bytes, pos: 0 };
    parse(&mut s).map_err(|e| {
        let line = 1 + bytes[..s.pos.min(bytes.len())]
            .iter()
            .filter(|&&c| c == b'\n')
            .count();
        e.context(format!("line {line}"))
    })
}

/// The entries of a FoamFile header that the readers use.
struct Header {
    format: Option<String>,
    class: Option<String>,
    object: String,
    arch: Option<String>,
}

/// Read the `FoamFile { ... }` header; every entry is `key value;`.
fn read_header(s: &mut Scanner) -> Result<Header> {
    s.expect_word("FoamFile")?;
    s.expect_punct(b'{')?;
    let mut h = Header {
        format: None,
        class: None,
        object: String::new(),
        arch: None,
    };
    loop {
        match s.token()? {
            Tok::Punct(b'}') => return Ok(h),
            Tok::Word(key) => {
                let value = match s.token()? {
                    Tok::Word(w) | Tok::Str(w) => w,
                    t => bail!("header entry `{key}`: unexpected {t}"),
                };
                s.expect_punct(b';')?;
                match key.as_str() {
                    "format" => h.format = Some(value),
                    "class" => h.class = Some(value),
                    "object" => h.object = value,
                    "arch" => h.arch = Some(value),
                    _ => {}
                }
            }
            t => bail!("unexpected {t} in the FoamFile header"),
        }
    }
}

fn parse(s: &mut Scanner) -> Result<FieldFile> {
    let Header {
        format,
        class,
        object,
        arch,
    } = read_header(s)?;
    let format = match format.as_deref() {
        Some("ascii") => Format::Ascii,
        Some("binary") => Format::Binary,
        Some(f) => bail!("unknown format `{f}`"),
        None => bail!("the FoamFile header has no `format`"),
    };
    if let Some(a) = &arch {
        if a.contains("MSB") || a.contains("scalar=32") || a.contains("label=64") {
            bail!("arch \"{a}\": only LSB;label=32;scalar=64 (Debian's build) is read");
        }
    }
    let class = class.ok_or_else(|| anyhow!("the FoamFile header has no `class`"))?;
    let vector = match class.as_str() {
        "volScalarField" => false,
        "volVectorField" => true,
        c => bail!("class `{c}`: only volScalarField and volVectorField are read"),
    };
    // Entries up to internalField.
    let mut dimensions = None;
    loop {
        match s.token()? {
            Tok::Word(w) if w == "dimensions" => {
                s.expect_punct(b'[')?;
                let mut d = [0.0; 7];
                let mut n = 0;
                loop {
                    match s.token()? {
                        Tok::Punct(b']') => break,
                        Tok::Word(w) if n < 7 => {
                            d[n] = w.parse().map_err(|_| anyhow!("bad dimension `{w}`"))?;
                            n += 1;
                        }
                        t => bail!("unexpected {t} in dimensions"),
                    }
                }
                if n != 5 && n != 7 {
                    bail!("dimensions need 5 or 7 exponents, got {n}");
                }
                s.expect_punct(b';')?;
                dimensions = Some(d);
            }
            Tok::Word(w) if w == "internalField" => break,
            Tok::Word(_) => s.skip_entry()?,
            t => bail!("unexpected {t} before internalField"),
        }
    }
    let dimensions = dimensions.ok_or_else(|| anyhow!("no `dimensions` before internalField"))?;
    let values = match s.word()?.as_str() {
        "uniform" => {
            let v = if vector {
                Values::Vectors(vec![s.vector()?])
            } else {
                Values::Scalars(vec![s.number()?])
            };
            s.expect_punct(b';')?;
            return Ok(FieldFile {
                format,
                class,
                object,
                dimensions,
                uniform: true,
                size: None,
                values: v,
            });
        }
        "nonuniform" => {
            let kind = s.word()?;
            let want = if vector {
                "List<vector>"
            } else {
                "List<scalar>"
            };
            if kind != want {
                bail!("internalField is `{kind}`, expected `{want}` for {class}");
            }
            let size = s.word()?;
            let n: usize = size.parse().map_err(|_| {
                anyhow!("bad list size `{size}` in internalField: expected a count of cells")
            })?;
            let width = if vector { 3 } else { 1 };
            s.skip_space();
            if s.peek() == Some(b'{') {
                // N{value}: every entry the same, kept as the one value.
                s.pos += 1;
                let one = if vector {
                    Values::Vectors(vec![s.vector()?])
                } else {
                    Values::Scalars(vec![s.number()?])
                };
                s.expect_punct(b'}')?;
                s.expect_punct(b';')?;
                return Ok(FieldFile {
                    format,
                    class,
                    object,
                    dimensions,
                    uniform: true,
                    size: Some(n),
                    values: one,
                });
            }
            let flat = if format == Format::Binary {
                s.expect_punct(b'(')?;
                // The size comes from the file: check it against what is there before
                // taking anything (a forged size must not overflow or allocate).
                let left = s.b.len() - s.pos;
                let len = n
                    .checked_mul(width * 8)
                    .filter(|&len| len <= left)
                    .ok_or_else(|| {
                        anyhow!(
                            "the binary list of {n} entries is cut short: it needs {} bytes, {left} follow its `(`",
                            n as f64 * (width * 8) as f64
                        )
                    })?;
                let raw = &s.b[s.pos..s.pos + len];
                s.pos += len;
                let v = raw
                    .chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                    .collect();
                s.expect_punct(b')')?;
                v
            } else {
                s.expect_punct(b'(')?;
                // An ASCII value takes at least two bytes (a digit and a separator): no more
                // room than the rest of the file can fill, whatever the stated size.
                let room = n.min((s.b.len() - s.pos) / 2);
                let mut v = Vec::with_capacity(room * width);
                for i in 0..n {
                    s.skip_ignorable();
                    if s.peek() == Some(b')') {
                        bail!("the list of {n} entries ends after {i}");
                    }
                    if vector {
                        v.extend_from_slice(s.vector()?.as_slice());
                    } else {
                        v.push(s.number()?);
                    }
                }
                s.expect_punct(b')')?;
                v
            };
            s.expect_punct(b';')?;
            let values = if vector {
                Values::Vectors(
                    flat.chunks_exact(3)
                        .map(|c| Vec3::new(c[0], c[1], c[2]))
                        .collect(),
                )
            } else {
                Values::Scalars(flat)
            };
            (values, n)
        }
        w => bail!("internalField `{w}`: expected uniform or nonuniform"),
    };
    let (values, n) = values;
    Ok(FieldFile {
        format,
        class,
        object,
        dimensions,
        uniform: false,
        size: Some(n),
        values,
    })
}

const BOUNDARY: &str =
    "boundaryField\n{\n    \".*\"\n    {\n        type            zeroGradient;\n    }\n}\n";
const BOUNDARY_DECOMPOSED: &str = "boundaryField\n{\n    \".*\"\n    {\n        type            zeroGradient;\n    }\n    processor\n    {\n        type            processor;\n    }\n}\n";

/// Read an OpenFOAM `labelList` file (a decomposition's `cellProcAddressing`), ASCII or
/// binary (32-bit labels, Debian's build). An error names the file.
pub fn read_label_list(path: &Path) -> Result<Vec<i64>> {
    let bytes =
        std::fs::read(path).with_context(|| format!("cannot read the list {}", path.display()))?;
    parse_label_list(&bytes).with_context(|| format!("malformed label list {}", path.display()))
}

/// Parse the bytes of a `labelList` file.
pub fn parse_label_list(bytes: &[u8]) -> Result<Vec<i64>> {
    let mut s = Scanner { b: bytes, pos: 0 };
    let Header {
        format,
        class,
        arch,
        ..
    } = read_header(&mut s)?;
    if let Some(a) = arch.filter(|a| a.contains("MSB") || a.contains("label=64")) {
        bail!("arch \"{a}\": only LSB;label=32 (Debian's build) is read");
    }
    if class.as_deref() != Some("labelList") {
        bail!("class `{}`: expected labelList", class.unwrap_or_default());
    }
    let binary = match format.as_deref() {
        Some("ascii") => false,
        Some("binary") => true,
        f => bail!("format `{}`: expected ascii or binary", f.unwrap_or("")),
    };
    let size = s.word()?;
    let n: usize = size
        .parse()
        .map_err(|_| anyhow!("bad list size `{size}`: expected a count"))?;
    s.skip_space();
    if s.peek() == Some(b'{') {
        s.pos += 1;
        let w = s.word()?;
        let v: i64 = w.parse().map_err(|_| anyhow!("`{w}` is not a label"))?;
        s.expect_punct(b'}')?;
        // A uniform list: as long as the file says, but no longer than a list of that
        // many labels could be written out (a forged size allocates nothing large).
        if n > bytes.len().saturating_mul(64) {
            bail!(
                "a uniform list of {n} labels in a file of {} bytes",
                bytes.len()
            );
        }
        return Ok(vec![v; n]);
    }
    s.expect_punct(b'(')?;
    let mut out;
    if binary && n > 0 {
        let left = s.b.len() - s.pos;
        let len = n.checked_mul(4).filter(|&len| len <= left).ok_or_else(|| {
            anyhow!("the binary list of {n} labels is cut short ({left} bytes follow its `(`)")
        })?;
        out = s.b[s.pos..s.pos + len]
            .chunks_exact(4)
            .map(|c| i32::from_le_bytes(c.try_into().expect("4 bytes")) as i64)
            .collect();
        s.pos += len;
    } else {
        out = Vec::with_capacity(n.min((s.b.len() - s.pos) / 2));
        for i in 0..n {
            s.skip_ignorable();
            if s.peek() == Some(b')') {
                bail!("the list of {n} labels ends after {i}");
            }
            let w = s.word()?;
            out.push(w.parse().map_err(|_| anyhow!("`{w}` is not a label"))?);
        }
    }
    s.expect_punct(b')')?;
    Ok(out)
}

fn header(format: Format, class: &str, object: &str, location: &str, d: [f64; 7]) -> Vec<u8> {
    let (fmt, arch) = match format {
        Format::Ascii => ("ascii", ""),
        Format::Binary => ("binary", "    arch        \"LSB;label=32;scalar=64\";\n"),
    };
    let dims: Vec<String> = d.iter().map(|x| format!("{x}")).collect();
    format!(
        "FoamFile\n{{\n    version     2.0;\n    format      {fmt};\n{arch}    class       {class};\n    location    \"{location}\";\n    object      {object};\n}}\n\ndimensions      [{}];\n\n",
        dims.join(" ")
    )
    .into_bytes()
}

/// 17 significant digits: enough to carry every double exactly.
fn ascii(v: f64) -> String {
    format!("{v:.16e}")
}

#[derive(Debug, PartialEq)]
enum Tok {
    Word(String),
    Str(String),
    Punct(u8),
}

/// As an error names it: `word`, "string", `(`.
impl std::fmt::Display for Tok {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Tok::Word(w) => write!(f, "`{w}`"),
            Tok::Str(w) => write!(f, "\"{w}\""),
            Tok::Punct(c) => write!(f, "`{}`", *c as char),
        }
    }
}

struct Scanner<'a> {
    b: &'a [u8],
    pos: usize,
}

impl Scanner<'_> {
    fn peek(&self) -> Option<u8> {
        self.b.get(self.pos).copied()
    }
    fn skip_space(&mut self) {
        while matches!(self.peek(), Some(c) if c.is_ascii_whitespace()) {
            self.pos += 1;
        }
    }
    /// Whitespace and // or /* */ comments.
    fn skip_ignorable(&mut self) {
        loop {
            self.skip_space();
            let rest = &self.b[self.pos..];
            if rest.starts_with(b"//") {
                while !matches!(self.peek(), None | Some(b'\n')) {
                    self.pos += 1;
                }
            } else if rest.starts_with(b"/*") {
                match rest.windows(2).position(|w| w == b"*/") {
                    Some(end) => self.pos += end + 2,
                    None => self.pos = self.b.len(),
                }
            } else {
                return;
            }
        }
    }
    fn token(&mut self) -> Result<Tok> {
        self.skip_ignorable();
        let c = self
            .peek()
            .ok_or_else(|| anyhow!("unexpected end of file"))?;
        if b"(){}[];".contains(&c) {
            self.pos += 1;
            return Ok(Tok::Punct(c));
        }
        if c == b'"' {
            let start = self.pos + 1;
            let end = self.b[start..]
                .iter()
                .position(|&x| x == b'"')
                .ok_or_else(|| anyhow!("unterminated string"))?;
            self.pos = start + end + 1;
            return Ok(Tok::Str(
                String::from_utf8_lossy(&self.b[start..start + end]).into(),
            ));
        }
        let start = self.pos;
        while matches!(self.peek(), Some(x) if !x.is_ascii_whitespace() && !b"(){}[];\"".contains(&x))
        {
            self.pos += 1;
        }
        Ok(Tok::Word(
            String::from_utf8_lossy(&self.b[start..self.pos]).into(),
        ))
    }
    fn word(&mut self) -> Result<String> {
        match self.token()? {
            Tok::Word(w) => Ok(w),
            t => bail!("expected a word, found {t}"),
        }
    }
    fn number(&mut self) -> Result<f64> {
        let w = self.word()?;
        w.parse().map_err(|_| anyhow!("`{w}` is not a number"))
    }
    fn vector(&mut self) -> Result<Vec3> {
        self.expect_punct(b'(')?;
        let v = Vec3::new(self.number()?, self.number()?, self.number()?);
        self.expect_punct(b')')?;
        Ok(v)
    }
    fn expect_punct(&mut self, p: u8) -> Result<()> {
        match self.token()? {
            Tok::Punct(c) if c == p => Ok(()),
            t => bail!("expected `{}`, found {t}", p as char),
        }
    }
    fn expect_word(&mut self, w: &str) -> Result<()> {
        match self.token()? {
            Tok::Word(x) if x == w => Ok(()),
            t => bail!("expected `{w}`, found {t}"),
        }
    }
    /// Skip an ASCII entry up to its `;` (or a whole `{ }` sub-dictionary).
    fn skip_entry(&mut self) -> Result<()> {
        let mut depth = 0usize;
        loop {
            match self.token()? {
                Tok::Punct(b'{') | Tok::Punct(b'(') | Tok::Punct(b'[') => depth += 1,
                Tok::Punct(b'}') | Tok::Punct(b')') | Tok::Punct(b']') => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 && self.b.get(self.pos - 1) == Some(&b'}') {
                        return Ok(());
                    }
                }
                Tok::Punct(b';') if depth == 0 => return Ok(()),
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn label_lists_read_in_both_formats() {
        let head = |fmt: &str| {
            format!("FoamFile\n{{\n    version 2.0;\n    format {fmt};\n    arch \"LSB;label=32;scalar=64\";\n    class labelList;\n    location \"constant/polyMesh\";\n    object cellProcAddressing;\n}}\n// comment\n\n")
        };
        let want = vec![3i64, 0, 4, 1, 2];
        let mut bin = head("binary").into_bytes();
        bin.extend_from_slice(b"5\n(");
        for v in &want {
            bin.extend_from_slice(&(*v as i32).to_le_bytes());
        }
        bin.extend_from_slice(b")\n\n\n// ***\n");
        assert_eq!(parse_label_list(&bin).unwrap(), want);
        let asc = format!("{}5\n(\n3\n0\n4\n1\n2\n)\n", head("ascii"));
        assert_eq!(parse_label_list(asc.as_bytes()).unwrap(), want);
        let uni = format!("{}3{{7}}\n", head("ascii"));
        assert_eq!(parse_label_list(uni.as_bytes()).unwrap(), vec![7, 7, 7]);
        // Cut short, a wrong class, too few entries: errors that say so.
        let e = format!(
            "{:#}",
            parse_label_list(&bin[..bin.len() - 16]).unwrap_err()
        );
        assert!(e.contains("cut short"), "{e}");
        let field = head("ascii").replace("labelList", "volScalarField");
        let e = format!(
            "{:#}",
            parse_label_list(format!("{field}1(0)").as_bytes()).unwrap_err()
        );
        assert!(e.contains("expected labelList"), "{e}");
        let short = format!("{}5\n(\n3\n0\n)\n", head("ascii"));
        let e = format!("{:#}", parse_label_list(short.as_bytes()).unwrap_err());
        assert!(e.contains("ends after 2"), "{e}");
    }

    #[test]
    fn decomposed_fields_name_the_processor_patch_group() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("Us");
        let v = [Vec3::new(1.0, 2.0, 3.0)];
        write_vector_field(&p, "Us", "0", dims::VELOCITY, &v, Format::Binary).unwrap();
        let serial = std::fs::read(&p).unwrap();
        write_vector_field_with(
            &p,
            "Us",
            "0",
            dims::VELOCITY,
            &v,
            Format::Binary,
            Boundary::Decomposed,
        )
        .unwrap();
        let decomposed = std::fs::read(&p).unwrap();
        let text = String::from_utf8_lossy(&decomposed);
        assert!(
            text.contains("processor\n    {\n        type            processor;"),
            "{text}"
        );
        assert!(!String::from_utf8_lossy(&serial).contains("processor"));
        // The same values either way.
        assert_eq!(
            parse_field(&decomposed).unwrap(),
            parse_field(&serial).unwrap()
        );
    }

    fn tricky() -> Vec<f64> {
        vec![
            0.1,
            1.0 / 3.0,
            -2.5e-300,
            5e-324,
            1.0e300,
            -0.0,
            0.46,
            std::f64::consts::PI,
        ]
    }

    #[test]
    fn scalar_round_trip_both_formats() {
        let dir = tempfile::tempdir().unwrap();
        for format in [Format::Ascii, Format::Binary] {
            let p = dir.path().join("voidfraction");
            write_scalar_field(&p, "voidfraction", "0", dims::NONE, &tricky(), format).unwrap();
            let f = read_field(&p).unwrap();
            assert_eq!(f.format, format);
            assert_eq!(f.object, "voidfraction");
            let Values::Scalars(v) = f.values else {
                panic!()
            };
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&v), bits(&tricky()), "{format:?}");
        }
    }

    #[test]
    fn vector_round_trip_both_formats() {
        let dir = tempfile::tempdir().unwrap();
        let vals: Vec<Vec3> = (0..7)
            .map(|i| Vec3::new(i as f64 * 0.1, -1.0 / (i as f64 + 3.0), 1e-17 * i as f64))
            .collect();
        for format in [Format::Ascii, Format::Binary] {
            let p = dir.path().join("Us");
            write_vector_field(&p, "Us", "0", dims::VELOCITY, &vals, format).unwrap();
            assert_eq!(read_vector_field(&p, 7).unwrap(), vals);
            assert!(read_scalar_field(&p, 7).is_err());
            assert!(read_vector_field(&p, 8).is_err());
        }
    }

    #[test]
    fn reads_openfoam_forms() {
        let text = b"/* banner */\nFoamFile\n{\n    version 2.0;\n    format ascii;\n    class volScalarField;\n    location \"0\";\n    object p;\n}\n// comment\ndimensions [0 2 -2 0 0 0 0];\n\ninternalField nonuniform List<scalar> 3{2.5};\nboundaryField { inlet { type zeroGradient; } }\n";
        let f = parse_field(text).unwrap();
        assert_eq!(f.dimensions, dims::KINEMATIC_PRESSURE);
        assert_eq!(f.values, Values::Scalars(vec![2.5]));
        assert!(f.uniform);
        assert_eq!(f.size, Some(3));
        let uni = b"FoamFile { format ascii; class volVectorField; object U; }\ndimensions [0 1 -1 0 0 0 0];\ninternalField uniform (1 0 0);\n";
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("U");
        std::fs::write(&p, uni).unwrap();
        assert_eq!(
            read_vector_field(&p, 4).unwrap(),
            vec![Vec3::new(1.0, 0.0, 0.0); 4]
        );
    }

    #[test]
    fn malformed_files_are_errors() {
        let cut = b"FoamFile { format binary; class volScalarField; object x; }\ndimensions [0 0 0 0 0 0 0];\ninternalField nonuniform List<scalar> 4 (\x00\x00";
        let e = parse_field(cut).unwrap_err();
        assert!(format!("{e:#}").contains("cut short"), "{e:#}");
        let no_class = b"FoamFile { format ascii; object x; }\n";
        assert!(parse_field(no_class).is_err());
        let dir = tempfile::tempdir().unwrap();
        let e = read_field(&dir.path().join("missing")).unwrap_err();
        assert!(format!("{e:#}").contains("missing"));
    }

    /// A list size forged to 10^18 (or one that overflows the byte count) is an error about
    /// the list, not an overflow panic or an allocation abort; `N{v}` allocates nothing and is
    /// checked against the mesh.
    #[test]
    fn forged_list_sizes_neither_panic_nor_allocate() {
        let head = "FoamFile { format FMT; class volScalarField; object x; }\ndimensions [0 0 0 0 0 0 0];\ninternalField nonuniform List<scalar> ";
        let file = |fmt: &str, rest: &[u8]| {
            let mut b = head.replace("FMT", fmt).into_bytes();
            b.extend_from_slice(rest);
            b
        };
        for n in [
            "1000000000000000000",
            "18446744073709551615",
            "2305843009213693952",
        ] {
            let bin = file(
                "binary",
                format!("{n}\n(\x00\x00\x00\x00\x00\x00\x00\x00);\n").as_bytes(),
            );
            let e = format!("{:#}", parse_field(&bin).unwrap_err());
            assert!(e.contains("cut short"), "{e}");
            let asc = file("ascii", format!("{n}\n(\n1\n2\n3\n)\n;\n").as_bytes());
            let e = format!("{:#}", parse_field(&asc).unwrap_err());
            assert!(
                e.contains(&format!("the list of {n} entries ends after 3")),
                "{e}"
            );
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x");
        std::fs::write(&p, file("ascii", b"1000000000000000000{0.5};\n")).unwrap();
        let f = read_field(&p).unwrap();
        assert_eq!((f.uniform, f.size), (true, Some(1_000_000_000_000_000_000)));
        let e = format!("{:#}", read_scalar_field(&p, 4).unwrap_err());
        assert!(
            e.contains("1000000000000000000 values, the mesh has 4 cells"),
            "{e}"
        );
        std::fs::write(&p, file("ascii", b"4{0.5};\n")).unwrap();
        assert_eq!(read_scalar_field(&p, 4).unwrap(), vec![0.5; 4]);
        std::fs::write(&p, file("ascii", b"-4{0.5};\n")).unwrap();
        let e = format!("{:#}", read_scalar_field(&p, 4).unwrap_err());
        assert!(
            e.contains("bad list size `-4`") && e.contains(&p.display().to_string()),
            "{e}"
        );
    }
}
