//! Particle insertion and removal, owned by the coupler for every backend pair (DESIGN.md
//! section 2).
//!
//! Decisions:
//! - **The inlet channel is DEM-only.** It is the straight channel x in [-L_c, 0] upstream of
//!   the fracture entrance (`fracture.inlet_channel_length`), of aperture W_fi and the fracture's
//!   height; its side walls come from `geometry::walls::wedge_walls`. It is not part of the fluid
//!   mesh: the fluid mesh starts at x = 0 with the inlet patch. A particle in the channel feels
//!   the Di Felice drag towards the inlet's interstitial velocity at the eps of the nearest
//!   first-column cell (see `coupling::exchange`). The part of a particle that straddles x = 0
//!   counts in the mesh only where it lies inside (the void-fraction docs), so particles as wide
//!   as the inlet that jam at the entrance close the first cells and seal "outside the inlet".
//! - **Rate.** The coupler schedules c / (1 - c) x Q_in x dt / V_p particles per coupling step,
//!   Q_in being the fluid backend's reported inlet flow of that step (eps U A, so the flow falls as
//!   a seal closes the inlet). `scheduled` accumulates that count; floor(scheduled) - created
//!   are queued; so created + queued = floor(scheduled), within one particle of scheduled.
//! - **Where.** Queued particles are placed, a few per step, at random positions in an insertion
//!   zone at the upstream end of the channel: x in [-L_c + r, -L_c + r + min(2 d, L_c - d)],
//!   |y| <= W_fi / 2 - r, z in [r, H - r], with the velocity the inlet's. A position must not
//!   overlap any particle (present or placed this step) nor the channel walls; each queued
//!   particle gets `attempts` tries (from a ChaCha8 RNG seeded with `injection.seed`), and the
//!   ones that find no room stay queued for the next step. A channel shorter than d shrinks
//!   the zone to the point x = r - L_c: the particle then straddles (or, with L_c = 0, sits
//!   just inside) the inlet, and its insertion is a small volume source in the first column.
//! - **Removal.** A particle wholly past the outlet (x > x_out + r) is removed and counted in
//!   `removed`. A particle with a non-finite position or more than one diameter outside the
//!   box of the mesh plus the channel is removed and counted in `lost` (a DEM failure to report).
//! - Ids start at 0 and increase by one per created particle; they are never reused.

use crate::particles::{NewParticle, ParticleState};
use crate::physics::size_distribution::SizeDistribution;
use crate::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Geometry and stream of an insertion.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InsertionSettings {
    /// Inlet channel length L_c, m (the channel is x in [-L_c, 0]).
    pub channel_length: f64,
    /// Channel aperture (the inlet width W_fi), m; the channel is |y| <= W_fi / 2.
    pub channel_width: f64,
    /// Channel and fracture height, m (z in [0, H]).
    pub height: f64,
    /// x of the outlet, m.
    pub outlet_x: f64,
    /// Particle radius, m: of every particle in a monodisperse stream, the largest of a
    /// blend's (what the zone and the bounds make room for).
    pub radius: f64,
    /// Particle volume concentration c of the slurry.
    pub concentration: f64,
    /// Velocity of a new particle (the inlet's interstitial velocity), m/s.
    pub velocity: Vec3,
    pub seed: u64,
    /// Placement tries per queued particle and step.
    pub attempts: usize,
    /// Whether particles are inserted at all (the mesh has an inlet and c > 0).
    pub enabled: bool,
    /// The box particles may occupy (the mesh's bounding box, with the channel): a particle
    /// more than one diameter outside it is lost.
    pub bounds_lo: Vec3,
    pub bounds_hi: Vec3,
}

/// Insertion and removal state with its counters and buffers.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Insertion {
    pub settings: InsertionSettings,
    rng: ChaCha8Rng,
    /// Particles scheduled so far (fractional).
    pub scheduled: f64,
    /// Particles created so far.
    pub created: u64,
    /// Particles removed past the outlet so far.
    pub removed: u64,
    /// Volume of the particles removed past the outlet, m3.
    pub removed_volume: f64,
    /// Particles removed as lost (non-finite or escaped).
    pub lost: u64,
    next_id: u64,
    /// A blend's size distribution (None: every particle of `settings.radius`), and the radius
    /// drawn for the particle at the head of the queue: drawn once and kept until it is
    /// placed, so a large particle that finds no room is not traded for a small one (which
    /// would shift the injected volume towards the fines).
    sizes: Option<SizeDistribution>,
    next_radius: Option<f64>,
    /// The component drawn with `next_radius` (a blend of several components).
    #[serde(default)]
    next_component: u8,
    /// A blend's created diameters, m, in creation order (empty for one size): the
    /// injected D10, D50 and D90.
    injected_diameters: Vec<f64>,
    /// Particles to create this step (buffer).
    pub new_particles: Vec<NewParticle>,
    /// Ids to remove this step (buffer).
    pub remove_ids: Vec<u64>,
    /// Scratch: the particles near the zone, with their radii.
    #[serde(skip)]
    near: Vec<(Vec3, f64)>,
}

impl Insertion {
    pub fn new(settings: InsertionSettings) -> Self {
        Insertion {
            settings,
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
            scheduled: 0.0,
            created: 0,
            removed: 0,
            removed_volume: 0.0,
            lost: 0,
            next_id: 0,
            sizes: None,
            next_radius: None,
            next_component: 0,
            injected_diameters: Vec::new(),
            new_particles: Vec::new(),
            remove_ids: Vec::new(),
            near: Vec::new(),
        }
    }

    /// An insertion of a blend: each particle's diameter drawn from `sizes` (by count, so
    /// that each size gets its volume fraction), the rate counted in the mean particle
    /// volume. A monodisperse distribution is [`Insertion::new`].
    pub fn with_sizes(settings: InsertionSettings, sizes: SizeDistribution) -> Self {
        let mut ins = Insertion::new(settings);
        if !sizes.is_monodisperse() {
            ins.sizes = Some(sizes);
        }
        ins
    }

    /// D10, D50 and D90 by volume of the particles created so far, m (None before the
    /// first).
    pub fn injected_percentiles(&self) -> Option<[f64; 3]> {
        match self.sizes {
            None => (self.created > 0).then_some([2.0 * self.settings.radius; 3]),
            Some(_) => {
                crate::physics::size_distribution::volume_percentiles(&self.injected_diameters)
            }
        }
    }

    /// Particles due but not yet created: floor(scheduled) - created.
    pub fn queued(&self) -> u64 {
        (self.scheduled.floor() as u64).saturating_sub(self.created)
    }

    /// Volume of one particle, m3 (of a blend: the mean by count).
    pub fn particle_volume(&self) -> f64 {
        match &self.sizes {
            None => crate::physics::sphere_volume(self.settings.radius),
            Some(sizes) => sizes.mean_particle_volume(),
        }
    }

    /// Add the particles that `fluid_inflow` (m3/s) over `dt` carries.
    pub fn schedule(&mut self, fluid_inflow: f64, dt: f64) {
        let s = &self.settings;
        if !s.enabled || s.concentration <= 0.0 {
            return;
        }
        let c = s.concentration;
        self.scheduled += c / (1.0 - c) * fluid_inflow.max(0.0) * dt / self.particle_volume();
    }

    /// The insertion zone's x range.
    pub fn zone(&self) -> (f64, f64) {
        let s = &self.settings;
        let d = 2.0 * s.radius;
        let lo = -s.channel_length + s.radius;
        (lo, lo + (2.0 * d).min(s.channel_length - d).max(0.0))
    }

    /// Plan the removals (into `remove_ids`) from the state after the DEM sub-steps.
    pub fn plan_removals(&mut self, state: &ParticleState) {
        let s = self.settings;
        let d = 2.0 * s.radius;
        self.remove_ids.clear();
        for p in 0..state.len() {
            let x = state.position[p];
            let r = state.radius[p];
            if x.x > s.outlet_x + r && x.iter().all(|v| v.is_finite()) {
                self.remove_ids.push(state.id[p]);
                self.removed += 1;
                self.removed_volume += crate::physics::sphere_volume_stepwise(r);
            } else if !x.iter().all(|v| v.is_finite())
                || (0..3).any(|a| x[a] < s.bounds_lo[a] - d || x[a] > s.bounds_hi[a] + d)
            {
                self.remove_ids.push(state.id[p]);
                self.lost += 1;
            }
        }
    }

    /// Plan the insertions (into `new_particles`) given the state after the removals are
    /// applied (removed ids are ignored here as they sit past the outlet, far from the zone).
    pub fn plan_insertions(&mut self, state: &ParticleState) {
        self.new_particles.clear();
        let due = self.queued();
        if due == 0 {
            return;
        }
        let s = self.settings;
        let blend = self.sizes.is_some();
        // The zone makes room for the largest particle; y and z for each particle's own.
        let (x_lo, x_hi) = self.zone();
        let r_max = s.radius;
        // Candidates for overlap: particles near the zone, collected once per step.
        self.near.clear();
        for p in 0..state.len() {
            let x = state.position[p];
            // Monodisperse stream: other particles of the near list may differ in radius
            // only if a backend changed them (a text dump's last digit); use this stream's
            // radius for both. A blend uses each particle's own.
            let rq = if blend { state.radius[p] } else { r_max };
            let reach = r_max + state.radius[p];
            if x.x > x_lo - reach && x.x < x_hi + reach {
                self.near.push((x, rq));
            }
        }
        for _ in 0..due {
            let r = match (&self.sizes, self.next_radius) {
                (None, _) => r_max,
                (Some(_), Some(r)) => r,
                (Some(sizes), None) => {
                    let (part, d) = sizes.sample_part(&mut self.rng);
                    self.next_component = part as u8;
                    *self.next_radius.insert(0.5 * d)
                }
            };
            let half_y = (0.5 * s.channel_width - r).max(0.0);
            let (z_lo, z_hi) = (r, (s.height - r).max(r));
            let mut placed = None;
            for _ in 0..s.attempts {
                let cand = Vec3::new(
                    if x_hi > x_lo {
                        self.rng.gen_range(x_lo..x_hi)
                    } else {
                        x_lo
                    },
                    if half_y > 0.0 {
                        self.rng.gen_range(-half_y..half_y)
                    } else {
                        0.0
                    },
                    if z_hi > z_lo {
                        self.rng.gen_range(z_lo..z_hi)
                    } else {
                        z_lo
                    },
                );
                if self.near.iter().all(|(q, rq)| {
                    let reach = r + rq;
                    (q - cand).norm_squared() >= reach * reach
                }) {
                    placed = Some(cand);
                    break;
                }
            }
            let Some(pos) = placed else {
                // No room: the rest stay queued (a blend's drawn radius with them).
                break;
            };
            self.next_radius = None;
            if blend {
                self.injected_diameters.push(2.0 * r);
            }
            self.near.push((pos, r));
            self.new_particles.push(NewParticle {
                component: self.next_component,
                id: self.next_id,
                position: pos,
                velocity: s.velocity,
                radius: r,
            });
            self.next_id += 1;
            self.created += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> InsertionSettings {
        InsertionSettings {
            channel_length: 2e-3,
            channel_width: 1e-3,
            height: 25.4e-3,
            outlet_x: 0.1,
            radius: 0.165e-3,
            concentration: 0.1,
            velocity: Vec3::new(1.0, 0.0, 0.0),
            seed: 7,
            attempts: 30,
            enabled: true,
            bounds_lo: Vec3::new(-2e-3, -0.5e-3, 0.0),
            bounds_hi: Vec3::new(0.1, 0.5e-3, 25.4e-3),
        }
    }

    fn empty<'a>() -> ParticleState<'a> {
        ParticleState {
            component: &[],
            id: &[],
            position: &[],
            velocity: &[],
            omega: &[],
            radius: &[],
        }
    }

    #[test]
    fn schedule_follows_the_inflow() {
        let mut ins = Insertion::new(settings());
        // Baseline: Q = 2.54e-5 m3/s, V_p = 1.8817e-11 m3, c/(1-c) = 1/9:
        // 1.5e5 particles/s, 1.4998 per 1e-5 s step.
        ins.schedule(2.54e-5, 1e-5);
        let vp = crate::physics::sphere_volume(0.165e-3);
        assert!((ins.scheduled - 2.54e-5 * 1e-5 / 9.0 / vp).abs() < 1e-12);
        assert!((ins.scheduled - 1.4998).abs() < 1e-3, "{}", ins.scheduled);
        assert_eq!(ins.queued(), 1);
        ins.plan_insertions(&empty());
        assert_eq!(ins.new_particles.len(), 1);
        assert_eq!(ins.queued(), 0);
    }

    #[test]
    fn no_room_queues_and_counts() {
        let mut s = settings();
        // A channel exactly one particle wide and tall: the zone holds few particles.
        s.channel_width = 2.0 * s.radius;
        s.height = 2.0 * s.radius;
        let mut ins = Insertion::new(s);
        ins.schedule(94.5 * ins.particle_volume() / 1e-5, 1e-5); // 10.5 due
        assert_eq!(ins.queued(), 10);
        ins.plan_insertions(&empty());
        let made = ins.new_particles.len() as u64;
        assert!((1..10).contains(&made), "{made}");
        assert_eq!(ins.created + ins.queued(), ins.scheduled.floor() as u64);
        // Placed ones do not overlap and lie in the zone, inside the channel.
        let (lo, hi) = ins.zone();
        for (a, pa) in ins.new_particles.iter().enumerate() {
            assert!(pa.position.x >= lo && pa.position.x <= hi);
            for pb in &ins.new_particles[..a] {
                assert!((pa.position - pb.position).norm() >= 2.0 * s.radius * (1.0 - 1e-12));
            }
        }
        // Ids unique and increasing.
        assert!(ins.new_particles.windows(2).all(|w| w[1].id == w[0].id + 1));
    }

    #[test]
    fn removal_past_the_outlet() {
        let mut ins = Insertion::new(settings());
        let id = [3u64, 4, 5];
        let pos = [
            Vec3::new(0.1 + 0.2e-3, 0.0, 0.01),
            Vec3::new(0.1 + 0.1e-3, 0.0, 0.01),
            Vec3::new(f64::NAN, 0.0, 0.01),
        ];
        let v = [Vec3::zeros(); 3];
        let rad = [0.165e-3; 3];
        let st = ParticleState {
            component: &[],
            id: &id,
            position: &pos,
            velocity: &v,
            omega: &v,
            radius: &rad,
        };
        ins.plan_removals(&st);
        assert_eq!(ins.remove_ids, vec![3, 5]);
        assert_eq!((ins.removed, ins.lost), (1, 1));
    }
}
