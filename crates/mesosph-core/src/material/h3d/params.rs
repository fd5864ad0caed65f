//! Parameters of the 3D-H model (`docs/h3d-equations.md` §9, the configurable choices table) and their
//! validation. The serde names are the public keys of the `[material]` table (issue 5).

use super::critical_state::CriticalState;
use crate::material::MaterialError;
use serde::{Deserialize, Serialize};

/// How the two hexagons of a frame are stored (`docs/h3d-equations.md` §7.3, §12).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Storage {
    /// Hexagon A only, its contribution doubled (exact for nψ even; default).
    #[default]
    AOnly,
    /// Hexagons A and B stored and updated separately (same stress to round-off).
    Full,
}

/// Contact-loss rules (`docs/h3d-equations.md` §6, A5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ContactLoss {
    /// Default: an open contact has zero force and its springs are switched off; a hexagon
    /// whose contact 1 is open carries no load; re-closing restarts T at 0.
    #[default]
    SpringsOff,
    /// Sensitivity variant of the public 2D code: zero the forces of open contacts, keep their
    /// springs in the system.
    KeepSprings,
    /// Tension allowed (not recommended: cohesion-like strength).
    Tension,
}

/// Normalisation volume V of the average (§7.2, A4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Volume {
    /// Default: V = Ṽ0 · J.
    #[default]
    InitialJ,
    /// V = Σ_k w_k Ṽ_k with the current meso volumes Ṽ = l2 l3 (l1 + d2 + d4)/6.
    Current,
}

fn default_kn() -> f64 {
    1.0e4
}
fn default_kt() -> f64 {
    5.0e3
}
fn default_phi_g() -> f64 {
    30.0
}
fn default_alpha0() -> f64 {
    60.0
}
fn default_d() -> f64 {
    1.0e-3
}
fn default_quadrature() -> [usize; 3] {
    [8, 4, 4]
}
fn default_true() -> bool {
    true
}
/// Isotropic step of the spec's model (the reference runs: δε = −2·10⁻⁶ I).
pub const ISO_STEP_SPEC: f64 = 2.0e-6;
/// Isotropic step with the critical-state extension: the state the shearing starts from at the
/// beds' 1–10 kPa is converged only below about 5·10⁻⁷ (a coarser step lets the inclined contacts
/// slide during the compression and picks a weaker branch: 3–4° lower peaks, docs/h3d.md).
pub const ISO_STEP_CRITICAL_STATE: f64 = 1.0e-7;
fn default_iso_pmax() -> f64 {
    1.0e6
}

/// Parameters of the 3D-H model. Defaults: the spec's project defaults (G2 = 0, (8, 4, 4),
/// A-only storage, C_i kept) and the R2 contact parameters (κ = 100 at 100 kPa, D = 1 mm).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct H3dParams {
    /// Normal contact stiffness kn (N/m).
    #[serde(default = "default_kn")]
    pub kn: f64,
    /// Tangential contact stiffness kt (N/m).
    #[serde(default = "default_kt")]
    pub kt: f64,
    /// Intergranular friction angle φg (degrees), μ = tan φg.
    #[serde(default = "default_phi_g")]
    pub phi_g_deg: f64,
    /// Initial opening angle α0 (degrees), 45–90 (§3.3).
    #[serde(default = "default_alpha0")]
    pub alpha0_deg: f64,
    /// Grain diameter D (m).
    #[serde(default = "default_d")]
    pub grain_diameter: f64,
    /// Hexagon closure flag G2 ∈ {0, 1} (§5.3, A1). Default 0.
    #[serde(default)]
    pub g2: u8,
    /// (nθ, nφ, nψ) on the reduced domain (§7.3). Default (8, 4, 4).
    #[serde(default = "default_quadrature")]
    pub quadrature: [usize; 3],
    /// Hexagon storage (`"a_only"` default, or `"full"`).
    #[serde(default)]
    pub storage: Storage,
    /// Keep the plastic correction term C_i (§5.4, A6). Default true.
    #[serde(default = "default_true")]
    pub keep_c: bool,
    /// Contact-loss rules (`"springs_off"` default, `"keep_springs"`, `"tension"`).
    #[serde(default)]
    pub contact_loss: ContactLoss,
    /// Normalisation volume (`"initial_j"` default, `"current"`).
    #[serde(default)]
    pub volume: Volume,
    /// Isotropic strain step of the tabulated isotropic path (§8.1) and of the K0 path; default
    /// (None) [`ISO_STEP_SPEC`] as in the reference runs, [`ISO_STEP_CRITICAL_STATE`] with the
    /// critical-state extension ([`H3dParams::iso_step`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iso_strain_step: Option<f64>,
    /// The isotropic path is tabulated up to this mean pressure (Pa); `init_state` beyond it
    /// continues the path incrementally (slower, same result).
    #[serde(default = "default_iso_pmax")]
    pub iso_table_p_max: f64,
    /// The critical-state extension (`critical_state.rs`); `None` (default) is the spec's model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub critical_state: Option<CriticalState>,
}

impl Default for H3dParams {
    fn default() -> Self {
        H3dParams {
            kn: default_kn(),
            kt: default_kt(),
            phi_g_deg: default_phi_g(),
            alpha0_deg: default_alpha0(),
            grain_diameter: default_d(),
            g2: 0,
            quadrature: default_quadrature(),
            storage: Storage::AOnly,
            keep_c: true,
            contact_loss: ContactLoss::SpringsOff,
            volume: Volume::InitialJ,
            iso_strain_step: None,
            iso_table_p_max: default_iso_pmax(),
            critical_state: None,
        }
    }
}

impl H3dParams {
    /// The isotropic strain step in use (see `iso_strain_step`).
    pub fn iso_step(&self) -> f64 {
        self.iso_strain_step.unwrap_or(if self.critical_state.is_some() { ISO_STEP_CRITICAL_STATE } else { ISO_STEP_SPEC })
    }

    /// Check the admissible ranges; the message names the key (`material.<key>`).
    pub fn validate(&self) -> Result<(), MaterialError> {
        let err = |m: String| Err(MaterialError(m));
        let finite = [
            ("kn", self.kn),
            ("kt", self.kt),
            ("phi_g_deg", self.phi_g_deg),
            ("alpha0_deg", self.alpha0_deg),
            ("grain_diameter", self.grain_diameter),
            ("iso_strain_step", self.iso_step()),
            ("iso_table_p_max", self.iso_table_p_max),
        ];
        for (k, v) in finite {
            if !v.is_finite() {
                return err(format!("material.{k}: {v} is not a finite number"));
            }
        }
        if !(45.0..=90.0).contains(&self.alpha0_deg) {
            return err(format!("material.alpha0_deg: {} is outside 45–90", self.alpha0_deg));
        }
        if self.kn <= 0.0 {
            return err(format!("material.kn: {} must be positive (N/m)", self.kn));
        }
        if self.kt <= 0.0 {
            return err(format!("material.kt: {} must be positive (N/m)", self.kt));
        }
        if !(self.phi_g_deg > 0.0 && self.phi_g_deg < 60.0) {
            return err(format!("material.phi_g_deg: {} is outside (0, 60) (exclusive)", self.phi_g_deg));
        }
        if self.grain_diameter <= 0.0 {
            return err(format!("material.grain_diameter: {} must be positive (m)", self.grain_diameter));
        }
        if self.g2 > 1 {
            return err(format!("material.g2: {} must be 0 or 1", self.g2));
        }
        let names = ["n_theta", "n_phi", "n_psi"];
        for (i, &n) in self.quadrature.iter().enumerate() {
            if n == 0 {
                return err(format!("material.quadrature: {:?} has zero {} count", self.quadrature, names[i]));
            }
        }
        if self.quadrature[0] < 3 {
            return err(format!(
                "material.quadrature: n_theta = {} must be at least 3 (isotropy of the direction set, §7.3)",
                self.quadrature[0]
            ));
        }
        if self.storage == Storage::AOnly && self.quadrature[2] % 2 == 1 {
            return err(format!(
                "material.quadrature: n_psi = {} is odd; A-only storage needs n_psi even (§7.3) — use storage = \"full\"",
                self.quadrature[2]
            ));
        }
        if self.iso_step() <= 0.0 || self.iso_step() > 1e-3 {
            return err(format!("material.iso_strain_step: {} is outside (0, 1e-3]", self.iso_step()));
        }
        if self.iso_table_p_max <= 0.0 {
            return err(format!("material.iso_table_p_max: {} must be positive (Pa)", self.iso_table_p_max));
        }
        if let Some(cs) = &self.critical_state {
            cs.validate()?;
        }
        Ok(())
    }

    /// κ = kn/(p D) at mean pressure p (§9.2).
    pub fn kappa(&self, p: f64) -> f64 {
        self.kn / (p * self.grain_diameter)
    }

    /// Virgin meso volume Ṽ0 = (2/3) D³ sin²α0 (3 + 2 cos α0) (§3.3).
    pub fn v0(&self) -> f64 {
        let a = self.alpha0_deg.to_radians();
        let d = self.grain_diameter;
        2.0 / 3.0 * d * d * d * a.sin().powi(2) * (3.0 + 2.0 * a.cos())
    }
}

/// Initial void ratio of the mesostructure, Eq. (17) (§3.3):
/// e0 = (2/π)(3 + 2 cos α0) sin²α0 − 1.
pub fn void_ratio_e0(alpha0_deg: f64) -> f64 {
    let a = alpha0_deg.to_radians();
    2.0 / std::f64::consts::PI * (3.0 + 2.0 * a.cos()) * a.sin().powi(2) - 1.0
}

/// Inverse of Eq. (17) on the branch 45° ≤ α0 ≤ 74.7° (§3.3, A13), by bisection.
/// Returns `None` outside [e0(45°), e0max].
pub fn alpha0_from_e0(e0: f64) -> Option<f64> {
    let amax = (((21.0f64).sqrt() - 3.0) / 6.0).acos().to_degrees();
    let (mut lo, mut hi) = (45.0, amax);
    if e0 < void_ratio_e0(lo) - 1e-12 || e0 > void_ratio_e0(hi) + 1e-12 {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if void_ratio_e0(mid) < e0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}
