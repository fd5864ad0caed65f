//! Layout of one point's state: one flat `f64` slice, struct-of-arrays by field within blocks
//! of [`CH`] frames (`docs/h3d-equations.md` §12, "State variables per frame").
//!
//! A-only (default), 6 fields: `[d1][d2][ĉ1][T1][l1][l2]`; full A+B, 11 fields:
//! `[d1][d2][ĉ1][T1][d3][d4][ĉ2][T3][l1][l2][l3]` (the minimal storage of §12, with cos α in
//! place of α). ĉ = cos α for a live hexagon and cos α + 4 for a collapsed (frozen) one
//! ([`encode_c`]); sin α = √(1 − cos²α) is exact on the admissible range 45° ≤ α ≤ 90°
//! (sin α ≥ 1/√2), which the collapse rule enforces (§6).
//!
//! The frames are cut into blocks of CH = 32 (the last one may be shorter); block b holds,
//! for its `len` frames, field 0 × len, field 1 × len, …, so the values of one field are
//! contiguous within a block (vectorised loop) and the kernel walks
//! the point's state strictly sequentially (one read stream and one write stream; the plain
//! `[field × nf]` layout was 5× slower out of cache on the project machine because its 12–16
//! strided streams defeated the prefetcher). After the blocks: the point value J0.
//! N1 = kn (D − d1)⁺ and N2 = kn (D − d2)⁺ are recomputed, not stored.
//!
//! J0 is the Jacobian of the initial state relative to the virgin state (set by the initial
//! state functions); the host's `jacobian` (ρ_init/ρ) multiplies it: V = Ṽ0 · J0 · J (§7.2).
//! With the critical-state extension, `point_extra` more point values follow J0
//! (`critical_state.rs`).

use super::kernel::CH;
use super::params::Storage;

/// Field indices and offsets of a point's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub storage: Storage,
    pub nf: usize,
    /// Point values after J0 (0, or those of the critical-state extension).
    pub point_extra: usize,
}

/// Index of field `d1`, … in the A-only layout (hexagon A fields; B is `HEX_B + i`).
pub const F_D: usize = 0;
pub const F_E: usize = 1;
pub const F_C: usize = 2;
pub const F_T: usize = 3;
pub const HEX_B: usize = 4;
/// Stored fields per hexagon.
pub const HEX_FIELDS: usize = 4;

/// Offset of the collapse code in the stored cos α (live: ĉ = c ∈ [0, 1/√2]).
const COL_SHIFT: f64 = 4.0;

/// Stored ĉ of a hexagon with cos α = c and collapse flag `col` (0 or 1).
#[inline(always)]
pub fn encode_c(c: f64, col: f64) -> f64 {
    c + COL_SHIFT * col
}

/// (cos α, sin α, collapsed) from the stored ĉ.
#[inline(always)]
pub fn decode_c(cs: f64) -> (f64, f64, f64) {
    let col = if cs > 0.5 * COL_SHIFT { 1.0 } else { 0.0 };
    let c = cs - COL_SHIFT * col;
    (c, (1.0 - c * c).max(0.0).sqrt(), col)
}

impl Layout {
    /// Number of per-frame fields.
    pub fn nfields(&self) -> usize {
        match self.storage {
            Storage::AOnly => 6,
            Storage::Full => 11,
        }
    }
    /// Values per point: fields × nf + 1 (J0) + the extra point values.
    pub fn len(&self) -> usize {
        self.frames_len() + 1 + self.point_extra
    }
    pub fn is_empty(&self) -> bool {
        false
    }
    pub fn frames_len(&self) -> usize {
        self.nfields() * self.nf
    }
    /// Index of field `f` of frame `k`.
    #[inline]
    pub fn idx(&self, f: usize, k: usize) -> usize {
        let k0 = k - k % CH;
        let len = CH.min(self.nf - k0);
        k0 * self.nfields() + f * len + (k - k0)
    }
    /// Field index of l1 (l2 = l1 + 1, l3 = l1 + 2 in full storage).
    #[inline]
    pub fn f_l1(&self) -> usize {
        match self.storage {
            Storage::AOnly => 4,
            Storage::Full => 8,
        }
    }
    #[inline]
    pub fn j0(&self) -> usize {
        self.frames_len()
    }
    /// Bytes of one state buffer of one point.
    pub fn bytes(&self) -> usize {
        self.len() * 8
    }
}
