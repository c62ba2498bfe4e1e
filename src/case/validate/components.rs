//! The checks of a blend's components (`[[particles.component]]`), their pairs
//! (`[[particles.pair]]`) and the walls' material (`fracture.wall_*`). A component's keys are
//! named `particles.component.NAME.KEY`, a pair's `particles.pair.A+B.KEY`.

use super::{
    limit, Check, Checker, FRACTURE_WALL_POISSON_RATIO, FRACTURE_WALL_YOUNGS_MODULUS,
    PARTICLES_FRICTION, PARTICLES_RESTITUTION, PARTICLES_ROLLING_FRICTION,
};
use crate::case::sections::WALL;
use crate::case::{Case, CaseError};

/// The most components a blend may have (a particle's component is one byte).
pub const MAX_COMPONENTS: usize = 32;

/// The range of a component's `size_factor`.
pub(super) const SIZE_FACTOR: super::Limit = (
    0.01,
    1.0,
    "",
    "a size after degradation over as made: a particle degrades, it does not grow",
);

pub(super) fn components(case: &Case, ck: &Checker) -> Check {
    let f = &case.fracture;
    if let Some(e) = f.wall_youngs_modulus {
        ck.within(
            "fracture.wall_youngs_modulus",
            e,
            FRACTURE_WALL_YOUNGS_MODULUS,
        )?;
    }
    if let Some(nu) = f.wall_poisson_ratio {
        ck.within(
            "fracture.wall_poisson_ratio",
            nu,
            FRACTURE_WALL_POISSON_RATIO,
        )?;
    }
    let p = &case.particles;
    if p.components.is_empty() {
        if !p.pairs.is_empty() {
            return Err(ck.error(
                "particles.pair",
                "lists pairs of components, but the case has none: add [[particles.component]] tables, or leave the pairs out (the walls' pair is `particles.wall_friction`)".into(),
            ));
        }
        return Ok(());
    }
    let err = |key: String, message: String| CaseError {
        file: ck.file.to_string(),
        line: ck.keys.line_of(&key),
        key,
        message,
    };
    if p.components.len() > MAX_COMPONENTS {
        return Err(ck.error(
            "particles.component",
            format!(
                "{} components; at most {MAX_COMPONENTS}",
                p.components.len()
            ),
        ));
    }
    let mut total = 0.0;
    for (k, c) in p.components.iter().enumerate() {
        let name = &c.name;
        if name.trim().is_empty() || name == WALL {
            return Err(err(
                format!("particles.component[{k}].name"),
                format!("a component needs a name of its own (not empty, not \"{WALL}\": that names the walls in [[particles.pair]])"),
            ));
        }
        if p.components[..k].iter().any(|o| &o.name == name) {
            return Err(err(
                format!("particles.component.{name}"),
                "is named twice: each component needs its own name".into(),
            ));
        }
        let key = |k: &str| format!("particles.component.{name}.{k}");
        let vf = c.volume_fraction;
        if !(vf > 0.0 && vf <= 1.0) {
            return Err(err(
                key("volume_fraction"),
                format!("must lie in (0, 1] (the component's share of the solid volume), got {vf}"),
            ));
        }
        total += vf;
        // The material keys it sets, in their ranges.
        for (k, v) in [
            ("density", c.density),
            ("youngs_modulus", c.youngs_modulus),
            ("poisson_ratio", c.poisson_ratio),
            ("restitution", c.restitution),
            ("friction", c.friction),
            ("wall_friction", c.wall_friction),
            ("rolling_friction", c.rolling_friction),
            ("size_factor", c.size_factor),
        ] {
            let Some(v) = v else { continue };
            let lim = if k == "size_factor" {
                SIZE_FACTOR
            } else {
                limit(&format!("particles.{k}")).expect("a particle key has a range")
            };
            if !(v.is_finite() && (lim.0..=lim.1).contains(&v)) {
                return Err(err(
                    key(k),
                    format!(
                        "must lie between {:e} and {:e}{} ({}), got {v:e}",
                        lim.0, lim.1, lim.2, lim.3
                    ),
                ));
            }
        }
        // Its sizes, checked as `[particles]`' are, the keys renamed.
        if c.sets_sizes() {
            let kind = c
                .size_distribution
                .unwrap_or(crate::case::SizeKind::Monodisperse);
            let others: &[(&str, bool)] = match kind {
                crate::case::SizeKind::Monodisperse => &[
                    ("diameters", c.diameters.is_some()),
                    ("d50", c.d50.is_some()),
                    ("geometric_sd", c.geometric_sd.is_some()),
                    ("d_min", c.d_min.is_some()),
                    ("d_max", c.d_max.is_some()),
                ],
                crate::case::SizeKind::Discrete => &[
                    ("diameter", c.diameter.is_some()),
                    ("d50", c.d50.is_some()),
                    ("d_max", c.d_max.is_some()),
                ],
                crate::case::SizeKind::Lognormal => &[
                    ("diameter", c.diameter.is_some()),
                    ("diameters", c.diameters.is_some()),
                ],
            };
            if let Some((k, _)) = others.iter().find(|(_, set)| *set) {
                return Err(err(
                    key(k),
                    format!(
                        "is set, but the component's size_distribution is \"{}\": set its `size_distribution`, or leave the key out",
                        kind.as_str()
                    ),
                ));
            }
            let view = p.component(k);
            let bare = Checker::new("", ck.file);
            super::sizes(&view, &bare).map_err(|e| CaseError {
                key: e
                    .key
                    .replacen("particles.", &format!("particles.component.{name}."), 1),
                line: None,
                ..e
            })?;
        }
    }
    if (total - 1.0).abs() > 1e-6 {
        return Err(ck.error(
            "particles.component",
            format!(
                "the components' volume_fraction values sum to {total:.6}; they must sum to 1 (each is its share of the solid volume)"
            ),
        ));
    }
    let names: Vec<&str> = p.components.iter().map(|c| c.name.as_str()).collect();
    for (k, e) in p.pairs.iter().enumerate() {
        let id = e.components.join("+");
        let key = |k: &str| format!("particles.pair.{id}.{k}");
        let known = |n: &String| names.contains(&n.as_str()) || n == WALL;
        if e.components.len() != 2 || !e.components.iter().all(known) {
            return Err(err(
                format!("particles.pair[{k}].components"),
                format!(
                    "must name two components ({}) or a component and \"{WALL}\", got {:?}",
                    names.join(", "),
                    e.components
                ),
            ));
        }
        if e.components.iter().all(|n| n == WALL) {
            return Err(err(
                format!("particles.pair[{k}].components"),
                "the walls never touch each other: name a component".into(),
            ));
        }
        if p.pairs[..k].iter().any(|o| {
            let mut a = o.components.clone();
            let mut b = e.components.clone();
            a.sort();
            b.sort();
            a == b
        }) {
            return Err(err(key("components"), "is listed twice".into()));
        }
        for (k, v, lim) in [
            ("friction", e.friction, PARTICLES_FRICTION),
            ("restitution", e.restitution, PARTICLES_RESTITUTION),
            (
                "rolling_friction",
                e.rolling_friction,
                PARTICLES_ROLLING_FRICTION,
            ),
        ] {
            let Some(v) = v else { continue };
            if !(v.is_finite() && (lim.0..=lim.1).contains(&v)) {
                return Err(err(
                    key(k),
                    format!(
                        "must lie between {:e} and {:e} ({}), got {v:e}",
                        lim.0, lim.1, lim.3
                    ),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::case::{Case, Override};

    const BLEND: &str = r#"
[[particles.component]]
name = "calcite"
volume_fraction = 0.6
diameter = 0.4e-3
friction = 0.6

[[particles.component]]
name = "graphite"
volume_fraction = 0.4
diameter = 0.25e-3
youngs_modulus = 10e9
friction = 0.2
"#;

    fn refused(text: &str, key: &str) -> String {
        let e = Case::from_toml(text, "t").expect_err(text);
        assert_eq!(e.key, key, "{e}");
        e.to_string()
    }

    #[test]
    fn a_blend_reads_with_its_pairs_by_the_mixing_rule() {
        let case = Case::from_toml(BLEND, "t").unwrap();
        let t = case.materials();
        assert_eq!(t.len(), 2);
        // Listed nothing: the mean of the two frictions; each with itself its own.
        assert!((t.pair(0, 1).friction - 0.4).abs() < 1e-15);
        assert_eq!(t.pair(1, 1).friction, 0.2);
        // Keys left out are [particles]' own (E 70 GPa for calcite), the walls too.
        assert_eq!(t.materials[0].youngs_modulus, 70e9);
        assert_eq!(t.materials[1].youngs_modulus, 10e9);
        assert_eq!(t.wall.youngs_modulus, 70e9);
        assert_eq!(t.wall_pairs[1].friction, 0.6, "particles.wall_friction");
        let listed = format!(
            "{BLEND}\n[[particles.pair]]\ncomponents = [\"graphite\", \"calcite\"]\nfriction = 0.1\n[[particles.pair]]\ncomponents = [\"graphite\", \"wall\"]\nrestitution = 0.2\n"
        );
        let t = Case::from_toml(&listed, "t").unwrap().materials();
        assert_eq!((t.pair(0, 1).friction, t.pair(1, 0).friction), (0.1, 0.1));
        assert_eq!(t.wall_pairs[1].restitution, 0.2);
        // The step limits: the shortest of each component's alone.
        let d = Case::from_toml(BLEND, "t").unwrap().derived();
        let alone = |text: &str| Case::from_toml(text, "t").unwrap().derived();
        let (a, b) = (
            alone("[particles]\ndiameter = 0.4e-3\n"),
            alone("[particles]\ndiameter = 0.25e-3\nyoungs_modulus = 10e9\n"),
        );
        assert_eq!(d.rayleigh_time_s, a.rayleigh_time_s.min(b.rayleigh_time_s));
        assert_eq!(d.dem_step_s, a.dem_step_s.min(b.dem_step_s));
        // The resolved case reads back to the same case.
        let c = Case::from_toml(&listed, "t").unwrap();
        assert_eq!(Case::from_toml(&c.to_toml(), "t").unwrap(), c);
    }

    #[test]
    fn blend_mistakes_are_refused_by_key() {
        let e = refused(
            &BLEND.replace("volume_fraction = 0.4", "volume_fraction = 0.3"),
            "particles.component",
        );
        assert!(e.contains("sum to 0.900000"), "{e}");
        refused(
            &BLEND.replace("name = \"graphite\"", "name = \"calcite\""),
            "particles.component.calcite",
        );
        refused(
            &BLEND.replace("name = \"graphite\"", "name = \"wall\""),
            "particles.component[1].name",
        );
        let e = refused(
            &BLEND.replace("friction = 0.2", "friction = 7.0"),
            "particles.component.graphite.friction",
        );
        assert!(e.contains("friction coefficient"), "{e}");
        refused(
            &BLEND.replace("diameter = 0.25e-3", "d50 = 0.25e-3"),
            "particles.component.graphite.d50",
        );
        refused(
            &format!("{BLEND}\n[[particles.pair]]\ncomponents = [\"graphite\", \"nutshell\"]\n"),
            "particles.pair[0].components",
        );
        refused(
            "[[particles.pair]]\ncomponents = [\"a\", \"b\"]\n",
            "particles.pair",
        );
        refused(
            "[fracture]\nwall_poisson_ratio = 0.7\n",
            "fracture.wall_poisson_ratio",
        );
        // Too large to fit: named by the components' key.
        refused(
            &BLEND.replace("diameter = 0.4e-3", "diameter = 2e-3"),
            "particles.component",
        );
    }

    #[test]
    fn a_component_key_may_be_a_table_against_temperature() {
        // Graphite's own size degradation and friction against temperature.
        let hot = format!(
            "[conditions]\ntemperature_c = 120.0\n{}",
            BLEND.replace(
                "friction = 0.2",
                "friction = [[20.0, 0.2], [220.0, 0.1]]\nsize_factor = [[20.0, 1.0], [220.0, 0.6]]"
            )
        );
        let c = Case::from_toml(&hot, "t").unwrap();
        let g = c.particles.component(1);
        assert!((g.friction - 0.15).abs() < 1e-12, "{}", g.friction);
        assert!((g.median_diameter() - 0.25e-3 * 0.8).abs() < 1e-15);
        // Calcite keeps its size; the resolved case writes the tables back and reads again.
        assert_eq!(c.particles.component(0).median_diameter(), 0.4e-3);
        let written = c.to_toml();
        assert!(
            written.contains("size_factor = [[20.0, 1.0], [220.0, 0.6]]"),
            "{written}"
        );
        assert_eq!(Case::from_toml(&written, "case.toml").unwrap(), c);
        // Outside the table, and a row out of range: errors naming the component's key.
        let e = Case::from_toml(&hot.replace("120.0", "230.0"), "t").unwrap_err();
        assert_eq!(e.key, "particles.component.graphite.friction", "{e}");
        let e = Case::from_toml(&hot.replace("[220.0, 0.6]", "[220.0, 1.6]"), "t").unwrap_err();
        assert_eq!(e.key, "particles.component.graphite.size_factor", "{e}");
        // A table without a temperature.
        let cold = hot.replace("[conditions]\ntemperature_c = 120.0\n", "");
        let e = Case::from_toml(&cold, "t").unwrap_err();
        assert_eq!(e.key, "particles.component.graphite.friction", "{e}");
    }

    #[test]
    fn a_component_key_is_set_by_name() {
        let set = |s: &str| -> Result<Case, crate::case::CaseError> {
            let o: Override = s.parse().unwrap();
            Case::from_toml_with(BLEND, "t", &[o])
        };
        let c = set("particles.component.graphite.diameter=0.3e-3").unwrap();
        assert_eq!(c.particles.components[1].diameter, Some(0.3e-3));
        let e = set("particles.component.nutshell.diameter=0.3e-3").unwrap_err();
        assert!(e.message.contains("calcite, graphite"), "{e}");
        let e = set("particles.component.graphite.diametre=0.3e-3").unwrap_err();
        assert!(e.message.contains("not a key of a component"), "{e}");
    }
}
