//! Layout of one point's state: one flat `f64` slice, struct-of-arrays by field
//! (`3dh-model.md` §12, "State variables per frame").
//!
//! A-only (default), 8 fields × nf: `[d1][d2][cos α1][sin α1][T1][collapsed][l1][l2]`, then
//! the point value J0. Full A+B, 15 fields × nf: `[d1][d2][cos α1][sin α1][T1][collapsedA]
//! [d3][d4][cos α2][sin α2][T3][collapsedB][l1][l2][l3]`, then J0. `[f]` is one array of nf
//! values (frame k at `f·nf + k`). N1 = kn (D − d1)⁺ and N2 = kn (D − d2)⁺ are recomputed.
//!
//! J0 is the Jacobian of the initial state relative to the virgin state (set by the initial
//! state functions); the host's `jacobian` (ρ_init/ρ) multiplies it: V = Ṽ0 · J0 · J (§7.2).

use super::params::Storage;

/// Field indices and offsets of a point's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub storage: Storage,
    pub nf: usize,
}

/// Index of field `d1`, … in the A-only layout (hexagon A fields; B is `HEX_B + i`).
pub const F_D: usize = 0;
pub const F_E: usize = 1;
pub const F_C: usize = 2;
pub const F_S: usize = 3;
pub const F_T: usize = 4;
pub const F_COL: usize = 5;
pub const HEX_B: usize = 6;

impl Layout {
    /// Number of per-frame fields.
    pub fn nfields(&self) -> usize {
        match self.storage {
            Storage::AOnly => 8,
            Storage::Full => 15,
        }
    }
    /// Values per point: fields × nf + 1 (J0).
    pub fn len(&self) -> usize {
        self.frames_len() + 1
    }
    pub fn is_empty(&self) -> bool {
        false
    }
    pub fn frames_len(&self) -> usize {
        self.nfields() * self.nf
    }
    /// Offset of hexagon field `i` (0–5 for A, 6–11 for B in full storage).
    #[inline]
    pub fn off(&self, i: usize) -> usize {
        i * self.nf
    }
    #[inline]
    pub fn l1(&self) -> usize {
        self.off(match self.storage {
            Storage::AOnly => 6,
            Storage::Full => 12,
        })
    }
    #[inline]
    pub fn l2(&self) -> usize {
        self.l1() + self.nf
    }
    /// Offset of l3 (full storage only; equals l2 + nf).
    #[inline]
    pub fn l3(&self) -> usize {
        self.l2() + self.nf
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
