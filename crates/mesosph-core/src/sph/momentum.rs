//! Symmetric momentum equation with the full stress tensor (`sph-fem.md` §A4, Bui et al. 2008):
//!
//! dv_a/dt = Σ_b m_b (σ_a/ρ_a² + σ_b/ρ_b² − Π_ab I + f_ab^n (R_a + R_b)) · ∇_a W_ab + g,
//! f_ab = W(r_ab)/W(Δx).
//!
//! The pair term is antisymmetric in (a, b), so Σ_a m_a dv_a/dt = Σ_a m_a g exactly
//! (up to round-off) — tested in `tests/sph.rs`.

use super::artificial::viscosity;
use super::PairGeometry;
use crate::kernels::Kernel;
use crate::math::{Sym3, Vec3};
use rayon::prelude::*;

/// Parameters of the momentum pass.
#[derive(Clone, Copy, Debug)]
pub struct MomentumParams {
    pub alpha: f64,
    pub beta: f64,
    /// Sound speed c (m/s) of the viscosity.
    pub c: f64,
    pub gravity: Vec3,
    /// Artificial stress: exponent n and W(Δx); `None` when off.
    pub art_stress: Option<(f64, f64)>,
}

/// Pass 2: accelerations from the stress field. `s_rho2[a]` = σ_a/ρ_a², `r_art[a]` = R_a.
#[allow(clippy::too_many_arguments)]
pub fn accelerations<K: Kernel>(
    kernel: K,
    g: PairGeometry<'_>,
    v: &[Vec3],
    m: &[f64],
    rho: &[f64],
    s_rho2: &[Sym3],
    r_art: &[Sym3],
    p: MomentumParams,
    acc: &mut [Vec3],
) {
    let h = g.h;
    let r_sup = K::SUPPORT * h;
    acc.par_iter_mut().enumerate().for_each(|(a, out)| {
        let (idx, sh) = g.nl.row(a);
        let sa = s_rho2[a];
        let ra = if p.art_stress.is_some() { r_art[a] } else { Sym3::ZERO };
        let mut f = Vec3::ZERO;
        for (&b, &s) in idx.iter().zip(sh) {
            let xab = g.x_ab(a, b, s);
            let r2 = xab.norm2();
            let r = r2.sqrt();
            if r >= r_sup || r == 0.0 {
                continue;
            }
            let bi = b as usize;
            let gw = xab * (kernel.dw(r, h) / r);
            let mut t = sa + s_rho2[bi];
            let pi = viscosity(p.alpha, p.beta, p.c, h, 0.5 * (rho[a] + rho[bi]), v[a] - v[bi], xab, r2);
            if pi != 0.0 {
                t.0[0] -= pi;
                t.0[1] -= pi;
                t.0[2] -= pi;
            }
            if let Some((n, w_dx)) = p.art_stress {
                let fab = (kernel.w(r, h) / w_dx).powf(n);
                t += (ra + r_art[bi]) * fab;
            }
            f += t.mul_vec(gw) * m[bi];
        }
        *out = f + p.gravity;
    });
}
