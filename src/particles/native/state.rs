//! The particle arrays of the native DEM: one `Vec` per quantity (structure of arrays), so the
//! kernels stream through memory and a re-sort is a gather per array.

use crate::Vec3;

/// "No index": a particle inserted since the last neighbour build has no entry in the old list.
pub(crate) const NONE: u32 = u32::MAX;

/// Per-particle state. Every array has the same length `n` except `wall_shear` (`n * n_walls`).
#[derive(Debug, Default, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct Particles {
    pub id: Vec<u64>,
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    pub omega: Vec<Vec3>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// 1 / I with I = 2/5 m r^2 (solid sphere).
    pub inv_inertia: Vec<f64>,
    /// Contact and wall force from the last force pass, N.
    pub force: Vec<Vec3>,
    /// Contact and wall torque from the last force pass, N m.
    pub torque: Vec<Vec3>,
    /// Coupling: drag coefficient K, kg/s.
    pub drag_k: Vec<f64>,
    /// Coupling: fluid velocity u at the particle, m/s.
    pub fluid_u: Vec<Vec3>,
    /// Coupling: explicit force held over the sub-steps, N.
    pub f_ext: Vec<Vec3>,
    /// Position at the last neighbour build (for the skin criterion).
    pub x_ref: Vec<Vec3>,
    /// This particle's index in the numbering the current neighbour list uses, or [`NONE`].
    pub list_index: Vec<u32>,
    /// Tangential history of each particle-wall pair, `n_walls` per particle.
    pub wall_shear: Vec<Vec3>,
    pub n_walls: usize,
    /// Sleep state (sleep.rs): [`AWAKE`], [`DROWSY`] or [`FROZEN`].
    pub sleep: Vec<u8>,
    /// How long the particle has been calm, s (awake particles).
    pub calm_s: Vec<f64>,
    /// At sleep: the contact force at rest, N; the sum of its contacts' force magnitudes, N
    /// (its contact-force scale); its touching contacts; the fluid's force on it at rest, N.
    pub sleep_force: Vec<Vec3>,
    pub sleep_scale: Vec<f64>,
    pub sleep_contacts: Vec<u32>,
    pub sleep_fluid: Vec<Vec3>,
    /// At sleep: what its contacts left of their Coulomb limit at the least
    /// (`sleep::coulomb_margin`), which narrows a near-limit sleeper's wake tolerances.
    pub sleep_margin: Vec<f64>,
    /// Neighbour-list pairs of the particle at the last build (a changed pair set wakes it).
    pub pairs_at_build: Vec<u32>,
    /// The blend component (material) of the particle: its index in the contact laws.
    #[serde(default)]
    pub component: Vec<u8>,
}

/// Sleep states: moving; asleep but its pairs not yet evaluated at rest (the next sub-step
/// does it); asleep with its pairs evaluated at rest, so a pair of two frozen particles is
/// skipped exactly.
pub(crate) const AWAKE: u8 = 0;
pub(crate) const DROWSY: u8 = 1;
pub(crate) const FROZEN: u8 = 2;

/// Scratch buffers for permuting the arrays without allocating once they have grown.
#[derive(Debug, Default, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct Scratch {
    v3: Vec<Vec3>,
    f: Vec<f64>,
    u64s: Vec<u64>,
    u32s: Vec<u32>,
    u8s: Vec<u8>,
}

fn gather<T: Copy>(a: &mut Vec<T>, tmp: &mut Vec<T>, order: &[u32]) {
    tmp.clear();
    tmp.extend(order.iter().map(|&o| a[o as usize]));
    std::mem::swap(a, tmp);
}

impl Particles {
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// Append one particle at rest force-wise, with no coupling and no history.
    #[allow(clippy::too_many_arguments)]
    pub fn push(&mut self, id: u64, x: Vec3, v: Vec3, radius: f64, density: f64, component: u8) {
        let m = crate::physics::sphere_mass(density, radius);
        self.id.push(id);
        self.component.push(component);
        self.x.push(x);
        self.v.push(v);
        self.omega.push(Vec3::zeros());
        self.radius.push(radius);
        self.mass.push(m);
        self.inv_mass.push(1.0 / m);
        self.inv_inertia.push(1.0 / (0.4 * m * radius * radius));
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        self.drag_k.push(0.0);
        self.fluid_u.push(Vec3::zeros());
        self.f_ext.push(Vec3::zeros());
        self.x_ref.push(x);
        self.list_index.push(NONE);
        self.wall_shear
            .extend(std::iter::repeat_n(Vec3::zeros(), self.n_walls));
        self.sleep.push(AWAKE);
        self.calm_s.push(0.0);
        self.sleep_force.push(Vec3::zeros());
        self.sleep_scale.push(0.0);
        self.sleep_contacts.push(0);
        self.sleep_fluid.push(Vec3::zeros());
        self.sleep_margin.push(1.0);
        self.pairs_at_build.push(0);
    }

    /// The per-particle `Vec3` arrays (all but `wall_shear`, which holds `n_walls` a particle).
    fn vec3_arrays(&mut self) -> [&mut Vec<Vec3>; 10] {
        [
            &mut self.sleep_force,
            &mut self.sleep_fluid,
            &mut self.x,
            &mut self.v,
            &mut self.omega,
            &mut self.force,
            &mut self.torque,
            &mut self.fluid_u,
            &mut self.f_ext,
            &mut self.x_ref,
        ]
    }

    /// The per-particle `f64` arrays.
    fn f64_arrays(&mut self) -> [&mut Vec<f64>; 8] {
        [
            &mut self.calm_s,
            &mut self.sleep_scale,
            &mut self.sleep_margin,
            &mut self.radius,
            &mut self.mass,
            &mut self.inv_mass,
            &mut self.inv_inertia,
            &mut self.drag_k,
        ]
    }

    /// The per-particle `u32` arrays.
    fn u32_arrays(&mut self) -> [&mut Vec<u32>; 3] {
        [
            &mut self.list_index,
            &mut self.sleep_contacts,
            &mut self.pairs_at_build,
        ]
    }

    /// Reserve room for `extra` more particles in every array.
    pub fn reserve(&mut self, extra: usize) {
        self.id.reserve(extra);
        self.sleep.reserve(extra);
        self.component.reserve(extra);
        for a in self.vec3_arrays() {
            a.reserve(extra);
        }
        for a in self.f64_arrays() {
            a.reserve(extra);
        }
        for a in self.u32_arrays() {
            a.reserve(extra);
        }
        self.wall_shear.reserve(extra * self.n_walls);
    }

    /// Keep the particles where `keep[i]`, in their order.
    pub fn retain(&mut self, keep: &[bool]) {
        fn r<T: Copy>(a: &mut Vec<T>, keep: &[bool]) {
            let mut k = 0;
            for i in 0..a.len() {
                if keep[i] {
                    a[k] = a[i];
                    k += 1;
                }
            }
            a.truncate(k);
        }
        r(&mut self.id, keep);
        for a in self.vec3_arrays() {
            r(a, keep);
        }
        for a in self.f64_arrays() {
            r(a, keep);
        }
        for a in self.u32_arrays() {
            r(a, keep);
        }
        r(&mut self.sleep, keep);
        r(&mut self.component, keep);
        let nw = self.n_walls;
        let mut k = 0;
        for (i, &kp) in keep.iter().enumerate() {
            if kp {
                for w in 0..nw {
                    self.wall_shear[k * nw + w] = self.wall_shear[i * nw + w];
                }
                k += 1;
            }
        }
        self.wall_shear.truncate(k * nw);
    }

    /// Reorder every array: the new particle `i` is the old particle `order[i]`.
    pub fn permute(&mut self, order: &[u32], s: &mut Scratch) {
        gather(&mut self.id, &mut s.u64s, order);
        for a in self.vec3_arrays() {
            gather(a, &mut s.v3, order);
        }
        for a in self.f64_arrays() {
            gather(a, &mut s.f, order);
        }
        for a in self.u32_arrays() {
            gather(a, &mut s.u32s, order);
        }
        gather(&mut self.sleep, &mut s.u8s, order);
        gather(&mut self.component, &mut s.u8s, order);
        let nw = self.n_walls;
        s.v3.clear();
        for &o in order {
            let o = o as usize;
            s.v3.extend_from_slice(&self.wall_shear[o * nw..(o + 1) * nw]);
        }
        std::mem::swap(&mut self.wall_shear, &mut s.v3);
    }

    /// Bytes held by the arrays (capacity, not length).
    pub fn bytes(&self) -> usize {
        use std::mem::size_of;
        let v3 = size_of::<Vec3>();
        self.id.capacity() * 8
            + (self.x.capacity()
                + self.v.capacity()
                + self.omega.capacity()
                + self.force.capacity()
                + self.torque.capacity()
                + self.fluid_u.capacity()
                + self.f_ext.capacity()
                + self.x_ref.capacity()
                + self.sleep_force.capacity()
                + self.sleep_fluid.capacity()
                + self.wall_shear.capacity())
                * v3
            + (self.radius.capacity()
                + self.mass.capacity()
                + self.inv_mass.capacity()
                + self.inv_inertia.capacity()
                + self.drag_k.capacity()
                + self.calm_s.capacity()
                + self.sleep_scale.capacity()
                + self.sleep_margin.capacity())
                * 8
            + (self.list_index.capacity()
                + self.sleep_contacts.capacity()
                + self.pairs_at_build.capacity())
                * 4
            + self.sleep.capacity()
            + self.component.capacity()
    }
}
