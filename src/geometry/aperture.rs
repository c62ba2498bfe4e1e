//! The aperture of the wedge along the whole flow path: the inlet channel, the wedge, the
//! outlet. The wedge's own formula lives on the bottom floor ([`crate::wedge`]: the case and
//! the flow references below this floor use it too); the case's [`Fracture::aperture`], the
//! mesh (its vertices and the shape that locates points), the walls, the sealing monitor and
//! the flow references all come to it.

use crate::case::Fracture;

pub use crate::wedge::{face_slope, wedge_aperture, wedge_aperture_at_fraction};

/// The aperture at `x` along the whole flow path: the wedge's ([`Fracture::aperture`]), with
/// the straight inlet channel upstream of the entrance (x < 0: the inlet width) and the outlet
/// width beyond the outlet. The mesh's shape, the void fraction and the sealing monitor all use
/// it.
#[inline]
pub fn aperture_along(f: &Fracture, x: f64) -> f64 {
    f.aperture(x.clamp(0.0, f.length))
}

/// How far along the fracture the aperture is at least `w`, m: the whole length where even the
/// outlet is that wide, 0 where the inlet is not wider, else where the wedge narrows to `w`.
pub fn x_where_aperture_is(f: &Fracture, w: f64) -> f64 {
    if f.outlet_width >= w {
        f.length
    } else if f.inlet_width <= w {
        0.0
    } else {
        f.length * (f.inlet_width - w) / (f.inlet_width - f.outlet_width)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each rounding is kept: the fraction first (the fracture, the located points) and the
    /// product first (the mesh's vertices) give the same numbers as the formulas they replace,
    /// bit for bit, and differ from each other in the last bit at some vertices.
    #[test]
    fn both_roundings_are_the_formulas_they_replace() {
        let f = Fracture {
            length: 0.01,
            ..Fracture::default()
        };
        let (w_in, w_out, l) = (f.inlet_width, f.outlet_width, f.length);
        let mut differ = 0;
        for nx in [5, 7, 50, 200] {
            for i in 0..=nx {
                let x = l * i as f64 / nx as f64;
                let fraction_first = w_in + (w_out - w_in) * (x / l);
                let product_first = w_in + (w_out - w_in) * x / l;
                assert_eq!(f.aperture(x).to_bits(), fraction_first.to_bits());
                assert_eq!(
                    wedge_aperture(w_in, w_out, x, l).to_bits(),
                    product_first.to_bits()
                );
                differ += usize::from(fraction_first != product_first);
            }
        }
        assert!(differ > 0, "the two roundings agree at every vertex tried");
        // Where the wedge narrows to 2 d (the baseline: 51.5 mm) and the clamps at the ends.
        let base = Fracture::default();
        let x = x_where_aperture_is(&base, 0.66e-3);
        assert!((x - 0.1 * 0.34 / 0.66).abs() < 1e-12, "{x}");
        assert!((base.aperture(x) - 0.66e-3).abs() < 1e-15);
        assert_eq!(x_where_aperture_is(&base, 0.2e-3), base.length);
        assert_eq!(x_where_aperture_is(&base, 1.0e-3), 0.0);
    }
}
