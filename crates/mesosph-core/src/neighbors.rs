//! Cell-list neighbour search with a Verlet skin and an optional periodic y direction.
//!
//! The list is stored in CSR form (`start`, `index`, `shift`), one row per particle, each row
//! in a fixed order (cells in lexicographic order, particles by index within a cell), so sums
//! over neighbours are identical with any thread count. Pairs are kept within the search
//! radius 2h + skin; the list is rebuilt when a particle has moved more than skin/2 since the
//! last build (rebuild policy). Periodic images along y carry a shift of −1, 0 or +1 periods.

use crate::math::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Periodicity along y: positions live in [y0, y0 + length).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeriodicY {
    pub y0: f64,
    pub length: f64,
}

impl PeriodicY {
    /// Wrap a coordinate into [y0, y0 + length).
    #[inline]
    pub fn wrap(&self, y: f64) -> f64 {
        let t = (y - self.y0).rem_euclid(self.length);
        self.y0 + t
    }
}

/// Neighbour lists (scratch owned by the stepper).
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// Row starts, len n + 1.
    pub start: Vec<usize>,
    /// Neighbour indices (self excluded unless it is a periodic image).
    pub index: Vec<u32>,
    /// Periodic image shift along y of each entry (−1, 0, +1).
    pub shift: Vec<i8>,
    /// Search radius used at the last build (2h + skin).
    pub radius: f64,
    /// Positions at the last build (the rebuild reference; checkpointed for bitwise restarts).
    pub x_build: Vec<Vec3>,
    /// Number of builds so far.
    pub builds: u64,
    // scratch for the cell sort
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
    counts: Vec<u32>,
}

struct Grid {
    lo: Vec3,
    /// Inverse cell size per axis (each cell is at least `radius` wide).
    inv: [f64; 3],
    dims: [usize; 3],
}

impl Grid {
    #[inline]
    fn cell_coords(&self, p: Vec3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let f = ((p.0[k] - self.lo.0[k]) * self.inv[k]).floor();
            c[k] = (f.max(0.0) as usize).min(self.dims[k] - 1);
        }
        c
    }
    #[inline]
    fn id(&self, c: [usize; 3]) -> usize {
        (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]
    }
}

impl NeighborList {
    /// True when some particle moved more than skin/2 since the last build.
    pub fn needs_rebuild(&self, x: &[Vec3], skin: f64, periodic: Option<PeriodicY>) -> bool {
        if self.x_build.len() != x.len() || self.builds == 0 {
            return true;
        }
        let lim2 = (0.5 * skin) * (0.5 * skin);
        x.par_iter().zip(self.x_build.par_iter()).any(|(a, b)| {
            let mut d = *a - *b;
            if let Some(p) = periodic {
                d.0[1] -= p.length * (d.0[1] / p.length).round();
            }
            d.norm2() > lim2
        })
    }

    /// Build the lists from positions `x` with search radius `radius`.
    pub fn build(&mut self, x: &[Vec3], radius: f64, periodic: Option<PeriodicY>) {
        let n = x.len();
        self.radius = radius;
        self.x_build.clear();
        self.x_build.extend_from_slice(x);
        self.builds += 1;
        if n == 0 {
            self.start = vec![0];
            self.index.clear();
            self.shift.clear();
            return;
        }
        // Bounds (ordered reduction over a fixed chunking: min/max are exact anyway).
        let mut lo = Vec3([f64::INFINITY; 3]);
        let mut hi = Vec3([f64::NEG_INFINITY; 3]);
        for p in x {
            for k in 0..3 {
                lo.0[k] = lo.0[k].min(p.0[k]);
                hi.0[k] = hi.0[k].max(p.0[k]);
            }
        }
        let mut dims = [1usize; 3];
        for k in 0..3 {
            dims[k] = (((hi.0[k] - lo.0[k]) / radius).floor() as usize + 1).max(1);
        }
        if let Some(p) = periodic {
            lo.0[1] = p.y0;
            dims[1] = ((p.length / radius).floor() as usize).max(1);
        }
        // Cap the number of cells for degenerate (very spread) clouds.
        while dims[0] * dims[1] * dims[2] > 8 * n + 64 {
            for d in dims.iter_mut() {
                *d = (*d / 2).max(1);
            }
        }
        let mut inv = [0.0; 3];
        for k in 0..3 {
            let size = ((hi.0[k] - lo.0[k]) / dims[k] as f64 * (1.0 + 1e-12)).max(radius);
            inv[k] = 1.0 / size;
        }
        if let Some(p) = periodic {
            // y cells tile the period exactly
            inv[1] = dims[1] as f64 / p.length;
        }
        let grid = Grid { lo, inv, dims };
        let ncell = dims[0] * dims[1] * dims[2];
        self.cell_of.resize(n, 0);
        self.cell_of.par_iter_mut().zip(x.par_iter()).for_each(|(c, p)| {
            let mut q = *p;
            if let Some(per) = periodic {
                q.0[1] = per.wrap(q.0[1]);
            }
            *c = grid.id(grid.cell_coords(q)) as u32;
        });
        // Counting sort of particles into cells (stable: index order within a cell).
        self.counts.clear();
        self.counts.resize(ncell + 1, 0);
        for &c in &self.cell_of {
            self.counts[c as usize + 1] += 1;
        }
        for i in 0..ncell {
            self.counts[i + 1] += self.counts[i];
        }
        self.cell_start.clear();
        self.cell_start.extend_from_slice(&self.counts);
        self.sorted.resize(n, 0);
        {
            let mut fill = self.counts.clone();
            for (i, &c) in self.cell_of.iter().enumerate() {
                self.sorted[fill[c as usize] as usize] = i as u32;
                fill[c as usize] += 1;
            }
        }
        let r2 = radius * radius;
        let cell_start = &self.cell_start;
        let sorted = &self.sorted;
        let cell_of = &self.cell_of;
        // Visit the candidate (cell, shift) pairs of particle i in a fixed order.
        let visit = |i: usize, f: &mut dyn FnMut(u32, i8)| {
            let c = cell_of[i] as usize;
            let cz = c % dims[2];
            let cyy = (c / dims[2]) % dims[1];
            let cx = c / (dims[1] * dims[2]);
            let xi = x[i];
            let mut ys: [(usize, i8); 9] = [(0, 0); 9];
            let mut ny = 0;
            match periodic {
                Some(_) if dims[1] >= 3 => {
                    for d in -1i64..=1 {
                        let t = cyy as i64 + d;
                        let (cell, s) = if t < 0 {
                            ((t + dims[1] as i64) as usize, -1i8)
                        } else if t >= dims[1] as i64 {
                            ((t - dims[1] as i64) as usize, 1i8)
                        } else {
                            (t as usize, 0i8)
                        };
                        ys[ny] = (cell, s);
                        ny += 1;
                    }
                }
                Some(_) => {
                    for cell in 0..dims[1] {
                        for s in [-1i8, 0, 1] {
                            ys[ny] = (cell, s);
                            ny += 1;
                        }
                    }
                }
                None => {
                    for d in -1i64..=1 {
                        let t = cyy as i64 + d;
                        if t >= 0 && t < dims[1] as i64 {
                            ys[ny] = (t as usize, 0);
                            ny += 1;
                        }
                    }
                }
            }
            let plen = periodic.map(|p| p.length).unwrap_or(0.0);
            for ddx in -1i64..=1 {
                let tx = cx as i64 + ddx;
                if tx < 0 || tx >= dims[0] as i64 {
                    continue;
                }
                for &(ty, s) in &ys[..ny] {
                    for ddz in -1i64..=1 {
                        let tz = cz as i64 + ddz;
                        if tz < 0 || tz >= dims[2] as i64 {
                            continue;
                        }
                        let cell = grid.id([tx as usize, ty, tz as usize]);
                        let (a, b) = (cell_start[cell] as usize, cell_start[cell + 1] as usize);
                        for &j in &sorted[a..b] {
                            if j as usize == i && s == 0 {
                                continue;
                            }
                            let mut d = xi - x[j as usize];
                            d.0[1] -= s as f64 * plen;
                            if d.norm2() < r2 {
                                f(j, s);
                            }
                        }
                    }
                }
            }
        };
        // Pass 1: counts; pass 2: fill disjoint rows.
        let mut counts = vec![0usize; n];
        counts.par_iter_mut().enumerate().for_each(|(i, c)| {
            let mut k = 0usize;
            visit(i, &mut |_, _| k += 1);
            *c = k;
        });
        self.start.clear();
        self.start.reserve(n + 1);
        self.start.push(0);
        let mut acc = 0usize;
        for c in &counts {
            acc += c;
            self.start.push(acc);
        }
        self.index.resize(acc, 0);
        self.shift.resize(acc, 0);
        // Split the flat arrays into per-row slices and fill them in parallel.
        let mut rows_i: Vec<&mut [u32]> = Vec::with_capacity(n);
        let mut rows_s: Vec<&mut [i8]> = Vec::with_capacity(n);
        let mut rest_i: &mut [u32] = &mut self.index;
        let mut rest_s: &mut [i8] = &mut self.shift;
        for c in &counts {
            let (a, b) = rest_i.split_at_mut(*c);
            rows_i.push(a);
            rest_i = b;
            let (a, b) = rest_s.split_at_mut(*c);
            rows_s.push(a);
            rest_s = b;
        }
        rows_i.into_par_iter().zip(rows_s.into_par_iter()).enumerate().for_each(|(i, (ri, rs))| {
            let mut k = 0usize;
            visit(i, &mut |j, s| {
                ri[k] = j;
                rs[k] = s;
                k += 1;
            });
        });
    }

    /// Neighbours of particle i: (indices, shifts).
    #[inline]
    pub fn row(&self, i: usize) -> (&[u32], &[i8]) {
        let (a, b) = (self.start[i], self.start[i + 1]);
        (&self.index[a..b], &self.shift[a..b])
    }

    /// Mean number of neighbours within `r` (self included), for reporting.
    pub fn mean_count_within(&self, x: &[Vec3], r: f64, periodic: Option<PeriodicY>) -> f64 {
        let n = x.len();
        if n == 0 {
            return 0.0;
        }
        let plen = periodic.map(|p| p.length).unwrap_or(0.0);
        let total: usize = (0..n)
            .into_par_iter()
            .map(|i| {
                let (idx, sh) = self.row(i);
                idx.iter()
                    .zip(sh)
                    .filter(|(j, s)| {
                        let mut d = x[i] - x[**j as usize];
                        d.0[1] -= **s as f64 * plen;
                        d.norm() < r
                    })
                    .count()
                    + 1
            })
            .sum();
        total as f64 / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(n: usize, dx: f64) -> Vec<Vec3> {
        let mut v = Vec::new();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    v.push(Vec3::new(i as f64 * dx, j as f64 * dx, k as f64 * dx));
                }
            }
        }
        v
    }

    #[test]
    fn matches_brute_force() {
        let mut x = lattice(9, 0.01);
        // jitter deterministically
        for (i, p) in x.iter_mut().enumerate() {
            p.0[0] += 1e-3 * ((i * 7919 % 13) as f64 / 13.0 - 0.5);
            p.0[2] += 1e-3 * ((i * 104729 % 17) as f64 / 17.0 - 0.5);
        }
        let r = 0.024;
        let mut nl = NeighborList::default();
        nl.build(&x, r, None);
        for i in 0..x.len() {
            let mut brute: Vec<u32> =
                (0..x.len()).filter(|&j| j != i && (x[i] - x[j]).norm() < r).map(|j| j as u32).collect();
            let mut got: Vec<u32> = nl.row(i).0.to_vec();
            brute.sort();
            got.sort();
            assert_eq!(brute, got, "particle {i}");
        }
        // 56 neighbours within 2h = 2.4Δx on a simple cubic lattice (interior), sph-fem.md §0
        let centre = 4 * 81 + 4 * 9 + 4;
        let clean = lattice(9, 0.01);
        nl.build(&clean, r, None);
        assert_eq!(nl.row(centre).0.len(), 56);
    }

    #[test]
    fn periodic_images_are_found() {
        // A slab 4 spacings thick, periodic in y: every particle sees the same count.
        let dx = 0.01;
        let mut x = Vec::new();
        for i in 0..10 {
            for j in 0..4 {
                for k in 0..10 {
                    x.push(Vec3::new(i as f64 * dx, (j as f64 + 0.5) * dx, k as f64 * dx));
                }
            }
        }
        let per = PeriodicY { y0: 0.0, length: 4.0 * dx };
        let mut nl = NeighborList::default();
        nl.build(&x, 2.4 * dx, Some(per));
        let centre = 5 * 40 + 0 * 10 + 5; // y layer 0
        let centre2 = 5 * 40 + 3 * 10 + 5; // y layer 3
        assert_eq!(nl.row(centre).0.len(), 56);
        assert_eq!(nl.row(centre2).0.len(), 56);
    }
}
