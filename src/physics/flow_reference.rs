//! Reference formulas for laminar single-phase flow, the yardsticks of the fluid solvers
//! (DESIGN.md section 3, "Reference formulas for validation").
//!
//! Signs: pressure gradients are dp/dx (negative for flow towards +x); pressure drops are
//! positive (inlet minus outlet). SI units.

use std::f64::consts::PI;

/// Laminar flow between parallel plates of gap `w` at mean velocity `u_mean`:
/// dp/dx = -12 mu U / w^2, Pa/m.
pub fn plates_pressure_gradient(viscosity: f64, u_mean: f64, w: f64) -> f64 {
    -12.0 * viscosity * u_mean / (w * w)
}

/// The side-wall factor of a rectangular duct of gap `w` (the short side) and height `h`:
/// Q = w^3 h (-dp/dx) / (12 mu) * factor, with
/// factor = 1 - 192 w / (pi^5 h) sum_{n odd} tanh(n pi h / (2 w)) / n^5.
/// It tends to 1 for h >> w (plates). The series converges as n^-5; 200 odd terms are far
/// below round-off.
pub fn duct_factor(w: f64, h: f64) -> f64 {
    let (w, h) = if w <= h { (w, h) } else { (h, w) };
    let mut sum = 0.0;
    for m in 0..200 {
        let n = (2 * m + 1) as f64;
        sum += (n * PI * h / (2.0 * w)).tanh() / n.powi(5);
    }
    1.0 - 192.0 * w / (PI.powi(5) * h) * sum
}

/// Flow rate through a w x h rectangular duct under the gradient `dpdx`, m3/s.
pub fn duct_flow_rate(viscosity: f64, w: f64, h: f64, dpdx: f64) -> f64 {
    let (s, l) = if w <= h { (w, h) } else { (h, w) };
    s.powi(3) * l * (-dpdx) / (12.0 * viscosity) * duct_factor(s, l)
}

/// dp/dx that drives the flow `q` through a w x h duct, Pa/m (negative for q > 0).
pub fn duct_pressure_gradient(viscosity: f64, w: f64, h: f64, q: f64) -> f64 {
    -q / duct_flow_rate(viscosity, w, h, -1.0)
}

/// A linear wedge from `w_in` to `w_out` over `length`, fed at `u_in` across its inlet width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wedge {
    pub length: f64,
    pub height: f64,
    pub w_in: f64,
    pub w_out: f64,
    /// Mean velocity at the inlet, m/s.
    pub u_in: f64,
    pub density: f64,
    pub viscosity: f64,
}

impl Wedge {
    /// Flow per unit height q = U w_in, m2/s.
    pub fn q(&self) -> f64 {
        self.u_in * self.w_in
    }

    fn aperture(&self, x: f64) -> f64 {
        crate::wedge::wedge_aperture(self.w_in, self.w_out, x, self.length)
    }

    /// Lubrication (local plate flow) integral: int 12 mu q / w^3 dx
    /// = 12 mu q L / (w_in - w_out) (w_out^-2 - w_in^-2) / 2, Pa.
    pub fn lubrication_drop(&self) -> f64 {
        let (a, b) = (self.w_in, self.w_out);
        if (a - b).abs() < 1e-12 * a {
            return 12.0 * self.viscosity * self.q() * self.length / a.powi(3);
        }
        12.0 * self.viscosity * self.q() * self.length / (a - b) * 0.5 * (b.powi(-2) - a.powi(-2))
    }

    /// What the side walls add: int 12 mu q / (w^3 f(w, H)) dx minus the lubrication integral,
    /// with f the rectangular-duct factor (Simpson's rule, 2000 intervals), Pa.
    pub fn side_wall_correction(&self) -> f64 {
        let n = 2000;
        let h = self.length / n as f64;
        let g = |x: f64| {
            let w = self.aperture(x);
            12.0 * self.viscosity * self.q() / (w.powi(3) * duct_factor(w, self.height))
        };
        let mut s = g(0.0) + g(self.length);
        for i in 1..n {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * g(i as f64 * h);
        }
        s * h / 3.0 - self.lubrication_drop()
    }

    /// Inertia of the parabolic profile: (27/35) rho q^2 (w_out^-2 - w_in^-2), Pa.
    pub fn inertia_drop(&self) -> f64 {
        27.0 / 35.0 * self.density * self.q().powi(2) * (self.w_out.powi(-2) - self.w_in.powi(-2))
    }

    /// The resolved-flow reference: lubrication + side walls + inertia, Pa.
    pub fn resolved_drop(&self) -> f64 {
        self.lubrication_drop() + self.side_wall_correction() + self.inertia_drop()
    }

    /// What a mesh one cell thick across the aperture gives: a plug profile with a half-cell
    /// wall gradient carries 1/3 of the lubrication drop, and the plug's Bernoulli term
    /// (1/2) rho q^2 (w_out^-2 - w_in^-2), Pa.
    pub fn one_cell_drop(&self) -> f64 {
        self.lubrication_drop() / 3.0
            + 0.5 * self.density * self.q().powi(2) * (self.w_out.powi(-2) - self.w_in.powi(-2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn baseline(viscosity: f64) -> Wedge {
        Wedge {
            length: 0.1,
            height: 0.0254,
            w_in: 1.0e-3,
            w_out: 0.34e-3,
            u_in: 1.0,
            density: 1700.0,
            viscosity,
        }
    }

    #[test]
    fn wedge_lubrication_matches_design() {
        let d = baseline(0.15).lubrication_drop();
        assert!((d - 1_043_253.0).abs() < 1.0, "{d}");
    }

    #[test]
    fn wedge_corrections_match_design() {
        let w = baseline(0.15);
        let lub = w.lubrication_drop();
        let side = w.side_wall_correction() / lub;
        let inertia = w.inertia_drop() / lub;
        // DESIGN.md: side walls +1.3 %, inertia +1.0 %.
        assert!((side - 0.013).abs() < 0.001, "side walls {side}");
        assert!((inertia - 0.0096).abs() < 0.0005, "inertia {inertia}");
        let total = w.resolved_drop();
        assert!((total / 1.068e6 - 1.0).abs() < 0.002, "{total}");
    }

    #[test]
    fn one_cell_values_match_design() {
        let a = baseline(0.01).one_cell_drop();
        let b = baseline(0.15).one_cell_drop();
        assert!((a - 29_690.0).abs() < 10.0, "{a}");
        assert!((b - 354_300.0).abs() < 100.0, "{b}");
    }

    #[test]
    fn duct_series_limits() {
        // Square duct: Q = 0.4217 w^4 (-dp/dx) / (12 mu) (the classic 0.0351 w^4 G / mu).
        let q = duct_flow_rate(1.0, 1.0, 1.0, -1.0);
        assert!((q - 0.035144).abs() < 2e-6, "{q}");
        // Wide duct tends to plates: factor ~ 1 - 0.630 w/h.
        let f = duct_factor(1.0, 100.0);
        assert!((f - (1.0 - 0.6302 / 100.0)).abs() < 1e-5, "{f}");
        // Plates: dp/dx = -12 mu U / w^2.
        assert_eq!(plates_pressure_gradient(0.01, 1.0, 1e-3), -120_000.0);
        let g = duct_pressure_gradient(0.01, 1e-3, 25e-3, 1e-3 * 25e-3 * 0.1);
        assert!((g / (-12_000.0 / duct_factor(1e-3, 25e-3)) - 1.0).abs() < 1e-12);
    }
}
