//! The seal read from the pressure: its hydraulic resistance, when a seal that formed was
//! lost (the paper's "unstable" seals), and the pressure difference the drag implies across
//! a sealing zone.

use crate::case::Fracture;

/// A seal counts as lost where its filtered hydraulic resistance falls below this fraction
/// of its filtered maximum (see [`seal_losses`]).
pub const SEAL_LOSS_FRACTION: f64 = 0.5;

/// The seal's hydraulic resistance in one sample: the pressure difference over the inflow,
/// Pa s/m3 (the inflow floored at 1e-6 of the single-phase one, so a blocked inlet reads as
/// a large resistance, not a division by zero). Why not the pressure difference alone: with
/// the fixed inlet velocity, the inflow eps U A falls as the seal grows back to the inlet, and
/// the pressure difference falls with it while the seal holds (a 50 mm wedge halves both by 4
/// fracture volumes); the resistance falls only when the seal gives way.
pub fn hydraulic_resistance(dp: f64, inflow: f64, single_phase_inflow: f64) -> f64 {
    dp / inflow.max(1e-6 * single_phase_inflow.abs())
}

/// When a seal that formed was lost (the paper's "unstable" seals, Figs. 9, 12, 15), from a
/// time series: `time` (s), `closed` (closed slices) and `filtered` (the sliding mean over
/// `window` of the [`hydraulic_resistance`]), one entry per sample. After the first closed
/// cross-section, a loss is either
/// - no closed cross-section for at least `window` seconds (a bridge that broke), or
/// - the filtered resistance below [`SEAL_LOSS_FRACTION`] of its maximum since the seal
///   formed, once that maximum passed `rise` (the rise factor times the single-phase
///   resistance), while fewer slices are closed than at the maximum (the zone shrinks).
///
/// A loss ends when a cross-section is closed again with the resistance back above the
/// fraction; the next loss is a new collapse. Returns the time of each loss, and whether the
/// seal was still lost at the end.
pub fn seal_losses(
    time: &[f64],
    closed: &[usize],
    filtered: &[f64],
    window: f64,
    rise: f64,
) -> (Vec<f64>, bool) {
    let mut losses = Vec::new();
    let (mut formed, mut lost) = (false, false);
    let (mut max_f, mut closed_at_max) = (f64::NEG_INFINITY, 0usize);
    let mut last_closed = f64::NAN;
    for n in 0..time.len().min(closed.len()).min(filtered.len()) {
        let (t, c, f) = (time[n], closed[n], filtered[n]);
        if c > 0 {
            formed = true;
            last_closed = t;
        }
        if !formed {
            continue;
        }
        if f > max_f {
            max_f = f;
            closed_at_max = c;
        }
        let pressure_active = max_f >= rise;
        let low = pressure_active && f < SEAL_LOSS_FRACTION * max_f;
        if lost {
            if c > 0 && !low {
                lost = false;
            }
            continue;
        }
        let opened = c == 0 && t - last_closed >= window;
        let collapsed = low && c < closed_at_max;
        if opened || collapsed {
            losses.push(t);
            lost = true;
        }
    }
    (losses, lost)
}

/// The pressure difference (Pa) the Di Felice drag implies across a sealing zone from x_a to
/// x_b of porosity `porosity`, carrying the flow `flow` (m3/s): the bed gradient at the local
/// superficial velocity flow / (w(x) H), integrated along x (the channel upstream of x = 0 has
/// the inlet width).
pub fn seal_bed_estimate(
    f: &Fracture,
    zone: (f64, f64),
    porosity: f64,
    flow: f64,
    density: f64,
    viscosity: f64,
    diameter: f64,
) -> f64 {
    let n = 200;
    let dx = (zone.1 - zone.0) / n as f64;
    (0..n)
        .map(|i| {
            let x = zone.0 + (i as f64 + 0.5) * dx;
            let w = crate::geometry::aperture_along(f, x);
            crate::physics::drag::di_felice_bed_gradient(
                diameter,
                porosity,
                density,
                viscosity,
                flow / (w * f.height),
            ) * dx
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bridge that holds, one that breaks and re-forms, and a pressure collapse.
    #[test]
    fn seal_losses_are_counted_and_recoveries_end_them() {
        let t: Vec<f64> = (0..100).map(|n| n as f64 * 1e-4).collect();
        let w = 5e-4;
        // Stable: closed from row 20 on, pressure rising.
        let closed: Vec<usize> = (0..100).map(|n| if n >= 20 { 3 } else { 0 }).collect();
        let f: Vec<f64> = (0..100).map(|n| 1e3 + 1e2 * n as f64).collect();
        assert_eq!(seal_losses(&t, &closed, &f, w, 2e3), (vec![], false));
        // Breaks at row 40 (open for more than the window), re-forms at row 60.
        let c2: Vec<usize> = (0..100)
            .map(|n| {
                if (20..40).contains(&n) || n >= 60 {
                    3
                } else {
                    0
                }
            })
            .collect();
        let (l, lost) = seal_losses(&t, &c2, &f, w, 2e3);
        assert_eq!((l.len(), lost), (1, false));
        assert!((l[0] - 44e-4).abs() < 1e-12, "{l:?}"); // open since 39e-4, for the window
                                                        // Opens for less than the window: no loss.
        let c3: Vec<usize> = (0..100)
            .map(|n| if n >= 20 && n != 50 { 3 } else { 0 })
            .collect();
        assert_eq!(seal_losses(&t, &c3, &f, w, 2e3).0.len(), 0);
        // The pressure collapses to a third of its maximum while the zone shrinks, to the end.
        let f4: Vec<f64> = (0..100).map(|n| if n < 70 { 1e4 } else { 3e3 }).collect();
        let c4: Vec<usize> = (0..100)
            .map(|n| {
                if n < 20 {
                    0
                } else if n < 70 {
                    4
                } else {
                    2
                }
            })
            .collect();
        assert_eq!(seal_losses(&t, &c4, &f4, w, 2e3), (vec![70e-4], true));
        // Never formed: nothing to lose.
        assert_eq!(seal_losses(&t, &[0; 100], &f, w, 2e3), (vec![], false));
    }
}
