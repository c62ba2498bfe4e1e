//! Reading field files: either format, `uniform` values, OpenFOAM's short form `N{value}` of a
//! uniform list; the header, `dimensions` and `internalField` (the boundary field is not read).

use super::scanner::{read_header, Header, Scanner, Tok};
use super::{FieldFile, Format, Values};
use crate::Vec3;
use anyhow::{anyhow, bail, Context, Result};
use std::path::Path;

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

#[cfg(test)]
mod tests {
    use crate::io::foam::*;
    use crate::Vec3;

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
