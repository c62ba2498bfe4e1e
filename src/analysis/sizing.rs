//! The bridging rules a lost-circulation blend is sized by, as the paper cites them
//! (section 4.3), applied to a case's size distribution and its fracture's apertures. They are
//! rules of thumb from the field and the laboratory, not physics fracseal computes: `fracseal
//! check` prints their verdicts beside the case, so that a study can set them against the
//! sealing the runs measure.
//!
//! Each rule reads the distribution by volume (physics::size_distribution):
//! - **1/3 rule** (Abrams 1977): D50 at least a third of the aperture, and the bridging
//!   particles (those of at least a third of it) at least 5 % of the slurry's volume.
//! - **1/2-2/3 rule** (Luo and Luo 1992): the bridging particles between a half and two thirds
//!   of the aperture. Its "bridging size" is read here as D90 (the coarse tenth, which
//!   bridges first): a choice, written down in docs/decisions.md.
//! - **D90 rule** (Hands et al. 1998): D90 about the aperture; met here when D90 is at least
//!   the aperture.
//! - **Ideal packing** (Dick et al. 2000): the cumulative volume linear in the square root of
//!   the diameter up to the aperture, Q3(D) = sqrt(D / W) for D <= W; met here when the
//!   distribution stays within [`IDEAL_PACKING_TOLERANCE`] of that line (largest gap at the
//!   sizes a sieve analysis lists: [`ideal_packing_gap`]).

use crate::case::Fracture;
use crate::physics::size_distribution::SizeDistribution;

/// The largest gap between a blend's cumulative volume and Dick's sqrt(D / W) line that
/// still counts as ideal packing (a 10 % band: the spread of the published "ideal" blends).
pub const IDEAL_PACKING_TOLERANCE: f64 = 0.1;

/// Abrams's least share of bridging particles in the slurry, by volume.
pub const ABRAMS_MIN_BRIDGING_CONCENTRATION: f64 = 0.05;

/// One rule's verdict at one aperture.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Verdict {
    /// The rule and its source ("1/3 rule (Abrams 1977)").
    pub rule: &'static str,
    /// Which aperture ("inlet", "outlet") and its width, m.
    pub at: &'static str,
    pub aperture_m: f64,
    pub met: bool,
    /// What was compared, in words and numbers.
    pub detail: String,
}

/// Where in the wedge each rule would be met: the distance from the inlet at which the
/// aperture has shrunk to what the rule asks of the blend (None where no aperture of the
/// fracture meets it).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RulePlace {
    pub rule: &'static str,
    /// The apertures the rule accepts for this blend, m (lowest, highest).
    pub apertures_m: (f64, f64),
    /// The stretch of the wedge with those apertures, m from the inlet.
    pub x_m: Option<(f64, f64)>,
}

/// The rules' verdicts for a blend of size distribution `sizes` at slurry concentration
/// `concentration`, at the fracture's inlet and outlet apertures.
pub fn verdicts(sizes: &SizeDistribution, concentration: f64, f: &Fracture) -> Vec<Verdict> {
    let mut out = Vec::new();
    for (at, w) in [("inlet", f.inlet_width), ("outlet", f.outlet_width)] {
        out.extend(at_aperture(sizes, concentration, at, w));
    }
    out
}

fn mm(x: f64) -> String {
    format!("{:.3} mm", 1e3 * x)
}

fn at_aperture(
    sizes: &SizeDistribution,
    concentration: f64,
    at: &'static str,
    w: f64,
) -> Vec<Verdict> {
    let (d50, d90) = (sizes.volume_percentile(0.5), sizes.volume_percentile(0.9));
    // The volume share of particles of at least w / 3 (those just below it excluded).
    let bridging = 1.0 - sizes.volume_cdf(w / 3.0 * (1.0 - 1e-12));
    let bridging_c = concentration * bridging;
    let gap = ideal_packing_gap(sizes, w);
    vec![
        Verdict {
            rule: "1/3 rule (Abrams 1977)",
            at,
            aperture_m: w,
            met: d50 >= w / 3.0 && bridging_c >= ABRAMS_MIN_BRIDGING_CONCENTRATION,
            detail: format!(
                "D50 {} against W/3 {}; particles of W/3 or more {:.1} % of the slurry (at least {:.0} %)",
                mm(d50),
                mm(w / 3.0),
                100.0 * bridging_c,
                100.0 * ABRAMS_MIN_BRIDGING_CONCENTRATION
            ),
        },
        Verdict {
            rule: "1/2-2/3 rule (Luo and Luo 1992)",
            at,
            aperture_m: w,
            met: (0.5 * w..=2.0 / 3.0 * w).contains(&d90),
            detail: format!(
                "bridging size D90 {} against W/2 to 2W/3, {} to {}",
                mm(d90),
                mm(0.5 * w),
                mm(2.0 / 3.0 * w)
            ),
        },
        Verdict {
            rule: "D90 rule (Hands et al. 1998)",
            at,
            aperture_m: w,
            met: d90 >= w,
            detail: format!("D90 {} against the aperture {}", mm(d90), mm(w)),
        },
        Verdict {
            rule: "ideal packing (Dick et al. 2000)",
            at,
            aperture_m: w,
            met: gap <= IDEAL_PACKING_TOLERANCE,
            detail: format!(
                "largest gap of the cumulative volume to sqrt(D/W) up to W: {:.2} (at most {IDEAL_PACKING_TOLERANCE})",
                gap
            ),
        },
    ]
}

/// The largest gap between the cumulative volume Q3(D) and sqrt(D / W) over 0 < D <= W, read
/// as a sieve analysis is: at the listed diameters of a discrete blend (and of one size), on a
/// fine grid for a log-normal, and at W.
pub fn ideal_packing_gap(sizes: &SizeDistribution, w: f64) -> f64 {
    let mut points = sieve_points(sizes, w);
    points.retain(|d| *d <= w);
    points.push(w);
    points
        .into_iter()
        .map(|d| (sizes.volume_cdf(d) - (d / w).sqrt()).abs())
        .fold(0.0, f64::max)
}

/// The diameters a sieve analysis of `sizes` reads the cumulative volume at (up to `w`): a
/// blend's, each of its parts'.
fn sieve_points(sizes: &SizeDistribution, w: f64) -> Vec<f64> {
    match sizes {
        SizeDistribution::Discrete { diameters, .. } => diameters.clone(),
        // One size has no spread to pack with: the line is missed just below it.
        SizeDistribution::Monodisperse { diameter } => vec![*diameter, diameter * (1.0 - 1e-9)],
        SizeDistribution::LogNormal { .. } => (1..=400).map(|k| w * k as f64 / 400.0).collect(),
        SizeDistribution::Mixture { parts } => {
            parts.iter().flat_map(|(_, p)| sieve_points(p, w)).collect()
        }
    }
}

/// Where in the wedge the 1/3 and the 1/2-2/3 rules would hold for this blend: apertures of
/// at most 3 D50 (Abrams), and between 1.5 and 2 D90 (Luo and Luo), located along the wedge.
pub fn places(sizes: &SizeDistribution, f: &Fracture) -> Vec<RulePlace> {
    let (d50, d90) = (sizes.volume_percentile(0.5), sizes.volume_percentile(0.9));
    let span = |lo: f64, hi: f64| -> Option<(f64, f64)> {
        // Apertures in [lo, hi] within the fracture's [outlet, inlet].
        let (a, b) = (lo.max(f.outlet_width), hi.min(f.inlet_width));
        (a <= b).then(|| {
            (
                crate::geometry::x_where_aperture_is(f, b),
                crate::geometry::x_where_aperture_is(f, a),
            )
        })
    };
    vec![
        RulePlace {
            rule: "1/3 rule (Abrams 1977)",
            apertures_m: (0.0, 3.0 * d50),
            x_m: span(0.0, 3.0 * d50),
        },
        RulePlace {
            rule: "1/2-2/3 rule (Luo and Luo 1992)",
            apertures_m: (1.5 * d90, 2.0 * d90),
            x_m: span(1.5 * d90, 2.0 * d90),
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_monodisperse_baseline_by_each_rule() {
        // 0.33 mm in the paper's 1 mm to 0.34 mm wedge at c = 0.1.
        let f = Fracture::default();
        let mono = SizeDistribution::Monodisperse { diameter: 0.33e-3 };
        let v = verdicts(&mono, 0.1, &f);
        let get = |rule: &str, at: &str| {
            v.iter()
                .find(|x| x.rule.starts_with(rule) && x.at == at)
                .unwrap()
                .met
        };
        // Inlet 1 mm: 0.33 < 1/3 mm by a hair; outlet 0.34 mm: D50 far above W/3.
        assert!(!get("1/3", "inlet") && get("1/3", "outlet"));
        // D90 0.33 mm: not in [0.5, 0.667] mm at the inlet; at the outlet not in [0.17, 0.227].
        assert!(!get("1/2", "inlet") && !get("1/2", "outlet"));
        // D90 against the aperture: under 1 mm, under 0.34 mm.
        assert!(!get("D90", "inlet") && !get("D90", "outlet"));
        // One size is a step, far from sqrt(D/W), even one as wide as the aperture.
        assert!(!get("ideal", "inlet"));
        let wide = SizeDistribution::Monodisperse { diameter: 1e-3 };
        assert!(ideal_packing_gap(&wide, 1e-3) > 0.99);
        // Where: Abrams from where the aperture is 0.99 mm; Luo from 0.66 to 0.495 mm.
        let p = places(&mono, &f);
        let (a, b) = p[0].x_m.unwrap();
        assert!((a - f.length * (1.0 - 0.99) / 0.66).abs() < 1e-9 && (b - f.length).abs() < 1e-12);
        let (a, b) = p[1].x_m.unwrap();
        assert!((a - f.length * (1.0 - 0.66) / 0.66).abs() < 1e-9, "{a}");
        assert!((b - f.length * (1.0 - 0.495) / 0.66).abs() < 1e-9, "{b}");
    }

    #[test]
    fn a_blend_on_dicks_line_is_ideal_and_abrams_counts_the_bridging_share() {
        // Q3(D) = sqrt(D / W) in 20 steps: a discrete blend on the ideal line.
        let w = 1e-3;
        let n = 20;
        let d: Vec<f64> = (1..=n).map(|k| w * k as f64 / n as f64).collect();
        let frac: Vec<f64> = (1..=n)
            .map(|k| (k as f64 / n as f64).sqrt() - ((k - 1) as f64 / n as f64).sqrt())
            .collect();
        let blend = SizeDistribution::discrete(&d, &frac);
        let gap = ideal_packing_gap(&blend, w);
        assert!(gap < IDEAL_PACKING_TOLERANCE, "{gap}");
        // Its bridging share (D >= W/3, the sizes from 7/20 W): 1 - sqrt(6/20) = 0.452 of the
        // solids, at c = 0.1 4.5 % of the slurry, under Abrams's 5 %; and D50 = 5/20 W < W/3.
        let f = Fracture {
            inlet_width: w,
            ..Fracture::default()
        };
        let v = verdicts(&blend, 0.1, &f);
        assert!(v[3].met, "{:?}", v[3]);
        assert!(
            !v[0].met && v[0].detail.contains("% of the slurry"),
            "{:?}",
            v[0]
        );
    }
}
