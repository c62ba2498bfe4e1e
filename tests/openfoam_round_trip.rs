//! A binary field file written by fracseal, read and written again by OpenFOAM
//! (foamFormatConvert, binary and ASCII at 17 digits), reads back bit-identical.

mod support;

use fracseal::case::Case;
use fracseal::fluid::openfoam::{case::write_case, run_utility};
use fracseal::geometry::Mesh;
use fracseal::io::foam::{self, dims, Format};
use fracseal::Vec3;
use support::openfoam::{foam_set, require_openfoam};

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn openfoam_round_trip_is_bit_identical() {
    require_openfoam();
    let case = Case::default();
    let mesh = Mesh::wedge(&case);
    let n = mesh.n_cells();
    let dir = tempfile::tempdir().unwrap();
    let of = dir.path().join("openfoam");
    write_case(&case, "round trip", &of).unwrap();
    run_utility("blockMesh", &[], &of).unwrap_or_else(|e| panic!("{e:#}"));

    // Values whose decimal forms are long: thirds, tiny and huge magnitudes, negative zero.
    let eps: Vec<f64> = (0..n).map(|i| 0.1 + 0.9 / (1.0 + i as f64 / 3.0)).collect();
    let ksl: Vec<f64> = (0..n)
        .map(|i| match i % 4 {
            0 => 1.0 / 3.0 * 1e7,
            1 => 5e-300,
            2 => -0.0,
            _ => std::f64::consts::E.powi(i as i32 % 40),
        })
        .collect();
    let us: Vec<Vec3> = (0..n)
        .map(|i| Vec3::new(i as f64 / 7.0, -1e-17 * i as f64, 2.0f64.sqrt()))
        .collect();

    for format in ["binary", "ascii"] {
        let t = of.join("0");
        foam::write_scalar_field(
            &t.join("voidfraction"),
            "voidfraction",
            "0",
            dims::NONE,
            &eps,
            Format::Binary,
        )
        .unwrap();
        foam::write_scalar_field(&t.join("Ksl"), "Ksl", "0", dims::KSL, &ksl, Format::Binary)
            .unwrap();
        foam::write_vector_field(
            &t.join("Us"),
            "Us",
            "0",
            dims::VELOCITY,
            &us,
            Format::Binary,
        )
        .unwrap();
        foam_set(&of, "system/controlDict", "writeFormat", format);
        run_utility("foamFormatConvert", &[], &of).unwrap_or_else(|e| panic!("{e:#}"));
        let back = foam::read_field(&t.join("voidfraction")).unwrap();
        let want = if format == "binary" {
            Format::Binary
        } else {
            Format::Ascii
        };
        assert_eq!(back.format, want, "OpenFOAM rewrote the file in {format}");
        assert_eq!(back.dimensions, dims::NONE);
        let eps2 = foam::read_scalar_field(&t.join("voidfraction"), n).unwrap();
        let ksl2 = foam::read_scalar_field(&t.join("Ksl"), n).unwrap();
        let us2 = foam::read_vector_field(&t.join("Us"), n).unwrap();
        assert_eq!(bits(&eps2), bits(&eps), "voidfraction via {format}");
        assert_eq!(bits(&ksl2), bits(&ksl), "Ksl via {format}");
        let flat = |v: &[Vec3]| bits(&v.iter().flat_map(|x| [x.x, x.y, x.z]).collect::<Vec<_>>());
        assert_eq!(flat(&us2), flat(&us), "Us via {format}");
    }
}
