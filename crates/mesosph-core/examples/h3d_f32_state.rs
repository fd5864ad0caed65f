//! Would the 3D-H state survive f32 storage? The trapdoor sand's drained triaxial curves at 2–100
//! kPa with every per-frame value rounded to f32 after each update (the arithmetic stays f64),
//! against the f64 state, in two encodings (`docs/performance.md`, "The 3D-H state in f32"):
//!
//! * `plain`: d1, d2, cos α, T, l1, l2 as they are;
//! * `offsets`: the small quantities the step accumulates: the overlaps D − d, cos α − cos α0,
//!   T, and the strains l/l0 − 1 of the lengths.
//!
//! Prints, per pressure and encoding, the largest relative difference of q/p over the curve (from
//! 0.5 % axial strain on, where q/p is not near zero), the largest |Δεv|, and the peak angle.
//!
//!   cargo run --release --example h3d_f32_state
use mesosph_core::material::element_test::{run_element_test, Curve, ElementTestSpec, TestKind};
use mesosph_core::material::h3d::layout::{F_C, F_D, F_E, F_T};
use mesosph_core::material::h3d::reference_curves::sand;
use mesosph_core::material::h3d::H3d;
use mesosph_core::material::{Constitutive, MaterialError, Objectivity};
use mesosph_core::math::Sym3;

#[derive(Clone, Copy, PartialEq)]
enum Enc {
    Plain,
    Offsets,
}

/// The model with its per-frame state rounded to f32 after every update.
struct F32Stored<'a> {
    m: &'a H3d,
    enc: Enc,
}

impl F32Stored<'_> {
    fn round(&self, st: &mut [f64]) {
        let r = |x: f64| x as f32 as f64;
        let m = self.m;
        let (dg, c0) = (m.hc.dg, m.params.alpha0_deg.to_radians().cos());
        let lay = &m.layout;
        let fl = lay.f_l1();
        for k in 0..lay.nf {
            for f in [F_D, F_E, F_C, F_T, fl, fl + 1] {
                let i = lay.idx(f, k);
                let x = st[i];
                st[i] = match (self.enc, f) {
                    (Enc::Plain, _) => r(x),
                    (Enc::Offsets, f) if f == F_D || f == F_E => dg - r(dg - x),
                    // ĉ carries +4 for a collapsed hexagon: keep the flag, round the deviation
                    (Enc::Offsets, F_C) => {
                        let col = if x > 2.0 { 4.0 } else { 0.0 };
                        col + c0 + r(x - col - c0)
                    }
                    (Enc::Offsets, F_T) => r(x),
                    (Enc::Offsets, f) => {
                        let l0 = if f == fl { m.l1_0 } else { m.l2_0 };
                        l0 * (1.0 + r(x / l0 - 1.0))
                    }
                };
            }
        }
    }
}

impl Constitutive for F32Stored<'_> {
    fn state_len(&self) -> usize {
        self.m.state_len()
    }
    fn diag_len(&self) -> usize {
        self.m.diag_len()
    }
    fn diag_names(&self) -> &'static [&'static str] {
        self.m.diag_names()
    }
    fn void_ratio(&self, state: &[f64], jacobian: f64) -> Option<f64> {
        self.m.void_ratio(state, jacobian)
    }
    fn critical_void_ratio(&self, p: f64) -> Option<f64> {
        self.m.critical_void_ratio(p)
    }
    fn isotropic_strain_step(&self) -> Option<f64> {
        self.m.isotropic_strain_step()
    }
    fn objectivity(&self) -> Objectivity {
        self.m.objectivity()
    }
    fn elastic_moduli(&self, p: f64) -> (f64, f64) {
        self.m.elastic_moduli(p)
    }
    fn init_state(&self, stress: &Sym3, state: &mut [f64]) -> Result<Sym3, MaterialError> {
        let s = self.m.init_state(stress, state)?;
        self.round(state);
        Ok(s)
    }
    fn update(&self, stress_old: &Sym3, dstrain: &Sym3, jacobian: f64, old: &[f64], new: &mut [f64], diag: &mut [f64]) -> Sym3 {
        self.m.update(stress_old, dstrain, jacobian, old, new, diag);
        self.round(new);
        // the stress of the stored (rounded) state: what the next step starts from
        self.m.stress(new, jacobian)
    }
}

fn curve<M: Constitutive>(m: &M, p0: f64) -> Curve {
    let mut t = ElementTestSpec::new(TestKind::Triaxial, p0, 0.20, 2e-5);
    t.output_every = 10;
    run_element_test(m, &t).expect("element test")
}

fn peak(c: &Curve) -> f64 {
    c.rows.iter().map(|r| ((r.sigma_axial - r.sigma_lateral) / (r.sigma_axial + r.sigma_lateral)).asin().to_degrees()).fold(0.0, f64::max)
}

fn main() {
    let m = sand();
    println!("p0_kPa,encoding,max_rel_diff_q_over_p,max_abs_diff_eps_vol,peak_f64_deg,peak_f32_deg");
    for p0 in [2e3, 5e3, 20e3, 100e3] {
        let a = curve(&m, p0);
        for (name, enc) in [("plain", Enc::Plain), ("offsets", Enc::Offsets)] {
            let b = curve(&F32Stored { m: &m, enc }, p0);
            let (mut dq, mut dv) = (0.0f64, 0.0f64);
            for (x, y) in a.rows.iter().zip(&b.rows) {
                if x.eps_axial >= 0.005 {
                    dq = dq.max((x.q_over_p - y.q_over_p).abs() / x.q_over_p.abs().max(1e-12));
                }
                dv = dv.max((x.eps_vol - y.eps_vol).abs());
            }
            if a.rows.len() != b.rows.len() {
                dq = f64::NAN;
            }
            println!("{},{name},{dq:.3e},{dv:.3e},{:.2},{:.2}", p0 / 1e3, peak(&a), peak(&b));
        }
    }
}
