//! The per-point frame loop (`3dh-model.md` §12, H3D_UPDATE): localisation (Eq. 13),
//! hexagon steps, Love–Weber sums and the averaged stress (Eq. 15, §7.3), over the
//! struct-of-arrays state of one point.
//!
//! Frames are processed in chunks of [`CH`]; per-lane accumulators (one per frame slot of a
//! chunk) are summed in a fixed order at the end, so the result is independent of threads and
//! of the SIMD width. The same inlined code is compiled twice, for the baseline target and
//! with AVX2 enabled (selected at run time); IEEE operations are lane-wise and no FMA
//! contraction happens, so both give bit-identical results.

use super::hexagon::{hex_step, Hex, HexConsts};
use super::layout::Layout;
use super::model::H3d;
use super::params::Storage;
use crate::math::Sym3;

/// Frames per chunk.
pub const CH: usize = 32;

/// Result of one point update: S = Σ_k w_k (…) (unnormalised, compression positive) and the
/// quadrature-weighted fractions of hexagons that slid, are open, are collapsed.
#[derive(Clone, Copy, Debug, Default)]
pub struct PointSums {
    pub s: [f64; 6],
    pub slide: f64,
    pub open: f64,
    pub col: f64,
}

struct Acc {
    s: [[f64; CH]; 6],
    slide: [f64; CH],
    open: [f64; CH],
    col: [f64; CH],
}

impl Acc {
    fn new() -> Acc {
        Acc { s: [[0.0; CH]; 6], slide: [0.0; CH], open: [0.0; CH], col: [0.0; CH] }
    }
    fn finish(&self, scale: f64, fscale: f64) -> PointSums {
        let mut r = PointSums::default();
        for q in 0..6 {
            let mut a = 0.0;
            for j in 0..CH {
                a += self.s[q][j];
            }
            r.s[q] = a * scale;
        }
        let sum = |v: &[f64; CH]| v.iter().fold(0.0, |a, b| a + b) * fscale;
        r.slide = sum(&self.slide);
        r.open = sum(&self.open);
        r.col = sum(&self.col);
        r
    }
}

/// Field offsets of one hexagon within a point's state.
#[derive(Clone, Copy)]
struct HexFields {
    d: usize,
    e: usize,
    c: usize,
    s: usize,
    t: usize,
    col: usize,
}

/// One hexagon pass over frames [k0, k0 + len) of `buf`, in place (the chunk is read whole
/// before it is written).
/// `lq` is the offset of the transverse length (l2 for A, l3 for B), `qq` its direction table.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn hex_pass(
    hc: &HexConsts,
    f: HexFields,
    l1: usize,
    lq: usize,
    k0: usize,
    len: usize,
    buf: &mut [f64],
    enn: &[f64; CH],
    eqq: &[f64; CH],
    w: &[f64],
    snn: &mut [f64; CH],
    sqq: &mut [f64; CH],
    acc: &mut Acc,
) {
    let src: &[f64] = buf;
    let (sd, se, sc, ss, st, scol) = (
        &src[f.d + k0..f.d + k0 + len],
        &src[f.e + k0..f.e + k0 + len],
        &src[f.c + k0..f.c + k0 + len],
        &src[f.s + k0..f.s + k0 + len],
        &src[f.t + k0..f.t + k0 + len],
        &src[f.col + k0..f.col + k0 + len],
    );
    let (sl1, slq) = (&src[l1 + k0..l1 + k0 + len], &src[lq + k0..lq + k0 + len]);
    let w = &w[k0..k0 + len];
    let mut out = [[0.0f64; CH]; 6];
    for j in 0..len {
        let h = Hex { d: sd[j], e: se[j], c: sc[j], s: ss[j], t: st[j], col: scol[j] };
        let (hn, o) = hex_step(hc, h, sl1[j] * enn[j], slq[j] * eqq[j]);
        out[0][j] = hn.d;
        out[1][j] = hn.e;
        out[2][j] = hn.c;
        out[3][j] = hn.s;
        out[4][j] = hn.t;
        out[5][j] = hn.col;
        snn[j] += w[j] * o.snn;
        sqq[j] = w[j] * o.stt;
        acc.slide[j] += w[j] * o.slide;
        acc.open[j] += w[j] * o.open;
        acc.col[j] += w[j] * o.col;
    }
    for (q, off) in [f.d, f.e, f.c, f.s, f.t, f.col].into_iter().enumerate() {
        buf[off + k0..off + k0 + len].copy_from_slice(&out[q][..len]);
    }
}

#[inline(always)]
fn localise(tab: &[Vec<f64>; 6], de: &[f64; 6], k0: usize, len: usize, out: &mut [f64; CH]) {
    let t: [&[f64]; 6] = std::array::from_fn(|q| &tab[q][k0..k0 + len]);
    for j in 0..len {
        out[j] = t[0][j] * de[0] + t[1][j] * de[1] + t[2][j] * de[2] + t[3][j] * de[3] + t[4][j] * de[4] + t[5][j] * de[5];
    }
}

#[inline(always)]
fn accumulate(tab: &[Vec<f64>; 6], k0: usize, len: usize, sv: &[f64; CH], acc: &mut Acc) {
    for q in 0..6 {
        let t = &tab[q][k0..k0 + len];
        let a = &mut acc.s[q][..len];
        for j in 0..len {
            a[j] += sv[j] * t[j];
        }
    }
}

#[inline(always)]
fn update_impl(m: &H3d, de: &Sym3, buf: &mut [f64]) -> PointSums {
    let lay: &Layout = &m.layout;
    let dirs = &m.dirs;
    let nf = dirs.nf;
    // Tensor shear doubled once, so n·δε·n = Σ_q (n⊗n)_q δε̂_q (Eq. 13).
    let e = de.0;
    let eh = [e[0], e[1], e[2], 2.0 * e[3], 2.0 * e[4], 2.0 * e[5]];
    let fa = HexFields { d: lay.off(0), e: lay.off(1), c: lay.off(2), s: lay.off(3), t: lay.off(4), col: lay.off(5) };
    let full = lay.storage == Storage::Full;
    let fb = HexFields { d: lay.off(6), e: lay.off(7), c: lay.off(8), s: lay.off(9), t: lay.off(10), col: lay.off(11) };
    let (l1, l2, l3) = (lay.l1(), lay.l2(), lay.l3());
    let mut acc = Acc::new();
    let mut k0 = 0;
    while k0 < nf {
        let len = CH.min(nf - k0);
        let (mut enn, mut ett, mut eww) = ([0.0; CH], [0.0; CH], [0.0; CH]);
        localise(&dirs.nn, &eh, k0, len, &mut enn);
        localise(&dirs.tt, &eh, k0, len, &mut ett);
        let (mut snn, mut stt, mut sww) = ([0.0; CH], [0.0; CH], [0.0; CH]);
        hex_pass(&m.hc, fa, l1, l2, k0, len, buf, &enn, &ett, &dirs.weight, &mut snn, &mut stt, &mut acc);
        if full {
            localise(&dirs.ww, &eh, k0, len, &mut eww);
            hex_pass(&m.hc, fb, l1, l3, k0, len, buf, &enn, &eww, &dirs.weight, &mut snn, &mut sww, &mut acc);
            accumulate(&dirs.ww, k0, len, &sww, &mut acc);
            let d3 = &mut buf[l3 + k0..l3 + k0 + len];
            for j in 0..len {
                d3[j] += d3[j] * eww[j];
            }
        }
        accumulate(&dirs.nn, k0, len, &snn, &mut acc);
        accumulate(&dirs.tt, k0, len, &stt, &mut acc);
        for (off, ee) in [(l1, &enn), (l2, &ett)] {
            let d = &mut buf[off + k0..off + k0 + len];
            for j in 0..len {
                d[j] += d[j] * ee[j];
            }
        }
        k0 += len;
    }
    // A-only: the contribution of A is doubled (§7.3); fractions count A and B together.
    if full {
        acc.finish(1.0, 0.5)
    } else {
        acc.finish(2.0, 1.0)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn update_avx2(m: &H3d, de: &Sym3, buf: &mut [f64]) -> PointSums {
    update_impl(m, de, buf)
}

/// One increment of one point's state, in place (`buf` has `layout.len()` values).
pub fn update_point(m: &H3d, de: &Sym3, buf: &mut [f64]) -> PointSums {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { update_avx2(m, de, buf) };
        }
    }
    update_impl(m, de, buf)
}
