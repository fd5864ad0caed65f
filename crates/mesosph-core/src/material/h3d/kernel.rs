//! The per-point frame loop (`docs/h3d-equations.md` §12, H3D_UPDATE): localisation (Eq. 13),
//! hexagon steps, Love–Weber sums and the averaged stress (Eq. 15, §7.3), over the
//! struct-of-arrays state of one point.
//!
//! Frames are processed in chunks of [`CH`]: the chunk's old values are copied into local
//! arrays (from the old buffer, or from the new one when sub-stepping in place), the
//! vectorised loop writes the new buffer directly. The Love–Weber sums go into 8 accumulator slots
//! each (frame j of a chunk into slot j mod 8, one AVX-512 vector, kept in registers over a
//! chunk), summed in a fixed order at the end, so the result is independent of threads and of
//! the SIMD width. The same inlined code is compiled for the baseline target and with
//! AVX2 + FMA enabled (selected at run time). Fused multiply–adds are written explicitly
//! (`mul_add`, correctly rounded everywhere: a hardware instruction with FMA, the libm `fma`
//! otherwise), IEEE operations are lane-wise and the compiler contracts nothing else, so the
//! variants give bit-identical results (the baseline is slow, it serves only CPUs without
//! AVX2/FMA).

use super::hexagon::{hex_step, Hex, HexConsts};
use super::layout::{decode_c, encode_c, HEX_B, HEX_FIELDS};
use super::model::H3d;
use super::params::Storage;
use crate::math::Sym3;
use std::mem::MaybeUninit;

/// Frames per chunk (= block of the state layout): four AVX-512 vectors per field.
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

/// Accumulator slots per sum: one AVX-512 vector. Frame j of a chunk adds into slot j mod
/// LANES, so the order of the additions is fixed whatever the SIMD width.
const LANES: usize = 8;

struct Acc {
    s: [[f64; LANES]; 6],
    slide: [f64; LANES],
    open: [f64; LANES],
    col: [f64; LANES],
}

/// a[l] += x[c + l] · y[c + l] over the chunks c of LANES values (then the remainder into slots
/// 0, 1, …): the slots stay in registers over a chunk of frames.
#[inline(always)]
fn lane_fma(a: &mut [f64; LANES], x: &[f64], y: &[f64]) {
    let n = x.len().min(y.len());
    let full = n / LANES * LANES;
    let mut c = 0;
    while c < full {
        for l in 0..LANES {
            a[l] = x[c + l].mul_add(y[c + l], a[l]);
        }
        c += LANES;
    }
    for (l, k) in (full..n).enumerate() {
        a[l] = x[k].mul_add(y[k], a[l]);
    }
}

impl Acc {
    #[inline(always)]
    fn new() -> Acc {
        Acc { s: [[0.0; LANES]; 6], slide: [0.0; LANES], open: [0.0; LANES], col: [0.0; LANES] }
    }
    /// Inlined into the SIMD variants of the update (a call compiled for the baseline target
    /// cost 3 % of it).
    #[inline(always)]
    fn finish(&self, scale: f64, fscale: f64) -> PointSums {
        // pairwise, in a fixed order (slots k and k + n/2 first): log₂ LANES dependent additions
        let sum = |v: &[f64; LANES]| {
            let mut w = *v;
            let mut n = LANES;
            while n > 1 {
                n /= 2;
                for k in 0..n {
                    w[k] += w[k + n];
                }
            }
            w[0]
        };
        let mut r = PointSums::default();
        for q in 0..6 {
            r.s[q] = sum(&self.s[q]) * scale;
        }
        r.slide = sum(&self.slide) * fscale;
        r.open = sum(&self.open) * fscale;
        r.col = sum(&self.col) * fscale;
        r
    }
}

/// Where the old values come from.
#[derive(Clone, Copy)]
pub enum Src<'a> {
    /// A separate old buffer laid out like the new one (double buffering: the next point's old
    /// state follows this one's).
    Other(&'a [f64]),
    /// A private copy of this point's old state (the in-place update of the stepper).
    Copy(&'a [f64]),
    /// The new buffer itself (sub-steps).
    InPlace,
}

/// One hexagon pass over one chunk: old values `inp` (d, e, c, s, t, col), lengths, local
/// strains; writes the new values into `out` and the weighted Love–Weber sums.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn hex_pass(
    hc: &HexConsts,
    len: usize,
    inp: [&[f64]; HEX_FIELDS],
    l1: &[f64],
    lq: &[f64],
    enn: &[f64; CH],
    eqq: &[f64; CH],
    w: &[f64],
    out: &mut [&mut [f64]],
    snn: &mut [f64; CH],
    sqq: &mut [f64; CH],
    acc: &mut Acc,
) {
    // the frames' flags (1.0 / 0.0), weighted into the slots after the loop
    let (mut fs, mut fo, mut fc) = ([0.0; CH], [0.0; CH], [0.0; CH]);
    let [od, oe, oc, ot] = out else { unreachable!() };
    let (od, oe, oc, ot) = (&mut od[..len], &mut oe[..len], &mut oc[..len], &mut ot[..len]);
    let w = &w[..len];
    let [id, ie, ic, it] = inp;
    let (id, ie, ic, it) = (&id[..len], &ie[..len], &ic[..len], &it[..len]);
    let (l1, lq) = (&l1[..len], &lq[..len]);
    for j in 0..len {
        let (c, s, col) = decode_c(ic[j]);
        let h = Hex { d: id[j], e: ie[j], c, s, t: it[j], col };
        let (hn, o) = hex_step(hc, h, l1[j] * enn[j], lq[j] * eqq[j]);
        od[j] = hn.d;
        oe[j] = hn.e;
        oc[j] = encode_c(hn.c, hn.col);
        ot[j] = hn.t;
        snn[j] = w[j].mul_add(o.snn, snn[j]);
        sqq[j] = w[j] * o.stt;
        fs[j] = o.slide;
        fo[j] = o.open;
        fc[j] = o.col;
    }
    lane_fma(&mut acc.slide, w, &fs[..len]);
    lane_fma(&mut acc.open, w, &fo[..len]);
    lane_fma(&mut acc.col, w, &fc[..len]);
}

#[inline(always)]
fn localise(tab: &[Vec<f64>; 6], de: &[f64; 6], k0: usize, len: usize, out: &mut [f64; CH]) {
    let t = [&tab[0][k0..k0 + len], &tab[1][k0..k0 + len], &tab[2][k0..k0 + len], &tab[3][k0..k0 + len], &tab[4][k0..k0 + len], &tab[5][k0..k0 + len]];
    for j in 0..len {
        let mut a = t[0][j] * de[0];
        for q in 1..6 {
            a = t[q][j].mul_add(de[q], a);
        }
        out[j] = a;
    }
}

#[inline(always)]
fn accumulate(tab: &[Vec<f64>; 6], k0: usize, len: usize, sv: &[f64; CH], acc: &mut Acc) {
    for q in 0..6 {
        lane_fma(&mut acc.s[q], &sv[..len], &tab[q][k0..k0 + len]);
    }
}

/// Prefetch the cache lines of `n` values from `p` into L1 (no-op off x86_64). The pointer
/// is only a hint: it is formed with `wrapping_add` and never dereferenced.
#[inline(always)]
fn prefetch(p: *const f64, n: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let mut i = 0;
        while i < n {
            // SAFETY: prefetching is non-faulting and has no architectural effect.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(i) as *const i8) };
            i += 8;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (p, n);
}

/// One chunk of `len` frames starting at frame `k0` (one block of the state layout): the old
/// values `old` and the new ones `new` are this block's `nfields × len` values.
/// `#[inline(always)]` and called with the constant [`CH`] for every full chunk, so the
/// compiler sees a fixed trip count there (fully vectorised loops, no remainder code); the
/// last, shorter chunk of quadratures whose nf is not a multiple of CH takes the same code
/// with a run-time length.
#[inline(always)]
fn chunk(m: &H3d, eh: &[f64; 6], old: &[f64], new: &mut [f64], k0: usize, len: usize, acc: &mut Acc) {
    let dirs = &m.dirs;
    let full = m.layout.storage == Storage::Full;
    let f_l1 = m.layout.f_l1();
    let (f_l2, f_l3) = (f_l1 + 1, f_l1 + 2);
    let field = |f: usize| -> &[f64] { &old[f * len..(f + 1) * len] };
    let inp_a: [&[f64]; HEX_FIELDS] = [field(0), field(1), field(2), field(3)];
    let inp_b: [&[f64]; HEX_FIELDS] = if full { [field(HEX_B), field(HEX_B + 1), field(HEX_B + 2), field(HEX_B + 3)] } else { [&[][..]; HEX_FIELDS] };
    let (l1, l2) = (field(f_l1), field(f_l2));
    let l3 = if full { field(f_l3) } else { &[][..] };
    // Field slices of the new block (a plain loop: `array::from_fn` over the iterator was not
    // inlined and cost 3 % of the update).
    let mut out: [&mut [f64]; 11] = Default::default();
    for (o, c) in out.iter_mut().zip(new.chunks_exact_mut(len)) {
        *o = c;
    }
    let (mut enn, mut ett) = ([0.0; CH], [0.0; CH]);
    localise(&dirs.nn, eh, k0, len, &mut enn);
    localise(&dirs.tt, eh, k0, len, &mut ett);
    let (mut snn, mut stt, mut sww) = ([0.0; CH], [0.0; CH], [0.0; CH]);
    let w = &dirs.weight[k0..k0 + len];
    hex_pass(&m.hc, len, inp_a, l1, l2, &enn, &ett, w, &mut out[0..HEX_FIELDS], &mut snn, &mut stt, acc);
    if full {
        let mut eww = [0.0; CH];
        localise(&dirs.ww, eh, k0, len, &mut eww);
        hex_pass(&m.hc, len, inp_b, l1, l3, &enn, &eww, w, &mut out[HEX_B..HEX_B + HEX_FIELDS], &mut snn, &mut sww, acc);
        accumulate(&dirs.ww, k0, len, &sww, acc);
        let o3 = &mut out[f_l3][..len];
        for j in 0..len {
            o3[j] = l3[j].mul_add(eww[j], l3[j]);
        }
    }
    accumulate(&dirs.nn, k0, len, &snn, acc);
    accumulate(&dirs.tt, k0, len, &stt, acc);
    for (f, l, ee) in [(f_l1, l1, &enn), (f_l2, l2, &ett)] {
        let o = &mut out[f][..len];
        for j in 0..len {
            o[j] = l[j].mul_add(ee[j], l[j]);
        }
    }
}

/// Prefetch block `base..base + n` of the *next* point, which hosts store right after this one,
/// in the new buffer (and in the old one when it is a whole buffer): spread over the chunks of
/// this point, the next point's state streams in while this one computes. Prefetching never
/// faults, so an address past the end of the slice is harmless; it is formed with
/// `wrapping_add`, never dereferenced.
#[inline(always)]
fn prefetch_next_point(src: Src, buf: &[f64], point_len: usize, base: usize, n: usize) {
    prefetch(buf.as_ptr().wrapping_add(point_len + base), n);
    if let Src::Other(s) = src {
        prefetch(s.as_ptr().wrapping_add(point_len + base), n);
    }
}

#[inline(always)]
fn update_impl(m: &H3d, de: &Sym3, src: Src, buf: &mut [f64], mut keep: Option<&mut [f64]>) -> PointSums {
    let nf = m.dirs.nf;
    let full = m.layout.storage == Storage::Full;
    let nfields = m.layout.nfields();
    // Tensor shear doubled once, so n·δε·n = Σ_q (n⊗n)_q δε̂_q (Eq. 13).
    let e = de.0;
    let eh = [e[0], e[1], e[2], 2.0 * e[3], 2.0 * e[4], 2.0 * e[5]];
    let mut acc = Acc::new();
    // the local copy of a block's old values for an update in place: each block's values are
    // written before they are read, so it is not zeroed (a 2.8 KB memset per point)
    let mut copy = [MaybeUninit::<f64>::uninit(); 11 * CH];
    let mut k0 = 0;
    while k0 < nf {
        let len = CH.min(nf - k0);
        let (base, n) = (k0 * nfields, nfields * len);
        if m.prefetch {
            prefetch_next_point(src, buf, m.layout.len(), base, n);
        }
        let new = &mut buf[base..base + n];
        match src {
            Src::Other(s) | Src::Copy(s) => {
                let old = &s[base..base + n];
                if len == CH {
                    chunk(m, &eh, old, new, k0, CH, &mut acc);
                } else {
                    chunk(m, &eh, old, new, k0, len, &mut acc);
                }
            }
            Src::InPlace => {
                // in place: the old values of the block first into the local copy, or into
                // `keep` (which then holds the whole old state: a step can be redone from it)
                let old: &[f64] = match keep.as_deref_mut() {
                    Some(k) => {
                        k[base..base + n].copy_from_slice(new);
                        &k[base..base + n]
                    }
                    None => {
                        for (c, v) in copy[..n].iter_mut().zip(new.iter()) {
                            c.write(*v);
                        }
                        // SAFETY: the first n values of `copy` were initialised just above.
                        unsafe { std::slice::from_raw_parts(copy.as_ptr().cast::<f64>(), n) }
                    }
                };
                if len == CH {
                    chunk(m, &eh, old, new, k0, CH, &mut acc);
                } else {
                    chunk(m, &eh, old, new, k0, len, &mut acc);
                }
            }
        }
        k0 += len;
    }
    // Point-level values (J0) past the frame fields.
    if let Src::Other(s) | Src::Copy(s) = src {
        let n = nfields * nf;
        buf[n..].copy_from_slice(&s[n..]);
    }
    // A-only: the contribution of A is doubled (§7.3); fractions count A and B together.
    if full {
        acc.finish(1.0, 0.5)
    } else {
        acc.finish(2.0, 1.0)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn update_avx2(m: &H3d, de: &Sym3, src: Src, buf: &mut [f64], keep: Option<&mut [f64]>) -> PointSums {
    update_impl(m, de, src, buf, keep)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn update_avx512(m: &H3d, de: &Sym3, src: Src, buf: &mut [f64], keep: Option<&mut [f64]>) -> PointSums {
    update_impl(m, de, src, buf, keep)
}

/// One increment of one point: old values from `src`, new values into `buf`
/// (`layout.len()` values each).
pub fn update_point(m: &H3d, de: &Sym3, src: Src, buf: &mut [f64]) -> PointSums {
    update_point_keep(m, de, src, buf, None)
}

/// As [`update_point`]; with `Src::InPlace` and `keep`, the old frame values are left in `keep`
/// (`layout.len()` values; its point values are not touched).
pub fn update_point_keep(m: &H3d, de: &Sym3, src: Src, buf: &mut [f64], keep: Option<&mut [f64]>) -> PointSums {
    #[cfg(target_arch = "x86_64")]
    {
        if m.simd >= 2 {
            // SAFETY: the CPU supports AVX-512 F/DQ/VL, AVX2 and FMA (checked at construction).
            return unsafe { update_avx512(m, de, src, buf, keep) };
        }
        if m.simd >= 1 {
            // SAFETY: the CPU supports AVX2 and FMA (checked at construction).
            return unsafe { update_avx2(m, de, src, buf, keep) };
        }
    }
    update_impl(m, de, src, buf, keep)
}

/// SIMD level of this CPU: 2 = AVX-512 (F, DQ, VL) with AVX2 + FMA, 1 = AVX2 + FMA,
/// 0 = baseline; capped by the environment variable `MESOSPH_SIMD` (`avx512`, `avx2` or
/// `baseline`) where one wide variant is slower than the next on a CPU (e.g. AVX-512 on cores
/// that lower their clock for it). All levels give the same bits.
pub fn detect_simd() -> u8 {
    let cap = match std::env::var("MESOSPH_SIMD").as_deref() {
        Ok("baseline") => 0,
        Ok("avx2") => 1,
        _ => 2,
    };
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        if has!("avx2") && has!("fma") {
            let avx512 = has!("avx512f") && has!("avx512dq") && has!("avx512vl");
            return cap.min(if avx512 { 2 } else { 1 });
        }
    }
    let _ = cap;
    0
}
