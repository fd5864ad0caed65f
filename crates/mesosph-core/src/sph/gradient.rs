//! Velocity gradient (strain rate and spin) with optional kernel-gradient correction, and the
//! continuity density rate (`sph-fem.md` §A2, §A3, §A5).
//!
//! G_a = Σ_b V_b (v_b − v_a) ⊗ ∇_a W_ab, corrected by M_a⁻¹ with
//! M_a = Σ_b V_b (x_b − x_a) ⊗ ∇_a W_ab (Bonet & Lok 1999): G_a ← G_a M_a⁻¹ reproduces any
//! linear velocity field exactly, including near free surfaces and walls.
//! dρ_a/dt = Σ_b m_b (v_a − v_b) · ∇_a W_ab.
//!
//! References: Bonet J, Lok T-SL (1999) CMAME 180:97–115; Bui et al. (2008) IJNAMG 32:1537.

use super::PairGeometry;
use crate::kernels::Kernel;
use crate::math::{Mat3, Vec3};
use rayon::prelude::*;

/// Below this |det M| the correction is not applied (too few neighbours, e.g. an isolated
/// particle) and the plain gradient is used instead.
pub const MIN_CORRECTION_DET: f64 = 1e-2;

/// Pass 1: velocity gradient `grad[a]` (∂v^α/∂x^β in row α, column β) and density rate.
///
/// In the KDK step the positions are x^{n+1} and the velocities v^{n+1/2}; the pair geometry
/// is taken back to mid-step, x_ab^{n+1/2} = x_ab − ½Δt v_ab (`half_dt` = ½Δt), so that a
/// rigid rotation produces no spurious dilation (second-order consistent).
#[allow(clippy::too_many_arguments)]
pub fn velocity_gradient<K: Kernel>(
    kernel: K,
    g: PairGeometry<'_>,
    half_dt: f64,
    v: &[Vec3],
    m: &[f64],
    rho: &[f64],
    correction: bool,
    grad: &mut [Mat3],
    drho: &mut [f64],
) {
    let h = g.h;
    let r_sup = K::SUPPORT * h;
    grad.par_iter_mut().zip(drho.par_iter_mut()).enumerate().for_each(|(a, (ga, da))| {
        let (idx, sh) = g.nl.row(a);
        let mut gv = [[0.0; 3]; 3];
        let mut mm = [[0.0; 3]; 3];
        let mut dr = 0.0;
        let va = v[a];
        for (&b, &s) in idx.iter().zip(sh) {
            let bi = b as usize;
            let dv = v[bi] - va;
            let xab = g.x_ab(a, b, s) + dv * half_dt;
            let r = xab.norm();
            if r >= r_sup || r == 0.0 {
                continue;
            }
            let dw = kernel.dw(r, h) / r;
            let gw = xab * dw; // ∇_a W_ab
            let vb = m[bi] / rho[bi];
            for al in 0..3 {
                for be in 0..3 {
                    gv[al][be] += vb * dv.0[al] * gw.0[be];
                    mm[al][be] -= vb * xab.0[al] * gw.0[be];
                }
            }
            dr -= m[bi] * dv.dot(gw);
        }
        let g0 = Mat3(gv);
        *ga = if correction {
            let mmat = Mat3(mm);
            if mmat.det().abs() > MIN_CORRECTION_DET {
                match mmat.inverse(1e-12) {
                    Some(inv) => g0.matmul(&inv),
                    None => g0,
                }
            } else {
                g0
            }
        } else {
            g0
        };
        *da = dr;
    });
}
