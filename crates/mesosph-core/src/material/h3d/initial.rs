//! Initial states (`docs/h3d-equations.md` §8): the isotropic incremental path (tabulated, one hexagon
//! suffices since every frame has the same state on it), the analytic isotropic alternative of
//! §8.1, and the oedometric (K0) path of §8.2. Also the small-strain moduli probe (§9.2).
#![allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a > b)` is meant: it is also true for NaN

use super::hexagon::{hex_step, Hex, HexConsts};
use super::model::H3d;
use super::params::ISO_STEP_SPEC;
use crate::math::Sym3;

/// Mean pressure of an isotropic state (A ≡ B, all frames equal), from Love–Weber:
/// p = (2/3)(S_nn + S_tt)/V = (4/3)(2 N1 d1 + N2 d2)/V (§8.1 closed form).
#[inline]
pub fn iso_pressure(snn: f64, stt: f64, v: f64) -> f64 {
    2.0 / 3.0 * (snn + stt) / v
}

/// One point of the isotropic path.
#[derive(Clone, Copy, Debug)]
pub struct IsoPoint {
    pub hex: Hex,
    pub l1: f64,
    pub l2: f64,
    /// J relative to the virgin state (J ← J (1 + tr δε)).
    pub j: f64,
    /// Mean pressure (Pa, compression positive).
    pub p: f64,
}

/// The isotropic path from the virgin state, δε = −δ I per step (§8.1), tabulated. Below
/// [`ISO_FINE_P_MAX`] the step is `step` and every `stride`-th point is stored (a fine step keeps
/// the table as small as with 2·10⁻⁶); above it, steps of `max(step, 2·10⁻⁶)`, every point stored.
#[derive(Clone, Debug)]
pub struct IsoTable {
    pub step: f64,
    pub stride: usize,
    pub pts: Vec<IsoPoint>,
}

/// Mean pressure (Pa) up to which the isotropic path keeps its fine step: the beds and the
/// element tests of the trapdoor sand (1–100 kPa); beyond, 2·10⁻⁶ resolves the path (its strain
/// is then ≥ 10⁻² per component).
pub const ISO_FINE_P_MAX: f64 = 1.0e5;

/// One isotropic increment δε = −δ I of one hexagon (plus lengths and J). `v0` is Ṽ0 for
/// V = Ṽ0·J, or `None` for the current meso volume Ṽ = l2² (l1 + 2 d2)/6 (§7.2; all frames
/// equal, so l3 = l2 and d4 = d2).
pub fn iso_advance(hc: &HexConsts, v0: Option<f64>, p: &IsoPoint, delta: f64) -> IsoPoint {
    let (h, o) = hex_step(hc, p.hex, -delta * p.l1, -delta * p.l2);
    let j = p.j * (1.0 - 3.0 * delta);
    let (l1, l2) = (p.l1 - delta * p.l1, p.l2 - delta * p.l2);
    let v = match v0 {
        Some(v0) => v0 * j,
        None => l2 * l2 * (l1 + 2.0 * h.e) / 6.0,
    };
    IsoPoint { hex: h, l1, l2, j, p: iso_pressure(o.snn, o.stt, v) }
}

impl IsoTable {
    /// Integrate from the virgin state until p ≥ `p_max` (steps and storage as the type says;
    /// stride = round(2·10⁻⁶ / step), at least 1).
    pub fn build(hc: &HexConsts, alpha0: f64, v0: Option<f64>, l1_0: f64, l2_0: f64, step: f64, p_max: f64) -> IsoTable {
        let mut t = IsoTable { step, stride: ((ISO_STEP_SPEC / step).round() as usize).max(1), pts: Vec::new() };
        let mut cur = IsoPoint { hex: Hex::virgin(hc.dg, alpha0), l1: l1_0, l2: l2_0, j: 1.0, p: 0.0 };
        t.pts.push(cur);
        let mut strain = 0.0; // at most 0.5 of strain per component (as before: 0.5 / step steps)
        let mut k = 0usize;
        while cur.p < p_max && strain < 0.5 {
            let fine = cur.p < ISO_FINE_P_MAX;
            let d = t.step_at(&cur);
            let n = iso_advance(hc, v0, &cur, d);
            if !(n.p > cur.p) {
                break; // no further stiffening possible (collapsed or open)
            }
            cur = n;
            strain += d;
            k += 1;
            // every point in the coarse part, and the first one there (where the step changes)
            if k % t.stride == 0 || !fine || cur.p >= ISO_FINE_P_MAX {
                t.pts.push(cur);
            }
        }
        t
    }

    /// The step the path takes from point `q`.
    #[inline]
    fn step_at(&self, q: &IsoPoint) -> f64 {
        if q.p < ISO_FINE_P_MAX {
            self.step
        } else {
            self.step.max(ISO_STEP_SPEC)
        }
    }

    /// The state at p0: from the last stored point with p ≤ p0, continue the path to the
    /// increment that passes p0 and redo it scaled by linear interpolation (as the reference runs
    /// do); beyond the table, the same from its last point.
    pub fn at(&self, hc: &HexConsts, v0: Option<f64>, p0: f64) -> IsoPoint {
        // Last stored point with p ≤ p0 (p is increasing along the path; pts[0].p = 0).
        let lo = self.pts.partition_point(|q| q.p <= p0).max(1) - 1;
        let mut cur = self.pts[lo];
        for _ in 0..10_000_000 {
            let d = self.step_at(&cur);
            let n = iso_advance(hc, v0, &cur, d);
            if n.p >= p0 {
                let f = (p0 - cur.p) / (n.p - cur.p);
                return iso_advance(hc, v0, &cur, f * d);
            }
            if !(n.p > cur.p) {
                return n;
            }
            cur = n;
        }
        cur
    }
}

/// Analytic isotropic state of §8.1 (not the incremental one): T1 = 0, α = α0,
/// N2 = N1 cos α0, d = D − N/kn, J0 = (l1 l2²)/(l1,0 l2,0²) (the affine volume ratio of the
/// frame), with N1 scaled by a fixed point so that the model's p equals p0 exactly, starting
/// from the closed form N1 = p0 D² sin²α0 (3 + 2 cos α0)/[2 (2 + cos α0)]. Returns the host
/// stress.
pub fn init_isotropic_analytic(m: &H3d, p0: f64, st: &mut [f64]) -> Sym3 {
    let a0 = m.params.alpha0_deg.to_radians();
    let (c, s) = (a0.cos(), a0.sin());
    let (dg, kn) = (m.hc.dg, m.hc.kn);
    let mut n1 = p0 * dg * dg * s * s * (3.0 + 2.0 * c) / (2.0 * (2.0 + c));
    let set = |n1: f64, st: &mut [f64]| {
        let d1 = dg - n1 / kn;
        let d2 = dg - n1 * c / kn;
        let (l1, l2) = (d2 + 2.0 * d1 * c, 2.0 * d1 * s);
        let j = l1 * l2 * l2 / (m.l1_0 * m.l2_0 * m.l2_0);
        m.set_uniform(st, &Hex { d: d1, e: d2, c, s, t: 0.0, col: 0.0 }, l1, l2, j);
        -m.stress(st, 1.0).mean()
    };
    for _ in 0..100 {
        let p = set(n1, st);
        let n_new = n1 * p0 / p;
        let done = ((n_new - n1) / n1).abs() < 1e-15;
        n1 = n_new;
        if done {
            break;
        }
    }
    set(n1, st);
    m.stress(st, 1.0)
}

/// Oedometric (K0) states of §8.2 for many vertical stresses at once: one 1D-compression path
/// (δε = −δ e3⊗e3, zero lateral strain, from the virgin state) is integrated with the full
/// model, and each target σv (Pa, compression positive) gets the state of the last increment
/// scaled by linear interpolation. `states` holds `sigma_v.len()` consecutive point states.
/// Returns the host stresses (tension positive); targets ≤ 0 get the virgin state.
pub fn init_k0_many(m: &H3d, sigma_v: &[f64], states: &mut [f64]) -> Vec<Sym3> {
    let n = m.state_len();
    assert_eq!(states.len(), n * sigma_v.len());
    let mut order: Vec<usize> = (0..sigma_v.len()).collect();
    order.sort_by(|&a, &b| sigma_v[a].total_cmp(&sigma_v[b]));
    let mut out = vec![Sym3::ZERO; sigma_v.len()];
    let mut cur = vec![0.0; n];
    let mut prev = vec![0.0; n];
    m.virgin_state(&mut cur);
    let delta = m.params.iso_step();
    let de = Sym3::diag(0.0, 0.0, -delta);
    let (mut j, mut sv) = (1.0, 0.0);
    let mut it = order.into_iter().peekable();
    let mut steps = 0usize;
    while let Some(&i) = it.peek() {
        if sigma_v[i] <= 0.0 {
            m.virgin_state(&mut states[i * n..(i + 1) * n]);
            it.next();
            continue;
        }
        prev.copy_from_slice(&cur);
        let r = m.step(&de, &mut cur);
        let j_new = j * (1.0 - delta);
        let sv_new = -m.stress_from_sums(&r, &cur, j_new).0[2];
        steps += 1;
        while let Some(&i) = it.peek() {
            if sigma_v[i] > sv_new && steps < 2_000_000 {
                break;
            }
            let f = ((sigma_v[i] - sv) / (sv_new - sv)).clamp(0.0, 1.0);
            let s = &mut states[i * n..(i + 1) * n];
            s.copy_from_slice(&prev);
            m.step(&(de * f), s);
            s[m.layout.j0()] = j * (1.0 - f * delta);
            out[i] = m.stress(s, 1.0);
            it.next();
        }
        j = j_new;
        sv = sv_new;
    }
    out
}

/// Oedometric (K0) state of one point at vertical stress σv (§8.2).
pub fn init_k0(m: &H3d, sigma_v: f64, st: &mut [f64]) -> Sym3 {
    init_k0_many(m, &[sigma_v], st)[0]
}

/// Small-strain (K, G) of the model (§9.2), probed once around the isotropic state at
/// κ = kn/(p D) = 1000: K from an isotropic increment, G from a pure shear increment, each
/// 10⁻⁹ (elastic: T1/N1 on the isotropic path stays below tan φg for φg ≳ 4°).
pub fn probe_moduli(m: &H3d) -> (f64, f64) {
    let p = m.params.kn / (1000.0 * m.params.grain_diameter);
    let mut st = vec![0.0; m.state_len()];
    let s0 = m.init_isotropic(p, &mut st);
    let eps = 1e-9;
    let mut a = st.clone();
    let r = m.step(&Sym3::diag(-eps, -eps, -eps), &mut a);
    let s1 = m.stress_from_sums(&r, &a, 1.0 - 3.0 * eps);
    let k = (s0.mean() - s1.mean()) / (3.0 * eps);
    let mut b = st.clone();
    let r = m.step(&Sym3([0.0, 0.0, 0.0, 0.0, 0.0, eps]), &mut b);
    let s2 = m.stress_from_sums(&r, &b, 1.0);
    let g = (s2.0[5] - s0.0[5]) / (2.0 * eps);
    (k, g)
}
