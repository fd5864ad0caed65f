//! The 3D-H micromechanical model (Xiong, Nicot & Yin 2017), as specified in
//! `docs/h3d-equations.md` (section numbers §1–§13, seed equations (13)–(31),
//! ambiguities A1–A14 are cited in the code).
//!
//! * [`params`]: `H3dParams` (the `[material]` keys) and validation; e0(α0), Eq. (17).
//! * [`directions`]: quadrature on the reduced domain and the per-frame tables (§4.1, §7.3).
//! * [`hexagon`]: one hexagon step, branch-free (§5, §6, §12 HEX_UPDATE).
//! * [`layout`] and [`kernel`]: the struct-of-arrays state of a point and the frame loop.
//! * [`model`]: `H3d`, the `Constitutive` impl (§7, §12, §13).
//! * [`initial`]: isotropic (incremental, tabulated; analytic) and K0 initial states (§8).
//! * [`mesostress`]: σ̃n^I(φ), σ̃t^I(φ) of one point (§10).
//! * [`plastic_strain`]: the host's equivalent plastic strain increment (issue 5, item 5).
//! * [`critical_state`]: the critical-state extension (rearrangement mechanism).
//! * [`reference_curves`]: the triaxial curves a kernel change must keep (its precision check).
//! * [`bench`]: the update benchmark's batches of states (`cargo bench --bench h3d`, `mesosph bench h3d`).
//!
//! # References
//! * Xiong H, Nicot F, Yin Z-Y (2017) A three-dimensional micromechanically based model.
//!   IJNAMG 41:1669–1686.
//! * Xiong H, Nicot F, Yin Z-Y (2019) From micro scale to boundary value problem: using a
//!   micromechanically based model. Acta Geotech 14:1307–1323.
//! * Xiong H, Yin Z-Y, Nicot F (2020) Programming a micro-mechanical model of granular
//!   materials in Julia. Adv Eng Softw 145:102816.
//! * Xiong H, Qiu Y, Shi Z, Wang Z, Chen X (2024) Acta Geotech 19:2419–2443 (the seed).
//! * Nicot F, Darve F (2011) The H-microdirectional model. Mech Mater 43:918–929.

pub mod bench;
pub mod critical_state;
pub mod directions;
pub mod hexagon;
pub mod initial;
pub mod kernel;
pub mod layout;
pub mod mesostress;
pub mod model;
pub mod params;
pub mod plastic_strain;
pub mod reference_curves;

pub use initial::{init_isotropic_analytic, init_k0, init_k0_many};
pub use mesostress::{meso_stress, MesoProfile};
pub use critical_state::CriticalState;
pub use model::H3d;
pub use params::{alpha0_from_e0, void_ratio_e0, ContactLoss, H3dParams, Storage, Volume};
pub use plastic_strain::plastic_strain_increment;
