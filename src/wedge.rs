//! The wedge's aperture formula, on the bottom floor so that every layer computes it one
//! way: the case's `Fracture::aperture`, the flow references of the physics, the geometry's
//! mesh and walls (the geometry's `aperture` module adds the inlet channel and the outlet).

/// The aperture of a linear wedge from `inlet_width` at x = 0 to `outlet_width` at x =
/// `length`: w_in + (w_out - w_in) x / length, m (not clamped: beyond either end the straight
/// line goes on). The product (w_out - w_in) x is rounded before the division, as the mesh's
/// vertices are placed; [`wedge_aperture_at_fraction`] divides x by the length first.
#[inline]
pub fn wedge_aperture(inlet_width: f64, outlet_width: f64, x: f64, length: f64) -> f64 {
    inlet_width + (outlet_width - inlet_width) * x / length
}

/// The aperture at the fraction `t` = x / length of the wedge's length: w_in + (w_out - w_in) t.
/// This is [`wedge_aperture`] over a unit length (dividing by 1 is exact, so the rounding is
/// that of the fraction taken first, as the fracture's aperture and the located points have
/// it). The two roundings differ in the last bit at some x, so each keeps its own.
#[inline]
pub fn wedge_aperture_at_fraction(inlet_width: f64, outlet_width: f64, t: f64) -> f64 {
    wedge_aperture(inlet_width, outlet_width, t, 1.0)
}

/// The slope dy/dx of each wedge face, (w_out - w_in) / (2 length): half the aperture's, the
/// faces leaning in symmetrically about y = 0 (negative for a narrowing wedge).
#[inline]
pub fn face_slope(inlet_width: f64, outlet_width: f64, length: f64) -> f64 {
    (outlet_width - inlet_width) / (2.0 * length)
}
