//! Writing field files: the header, the internalField in ASCII or binary, the boundaryField.

use super::{Boundary, Format};
use crate::io::write_atomic;
use crate::Vec3;
use anyhow::Result;
use std::path::Path;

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

const BOUNDARY: &str =
    "boundaryField\n{\n    \".*\"\n    {\n        type            zeroGradient;\n    }\n}\n";
const BOUNDARY_DECOMPOSED: &str = "boundaryField\n{\n    \".*\"\n    {\n        type            zeroGradient;\n    }\n    processor\n    {\n        type            processor;\n    }\n}\n";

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

#[cfg(test)]
mod tests {
    use crate::io::foam::*;
    use crate::Vec3;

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
}
