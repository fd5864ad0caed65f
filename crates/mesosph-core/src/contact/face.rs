//! Particle-to-face penalty contact: SPH particles (slaves) against bilinear FE faces
//! (masters), Coulomb friction with elastic stick (`docs/sph-fem-equations.md` §B1, §B3, §B4, T5).
//!
//! A self-contained, pure layer: the caller hands in slave points and master faces as slices,
//! [`FaceContact::compute`] writes forces on the points, forces on the FE nodes, the normal
//! force per face and the penetration per point into pre-sized buffers, and keeps the
//! tangential (stick) history per point. No allocation after the first call.
//!
//! Algorithm (B3):
//! 1. broad phase: faces binned into a uniform grid (cell ≥ largest inflated face box, so a
//!    face touches ≤ 8 cells); a point visits the faces of its own cell only;
//! 2. closest-point projection x(ξ*,η*) on the bilinear quad by Newton on (ξ, η);
//!    g = (x − x(ξ*,η*))·n − δ₀; contact if g < 0, g + δ₀ > −`max_depth` and
//!    (ξ*,η*) ∈ [−1−tol, 1+tol]²;
//!    over several candidates (edges, corners) the smallest |g| wins (ties: lowest face index);
//! 3. normal: f_N = (−k g − c_n v_n)₊ n with k = min(k_master, k_slave), c_n = 2ζ√(k m);
//! 4. tangential: f_t^trial = R(f_t^old) − k_t v_t Δt, capped at μ f_N (elastic stick);
//!    R rotates the stored force into the current tangent plane keeping its magnitude
//!    (steps 3–4 are the shared [`PenaltyLaw`] that the rigid walls use too);
//! 5. the point receives f = f_N n + f_t, face node k receives −N_k(ξ*,η*) f.
//!
//! Stiffnesses (B1, B3 step 6): k_master = k1 K_FE s²/V_FE per face ([`master_stiffness`]),
//! k_slave = k1 K_soil Δx per particle.
//!
//! Determinism: per-point results are computed in parallel into per-point slots, node and
//! face sums are then accumulated serially in point order, so the results do not depend on
//! the number of threads.
//!
//! ## References
//! * LS-DYNA Theory Manual, "Standard penalty formulation" (k = f_s K A²/V, PENOPT min rule).
//! * Hallquist, Goudreau & Benson (1985) CMAME 51:107–137, sliding interfaces with contact–impact.
//! * Wriggers (2006) *Computational Contact Mechanics*, 2nd ed., Springer: §4.1 closest-point
//!   projection, §5.2 penalty regularisation of Coulomb friction (elastic stick, return map).
//! * Cundall & Strack (1979) Géotechnique 29:47–65 (incremental tangential spring, Coulomb cap).

// Index loops over fixed-size element arrays read like the formulas; `!(a > b)` comparisons
// deliberately reject NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord, clippy::too_many_arguments)]

use crate::fem::hex8::{quad_shape, quad_tangents};
use super::law::PenaltyLaw;
use crate::config::ContactConfig;
use crate::fem::{Face, Structure};
use crate::math::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

fn d_k1() -> f64 {
    0.1
}
fn d_zeta() -> f64 {
    0.1
}
fn d_one() -> f64 {
    1.0
}
fn d_depth() -> f64 {
    5e-3
}
fn d_tol() -> f64 {
    1e-3
}

/// Contact law parameters (case-file section, unknown keys rejected).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaceContactParams {
    /// Penalty scale k1 (LS-DYNA SLSFAC), default 0.1.
    #[serde(default = "d_k1")]
    pub k1: f64,
    /// Coulomb friction coefficient μ.
    pub mu: f64,
    /// Normal contact damping ratio ζ (c_n = 2ζ√(k m)), default 0.1.
    #[serde(default = "d_zeta")]
    pub damping_ratio: f64,
    /// Gap offset δ₀ (0 or Δx/2), default 0.
    #[serde(default)]
    pub offset: f64,
    /// k_t / k_n, default 1.
    #[serde(default = "d_one")]
    pub kt_ratio: f64,
    /// Largest distance of a point behind the face itself (g + δ₀ > −max_depth) that still
    /// counts as contact (rejects the far side of a thin plate), m.
    #[serde(default = "d_depth")]
    pub max_depth: f64,
    /// Tolerance on the face parameters (ξ, η) ∈ [−1−tol, 1+tol]².
    #[serde(default = "d_tol")]
    pub edge_tol: f64,
}

impl FaceContactParams {
    pub fn new(mu: f64) -> Self {
        FaceContactParams { k1: d_k1(), mu, damping_ratio: d_zeta(), offset: 0.0, kt_ratio: 1.0, max_depth: d_depth(), edge_tol: d_tol() }
    }
    /// From the run's shared contact section (k1, k_t/k_n, ζ, δ₀/Δx), with μ, the particle
    /// spacing Δx and the depth limit given here.
    pub fn from_contact_config(c: &ContactConfig, mu: f64, dx: f64, max_depth: f64) -> Self {
        FaceContactParams {
            k1: c.k1,
            mu,
            damping_ratio: c.damping_ratio,
            offset: c.offset_over_dx * dx,
            kt_ratio: c.tangential_ratio,
            max_depth,
            edge_tol: d_tol(),
        }
    }
    /// Key-path validation, e.g. `contact.face.mu: -0.1 must be >= 0`.
    pub fn validate(&self, path: &str) -> Result<(), String> {
        let pos = |v: f64, name: &str| if v > 0.0 && v.is_finite() { Ok(()) } else { Err(format!("{path}.{name}: {v} must be > 0")) };
        let nonneg = |v: f64, name: &str| if v >= 0.0 && v.is_finite() { Ok(()) } else { Err(format!("{path}.{name}: {v} must be >= 0")) };
        pos(self.k1, "k1")?;
        nonneg(self.mu, "mu")?;
        nonneg(self.damping_ratio, "damping_ratio")?;
        nonneg(self.offset, "offset")?;
        nonneg(self.kt_ratio, "kt_ratio")?;
        pos(self.max_depth, "max_depth")?;
        nonneg(self.edge_tol, "edge_tol")
    }
}

/// The slave side: SPH particles (or any points).
#[derive(Clone, Copy)]
pub struct SlavePoints<'a> {
    pub x: &'a [Vec3],
    pub v: &'a [Vec3],
    pub mass: &'a [f64],
    /// k_slave = k1 K_soil Δx per point.
    pub stiffness: &'a [f64],
}

/// The master side: quads given by node indices into `x` / `v`, with their penalty stiffness.
#[derive(Clone, Copy)]
pub struct MasterFaces<'a> {
    /// Node indices, counter-clockwise seen from outside (outward normal).
    pub faces: &'a [[usize; 4]],
    /// k_master per face.
    pub stiffness: &'a [f64],
    pub x: &'a [Vec3],
    pub v: &'a [Vec3],
}

/// k_master = k1 K s² / V per face (current area s, reference owner-element volume V).
pub fn master_stiffness(k1: f64, structure: &Structure, faces: &[Face]) -> Vec<f64> {
    let k = structure.bulk_modulus();
    faces
        .iter()
        .map(|f| {
            let s = f.area(structure.positions());
            k1 * k * s * s / structure.element_volume(f.element)
        })
        .collect()
}

/// The node quadruples of a face list (the form [`MasterFaces`] takes).
pub fn face_nodes(faces: &[Face]) -> Vec<[usize; 4]> {
    faces.iter().map(|f| f.nodes).collect()
}

/// Closest point on a bilinear quad: Newton on (s, t). Returns (s, t) unclamped.
#[inline]
pub fn project_on_quad(q: &[Vec3; 4], p: Vec3) -> (f64, f64) {
    let xst = (q[0] - q[1] + q[2] - q[3]) * 0.25;
    let (mut s, mut t) = (0.0f64, 0.0f64);
    for _ in 0..12 {
        let n = quad_shape(s, t);
        let x = q[0] * n[0] + q[1] * n[1] + q[2] * n[2] + q[3] * n[3];
        let (xs, xt) = quad_tangents(q, s, t);
        let r = x - p;
        let (g1, g2) = (r.dot(xs), r.dot(xt));
        let (h11, h22, h12) = (xs.dot(xs), xt.dot(xt), xs.dot(xt) + r.dot(xst));
        let det = h11 * h22 - h12 * h12;
        if !(det.abs() > 0.0) {
            break;
        }
        let ds = (h22 * g1 - h12 * g2) / det;
        let dtt = (h11 * g2 - h12 * g1) / det;
        s = (s - ds).clamp(-3.0, 3.0);
        t = (t - dtt).clamp(-3.0, 3.0);
        if ds.abs() + dtt.abs() < 1e-13 {
            break;
        }
    }
    (s, t)
}

/// Per-point contact record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PointContact {
    /// Master face index, `u32::MAX` when not in contact.
    pub face: u32,
    /// Face shape-function weights N_k(ξ*, η*).
    pub weights: [f64; 4],
    /// Normal force magnitude.
    pub normal: f64,
}

const NONE: u32 = u32::MAX;

/// The per-point contact state for checkpoints (the stick history and the last pairs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaceContactState {
    pub pairs: Vec<PointContact>,
    pub tangential: Vec<Vec3>,
    pub point_force: Vec<Vec3>,
    pub penetration: Vec<f64>,
    pub node_force: Vec<Vec3>,
    pub face_normal_force: Vec<f64>,
}

/// Contact state and pre-sized output buffers for one slave set against one master surface.
#[derive(Clone, Debug, Default)]
pub struct FaceContact {
    // broad phase
    origin: Vec3,
    cell: f64,
    inv_cell: f64,
    dims: [usize; 3],
    cell_start: Vec<usize>,
    cell_faces: Vec<u32>,
    face_lo: Vec<Vec3>,
    face_hi: Vec<Vec3>,
    // per point
    /// Force on each slave point.
    pub point_force: Vec<Vec3>,
    /// Penetration −g (≥ 0) of each point; 0 when not in contact.
    pub penetration: Vec<f64>,
    pub pairs: Vec<PointContact>,
    /// Compact copy of `pairs[i].face` (4 bytes per point: the idle-point scan reads only this).
    face_of: Vec<u32>,
    hist: Vec<Vec3>,
    // per master node / face
    /// Force on each master node (−N_k f summed in point order).
    pub node_force: Vec<Vec3>,
    /// Normal force per master face (for pressure maps: divide by the face area).
    pub face_normal_force: Vec<f64>,
}

impl FaceContact {
    pub fn new(n_points: usize, n_nodes: usize, n_faces: usize) -> Self {
        FaceContact {
            point_force: vec![Vec3::ZERO; n_points],
            penetration: vec![0.0; n_points],
            pairs: vec![PointContact { face: NONE, ..Default::default() }; n_points],
            face_of: vec![NONE; n_points],
            hist: vec![Vec3::ZERO; n_points],
            node_force: vec![Vec3::ZERO; n_nodes],
            face_normal_force: vec![0.0; n_faces],
            face_lo: vec![Vec3::ZERO; n_faces],
            face_hi: vec![Vec3::ZERO; n_faces],
            ..Default::default()
        }
    }

    /// Resize the per-point buffers (particles added or removed); history is kept by index.
    pub fn resize_points(&mut self, n: usize) {
        self.point_force.resize(n, Vec3::ZERO);
        self.penetration.resize(n, 0.0);
        self.pairs.resize(n, PointContact { face: NONE, ..Default::default() });
        self.face_of.resize(n, NONE);
        self.hist.resize(n, Vec3::ZERO);
    }

    /// Follow a permutation of the particle store (new index i holds old point `perm[i]`), so
    /// that the stick history stays with its particle.
    pub fn permute_points(&mut self, perm: &[usize]) {
        fn apply<T: Copy>(v: &mut [T], perm: &[usize]) {
            let old = v.to_vec();
            for (i, &p) in perm.iter().enumerate() {
                v[i] = old[p];
            }
        }
        assert_eq!(perm.len(), self.hist.len());
        apply(&mut self.point_force, perm);
        apply(&mut self.penetration, perm);
        apply(&mut self.pairs, perm);
        apply(&mut self.face_of, perm);
        apply(&mut self.hist, perm);
    }

    /// Snapshot for a checkpoint.
    pub fn state(&self) -> FaceContactState {
        FaceContactState {
            pairs: self.pairs.clone(),
            tangential: self.hist.clone(),
            point_force: self.point_force.clone(),
            penetration: self.penetration.clone(),
            node_force: self.node_force.clone(),
            face_normal_force: self.face_normal_force.clone(),
        }
    }
    /// Restore a snapshot (buffers take the snapshot's sizes).
    pub fn restore(&mut self, st: &FaceContactState) {
        self.pairs.clone_from(&st.pairs);
        self.face_of = self.pairs.iter().map(|p| p.face).collect();
        self.hist.clone_from(&st.tangential);
        self.point_force.clone_from(&st.point_force);
        self.penetration.clone_from(&st.penetration);
        self.node_force.clone_from(&st.node_force);
        self.face_normal_force.clone_from(&st.face_normal_force);
    }

    /// Tangential (stick) force history per point.
    pub fn tangential_history(&self) -> &[Vec3] {
        &self.hist
    }
    /// Total force on the master (sum of node forces).
    pub fn total_master_force(&self) -> Vec3 {
        self.node_force.iter().fold(Vec3::ZERO, |s, f| s + *f)
    }
    /// Contact pressure per master face: normal force / current face area (Pa).
    pub fn face_pressure(&self, master: &MasterFaces, out: &mut [f64]) {
        for (f, (o, nodes)) in out.iter_mut().zip(master.faces).enumerate() {
            let q = [master.x[nodes[0]], master.x[nodes[1]], master.x[nodes[2]], master.x[nodes[3]]];
            *o = self.face_normal_force[f] / crate::fem::hex8::quad_area(&q);
        }
    }
    /// Number of points in contact.
    pub fn active(&self) -> usize {
        self.face_of.iter().filter(|&&f| f != NONE).count()
    }

    fn build_grid(&mut self, p: &FaceContactParams, m: &MasterFaces) {
        let reach = p.max_depth + p.offset;
        let nf = m.faces.len();
        self.face_lo.resize(nf, Vec3::ZERO);
        self.face_hi.resize(nf, Vec3::ZERO);
        let mut glo = Vec3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let mut ghi = -glo;
        let mut ext: f64 = 0.0;
        for (f, nodes) in m.faces.iter().enumerate() {
            let mut lo = m.x[nodes[0]];
            let mut hi = lo;
            for &k in &nodes[1..] {
                for d in 0..3 {
                    lo.0[d] = lo.0[d].min(m.x[k].0[d]);
                    hi.0[d] = hi.0[d].max(m.x[k].0[d]);
                }
            }
            for d in 0..3 {
                lo.0[d] -= reach;
                hi.0[d] += reach;
                ext = ext.max(hi.0[d] - lo.0[d]);
                glo.0[d] = glo.0[d].min(lo.0[d]);
                ghi.0[d] = ghi.0[d].max(hi.0[d]);
            }
            self.face_lo[f] = lo;
            self.face_hi[f] = hi;
        }
        if nf == 0 {
            self.dims = [0; 3];
            self.cell_start.clear();
            self.cell_start.push(0);
            return;
        }
        // cell ≥ the largest inflated face box (a face spans ≤ 2 cells per axis), ≤ 1024 cells per axis
        let span = (0..3).map(|d| ghi.0[d] - glo.0[d]).fold(0.0, f64::max);
        self.cell = ext.max(span / 1000.0);
        self.inv_cell = 1.0 / self.cell;
        self.origin = glo;
        for d in 0..3 {
            self.dims[d] = ((ghi.0[d] - glo.0[d]) * self.inv_cell) as usize + 1;
        }
        let ncell = self.dims[0] * self.dims[1] * self.dims[2];
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.bin_faces(nf);
    }

    /// Counting sort of the faces into the cells (CSR, ascending face order per cell).
    fn bin_faces(&mut self, nf: usize) {
        let ncell = self.dims[0] * self.dims[1] * self.dims[2];
        for f in 0..nf {
            let (a, b) = (self.cell_of(self.face_lo[f]), self.cell_of(self.face_hi[f]));
            for k in a[2]..=b[2] {
                for j in a[1]..=b[1] {
                    for i in a[0]..=b[0] {
                        self.cell_start[i + self.dims[0] * (j + self.dims[1] * k) + 1] += 1;
                    }
                }
            }
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_faces.clear();
        self.cell_faces.resize(self.cell_start[ncell], 0);
        // fill using cell_start[c] as the cursor of cell c, then shift back by one cell
        for f in 0..nf {
            let (a, b) = (self.cell_of(self.face_lo[f]), self.cell_of(self.face_hi[f]));
            for k in a[2]..=b[2] {
                for j in a[1]..=b[1] {
                    for i in a[0]..=b[0] {
                        let c = i + self.dims[0] * (j + self.dims[1] * k);
                        let at = self.cell_start[c];
                        self.cell_faces[at] = f as u32;
                        self.cell_start[c] += 1;
                    }
                }
            }
        }
        for c in (1..=ncell).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
    }

    // (`as usize` truncation instead of `floor`: on baseline x86-64, floor is a libm call)
    #[inline]
    fn cell_of(&self, x: Vec3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for d in 0..3 {
            let r = (x.0[d] - self.origin.0[d]) * self.inv_cell;
            c[d] = if r > 0.0 { (r as usize).min(self.dims[d] - 1) } else { 0 };
        }
        c
    }

    #[inline]
    fn cell_index(&self, x: Vec3) -> Option<usize> {
        let mut c = [0usize; 3];
        for d in 0..3 {
            let r = (x.0[d] - self.origin.0[d]) * self.inv_cell;
            if !(r >= 0.0) {
                return None;
            }
            c[d] = r as usize;
            if c[d] >= self.dims[d] {
                return None;
            }
        }
        Some(c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2]))
    }

    /// One contact evaluation at time level n (positions and velocities of both sides).
    /// Writes `point_force`, `penetration`, `pairs`, `node_force`, `face_normal_force` and
    /// advances the tangential history.
    pub fn compute(&mut self, p: &FaceContactParams, s: &SlavePoints, m: &MasterFaces, dt: f64) {
        let np = s.x.len();
        assert!(s.v.len() == np && s.mass.len() == np && s.stiffness.len() == np, "slave slices differ in length");
        assert_eq!(m.faces.len(), m.stiffness.len(), "one master stiffness per face");
        if self.point_force.len() != np {
            self.resize_points(np);
        }
        self.node_force.resize(m.x.len(), Vec3::ZERO);
        self.face_normal_force.resize(m.faces.len(), 0.0);
        self.build_grid(p, m);
        let mut out_f = std::mem::take(&mut self.point_force);
        let mut out_pen = std::mem::take(&mut self.penetration);
        let mut out_pair = std::mem::take(&mut self.pairs);
        let mut out_face = std::mem::take(&mut self.face_of);
        let mut out_hist = std::mem::take(&mut self.hist);
        let grid = &*self;
        let (cs, cf, lo, hi) = (&grid.cell_start, &grid.cell_faces, &grid.face_lo, &grid.face_hi);
        // Each point reads and writes only its own slots (history included), so one buffer
        // suffices; points out of contact keep all-zero slots and are not rewritten.
        out_f
            .par_iter_mut()
            .with_min_len(1024)
            .zip(out_pen.par_iter_mut())
            .zip(out_pair.par_iter_mut())
            .zip(out_hist.par_iter_mut())
            .zip(out_face.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((((f, pen), pair), h), fo))| {
                let clear = |f: &mut Vec3, pen: &mut f64, pair: &mut PointContact, h: &mut Vec3, fo: &mut u32| {
                    if *fo != NONE {
                        *f = Vec3::ZERO;
                        *pen = 0.0;
                        *pair = PointContact { face: NONE, weights: [0.0; 4], normal: 0.0 };
                        *h = Vec3::ZERO;
                        *fo = NONE;
                    }
                };
                let x = s.x[i];
                let Some(c) = grid.cell_index(x) else { return clear(f, pen, pair, h, fo) };
                let mut best: Option<(f64, u32, f64, f64)> = None; // (|g|, face, s, t)
                for &fi in &cf[cs[c]..cs[c + 1]] {
                    let fu = fi as usize;
                    let (l, u) = (lo[fu], hi[fu]);
                    if (0..3).any(|d| x.0[d] < l.0[d] || x.0[d] > u.0[d]) {
                        continue;
                    }
                    let q = [m.x[m.faces[fu][0]], m.x[m.faces[fu][1]], m.x[m.faces[fu][2]], m.x[m.faces[fu][3]]];
                    let (ss, tt) = project_on_quad(&q, x);
                    let lim = 1.0 + p.edge_tol;
                    if ss.abs() > lim || tt.abs() > lim {
                        continue;
                    }
                    let (ss, tt) = (ss.clamp(-1.0, 1.0), tt.clamp(-1.0, 1.0));
                    let nw = quad_shape(ss, tt);
                    let xf = q[0] * nw[0] + q[1] * nw[1] + q[2] * nw[2] + q[3] * nw[3];
                    let (xs, xt) = quad_tangents(&q, ss, tt);
                    let n = xs.cross(xt).normalized();
                    let g = (x - xf).dot(n) - p.offset;
                    // depth limit on the distance behind the face itself (g + δ₀)
                    if g < 0.0 && g + p.offset > -p.max_depth && best.is_none_or(|b| g.abs() < b.0) {
                        best = Some((g.abs(), fi, ss, tt));
                    }
                }
                let Some((ag, fi, ss, tt)) = best else { return clear(f, pen, pair, h, fo) };
                let fu = fi as usize;
                let nd = m.faces[fu];
                let q = [m.x[nd[0]], m.x[nd[1]], m.x[nd[2]], m.x[nd[3]]];
                let nw = quad_shape(ss, tt);
                let (xs, xt) = quad_tangents(&q, ss, tt);
                let n = xs.cross(xt).normalized();
                let vf = m.v[nd[0]] * nw[0] + m.v[nd[1]] * nw[1] + m.v[nd[2]] * nw[2] + m.v[nd[3]] * nw[3];
                let k = m.stiffness[fu].min(s.stiffness[i]);
                let law = PenaltyLaw { k_n: k, k_t: p.kt_ratio * k, damping_ratio: p.damping_ratio, friction: p.mu };
                let force = law.force(-ag, n, s.v[i] - vf, s.mass[i], dt, h);
                *f = force;
                *pen = ag;
                *pair = PointContact { face: fi, weights: nw, normal: (force - *h).dot(n) };
                *fo = fi;
            });
        // ordered reduction onto the master
        for v in self.node_force.iter_mut() {
            *v = Vec3::ZERO;
        }
        for v in self.face_normal_force.iter_mut() {
            *v = 0.0;
        }
        for (i, &fo) in out_face.iter().enumerate() {
            if fo == NONE {
                continue;
            }
            let (pair, f) = (&out_pair[i], &out_f[i]);
            let fu = pair.face as usize;
            for k in 0..4 {
                self.node_force[m.faces[fu][k]] -= *f * pair.weights[k];
            }
            self.face_normal_force[fu] += pair.normal;
        }
        self.point_force = out_f;
        self.penetration = out_pen;
        self.pairs = out_pair;
        self.face_of = out_face;
        self.hist = out_hist;
    }
}

/// Convenience bundle for one structure: its master faces, their penalty stiffnesses and the
/// contact buffers. The [`Structure`] itself stays with its owner (the World).
#[derive(Clone, Debug)]
pub struct StructureContact {
    pub params: FaceContactParams,
    pub faces: Vec<Face>,
    pub face_nodes: Vec<[usize; 4]>,
    /// k_master = k1 K s²/V per face (set-up geometry).
    pub stiffness: Vec<f64>,
    pub contact: FaceContact,
}

impl StructureContact {
    /// `faces`: the master faces (e.g. `StructureConfig::master_faces`).
    pub fn new(params: FaceContactParams, structure: &Structure, faces: Vec<Face>, n_points: usize) -> Self {
        let stiffness = master_stiffness(params.k1, structure, &faces);
        let face_nodes = face_nodes(&faces);
        let contact = FaceContact::new(n_points, structure.positions().len(), faces.len());
        StructureContact { params, faces, face_nodes, stiffness, contact }
    }
    /// The master side: the faces at the structure's current positions, moving with its mean
    /// velocities over the last outer step ([`Structure::step_velocities`]).
    fn master<'a>(face_nodes: &'a [[usize; 4]], stiffness: &'a [f64], s: &'a Structure) -> MasterFaces<'a> {
        MasterFaces { faces: face_nodes, stiffness, x: s.positions(), v: s.step_velocities() }
    }
    /// Evaluate the contact against the structure's current state (`master`).
    pub fn compute(&mut self, structure: &Structure, slaves: &SlavePoints, dt: f64) {
        let m = Self::master(&self.face_nodes, &self.stiffness, structure);
        self.contact.compute(&self.params, slaves, &m, dt);
    }
    /// Forces on the slave points (add to the particle forces).
    pub fn point_forces(&self) -> &[Vec3] {
        &self.contact.point_force
    }
    /// Forces on the structure's nodes (pass to [`Structure::advance`]).
    pub fn node_forces(&self) -> &[Vec3] {
        &self.contact.node_force
    }
    /// Sum of the face normal forces (the door force), N.
    pub fn total_normal_force(&self) -> f64 {
        self.contact.face_normal_force.iter().sum()
    }
    /// Contact pressure per master face (Pa).
    pub fn face_pressure(&self, structure: &Structure, out: &mut [f64]) {
        self.contact.face_pressure(&Self::master(&self.face_nodes, &self.stiffness, structure), out);
    }
}
