//! A critical state for the 3D-H soil: the state-dependent rearrangement mechanism
//! (`docs/h3d.md`, "Critical state"; issue 13). Off unless `[material.critical_state]` is given,
//! and then the hexagon model is bit for bit the spec's.
//!
//! The hexagon assembly of a point (the spec's model) is put in series with a **rearrangement
//! mechanism R**: of a host increment δε, the hexagons receive δε_H = δε − δε_R and carry the
//! stress; δε_R is the deformation by which grains change neighbours instead of deforming the
//! contact network. With σ compression positive, p = tr σ/3, n̂ = dev σ/|dev σ|:
//!
//! * (CS1) critical-state line (Li & Wang 1998): e_c(p) = e_Γ − λ_c (p/p_ref)^ξ;
//!   state parameter (Been & Jefferies 1985): ψ = e − e_c(p), with the point's void ratio
//!   e = (1 + e_v)·J0·J − 1 carried by the state (e_v: void ratio of the stress-free packing).
//! * (CS2) mobilised friction sin φ_m = (σ1 − σ3)/(σ1 + σ3) (Mohr–Coulomb, any Lode angle).
//! * (CS3) bounding friction, the interlocking rule of Chang & Hicher (2005):
//!   tan φ_b = (e_c/e)^{n_b} tan φ_cs; the share of the loading shear δγ = −dev δε : n̂ (> 0)
//!   taken by R is χ = min((sin φ_m / sin φ_b)^{n_χ}, 2) (χ > 1 unloads the hexagons: φ_m ≤ φ_b).
//! * (CS4) dilatancy of R, Rowe's stress–dilatancy in the form of Schanz & Vermeer (1996) with the
//!   state-dependent angle of Li & Dafalias (2000): tan φ_d = (e/e_c)^{n_d} tan φ_cs,
//!   sin ψ_R = (sin φ_m − sin φ_d)/(1 − sin φ_m sin φ_d).
//! * (CS5) δε_R = −χ δγ n̂ + ⅓ A_d sin ψ_R √(2/3) χ δγ I (tension positive): the deviatoric part
//!   along −n̂, the volume change (dilation for sin ψ_R > 0) with the magnitude A_d.
//! * (CS6) capacity guard: a loading increment after which the hexagons' φ_m has fallen is redone
//!   with χ = max(χ, 1): the hexagon network is at its own capacity and R takes the loading shear.
//!   The point stays in that mode ("at capacity", φ_m of that moment stored) until R has taken
//!   `probe_strain` of shear (the hexagons are then tried again) or φ_m has dropped below
//!   (1 − `release_drop`) of the stored value (the point was unloaded).
//! * (CS7) V = Ṽ0·J0·J/J_R: the Love–Weber stress is normalised with the volume of the hexagon
//!   network, J_R = Π (1 + tr δε_R) the volume change by rearrangement.
//!
//! * (CS8) φ_cs no stronger than the network: φ_cs,eff = min(φ_cs, φ_H), with φ_H the peak
//!   friction of the hexagon network alone (the spec's model) in drained triaxial compression at
//!   κ = kn/(pD) = `capacity_kappa` (1000: the trapdoor bed). The critical-state angle of a
//!   granular assembly grows with the inter-granular friction and cannot exceed what its contact
//!   network carries (Huang et al. 2014, DEM); without the cap a φg = 5° soil would flow at the
//!   32° of a sand in plane strain, where the hexagons are stronger than in compression.
//!   `cap_phi_cs = false` keeps the uncapped rule.
//!
//! At ψ = 0, φ_b = φ_d = φ_cs: R flows at constant volume and constant φ_m = φ_cs, and the
//! hexagons, whose loading shear R takes, stop changing: a critical state, whatever the initial
//! state. A dense point (ψ < 0) peaks at min(φ_b, the hexagons' capacity) and dilates; a loose one
//! contracts. Where the hexagons are weaker than φ_cs (low κ or small φg), the guard holds them
//! at their capacity and the end state lies on a line parallel to e_c(p) (docs/h3d.md).
//!
//! State after the hexagon fields and J0: [`ST_JR`] J_R, [`ST_CAP`] the stored φ_m of the
//! capacity mode (0 = off), [`ST_PROBE`] R shear since entering it.
//!
//! # References
//! * Been K, Jefferies MG (1985) A state parameter for sands. Géotechnique 35:99–112.
//! * Huang X, Hanley KJ, O'Sullivan C, Kwok CY (2014) Exploring the influence of interparticle
//!   friction on critical state behaviour using DEM. Int J Numer Anal Methods Geomech
//!   38:1276–1297.
//! * Chang CS, Hicher P-Y (2005) An elasto-plastic model for granular materials with
//!   microstructural consideration. Int J Solids Struct 42:4258–4277.
//! * Li XS, Wang Y (1998) Linear representation of steady-state line for sand. J Geotech
//!   Geoenviron Eng 124:1215–1217.
//! * Li XS, Dafalias YF (2000) Dilatancy for cohesionless soils. Géotechnique 50:449–460.
//! * Rowe PW (1962) The stress–dilatancy relation for static equilibrium of an assembly of
//!   particles in contact. Proc R Soc Lond A 269:500–527.
//! * Schanz T, Vermeer PA (1996) Angles of friction and dilatancy of sand. Géotechnique 46:145–151.

use crate::material::MaterialError;
use crate::math::Sym3;
use serde::{Deserialize, Serialize};

/// Point values of the extension, after J0 (offsets from `Layout::j0()`).
pub const ST_JR: usize = 1;
pub const ST_CAP: usize = 2;
pub const ST_PROBE: usize = 3;
/// Number of point values the extension adds.
pub const CS_POINT_VALUES: usize = 3;
/// Largest share χ of (CS3): a point above its bound unloads its hexagons at most as fast as the
/// loading shear (χ − 1 ≤ 1), which brings φ_m back to φ_b in a few host steps without overshoot.
pub const CHI_MAX: f64 = 2.0;

fn d_p_ref() -> f64 {
    101_325.0
}
fn d_lambda() -> f64 {
    0.07
}
fn d_xi() -> f64 {
    1.0
}
fn d_phi_cs() -> f64 {
    32.0
}
fn d_nb() -> f64 {
    5.0
}
fn d_nd() -> f64 {
    6.0
}
fn d_ad() -> f64 {
    1.0
}
fn d_nchi() -> u32 {
    8
}
fn d_true() -> bool {
    true
}
fn d_probe() -> f64 {
    0.01
}
fn d_release() -> f64 {
    0.05
}
fn d_hmin() -> f64 {
    0.02
}
fn d_kappa_cap() -> f64 {
    1000.0
}

/// `[material.critical_state]`: the rearrangement mechanism and its critical-state line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriticalState {
    /// Void ratio e_v of the stress-free packing (default: e0(α0) of Eq. 17).
    #[serde(default)]
    pub void_ratio: Option<f64>,
    /// e_Γ of the critical-state line (CS1), the critical void ratio at p → 0.
    pub e_gamma: f64,
    /// λ_c of the critical-state line (CS1).
    #[serde(default = "d_lambda")]
    pub lambda_c: f64,
    /// ξ of the critical-state line (CS1).
    #[serde(default = "d_xi")]
    pub xi: f64,
    /// Reference pressure p_ref of (CS1) (Pa; default the atmospheric pressure).
    #[serde(default = "d_p_ref")]
    pub p_ref: f64,
    /// Critical-state friction angle φ_cs (degrees).
    #[serde(default = "d_phi_cs")]
    pub phi_cs_deg: f64,
    /// Interlocking exponent n_b of the bounding friction (CS3).
    #[serde(default = "d_nb")]
    pub n_b: f64,
    /// Exponent n_d of the dilatancy angle (CS4).
    #[serde(default = "d_nd")]
    pub n_d: f64,
    /// Dilatancy magnitude A_d (CS5).
    #[serde(default = "d_ad")]
    pub a_d: f64,
    /// Exponent n_χ of the share taken by rearrangement (CS3).
    #[serde(default = "d_nchi")]
    pub n_chi: u32,
    /// Capacity guard (CS6); off only for studies of the mechanism.
    #[serde(default = "d_true")]
    pub capacity_guard: bool,
    /// R shear after which a point at capacity tries its hexagons again (CS6).
    #[serde(default = "d_probe")]
    pub probe_strain: f64,
    /// Relative drop of φ_m that releases a point from the capacity mode (CS6).
    #[serde(default = "d_release")]
    pub release_drop: f64,
    /// Hardening modulus d(sin φ_m)/dγ below which the hexagons count as at their capacity (CS6).
    #[serde(default = "d_hmin")]
    pub capacity_hardening: f64,
    /// Cap φ_cs by the hexagon network's own peak friction (CS8).
    #[serde(default = "d_true")]
    pub cap_phi_cs: bool,
    /// κ = kn/(pD) of the triaxial test that measures the network's peak friction (CS8).
    #[serde(default = "d_kappa_cap")]
    pub capacity_kappa: f64,
}

impl CriticalState {
    /// Check the ranges; messages name the key (`material.critical_state.<key>`).
    pub fn validate(&self) -> Result<(), MaterialError> {
        let k = |name: &str| format!("material.critical_state.{name}");
        let check = |name: &str, v: f64, lo: f64, hi: f64, lo_open: bool| -> Result<(), MaterialError> {
            let bad_lo = if lo_open { v <= lo } else { v < lo };
            if !v.is_finite() || bad_lo || v > hi {
                let a = if lo_open { "(" } else { "[" };
                return Err(MaterialError(format!("{}: {v} is outside {a}{lo}, {hi}]", k(name))));
            }
            Ok(())
        };
        if let Some(e) = self.void_ratio {
            check("void_ratio", e, 0.1, 3.0, false)?;
        }
        check("e_gamma", self.e_gamma, 0.1, 3.0, false)?;
        check("lambda_c", self.lambda_c, 0.0, 1.0, false)?;
        check("xi", self.xi, 0.0, 1.0, true)?;
        check("p_ref", self.p_ref, 0.0, 1e9, true)?;
        check("phi_cs_deg", self.phi_cs_deg, 0.0, 60.0, true)?;
        check("n_b", self.n_b, 0.0, 20.0, false)?;
        check("n_d", self.n_d, 0.0, 20.0, false)?;
        check("a_d", self.a_d, 0.0, 20.0, true)?;
        check("n_chi", self.n_chi as f64, 1.0, 32.0, false)?;
        check("probe_strain", self.probe_strain, 0.0, 1.0, true)?;
        check("release_drop", self.release_drop, 0.0, 1.0, true)?;
        check("capacity_hardening", self.capacity_hardening, 0.0, 100.0, false)?;
        check("capacity_kappa", self.capacity_kappa, 10.0, 1e6, false)?;
        Ok(())
    }
}

/// The extension's constants, derived once (`H3d::new`).
#[derive(Clone, Copy, Debug)]
pub struct CsConsts {
    /// e_v, the void ratio of the stress-free packing.
    pub e_v: f64,
    pub e_gamma: f64,
    pub lambda_c: f64,
    pub xi: f64,
    pub p_ref: f64,
    /// tan φ_cs.
    pub tan_cs: f64,
    pub n_b: f64,
    pub n_d: f64,
    /// A_d √(3/2): volume change of R per unit loading shear δγ and unit sin ψ_R (CS5).
    pub a_dv: f64,
    pub n_chi: i32,
    pub guard: bool,
    pub probe: f64,
    pub keep: f64,
    pub h_min: f64,
}

impl CsConsts {
    /// The constants of `cs` with the critical-state angle `phi_cs_deg` (φ_cs,eff of CS8).
    pub fn new(cs: &CriticalState, e0_alpha: f64, phi_cs_deg: f64) -> CsConsts {
        CsConsts {
            e_v: cs.void_ratio.unwrap_or(e0_alpha),
            e_gamma: cs.e_gamma,
            lambda_c: cs.lambda_c,
            xi: cs.xi,
            p_ref: cs.p_ref,
            tan_cs: phi_cs_deg.to_radians().tan(),
            n_b: cs.n_b,
            n_d: cs.n_d,
            a_dv: cs.a_d * 1.5f64.sqrt(),
            n_chi: cs.n_chi as i32,
            guard: cs.capacity_guard,
            probe: cs.probe_strain,
            keep: 1.0 - cs.release_drop,
            h_min: cs.capacity_hardening,
        }
    }

    /// Critical void ratio e_c(p) (CS1), p in Pa (compression positive).
    #[inline]
    pub fn e_c(&self, p: f64) -> f64 {
        let x = p.max(0.0) / self.p_ref;
        // ξ = 1 (the presets' sand) without the call: pow(x, 1) = x exactly
        self.e_gamma - self.lambda_c * if self.xi == 1.0 { x } else { x.powf(self.xi) }
    }

    /// Void ratio of a point from J0 (initial state against the virgin one) and the host J (CS1).
    #[inline]
    pub fn void_ratio(&self, j0: f64, jacobian: f64) -> f64 {
        (1.0 + self.e_v) * j0 * jacobian - 1.0
    }
}

/// sin φ_m = (σ1 − σ3)/(σ1 + σ3) of a compression-positive stress (CS2), from the invariants
/// (σ1 − σ3 = 2 √(J2/3) · 2 sin(π/3) cos(θ_L) with the Lode angle θ_L = ⅓ acos(…) − π/6);
/// 0 for σ1 + σ3 ≤ 0.
#[inline]
pub fn sin_mobilised(sig: &Sym3) -> f64 {
    let p = sig.mean();
    let d = sig.dev();
    let j2 = 0.5 * d.ddot(&d);
    if !(j2 > 1e-300) {
        return 0.0;
    }
    let a = d.0;
    let j3 = a[0] * a[1] * a[2] + 2.0 * a[3] * a[4] * a[5] - a[0] * a[3] * a[3] - a[1] * a[4] * a[4] - a[2] * a[5] * a[5];
    let c3 = (1.5 * 3f64.sqrt() * j3 / (j2 * j2.sqrt())).clamp(-1.0, 1.0);
    // θ ∈ [0, π/3]: cos(θ + 2π/3) = −½ cos θ − (√3/2) sin θ with sin θ = √(1 − cos²θ) ≥ 0
    let ct = (c3.acos() / 3.0).cos();
    let st = (1.0 - ct * ct).max(0.0).sqrt();
    let r = 2.0 * (j2 / 3.0).sqrt();
    let s1 = p + r * ct;
    let s3 = p - r * 0.5f64.mul_add(ct, 0.5 * 3f64.sqrt() * st);
    if s1 + s3 <= 0.0 {
        return 0.0;
    }
    ((s1 - s3) / (s1 + s3)).clamp(0.0, 1.0)
}

/// x^n: `powi` (repeated multiplication) when n is a small whole number (the presets' n_b = 5,
/// n_d = 6), else `powf`.
#[inline]
fn pow(x: f64, n: f64) -> f64 {
    if n == n.trunc() && (0.0..=16.0).contains(&n) {
        x.powi(n as i32)
    } else {
        x.powf(n)
    }
}

#[inline]
fn sin_of_tan(t: f64) -> f64 {
    t / (1.0 + t * t).sqrt()
}

/// The loading context of one increment: what (CS3)–(CS5) need.
#[derive(Clone, Copy, Debug)]
pub struct Loading {
    /// n̂ = dev σ/|dev σ|.
    pub n_hat: Sym3,
    /// δγ = −dev δε : n̂ > 0.
    pub dgamma: f64,
    pub sin_m: f64,
    /// χ of (CS3) before the guard.
    pub chi_b: f64,
    /// sin φ_d of (CS4).
    pub sin_d: f64,
}

impl CsConsts {
    /// The loading context of δε at the (compression-positive) stress σ and void ratio e, or
    /// `None` when the increment does not load in shear (δγ ≤ 0, p ≤ 0, isotropic σ).
    #[inline]
    pub fn loading(&self, sig: &Sym3, de: &Sym3, e: f64) -> Option<Loading> {
        let p = sig.mean();
        let s = sig.dev();
        let sn = s.ddot(&s).sqrt();
        if !(p > 0.0 && sn > 1e-9 * p && e > 0.0) {
            return None;
        }
        let n_hat = s * (1.0 / sn);
        let dgamma = -de.dev().ddot(&n_hat);
        if !(dgamma > 0.0) {
            return None;
        }
        let r = self.e_c(p) / e; // e_c/e
        let sin_m = sin_mobilised(sig);
        let sin_b = sin_of_tan(self.tan_cs * pow(r, self.n_b));
        let sin_d = sin_of_tan(self.tan_cs / pow(r, self.n_d));
        let chi_b = (sin_m / sin_b).powi(self.n_chi).min(CHI_MAX);
        Some(Loading { n_hat, dgamma, sin_m, chi_b, sin_d })
    }

    /// (δε_H, tr δε_R) for the share χ (CS4, CS5).
    #[inline]
    pub fn split(&self, de: &Sym3, l: &Loading, chi: f64) -> (Sym3, f64) {
        let sin_r = (l.sin_m - l.sin_d) / (1.0 - l.sin_m * l.sin_d);
        let g = chi * l.dgamma;
        let ev = self.a_dv * sin_r * g;
        let third = ev / 3.0;
        (*de + l.n_hat * g - Sym3::diag(third, third, third), ev)
    }
}
