//! The paper's findings (its section 4), as one table, how a run is judged against them, and
//! which runs ended too early to be judged.
//!
//! Each finding covers a range of one swept parameter and says what the paper saw there. A
//! finding about one point ("f = 0 never seals") is judged run by run; a finding that compares
//! points ("E = 1 GPa seals deeper than the stiff ones", "lower viscosity seals sooner") is
//! judged run by run against the mean of the other points of the same sweep family. The
//! regime table (`regime.csv`, [`super::tables`]) then counts the runs of a point that
//! behave as the paper says and calls the agreement only where the 95 % Wilson interval of
//! that share lies wholly above one half (yes) or below it (no); otherwise it is "indicative".

use super::collect::{Collected, Regime, RegimeRow, RunRow};
use super::stats::{self, Call};

/// A parameter the paper swept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parameter {
    /// `fluid.viscosity`, Pa s.
    Viscosity,
    /// `particles.diameter`, in inlet widths W_fi.
    Diameter,
    /// `particles.youngs_modulus`, Pa.
    YoungsModulus,
    /// `particles.poisson_ratio`.
    PoissonRatio,
    /// `particles.friction` and `particles.wall_friction` together.
    Friction,
}

impl Parameter {
    /// The paper's parameter of a `[vary]` entry's keys, or why it has none.
    pub fn of_keys(keys: &[String]) -> Result<Parameter, String> {
        let has = |k: &str| keys.iter().any(|x| x == k);
        let one = |k: &str, p: Parameter| (keys.len() == 1 && has(k)).then_some(p);
        if let Some(p) = one("fluid.viscosity", Parameter::Viscosity)
            .or_else(|| one("particles.diameter", Parameter::Diameter))
            .or_else(|| one("particles.youngs_modulus", Parameter::YoungsModulus))
            .or_else(|| one("particles.poisson_ratio", Parameter::PoissonRatio))
        {
            return Ok(p);
        }
        if keys.len() == 2 && has("particles.friction") && has("particles.wall_friction") {
            return Ok(Parameter::Friction);
        }
        if has("particles.friction") || has("particles.wall_friction") {
            return Err("the paper varies the particle and the wall friction together (\"particles.friction+particles.wall_friction\")".into());
        }
        Err(format!("the paper did not vary {}", keys.join(" + ")))
    }

    /// The key of [`super::manifest::Manifest`]'s point parameters that holds this one.
    pub fn key(self) -> &'static str {
        match self {
            Parameter::Viscosity => "fluid.viscosity",
            Parameter::Diameter => "particles.diameter_over_inlet_width",
            Parameter::YoungsModulus => "particles.youngs_modulus",
            Parameter::PoissonRatio => "particles.poisson_ratio",
            Parameter::Friction => "particles.friction",
        }
    }
}

/// What the paper saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Expect {
    /// No seal: no run bridges for good.
    NoSeal,
    /// A seal forms, then collapses (regime "seal that collapsed").
    Collapses,
    /// A stable seal.
    Stable,
    /// Anything but a stable seal.
    NoStableSeal,
    /// A stable seal deeper than the mean of the family's E >= 10 GPa points.
    DeeperThanStiff,
    /// A stable seal whose downstream end lies within one particle diameter of the inlet.
    OutsideInlet,
    /// A stable seal beyond one diameter from the inlet with a single-particle bridge.
    SingleInside,
    /// A stable seal whose first bridge is dual-particle (the paper's near-field bridge;
    /// fracseal records the bridge type at the bridging time only).
    DualNear,
    /// A stable seal with a dual-particle bridge.
    Dual,
    /// Anything but a stable seal ("no complete seal").
    NoCompleteSeal,
    /// The regime of most of the family's runs.
    NoEffect,
    /// Against the next higher viscosity of the family: bridging at a smaller injected
    /// volume, a shallower seal and a lower maximum pressure difference.
    SoonerShallowerLower,
}

/// One finding: a range of one parameter (both ends included) and what the paper saw there.
#[derive(Debug, Clone, Copy)]
pub struct Finding {
    pub parameter: Parameter,
    pub from: f64,
    pub to: f64,
    pub expect: Expect,
    /// In the paper's words.
    pub text: &'static str,
    pub section: &'static str,
}

const INF: f64 = f64::INFINITY;

/// Injected fracture volumes by which a bridge can be expected: the paper's baseline
/// bridges near 1 volume (fracseal's runs of it: first bridge 0.8, bridging 1.1 volumes),
/// its f = 0.2 at 1.8 (Fig. 12), the quick 10 mm wedge at about 2. A run that ended sooner
/// without one says nothing about whether the point seals: the report warns and does not
/// judge it against the paper.
pub const BRIDGING_EXPECTED_BY_VOLUMES: f64 = 2.0;

/// The paper's section 4, point by point.
pub const FINDINGS: &[Finding] = &[
    Finding {
        parameter: Parameter::Friction,
        from: 0.0,
        to: 0.0,
        expect: Expect::NoSeal,
        text: "f = 0 never seals: the particles flow out, no bridging zone forms",
        section: "4.3, Fig. 11",
    },
    Finding {
        parameter: Parameter::Friction,
        from: 0.2,
        to: 0.2,
        expect: Expect::Collapses,
        text: "f = 0.2 bridges, then the seal collapses and disappears",
        section: "4.3, Fig. 12",
    },
    Finding {
        parameter: Parameter::Friction,
        from: 0.4,
        to: INF,
        expect: Expect::Stable,
        text: "f >= 0.4 seals stably, with a similar shape",
        section: "4.3, Fig. 11",
    },
    Finding {
        parameter: Parameter::YoungsModulus,
        from: 10e9,
        to: INF,
        expect: Expect::Stable,
        text: "E >= 10 GPa: alike, stable seals",
        section: "4.4, Fig. 14",
    },
    Finding {
        parameter: Parameter::YoungsModulus,
        from: 1e9,
        to: 1e9,
        expect: Expect::DeeperThanStiff,
        text: "E = 1 GPa seals like the stiff particles, slightly deeper",
        section: "4.4, Fig. 14",
    },
    Finding {
        parameter: Parameter::YoungsModulus,
        from: 0.0,
        to: 0.1e9,
        expect: Expect::NoStableSeal,
        text: "E <= 0.1 GPa: bridges break and re-form; no stable seal",
        section: "4.4, Fig. 15",
    },
    Finding {
        parameter: Parameter::Diameter,
        from: 1.0,
        to: 1.0,
        expect: Expect::OutsideInlet,
        text: "d = 1.0 W_fi seals outside the inlet",
        section: "4.2, Fig. 8",
    },
    Finding {
        parameter: Parameter::Diameter,
        from: 0.6,
        to: 0.9,
        expect: Expect::SingleInside,
        text: "d = 0.6-0.9 W_fi: single-particle bridges inside the fracture",
        section: "4.2, Fig. 8",
    },
    Finding {
        parameter: Parameter::Diameter,
        from: 0.4,
        to: 0.5,
        expect: Expect::DualNear,
        text: "d = 0.4-0.5 W_fi: dual-particle bridges near the inlet, single-particle far",
        section: "4.2, Figs. 8-9",
    },
    // The paper's "<= 0.3" includes its baseline 0.33 W_fi (Fig. 8's first figures).
    Finding {
        parameter: Parameter::Diameter,
        from: 0.2,
        to: 0.34,
        expect: Expect::Dual,
        text: "d <= 0.3 W_fi: dual-particle bridges",
        section: "4.2, Fig. 8",
    },
    Finding {
        parameter: Parameter::Diameter,
        from: 0.0,
        to: 0.199,
        expect: Expect::NoCompleteSeal,
        text: "d < 0.2 W_fi: no complete seal over the fracture height",
        section: "4.2",
    },
    Finding {
        parameter: Parameter::PoissonRatio,
        from: 0.0,
        to: 0.5,
        expect: Expect::NoEffect,
        text: "Poisson's ratio has no effect",
        section: "4.5, Fig. 17",
    },
    Finding {
        parameter: Parameter::Viscosity,
        from: 0.0,
        to: INF,
        expect: Expect::SoonerShallowerLower,
        text: "lower viscosity seals sooner and shallower, with a lower pressure difference",
        section: "4.1, Figs. 5-7",
    },
];

/// The finding for `value` of `parameter`, if the paper has one there.
pub fn finding(parameter: Parameter, value: f64) -> Option<&'static Finding> {
    let tol = 1e-6 * value.abs();
    FINDINGS
        .iter()
        .find(|f| f.parameter == parameter && value >= f.from - tol && value <= f.to + tol)
}

/// How a point's runs are judged against the paper's finding there (beside the findings and
/// their `Expect`s): the regime table's paper columns.
impl Collected {
    /// Fill `row`'s paper columns: point `i` in family `f`.
    pub(super) fn judge(&self, i: usize, f: usize, row: &mut RegimeRow) {
        let p = &self.manifest.points[i];
        let parameter = match Parameter::of_keys(&self.manifest.vary[f].keys) {
            Ok(x) => x,
            Err(why) => {
                row.note = why;
                return;
            }
        };
        let Some(value) = p.parameters.get(parameter.key()).copied() else {
            row.note = "the manifest lacks the point's parameters".into();
            return;
        };
        let Some(finding) = finding(parameter, value) else {
            row.note = "the paper has no finding at this value".into();
            return;
        };
        row.paper = finding.text.into();
        row.paper_section = finding.section.into();
        let runs = self.complete_runs(i);
        let d = p
            .parameters
            .get("particles.diameter")
            .copied()
            .unwrap_or(0.0);
        let members = self.members(f);
        let family_runs: Vec<&RunRow> = members
            .iter()
            .flat_map(|&j| self.complete_runs(j))
            .collect();
        // The reference a comparing finding needs.
        let reference: Option<Vec<f64>> = match finding.expect {
            Expect::DeeperThanStiff => {
                let stiff: Vec<f64> = members
                    .iter()
                    .filter(|&&j| {
                        self.manifest.points[j]
                            .parameters
                            .get("particles.youngs_modulus")
                            .is_some_and(|&e| e >= 10e9)
                    })
                    .flat_map(|&j| self.complete_runs(j))
                    .filter(|r| r.regime() == Regime::Stable)
                    .filter_map(|r| r.seal_depth_m())
                    .collect();
                match stats::mean_std(&stiff).0 {
                    Some(m) => {
                        row.note = format!("against the mean seal depth of E >= 10 GPa, {m:.4e} m");
                        Some(vec![m])
                    }
                    None => None,
                }
            }
            Expect::SoonerShallowerLower => {
                let higher = members
                    .iter()
                    .filter_map(|&j| {
                        let v = *self.manifest.points[j].parameters.get("fluid.viscosity")?;
                        (v > value * (1.0 + 1e-9)).then_some((j, v))
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                match higher {
                    Some((j, v)) => {
                        let means = [
                            self.mean(j, |m| m.injected_fracture_volumes_at_bridging),
                            self.mean(j, |m| m.seal_depth_m),
                            self.mean(j, |m| Some(m.max_pressure_difference_filtered_pa)),
                        ];
                        if means.iter().all(Option::is_some) {
                            row.note = format!(
                                "against viscosity {v} Pa s ({})",
                                self.manifest.points[j].name
                            );
                            Some(means.into_iter().flatten().collect())
                        } else {
                            None
                        }
                    }
                    None => {
                        row.note =
                            "the highest viscosity of the sweep: nothing to compare with".into();
                        return;
                    }
                }
            }
            _ => Some(vec![]),
        };
        let Some(reference) = reference else {
            if row.note.is_empty() {
                row.note = "no complete reference runs to compare with".into();
            }
            return;
        };
        let family_mode = Regime::mode(family_runs.iter().copied()).0;
        let as_paper = |r: &RunRow| -> bool {
            let stable = r.regime() == Regime::Stable;
            let depth = r.seal_depth_m();
            match finding.expect {
                Expect::NoSeal => r.regime() == Regime::NoSeal,
                Expect::Collapses => r.regime() == Regime::Collapsed,
                Expect::Stable => stable,
                Expect::NoStableSeal | Expect::NoCompleteSeal => !stable,
                Expect::DeeperThanStiff => stable && depth.is_some_and(|x| x > reference[0]),
                Expect::OutsideInlet => stable && depth.is_some_and(|x| x <= d),
                Expect::SingleInside => {
                    stable && r.bridge() == Some("single") && depth.is_some_and(|x| x > d)
                }
                Expect::DualNear | Expect::Dual => stable && r.bridge() == Some("dual"),
                Expect::NoEffect => r.regime() == family_mode,
                Expect::SoonerShallowerLower => {
                    let v = [
                        r.metric(|m| m.injected_fracture_volumes_at_bridging),
                        depth,
                        r.metric(|m| Some(m.max_pressure_difference_filtered_pa)),
                    ];
                    v.iter()
                        .zip(&reference)
                        .all(|(x, m)| x.is_some_and(|x| x < *m))
                }
            }
        };
        let k = runs.iter().filter(|r| as_paper(r)).count();
        let n = runs.len();
        row.as_paper = Some((k, n, stats::wilson(k, n)));
        row.agrees = match stats::call(k, n) {
            Call::Yes => "yes",
            Call::No => "no",
            Call::Indicative => "indicative",
            Call::Unknown => "n.a.",
        }
        .into();
        if finding.expect == Expect::NoEffect && row.note.is_empty() {
            row.note = format!(
                "against the family's most common regime, {}",
                family_mode.name()
            );
        }
    }
}

/// Runs that ended before a bridge can be expected ([`BRIDGING_EXPECTED_BY_VOLUMES`]): the
/// paper's findings are not judged on them.
impl Collected {
    /// Where some complete run of point `i` ended without a bridge before one can be
    /// expected ([`BRIDGING_EXPECTED_BY_VOLUMES`]): the latest such end, in injected
    /// fracture volumes, and how many runs.
    pub fn ended_before_bridging(&self, i: usize) -> Option<(f64, usize)> {
        let early: Vec<f64> = self
            .complete_runs(i)
            .iter()
            .filter(|r| r.metric(|m| m.bridging_time_s).is_none())
            .filter_map(|r| r.injected_fracture_volumes)
            .filter(|&v| v < BRIDGING_EXPECTED_BY_VOLUMES)
            .collect();
        let latest = early.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (!early.is_empty()).then_some((latest, early.len()))
    }

    /// The warning a reader of point `i` must see ("" where none): runs too short to judge.
    pub fn early_end_warning(&self, i: usize) -> String {
        match self.ended_before_bridging(i) {
            Some((v, n)) => format!(
                "{n} run(s) ended at {v:.2} fracture volumes or sooner without a bridge, before one can be expected ({} volumes): their \"no seal\" is not a result",
                BRIDGING_EXPECTED_BY_VOLUMES
            ),
            None => String::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_paper_point_has_its_finding() {
        let e = |p, v| finding(p, v).map(|f| f.expect);
        assert_eq!(e(Parameter::Friction, 0.0), Some(Expect::NoSeal));
        assert_eq!(e(Parameter::Friction, 0.2), Some(Expect::Collapses));
        assert_eq!(e(Parameter::Friction, 1.0), Some(Expect::Stable));
        assert_eq!(e(Parameter::Friction, 0.1), None);
        assert_eq!(
            e(Parameter::YoungsModulus, 1e9),
            Some(Expect::DeeperThanStiff)
        );
        assert_eq!(
            e(Parameter::YoungsModulus, 0.1e9),
            Some(Expect::NoStableSeal)
        );
        assert_eq!(e(Parameter::YoungsModulus, 5e9), None);
        assert_eq!(e(Parameter::Diameter, 0.33), Some(Expect::Dual));
        assert_eq!(e(Parameter::Diameter, 0.1), Some(Expect::NoCompleteSeal));
        assert_eq!(e(Parameter::Diameter, 0.7), Some(Expect::SingleInside));
        assert_eq!(e(Parameter::Diameter, 1.0), Some(Expect::OutsideInlet));
        let k =
            |v: &[&str]| Parameter::of_keys(&v.iter().map(|s| s.to_string()).collect::<Vec<_>>());
        assert_eq!(
            k(&["particles.wall_friction", "particles.friction"]),
            Ok(Parameter::Friction)
        );
        assert!(k(&["particles.friction"]).is_err());
        assert!(k(&["particles.restitution"]).is_err());
    }
}
