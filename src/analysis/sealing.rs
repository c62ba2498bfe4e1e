//! The sealing metrics of the paper's Figs. 5-17, defined once for every backend.
//!
//! Definitions (all lengths along the fracture from its inlet, x = 0; the inlet channel is x < 0):
//!
//! - **Immobile particle**: its speed has stayed below `immobile_speed_fraction` times the inlet
//!   velocity for at least `immobile_hold_time` (a particle at the turning point of a bounce is
//!   slow for a microsecond only).
//! - **Cross-section slices**: the channel and fracture are cut into slices of width `d` along
//!   x. The immobile particles whose spheres reach into a slice are projected onto its y-z
//!   cross-section (aperture at the slice's middle x height) as discs of their largest chord in
//!   the slice, on a raster of pixels about d/8 wide. The cross-section is cut into z-bands of
//!   height `2 d`.
//! - **Closed cross-section**: a slice where, in every z-band, at least `closed_coverage`
//!   (default 0.7) of the area is covered by immobile particles: stopped particles span the whole
//!   height and the aperture. One layer of touching spheres across a gap as wide as they are
//!   covers pi/4 = 0.785; a random packing several layers thick covers nearly all.
//! - **Sealing zone**: the x-range from the most upstream to the most downstream closed slice; its
//!   volume is that range times the aperture times the height. **Seal depth** is the distance
//!   from the inlet to the zone's downstream end; **seal length** is the zone's length;
//!   **seal porosity** is 1 minus the volume of all particles with centres in the zone over the
//!   zone volume.
//! - **Bridging time**: the first time a closed cross-section exists.
//! - **Sealed**: at the end of the run a closed cross-section exists and the final (filtered)
//!   pressure difference is at least `pressure_rise_factor` times its single-phase value and
//!   at least `timeseries::SEAL_NOISE_MARGIN` (3) standard deviations of the filtered noise
//!   before bridging above it (the paper: particles stop across a whole cross-section and the
//!   inlet pressure rises at the same time; the margin keeps the pressure half of the rule
//!   meaningful where the noise dwarfs the single-phase value, as at 0.1 mPa s).
//! - **Bridge type**, at the bridging time, in the most downstream closed slice: `single` when
//!   one immobile particle touches both fracture faces; `dual` when two touching immobile
//!   particles touch one face each; `multiple` otherwise; `none` without a bridge.
//! - **Particle bridges**: anywhere in the fracture (0 <= x <= L), the single-particle bridges
//!   (one immobile particle touching both faces) plus the dual-particle bridges (two touching
//!   immobile particles, one on each face), counted at every sample. The first one is the
//!   bridging *initiation* the paper's Fig. 5 shows at 0.6-0.8 fracture volumes ("few particle
//!   bridges"); the bridging time above is later: the first cross-section closed over the whole
//!   height. "Touching" is within 1 % of the radius, as for the bridge type.

use crate::case::Fracture;
use crate::particles::ParticleState;
use serde::{Deserialize, Serialize};

mod pressure;

pub use crate::case::SealingCriteria;
pub use pressure::{hydraulic_resistance, seal_bed_estimate, seal_losses, SEAL_LOSS_FRACTION};

/// How a bridge spans the aperture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BridgeType {
    None,
    Single,
    Dual,
    Multiple,
}

impl BridgeType {
    pub fn as_str(&self) -> &'static str {
        match self {
            BridgeType::None => "none",
            BridgeType::Single => "single",
            BridgeType::Dual => "dual",
            BridgeType::Multiple => "multiple",
        }
    }
}

/// The seal at one moment.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SealState {
    /// Immobile particles (inlet channel and fracture).
    pub immobile: usize,
    /// Immobile particles with centres inside the fracture, 0 <= x <= L (the time series'
    /// count, like its `particles_in_fracture`).
    pub immobile_in_fracture: usize,
    /// Closed slices.
    pub closed_slices: usize,
    /// Upstream and downstream ends of the sealing zone, m from the inlet (None: no zone).
    pub zone: Option<(f64, f64)>,
    /// Porosity of the sealing zone (NaN without one).
    pub porosity: f64,
    /// Bridge type in the most downstream closed slice.
    pub bridge: Option<BridgeType>,
    /// Particle bridges (single plus dual) in the fracture, and the largest x among them (the
    /// deepest bridge's middle, m from the inlet; None without one).
    pub particle_bridges: usize,
    pub deepest_bridge: Option<f64>,
    /// D10, D50 and D90 by volume of the particles with centres in the sealing zone (the
    /// porosity's particles), m (None without a zone).
    pub zone_percentiles: Option<[f64; 3]>,
    /// The mean diameter of the particles that form the particle bridges (each bridge's one
    /// or two), m (None without a bridge).
    pub bridge_diameter: Option<f64>,
    /// Each blend component's share of the zone's solid volume, by component index (empty
    /// without a zone).
    pub zone_component_shares: Vec<f64>,
}

/// Tracks immobility over time and evaluates the seal each sample.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct SealingMonitor {
    criteria: SealingCriteria,
    fracture: Fracture,
    inlet_velocity: f64,
    diameter: f64,
    slice_width: f64,
    x0: f64,
    n_slices: usize,
    /// Raster: pixels along z, and the pixel width target.
    nz_pix: usize,
    pixel: f64,
    band_pixels: usize,
    /// Time since which each particle id has been slow (NaN: not slow), indexed by id.
    slow_since: Vec<f64>,
    // Work arrays, kept between samples.
    immobile_now: Vec<bool>,
    /// (x, index) of immobile particles, sorted by x.
    by_x: Vec<(f64, usize)>,
    raster: Vec<bool>,
    /// The sizes in the seal over the injection ([`SealingMonitor::sizes`]).
    sizes: SealSizes,
}

/// What the seal is made of, by size: the summary's `seal_d10_m` ... and
/// `first_bridge_diameter_m`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SealSizes {
    /// D10, D50, D90 by volume of the zone's particles at the injection's last sample (None
    /// without a zone there).
    pub zone: Option<[f64; 3]>,
    /// The mean diameter of the particles of the particle bridges at the first sample with one.
    pub first_bridge_diameter: Option<f64>,
    /// Each component's share of the zone's solid volume at the injection's last sample, by
    /// component index (empty without a zone there).
    pub zone_component_shares: Vec<f64>,
    /// Set when the injection ends (a pressure test's samples change nothing here).
    pub frozen: bool,
}

impl SealingMonitor {
    pub fn new(
        criteria: SealingCriteria,
        fracture: &Fracture,
        inlet_velocity: f64,
        diameter: f64,
    ) -> Self {
        let slice_width = diameter;
        let x0 = -fracture.inlet_channel_length;
        let n_slices = ((fracture.length - x0) / slice_width).ceil().max(1.0) as usize;
        let pixel = diameter / 8.0;
        let nz_pix = (fracture.height / pixel).ceil() as usize;
        let band_pixels = ((2.0 * diameter / (fracture.height / nz_pix as f64)).round() as usize)
            .clamp(1, nz_pix);
        let ny_max = (fracture.inlet_width / pixel).ceil() as usize;
        SealingMonitor {
            criteria,
            fracture: fracture.clone(),
            inlet_velocity,
            diameter,
            slice_width,
            x0,
            n_slices,
            nz_pix,
            pixel,
            band_pixels,
            slow_since: Vec::new(),
            immobile_now: Vec::new(),
            by_x: Vec::new(),
            raster: vec![false; ny_max * nz_pix],
            sizes: SealSizes::default(),
        }
    }

    /// The seal's sizes over the injection's samples.
    pub fn sizes(&self) -> SealSizes {
        self.sizes.clone()
    }

    /// Keep the seal's sizes as they are from now on (the injection is over).
    pub fn freeze_sizes(&mut self) {
        self.sizes.frozen = true;
    }

    pub fn criteria(&self) -> &SealingCriteria {
        &self.criteria
    }

    /// The immobile flag of every particle at the last sample, in the order of the state it
    /// was given: the one definition of "immobile" (slow, held for the hold time).
    pub fn immobile(&self) -> &[bool] {
        &self.immobile_now
    }

    /// Aperture at x, with the straight channel upstream of the inlet.
    fn aperture(&self, x: f64) -> f64 {
        crate::geometry::aperture_along(&self.fracture, x)
    }

    /// Zone volume between x_a and x_b: the integral of aperture x height.
    fn zone_volume(&self, xa: f64, xb: f64) -> f64 {
        let f = &self.fracture;
        let channel = (xb.min(0.0) - xa.min(0.0)).max(0.0) * f.inlet_width;
        let (a, b) = (xa.max(0.0).min(f.length), xb.max(0.0).min(f.length));
        let wedge = (b - a).max(0.0) * 0.5 * (f.aperture(a) + f.aperture(b));
        (channel + wedge) * f.height
    }

    /// Update immobility at time `t` and evaluate the seal.
    pub fn sample(&mut self, t: f64, p: &ParticleState) -> SealState {
        let slow_speed = self.criteria.immobile_speed_fraction * self.inlet_velocity;
        let max_id = p.id.iter().copied().max().unwrap_or(0) as usize;
        if self.slow_since.len() <= max_id {
            self.slow_since.resize(max_id + 1, f64::NAN);
        }
        self.immobile_now.clear();
        self.by_x.clear();
        for n in 0..p.len() {
            let id = p.id[n] as usize;
            let slow = p.velocity[n].norm() < slow_speed;
            if !slow {
                self.slow_since[id] = f64::NAN;
            } else if self.slow_since[id].is_nan() {
                self.slow_since[id] = t;
            }
            let is_immobile = slow && t - self.slow_since[id] >= self.criteria.immobile_hold_time;
            self.immobile_now.push(is_immobile);
            if is_immobile {
                self.by_x.push((p.position[n].x, n));
            }
        }
        let immobile = self.by_x.len();
        let length = self.fracture.length;
        let immobile_in_fracture = self
            .by_x
            .iter()
            .filter(|(x, _)| (0.0..=length).contains(x))
            .count();
        self.by_x.sort_by(|a, b| a.0.total_cmp(&b.0));
        // The largest radius: how far a sphere reaches past its centre, for every search below.
        let r_max = p.radius.iter().copied().fold(0.0, f64::max);
        let (closed, first, last) = self.closed_slices(p, r_max);
        let mut state = SealState {
            immobile,
            immobile_in_fracture,
            closed_slices: closed,
            zone: None,
            porosity: f64::NAN,
            bridge: None,
            particle_bridges: 0,
            deepest_bridge: None,
            zone_percentiles: None,
            bridge_diameter: None,
            zone_component_shares: Vec::new(),
        };
        let bridges = self.particle_bridges(p, r_max);
        (state.particle_bridges, state.deepest_bridge) = (bridges.0, bridges.1);
        state.bridge_diameter = bridges.2;
        if let (Some(a), Some(b)) = (first, last) {
            let xa = self.x0 + a as f64 * self.slice_width;
            let xb = (self.x0 + (b + 1) as f64 * self.slice_width).min(self.fracture.length);
            // The zone's particles: their volume (the porosity) and diameters (the sizes).
            let (mut solid, mut in_zone) = (0.0, Vec::new());
            let mut by_component: Vec<f64> = Vec::new();
            for n in (0..p.len()).filter(|&n| (xa..xb).contains(&p.position[n].x)) {
                let v = crate::physics::sphere_volume(p.radius[n]);
                solid += v;
                in_zone.push(2.0 * p.radius[n]);
                let c = p.component_of(n) as usize;
                if by_component.len() <= c {
                    by_component.resize(c + 1, 0.0);
                }
                by_component[c] += v;
            }
            if solid > 0.0 {
                state.zone_component_shares = by_component.iter().map(|v| v / solid).collect();
            }
            state.zone_percentiles =
                crate::physics::size_distribution::volume_percentiles(&in_zone);
            state.zone = Some((xa, xb));
            state.porosity = 1.0 - solid / self.zone_volume(xa, xb);
            let most_downstream = xa + (b - a) as f64 * self.slice_width;
            state.bridge = Some(self.bridge_type(p, most_downstream, r_max));
        }
        if !self.sizes.frozen {
            self.sizes.zone = state.zone_percentiles;
            self.sizes
                .zone_component_shares
                .clone_from(&state.zone_component_shares);
            if self.sizes.first_bridge_diameter.is_none() {
                self.sizes.first_bridge_diameter = state.bridge_diameter;
            }
        }
        state
    }

    /// The closed slices counting every particle, moving or not, and the zone they span:
    /// the blockage alone, for a seal under a rising load (src/run/pressure_test.rs), whose
    /// particles creep faster than the immobility rule allows while they still close the
    /// fracture. Leaves the immobility state as it was; call it after [`SealingMonitor::sample`]
    /// (it reuses the sample's scratch).
    pub fn covered(&mut self, p: &ParticleState) -> (usize, Option<(f64, f64)>) {
        self.by_x.clear();
        self.by_x.extend((0..p.len()).map(|n| (p.position[n].x, n)));
        self.by_x.sort_by(|a, b| a.0.total_cmp(&b.0));
        let r_max = p.radius.iter().copied().fold(0.0, f64::max);
        let (closed, first, last) = self.closed_slices(p, r_max);
        let zone = first.zip(last).map(|(a, b)| {
            let xa = self.x0 + a as f64 * self.slice_width;
            let xb = (self.x0 + (b + 1) as f64 * self.slice_width).min(self.fracture.length);
            (xa, xb)
        });
        (closed, zone)
    }

    /// The closed slices of the particles in `by_x`: their count, the first and the last.
    fn closed_slices(
        &mut self,
        p: &ParticleState,
        r_max: f64,
    ) -> (usize, Option<usize>, Option<usize>) {
        let (mut closed, mut first, mut last) = (0, None, None);
        if !self.by_x.is_empty() {
            for s in 0..self.n_slices {
                let xa = self.x0 + s as f64 * self.slice_width;
                if self.slice_is_closed(p, xa, xa + self.slice_width, r_max) {
                    closed += 1;
                    first.get_or_insert(s);
                    last = Some(s);
                }
            }
        }
        (closed, first, last)
    }

    /// Rasterise the immobile particles reaching into [xa, xb) and test every z-band's coverage.
    fn slice_is_closed(&mut self, p: &ParticleState, xa: f64, xb: f64, r_max: f64) -> bool {
        let lo = self.by_x.partition_point(|e| e.0 < xa - r_max);
        let hi = self.by_x.partition_point(|e| e.0 < xb + r_max);
        if lo == hi {
            return false;
        }
        let w = self.aperture(0.5 * (xa + xb));
        let ny = ((w / self.pixel).ceil() as usize).max(1);
        let (hy, hz) = (w / ny as f64, self.fracture.height / self.nz_pix as f64);
        let raster = &mut self.raster[..ny * self.nz_pix];
        raster.iter_mut().for_each(|c| *c = false);
        for &(x, n) in &self.by_x[lo..hi] {
            let r = p.radius[n];
            let dx = if x < xa {
                xa - x
            } else if x > xb {
                x - xb
            } else {
                0.0
            };
            if dx >= r {
                continue;
            }
            let chord = (r * r - dx * dx).sqrt();
            let c = &p.position[n];
            let (y0, z0) = (c.y + 0.5 * w, c.z);
            let iz0 = ((z0 - chord) / hz).floor().max(0.0) as usize;
            let iz1 = (((z0 + chord) / hz).ceil() as usize).min(self.nz_pix);
            let iy0 = ((y0 - chord) / hy).floor().max(0.0) as usize;
            let iy1 = (((y0 + chord) / hy).ceil() as usize).min(ny);
            for iz in iz0..iz1 {
                let dz = (iz as f64 + 0.5) * hz - z0;
                for iy in iy0..iy1 {
                    let dy = (iy as f64 + 0.5) * hy - y0;
                    if dy * dy + dz * dz <= chord * chord {
                        raster[iz * ny + iy] = true;
                    }
                }
            }
        }
        raster.chunks(ny * self.band_pixels).all(|band| {
            band.iter().filter(|&&c| c).count() as f64
                >= self.criteria.closed_coverage * band.len() as f64
        })
    }

    /// Whether particle `n` touches the upper (+y) and the lower (-y) fracture face, within
    /// 1 % of its radius (contacts overlap slightly; gaps are numerical): the one test of the
    /// bridge type and of the particle bridges.
    fn touches_faces(&self, p: &ParticleState, n: usize) -> (bool, bool) {
        let x = &p.position[n];
        let reach = p.radius[n] + 0.01 * p.radius[n];
        let half = 0.5 * self.aperture(x.x);
        (half - x.y <= reach, x.y + half <= reach)
    }

    /// Whether immobile particles `i` and `j` touch each other (within 1 % of the radius).
    fn touching(p: &ParticleState, i: usize, j: usize) -> bool {
        let tol = 0.01 * p.radius[i].min(p.radius[j]);
        (p.position[i] - p.position[j]).norm() <= p.radius[i] + p.radius[j] + tol
    }

    /// Bridge type among the immobile particles of slice `s`.
    fn bridge_type(&self, p: &ParticleState, xa: f64, r_max: f64) -> BridgeType {
        let xb = xa + self.slice_width;
        let mut upper = Vec::new();
        let mut lower = Vec::new();
        for n in 0..p.len() {
            // The particles reaching into the slice, as in the raster.
            if !self.immobile_now[n] || !(xa - r_max..xb + r_max).contains(&p.position[n].x) {
                continue;
            }
            match self.touches_faces(p, n) {
                (true, true) => return BridgeType::Single,
                (true, false) => upper.push(n),
                (false, true) => lower.push(n),
                (false, false) => {}
            }
        }
        for &i in &upper {
            for &j in &lower {
                if Self::touching(p, i, j) {
                    return BridgeType::Dual;
                }
            }
        }
        BridgeType::Multiple
    }

    /// The particle bridges in the fracture (module docs) and the deepest one's x. The
    /// immobile particles are in `by_x`, sorted by x; the lower-face ones are binned by
    /// slice and searched by z, so a sample costs O(immobile) and not O(upper x lower).
    /// The particle bridges: their count, the deepest's x, and the mean diameter of their
    /// particles.
    fn particle_bridges(&self, p: &ParticleState, r_max: f64) -> (usize, Option<f64>, Option<f64>) {
        let length = self.fracture.length;
        let mut count = 0;
        let mut deepest: Option<f64> = None;
        // Diameters summed over the bridges' particles, and their number.
        let (mut d_sum, mut d_n) = (0.0, 0usize);
        let mut found = |x: f64, diameters: &[f64]| {
            count += 1;
            deepest = Some(deepest.map_or(x, |d: f64| d.max(x)));
            d_sum += diameters.iter().sum::<f64>();
            d_n += diameters.len();
        };
        let mut upper = Vec::new();
        // (slice, z, index) of the lower-face particles.
        let mut lower: Vec<(usize, f64, usize)> = Vec::new();
        for &(x, n) in &self.by_x {
            if !(0.0..=length).contains(&x) {
                continue;
            }
            match self.touches_faces(p, n) {
                (true, true) => found(x, &[2.0 * p.radius[n]]),
                (true, false) => upper.push(n),
                (false, true) => lower.push(((x / self.slice_width) as usize, p.position[n].z, n)),
                (false, false) => {}
            }
        }
        lower.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        // Two touching spheres are at most 2 r_max (plus the tolerance) apart in x and z:
        // the slices within that reach, and the z-window inside each.
        let reach = 2.0 * r_max * 1.01;
        let slices = (reach / self.slice_width).ceil() as usize;
        for &i in &upper {
            let (xi, zi) = (p.position[i].x, p.position[i].z);
            let s = (xi / self.slice_width) as usize;
            for t in s.saturating_sub(slices)..=s + slices {
                let lo = lower.partition_point(|e| (e.0, e.1) < (t, zi - reach));
                let hi = lower.partition_point(|e| (e.0, e.1) <= (t, zi + reach));
                for &(_, _, j) in &lower[lo..hi] {
                    if Self::touching(p, i, j) {
                        found(
                            0.5 * (xi + p.position[j].x),
                            &[2.0 * p.radius[i], 2.0 * p.radius[j]],
                        );
                    }
                }
            }
        }
        (count, deepest, (d_n > 0).then(|| d_sum / d_n as f64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    /// A packed plug of particles across the whole height at x in [30, 32] mm.
    fn plug(d: f64, f: &Fracture) -> Vec<Vec3> {
        let mut x = vec![];
        let mut xc = 0.030 + 0.5 * d;
        while xc < 0.032 {
            let w = f.aperture(xc);
            let mut z = 0.5 * d;
            while z < f.height {
                // ceil(w/d) particles spread from wall to wall.
                let across = (w / d).ceil() as usize;
                for m in 0..across {
                    let y = -0.5 * (w - d) + (w - d) * m as f64 / (across - 1).max(1) as f64;
                    x.push(Vec3::new(xc, y, z));
                }
                z += d;
            }
            xc += d;
        }
        x
    }

    /// The monitor's samples at t = 0 and `t1` of particles of diameter `d` at `x`, all moving
    /// (and spinning) at `v`, numbered from 0.
    fn sample_twice(f: &Fracture, d: f64, x: &[Vec3], v: Vec3, t1: f64) -> (SealState, SealState) {
        let id: Vec<u64> = (0..x.len() as u64).collect();
        let v = vec![v; x.len()];
        let r = vec![0.5 * d; x.len()];
        let st = ParticleState {
            component: &[],
            id: &id,
            position: x,
            velocity: &v,
            omega: &v,
            radius: &r,
        };
        let mut m = SealingMonitor::new(SealingCriteria::default(), f, 1.0, d);
        let s0 = m.sample(0.0, &st);
        (s0, m.sample(t1, &st))
    }

    #[test]
    fn a_resting_plug_is_a_closed_zone_after_the_hold_time() {
        let f = Fracture::default();
        let d = 0.33e-3;
        let x = plug(d, &f);
        let (s0, s1) = sample_twice(&f, d, &x, Vec3::zeros(), 3e-4);
        assert_eq!(s0.immobile, 0, "not immobile before the hold time");
        assert!(s0.zone.is_none());
        assert_eq!(s1.immobile, x.len());
        let (a, b) = s1.zone.expect("closed");
        assert!(a >= 0.029 && b <= 0.0335, "{a} {b}");
        assert!(s1.porosity > 0.2 && s1.porosity < 0.7, "{}", s1.porosity);
        // Three particles across w(31 mm) = 0.795 mm: no one or two of them span it.
        assert_eq!(s1.bridge, Some(BridgeType::Multiple));
    }

    #[test]
    fn moving_particles_never_seal() {
        let f = Fracture::default();
        let d = 0.33e-3;
        let x = plug(d, &f);
        let (_, s) = sample_twice(&f, d, &x, Vec3::new(0.5, 0.0, 0.0), 1e-3);
        assert_eq!(s.immobile, 0);
        assert!(s.zone.is_none());
    }

    /// Columns of particles at rest at `x0`, `x0 + d` and `x0 + 2d`, each built by `row(x, w)`.
    fn columns(x0: f64, d: f64, f: &Fracture, row: impl Fn(f64, f64) -> Vec<f64>) -> SealState {
        let mut x = vec![];
        for c in 0..3 {
            let xc = x0 + c as f64 * d;
            let mut z = 0.5 * d;
            while z < f.height {
                for y in row(xc, f.aperture(xc)) {
                    x.push(Vec3::new(xc, y, z));
                }
                z += d;
            }
        }
        sample_twice(f, d, &x, Vec3::zeros(), 1.0).1
    }

    #[test]
    fn two_touching_particles_across_are_a_dual_bridge() {
        let f = Fracture::default();
        let d = 0.33e-3;
        // Near x = 51.5 mm the aperture is 2 d: one particle on each face, touching.
        let s = columns(0.0515, d, &f, |_, w| {
            vec![-0.5 * w + 0.5 * d, 0.5 * w - 0.5 * d]
        });
        assert!(s.zone.is_some());
        assert_eq!(s.bridge, Some(BridgeType::Dual));
        // Each pair of each column is one particle bridge; the deepest is the third column.
        let per_column = (f.height / d).ceil() as usize;
        assert_eq!(s.particle_bridges, 3 * per_column);
        assert!((s.deepest_bridge.unwrap() - (0.0515 + 2.0 * d)).abs() < 1e-12);
    }

    #[test]
    fn a_plug_three_across_has_no_particle_bridges() {
        let f = Fracture::default();
        let d = 0.33e-3;
        let (_, s) = sample_twice(&f, d, &plug(d, &f), Vec3::zeros(), 3e-4);
        assert!(s.zone.is_some());
        assert_eq!((s.particle_bridges, s.deepest_bridge), (0, None));
    }

    #[test]
    fn particle_bridges_match_a_count_over_every_pair() {
        // Random resting particles near x = 51.5 mm (aperture 2 d), many on a face: the binned
        // search against the plain O(n^2) count, with its own touching tests.
        let f = Fracture::default();
        let d = 0.33e-3;
        let r = 0.5 * d;
        let mut seed = 12345u64;
        let mut uniform = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut x = vec![];
        for _ in 0..3000 {
            let xc = 0.049 + 0.006 * uniform();
            let half = 0.5 * f.aperture(xc);
            let y = match (uniform() * 3.0) as usize {
                0 => half - r,
                1 => -half + r,
                _ => (2.0 * uniform() - 1.0) * (half - r),
            };
            x.push(Vec3::new(xc, y, r + (f.height - d) * uniform()));
        }
        let (_, s) = sample_twice(&f, d, &x, Vec3::zeros(), 1.0);
        let reach = r * 1.01;
        let faces = |p: &Vec3| {
            let half = 0.5 * f.aperture(p.x);
            (half - p.y <= reach, p.y + half <= reach)
        };
        let mut count = 0;
        let mut deepest = f64::NEG_INFINITY;
        for p in &x {
            let (up, low) = faces(p);
            if up && low {
                count += 1;
                deepest = deepest.max(p.x);
            }
            if !up || low {
                continue;
            }
            for q in &x {
                let (u, l) = faces(q);
                if l && !u && (p - q).norm() <= 2.0 * r + 0.01 * r {
                    count += 1;
                    deepest = deepest.max(0.5 * (p.x + q.x));
                }
            }
        }
        assert!(count > 50, "the test makes bridges: {count}");
        assert_eq!(s.particle_bridges, count);
        assert!((s.deepest_bridge.unwrap() - deepest).abs() < 1e-15);
    }

    #[test]
    fn one_wide_particle_is_a_single_bridge() {
        let f = Fracture::default();
        // At x = 80 mm the aperture is 0.472 mm; a 0.48 mm sphere touches both faces.
        let d = 0.48e-3;
        let mut x = vec![];
        let mut z = 0.5 * d;
        while z < f.height {
            x.push(Vec3::new(0.0805, 0.0, z));
            x.push(Vec3::new(0.0805 + d, 0.0, z));
            z += d;
        }
        let (_, s) = sample_twice(&f, d, &x, Vec3::zeros(), 1.0);
        assert!(s.zone.is_some());
        assert_eq!(s.bridge, Some(BridgeType::Single));
    }
}
