//! One planar hexagon: elastic predictor, sliding corrector, contact loss, geometric limits
//! (`docs/h3d-equations.md` §5, §6, §12 HEX_UPDATE), written for Hexagon A (d = d1, e = d2, α = α1,
//! T = T1; Hexagon B by the substitution of §3.2).
//!
//! The step is **branch-free** (every `if` is a select on floats), so the frame loop in
//! `kernel.rs` vectorises. The state keeps (cos α, sin α) instead of α, advanced by the exact
//! rotation by δα, cos(α + δα) = cos α cos δα − sin α sin δα, with series for cos δα and
//! sin δα (truncation δα⁸/8! and δα⁷/7!, below 10⁻²⁸ for the |δα| ≲ 10⁻⁴ of sub-stepped
//! increments, ≈ 2·10⁻¹⁸ at δα = 10⁻²), so no trigonometry is evaluated per frame. α itself
//! is `atan2(s, c)`. N1 = kn (D − d)⁺ and N2 = kn (D − e)⁺ are not stored (§12, "minimal
//! storage"); the spec's update sets them this way after every step anyway.
//! Only cos α is stored (layout.rs); sin α = √(1 − cos²α) is exact on 45° ≤ α ≤ 90°.

/// Constants of the hexagon step (shared by all frames).
#[derive(Clone, Copy, Debug)]
pub struct HexConsts {
    pub kn: f64,
    pub kt: f64,
    /// μ = tan φg.
    pub mu: f64,
    /// Grain diameter D.
    pub dg: f64,
    /// G2 ∈ {0, 1} as a float.
    pub g2: f64,
    /// 1 to keep C_i, 0 to drop it (§5.4, A6).
    pub keep_c: f64,
    /// Lower bound of the overlap D − d in N = kn (D − d): 0, or −∞ when tension is allowed.
    pub gap_min: f64,
    /// Springs of open contacts stay in the system of §5.5 (contact-loss variants A5).
    pub springs_always: bool,
    /// Tension allowed: contacts never open (A5 variant, not recommended).
    pub tension: bool,
    /// A hexagon whose contact 1 is open carries no load (default rules of §6).
    pub unload_on_open: bool,
}

impl HexConsts {
    /// Constants with the default contact-loss rules of §6.
    pub fn new(kn: f64, kt: f64, mu: f64, dg: f64, g2: f64, keep_c: f64) -> HexConsts {
        HexConsts { kn, kt, mu, dg, g2, keep_c, gap_min: 0.0, springs_always: false, tension: false, unload_on_open: true }
    }
}

/// State of one hexagon: (d1, d2, cos α1, sin α1, T1, collapsed ∈ {0, 1}).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hex {
    pub d: f64,
    pub e: f64,
    pub c: f64,
    pub s: f64,
    pub t: f64,
    pub col: f64,
}

impl Hex {
    /// Virgin state: d = e = D, α = α0, T = 0 (§12 Initialization).
    pub fn virgin(dg: f64, alpha0: f64) -> Hex {
        Hex { d: dg, e: dg, c: alpha0.cos(), s: alpha0.sin(), t: 0.0, col: 0.0 }
    }
    /// Opening angle α1 (rad).
    pub fn alpha(&self) -> f64 {
        self.s.atan2(self.c)
    }
    /// N1 = kn (D − d1)⁺, zero when contact 1 is open (§5.4, §6).
    #[inline(always)]
    pub fn n1(&self, k: &HexConsts) -> f64 {
        k.kn * (k.dg - self.d).max(k.gap_min)
    }
    /// N2 = kn (D − d2)⁺.
    #[inline(always)]
    pub fn n2(&self, k: &HexConsts) -> f64 {
        k.kn * (k.dg - self.e).max(k.gap_min)
    }
}

/// What one step reports besides the new state: the Love–Weber sums (S_nn, S_tt) of the new
/// state (Eq. 16), and flags (1.0 / 0.0): contact 1 slid, contact 1 open, collapsed.
#[derive(Clone, Copy, Debug)]
pub struct HexOut {
    pub snn: f64,
    pub stt: f64,
    pub slide: f64,
    pub open: f64,
    pub col: f64,
}

#[inline(always)]
fn sel(c: bool, a: f64, b: f64) -> f64 {
    if c {
        a
    } else {
        b
    }
}

/// Cramer solution of the system of §5.5 with rows (2c, 1, −2ds), (2s, 0, 2dc), (r1, r2, r3)
/// and right-hand side (δl1, δl2, b3): returns (δd1, δd2, δα1, |D|). With the adjugate
/// columns b×r, r×a, a×b: |D| = 2dc r1 − 4d r2 − 2s r3.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn solve3(d: f64, c: f64, s: f64, r1: f64, r2: f64, r3: f64, l1: f64, l2: f64, b3: f64) -> (f64, f64, f64, f64) {
    let (nd, ne, na, det) = solve3_scaled(d, c, s, r1, r2, r3, l1, l2, b3);
    let inv = 1.0 / det;
    (nd * inv, ne * inv, na * inv, det)
}

/// [`solve3`] without the division: (|D| δd1, |D| δd2, |D| δα1, |D|), the numerators of
/// Cramer's rule (the predictor's Mohr–Coulomb test needs only their signs and ratios).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn solve3_scaled(d: f64, c: f64, s: f64, r1: f64, r2: f64, r3: f64, l1: f64, l2: f64, b3: f64) -> (f64, f64, f64, f64) {
    let dc2 = 2.0 * d * c;
    let ds2 = 2.0 * d * s;
    let s2 = 2.0 * s;
    let d4 = 4.0 * d;
    // det = 2dc r1 − 4d r2 − 2s r3, written with fused multiply–adds.
    let a = dc2.mul_add(r1, -(s2 * r3));
    let det = (-d4).mul_add(r2, a);
    let nd = (-dc2 * r2).mul_add(l1, (-ds2.mul_add(r2, r3)).mul_add(l2, dc2 * b3));
    let ne = a.mul_add(l1, (2.0 * c).mul_add(r3, ds2 * r1).mul_add(l2, -d4 * b3));
    let na = (s2 * r2).mul_add(l1, (-2.0 * c).mul_add(r2, r1).mul_add(l2, -s2 * b3));
    (nd, ne, na, det)
}

/// Love–Weber sums of one hexagon (Eq. 16): S_nn = 4 N1 d1 c² + 4 T1 d1 c s + 2 N2 d2,
/// S_tt = 4 N1 d1 s² − 4 T1 d1 c s. Zero when contact 1 is open or the hexagon collapsed (§6).
#[inline(always)]
pub fn love_weber(k: &HexConsts, h: &Hex) -> (f64, f64) {
    let n = h.n1(k);
    let q = h.n2(k);
    let unloaded = k.unload_on_open && h.d >= k.dg;
    let live = sel(!unloaded && h.col == 0.0, 1.0, 0.0);
    let nd = 4.0 * n * h.d;
    let tcs = 4.0 * h.t * h.d * h.c * h.s;
    (live * (nd * h.c * h.c + tcs + 2.0 * q * h.e), live * (nd * h.s * h.s - tcs))
}

/// One increment (δl1, δl2) of one hexagon (§5.8, §6, §12 HEX_UPDATE). Branch-free.
#[inline(always)]
pub fn hex_step(k: &HexConsts, h: Hex, dlp: f64, dlq: f64) -> (Hex, HexOut) {
    hex_correct(k, h, dlp, dlq, hex_predict(k, h, dlp, dlq))
}

/// Steps 1–2 of §5.8: elastic predictor and Mohr–Coulomb test. Returns the sliding code
/// ξ1 ∈ {−1, +1} when contact 1 slides, 0 when it stays elastic (or is open).
#[inline(always)]
pub fn hex_predict(k: &HexConsts, h: Hex, dlp: f64, dlq: f64) -> f64 {
    let Hex { d, e, c, s, t, .. } = h;
    let act1 = (d < k.dg) | k.springs_always;
    let act2 = (e < k.dg) | k.springs_always;
    let n = k.kn * (k.dg - d).max(k.gap_min);
    let sg = s + k.g2;
    let kn1 = sel(act1, k.kn, 0.0);
    let kt1 = sel(act1, k.kt, 0.0);
    let kn2 = sel(act2, k.kn, 0.0);
    // Row 3 of §5.5; an open contact 1 replaces it by (0, 1, 0 | 0) (§6).
    let r2 = sel(act1, -kn2, 1.0);
    let base3 = n * s - t * c;
    // 1. Elastic predictor (A, B, C) = (0, kt d1, 0), as Cramer's numerators: |D| δd1, |D| δα1.
    let (ndd, _, nda, det) = solve3_scaled(d, c, s, kn1 * c, r2, sel(act1, base3 - sg * kt1 * d, 0.0), dlp, dlq, 0.0);
    // 2. Trial forces N_tr = N − kn δd1, T_tr = T + kt d1 δα1 and the Mohr–Coulomb test (seed
    // Appendix 2), all scaled by |det| > 0 (signs and the ratio |T|/N unchanged): no division.
    // ξ = +1 at T_tr = 0.
    let g = sel(det >= 0.0, 1.0, -1.0);
    let ntr = g * n.mul_add(det, -kn1 * ndd);
    let ttr = g * t.mul_add(det, kt1 * d * nda);
    let slide = act1 & (ntr > 0.0) & (ttr.abs() >= k.mu * ntr);
    sel(slide, sel(ttr >= 0.0, 1.0, -1.0), 0.0)
}

/// Steps 3–4 of §5.8 for the sliding code of [`hex_predict`]: final solve with the selected
/// (A1, B1, C1), update, contact loss and collapse (§6), Love–Weber sums of the new state.
#[inline(always)]
pub fn hex_correct(k: &HexConsts, h: Hex, dlp: f64, dlq: f64, code: f64) -> (Hex, HexOut) {
    let Hex { d, e, c, s, t, col } = h;
    let act1 = (d < k.dg) | k.springs_always;
    let act2 = (e < k.dg) | k.springs_always;
    let n = k.kn * (k.dg - d).max(k.gap_min);
    let sg = s + k.g2;
    let kn1 = sel(act1, k.kn, 0.0);
    let kt1 = sel(act1, k.kt, 0.0);
    let kn2 = sel(act2, k.kn, 0.0);
    let r2 = sel(act1, -kn2, 1.0);
    let base3 = n * s - t * c;
    let slide = code != 0.0;
    let xi = code;
    let a1 = sel(slide, k.kn * xi * k.mu, 0.0);
    let b1 = sel(slide, 0.0, kt1 * d);
    let c1 = sel(slide, k.keep_c * (xi * k.mu * n - t), 0.0);
    // Final solve with the selected (A1, B1, C1) (identical to the predictor when elastic).
    let (dd, de, da, det) = solve3(d, c, s, kn1 * c + sg * a1, r2, sel(act1, base3 - sg * b1, 0.0), dlp, dlq, sg * c1);
    // 3. Update geometry; (c, s) rotated by δα (series, see module docs).
    let d_new = d + dd;
    let e_new = e + de;
    let a2 = da * da;
    let cd = 1.0 - a2 * (0.5 - a2 * (1.0 / 24.0 - a2 * (1.0 / 720.0)));
    let sd = da * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0)));
    // (cos, sin)(α + δα) by the rotation; the stored cos α gives sin α = √(1 − cos²α) at the
    // next step (α ∈ [45°, 90°], see layout.rs), so one square root per step.
    let c_new = c.mul_add(cd, -(s * sd));
    let s_new = s.mul_add(cd, c * sd);
    let n_new = k.kn * (k.dg - d_new).max(k.gap_min);
    let t_slide = sel(k.keep_c != 0.0, xi * k.mu * n_new, t - a1 * dd);
    let t_el = t + kt1 * d * da;
    let open = (d_new >= k.dg) & !k.tension;
    let t_new = sel(open, 0.0, sel(slide, t_slide, t_el));
    // 4. Collapse: singular system (|D| < 1e-10·2 d1 kn) or α outside [45°, 90°] (§6, A11):
    // α > 90° ⇔ cos α < 0; α < 45° ⇔ cos α > sin α.
    let singular = act1 & (det.abs() < 1e-10 * 2.0 * d * k.kn);
    let geo = (c_new < 0.0) | (c_new > s_new);
    let frozen = col != 0.0;
    let col_new = frozen | singular | geo;
    let hn = Hex {
        d: sel(col_new, d, d_new),
        e: sel(col_new, e, e_new),
        c: sel(col_new, c, c_new),
        s: sel(col_new, s, s_new),
        t: sel(col_new, t, t_new),
        col: sel(col_new, 1.0, 0.0),
    };
    // Love–Weber of the new state (Eq. 16), inline to reuse n_new.
    let live = sel((open & k.unload_on_open) | col_new, 0.0, 1.0);
    let q_new = k.kn * (k.dg - e_new).max(k.gap_min);
    let nd = 4.0 * n_new * d_new;
    let tcs = 4.0 * t_new * d_new * c_new * s_new;
    let out = HexOut {
        snn: live * (nd * c_new * c_new + tcs + 2.0 * q_new * e_new),
        stt: live * (nd * s_new * s_new - tcs),
        slide: sel(slide & !col_new, 1.0, 0.0),
        open: sel(open & !col_new, 1.0, 0.0),
        col: hn.col,
    };
    (hn, out)
}

/// External forces of the hexagon (22a), (22b): F1 = 2 (N1 c + T1 s), F2 = N1 s − T1 c.
pub fn external_forces(k: &HexConsts, h: &Hex) -> (f64, f64) {
    let n = h.n1(k);
    (2.0 * (n * h.c + h.t * h.s), n * h.s - h.t * h.c)
}

/// The closed-form determinant |D| of §5.5 for given (A1, B1).
pub fn det_closed_form(k: &HexConsts, h: &Hex, a1: f64, b1: f64) -> f64 {
    let (c, s, d, n, t, sg) = (h.c, h.s, h.d, h.n1(k), h.t, h.s + k.g2);
    2.0 * d * k.kn * (2.0 + c * c) + 2.0 * a1 * d * c * sg + 2.0 * b1 * s * sg - 2.0 * n * s * s + 2.0 * t * s * c
}

/// The closed-form 2×2 stiffness K of §5.6 (Eqs. 25–27): [δF1, δF2] = K [δl1, δl2] / |D|.
pub fn stiffness_closed_form(k: &HexConsts, h: &Hex, a1: f64, b1: f64) -> [[f64; 2]; 2] {
    let (c, s, d, n, t, g2, kn) = (h.c, h.s, h.d, h.n1(k), h.t, k.g2, k.kn);
    let k11 = -4.0 * kn * (d * kn * c * c + a1 * d * s * c + b1 * s * s - n * s * s + t * s * c);
    let k12 = -4.0 * kn * (d * kn * s * c + a1 * d * s * s - b1 * s * c + n * s * c - t * c * c)
        - 2.0 * g2 * (a1 * (n * s - t * c) + b1 * kn * c);
    let k21 = -2.0 * kn * (d * kn * s * c - a1 * d * c * c - b1 * s * c + n * s * c + t * s * s);
    let k22 = -2.0 * d * kn * kn * s * s + 2.0 * a1 * d * kn * s * c + (n - b1) * kn * (1.0 + 2.0 * c * c)
        + 2.0 * t * kn * s * c
        + a1 * t
        + g2 * (a1 * (n * c + t * s) - b1 * kn * s);
    [[k11, k12], [k21, k22]]
}
