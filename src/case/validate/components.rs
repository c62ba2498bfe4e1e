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
                (0.01, 1.0, "", "a size after degradation over as made")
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
                "the components' volume_fraction values sum to {total}; they must sum to 1 (each is its share of the solid volume)"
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
