//! Cell lists and Verlet neighbour lists with a skin.
//!
//! Decisions:
//! - The list is *half*: each pair within r_i + r_j + skin is stored once, under its lower
//!   index i (`j[k] > i` for k in `start[i]..start[i+1]`), so the contact pass computes each
//!   contact once. Its results go to a per-pair buffer (contact.rs), and every particle then
//!   gathers its contacts in a fixed order, the *gather list* (`gather_start`, `gather`): for
//!   particle i, every pair it belongs to, in the order a full list would hold them (the cell
//!   scan below), each entry the pair index with [`SECOND`] set where i is the pair's upper
//!   index. So the sums do not depend on the thread count, and they are the sums the full
//!   list formed before (each particle's own side of a contact is an exact mirror of the
//!   other: contact.rs).
//! - The tangential history lives beside the pair (`shear[k]`), seen from the lower index.
//! - The grid spans the particles' bounding box (recomputed at each build, so particles that
//!   leave the walls cannot blow it up), with cells at least 2 r_max + skin wide and at most
//!   about 2 n + 64 cells in all.
//! - At each build the particles are re-sorted by cell (counting sort), so neighbours sit close
//!   in memory. The histories of surviving pairs are carried from the old list to the new one
//!   through each particle's index in the old numbering (`Particles::list_index`).
//! - The build is serial: at the skin used here it runs every few hundred steps and costs about
//!   as much as one or two force passes.

use super::state::{Particles, Scratch, NONE};
use crate::geometry::Plane;
use crate::Vec3;

/// Bit of a gather entry: this particle is the pair's upper index (its force is minus the
/// pair's).
pub(crate) const SECOND: u32 = 1 << 31;

#[derive(Debug, Default, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct NeighbourList {
    /// Pairs of lower index i are `start[i]..start[i+1]`; `j[k]` is the upper index.
    pub start: Vec<u32>,
    pub j: Vec<u32>,
    /// Tangential history of pair k, seen from its lower index.
    pub shear: Vec<Vec3>,
    /// Contacts of particle i, in full-list order, are `gather[gather_start[i]..gather_start[i+1]]`.
    pub gather_start: Vec<u32>,
    pub gather: Vec<u32>,
    /// The lowest index particle i shares a pair with (i itself if none lower): the pairs that
    /// read i's state are those of `low[i]..=i`.
    pub low: Vec<u32>,
    /// Per particle, bit w set when wall w lies within r + skin (the walls to test).
    pub wall_mask: Vec<u8>,
    /// Per particle, 1 where the last build changed its pair set (a pair gained or lost):
    /// what wakes a sleeping particle at a build (sleep.rs).
    #[serde(skip)]
    pub changed: Vec<u8>,
    // The previous list while a build carries its histories over, and the cell grid: scratch,
    // not state (a checkpoint leaves them out).
    #[serde(skip)]
    old_start: Vec<u32>,
    #[serde(skip)]
    old_j: Vec<u32>,
    #[serde(skip)]
    old_shear: Vec<Vec3>,
    #[serde(skip)]
    cell_of: Vec<u32>,
    #[serde(skip)]
    cell_start: Vec<u32>,
    #[serde(skip)]
    order: Vec<u32>,
    #[serde(skip)]
    scratch: Scratch,
    /// Builds so far.
    pub builds: u64,
}

impl NeighbourList {
    /// Rebuild the list for the current positions, re-sorting `p` by cell.
    /// Fails (naming the particle id) when a position is not finite.
    pub fn build(&mut self, p: &mut Particles, skin: f64, walls: &[Plane]) -> anyhow::Result<()> {
        let n = p.len();
        if let Some(i) = p.x.iter().position(|x| !x.iter().all(|c| c.is_finite())) {
            anyhow::bail!(
                "particle {} has a non-finite position {:?} (DEM step too large for the contact stiffness?)",
                p.id[i],
                p.x[i]
            );
        }
        self.builds += 1;
        // Swap the current list into the "old" slot; its indices are the list_index numbering.
        std::mem::swap(&mut self.start, &mut self.old_start);
        std::mem::swap(&mut self.j, &mut self.old_j);
        std::mem::swap(&mut self.shear, &mut self.old_shear);
        self.start.clear();
        self.j.clear();
        self.shear.clear();
        self.gather_start.clear();
        self.gather.clear();
        self.low.clear();
        self.wall_mask.clear();
        self.changed.clear();
        self.changed.resize(n, 0);
        if n == 0 {
            self.start.push(0);
            self.gather_start.push(0);
            return Ok(());
        }

        // Grid over the bounding box.
        let mut lo = p.x[0];
        let mut hi = p.x[0];
        let mut r_max: f64 = 0.0;
        for (x, &r) in p.x.iter().zip(&p.radius) {
            lo = lo.inf(x);
            hi = hi.sup(x);
            r_max = r_max.max(r);
        }
        let mut h = 2.0 * r_max + skin;
        let ext = hi - lo;
        let dims = |h: f64| -> [usize; 3] {
            [0, 1, 2].map(|k| ((ext[k] / h).floor() as usize).saturating_add(1))
        };
        let mut d = dims(h);
        let limit = 2 * n + 64;
        while d[0].saturating_mul(d[1]).saturating_mul(d[2]) > limit {
            h *= 1.26;
            d = dims(h);
        }
        let inv_h = 1.0 / h;
        let n_cells = d[0] * d[1] * d[2];
        let cell_coords = |x: &Vec3| -> [usize; 3] {
            [0, 1, 2].map(|k| (((x[k] - lo[k]) * inv_h) as usize).min(d[k] - 1))
        };

        // Counting sort by cell.
        self.cell_of.clear();
        self.cell_of.extend(p.x.iter().map(|x| {
            let c = cell_coords(x);
            (c[0] + d[0] * (c[1] + d[1] * c[2])) as u32
        }));
        self.cell_start.clear();
        self.cell_start.resize(n_cells + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.order.clear();
        self.order.resize(n, 0);
        {
            // Fill using cell_start as running cursors, then restore.
            for (i, &c) in self.cell_of.iter().enumerate() {
                let slot = &mut self.cell_start[c as usize];
                self.order[*slot as usize] = i as u32;
                *slot += 1;
            }
            for c in (1..=n_cells).rev() {
                self.cell_start[c] = self.cell_start[c - 1];
            }
            self.cell_start[0] = 0;
        }
        p.permute(&self.order, &mut self.scratch);
        // After the permutation particle i lies in cell sorted order; recompute cell_of.
        for (i, x) in p.x.iter().enumerate() {
            let c = cell_coords(x);
            self.cell_of[i] = (c[0] + d[0] * (c[1] + d[1] * c[2])) as u32;
        }

        // Neighbour search over the 27 surrounding cells, in the order a full list holds them.
        // A pair is stored when its lower index is reached; the upper index finds it there.
        self.start.push(0);
        self.gather_start.push(0);
        for i in 0..n {
            let xi = p.x[i];
            let ri = p.radius[i];
            let c = self.cell_of[i] as usize;
            let cx = c % d[0];
            let cy = (c / d[0]) % d[1];
            let cz = c / (d[0] * d[1]);
            let old_i = p.list_index[i];
            let mut low = i;
            for z in cz.saturating_sub(1)..(cz + 2).min(d[2]) {
                for y in cy.saturating_sub(1)..(cy + 2).min(d[1]) {
                    let row = d[0] * (y + d[1] * z);
                    let c0 = row + cx.saturating_sub(1);
                    let c1 = row + (cx + 1).min(d[0] - 1);
                    let (s, e) = (
                        self.cell_start[c0] as usize,
                        self.cell_start[c1 + 1] as usize,
                    );
                    for jj in s..e {
                        if jj == i {
                            continue;
                        }
                        let cut = ri + p.radius[jj] + skin;
                        if (p.x[jj] - xi).norm_squared() < cut * cut {
                            if jj > i {
                                self.gather.push(self.j.len() as u32);
                                self.j.push(jj as u32);
                                let old = self.old_history(old_i, p.list_index[jj]);
                                if old.is_none() {
                                    self.changed[i] = 1;
                                    self.changed[jj] = 1;
                                }
                                self.shear.push(old.unwrap_or_else(Vec3::zeros));
                            } else {
                                // The pair (jj, i), stored when jj was reached (the search
                                // is symmetric: jj found i).
                                let (a, b) = (self.start[jj] as usize, self.start[jj + 1] as usize);
                                let k = a + self.j[a..b]
                                    .iter()
                                    .position(|&m| m as usize == i)
                                    .expect("neighbour search is symmetric");
                                self.gather.push(k as u32 | SECOND);
                                low = low.min(jj);
                            }
                        }
                    }
                }
            }
            self.start.push(self.j.len() as u32);
            self.gather_start.push(self.gather.len() as u32);
            self.low.push(low as u32);
        }
        anyhow::ensure!(self.j.len() < SECOND as usize, "too many neighbour pairs");
        debug_assert!(walls.len() <= 8);
        self.wall_mask
            .extend(p.x.iter().zip(&p.radius).map(|(x, &r)| {
                walls
                    .iter()
                    .enumerate()
                    .filter(|(_, w)| w.distance(x) < r + skin)
                    .fold(0u8, |m, (k, _)| m | (1 << k))
            }));
        for (i, li) in p.list_index.iter_mut().enumerate() {
            *li = i as u32;
        }
        // With no pair gained, a particle with fewer pairs than before lost one.
        for i in 0..n {
            let pairs = self.gather_start[i + 1] - self.gather_start[i];
            if pairs != p.pairs_at_build[i] {
                self.changed[i] = 1;
            }
            p.pairs_at_build[i] = pairs;
        }
        p.x_ref.copy_from_slice(&p.x);
        Ok(())
    }

    /// The shear history of the pair (old_i, old_j) in the old list, seen from old_i, or None
    /// where the old list did not hold the pair.
    fn old_history(&self, old_i: u32, old_j: u32) -> Option<Vec3> {
        if old_i == NONE || old_j == NONE {
            return None;
        }
        let (lo, hi, sign) = if old_i < old_j {
            (old_i, old_j, 1.0)
        } else {
            (old_j, old_i, -1.0)
        };
        if lo as usize + 1 >= self.old_start.len() {
            return None;
        }
        let s = self.old_start[lo as usize] as usize;
        let e = self.old_start[lo as usize + 1] as usize;
        for k in s..e {
            if self.old_j[k] == hi {
                // Negation is exact: the upper index's side is the mirror image.
                return Some(if sign > 0.0 {
                    self.old_shear[k]
                } else {
                    -self.old_shear[k]
                });
            }
        }
        None
    }

    /// Bytes held by the list, its history and the grid (capacities).
    pub fn bytes(&self) -> usize {
        use std::mem::size_of;
        (self.start.capacity()
            + self.j.capacity()
            + self.gather_start.capacity()
            + self.gather.capacity()
            + self.low.capacity()
            + self.old_start.capacity()
            + self.old_j.capacity()
            + self.cell_of.capacity()
            + self.cell_start.capacity()
            + self.order.capacity())
            * 4
            + self.wall_mask.capacity()
            + (self.shear.capacity() + self.old_shear.capacity()) * size_of::<Vec3>()
    }

    /// Pairs in the list (each once).
    pub fn pairs(&self) -> usize {
        self.j.len()
    }

    /// Entries a full list would hold (each pair twice).
    pub fn entries(&self) -> usize {
        self.gather.len()
    }
}
