//! Element tests for any [`Constitutive`] material: isotropic compression, drained triaxial
//! compression at constant lateral stress, oedometric compression (issue 5, item 3;
//! `data/README.md` for the triaxial procedure).
//!
//! Every test starts from the virgin (stress-free) state of the material (for 3D-H: all
//! d = D, α = α0, zero forces; for elastic and Drucker–Prager: zero stress) and compresses it
//! isotropically with δε = −δ_iso I until p reaches p0, the last increment scaled by linear
//! interpolation so that p ends at p0. Then:
//! * `triaxial`: axial steps δε33 = −`strain_step`, lateral δε11 = δε22 found by secant
//!   iteration so that (σ11 + σ22)/2 = −p0 to `lateral_tolerance`·p0;
//! * `oedometer`: axial steps with zero lateral strain (p0 = 0 starts from the virgin state);
//! * `isotropic`: the isotropic stage only (rows along it);
//! * `plane_strain`: drained biaxial (plane-strain) compression, δε22 = 0, axial steps
//!   δε33 = −`strain_step`, δε11 by the same secant so that σ11 = −p0 (the loading of a trapdoor
//!   or footing bed); `q_over_p` is then √(3 J2)/p and `sigma_lateral` is σ11.
//!
//! Output rows: εa since the start of shearing (compression +), q/p, εv = −Σ tr δε from the
//! virgin state (compression +), p (Pa, compression +), sliding fraction (the material's
//! `sliding_fraction` diagnostic, 0 if it has none). J passed to `update` is Π (1 + tr δε)
//! from the virgin state. Strain increments are tension positive at the material interface.

use crate::material::{Constitutive, MaterialError};
use crate::math::{Mat3, Sym3};
use serde::Deserialize;

/// Which element test (`type` key of the `[test]` table).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TestKind {
    Isotropic,
    Triaxial,
    Oedometer,
    #[serde(rename = "plane_strain")]
    PlaneStrain,
}

fn d_max_axial() -> f64 {
    0.10
}
fn d_step() -> f64 {
    2.0e-5
}
fn d_every() -> usize {
    50
}
fn d_tol() -> f64 {
    1e-7
}

/// The `[test]` table of an element-test case.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementTestSpec {
    #[serde(rename = "type")]
    pub kind: TestKind,
    /// Isotropic consolidation pressure (Pa).
    pub p0: f64,
    #[serde(default = "d_max_axial")]
    pub max_axial_strain: f64,
    /// Axial strain step of the shearing stage.
    #[serde(default = "d_step")]
    pub strain_step: f64,
    /// Isotropic strain step; default `strain_step`/10 (2·10⁻⁶ for the reference runs).
    #[serde(default)]
    pub iso_strain_step: Option<f64>,
    /// A row every this many steps (50 × 2·10⁻⁵ = every 10⁻³, as the reference files).
    #[serde(default = "d_every")]
    pub output_every: usize,
    /// Lateral stress tolerance of the triaxial secant iteration, relative to p0.
    #[serde(default = "d_tol")]
    pub lateral_tolerance: f64,
}

impl ElementTestSpec {
    pub fn new(kind: TestKind, p0: f64, max_axial_strain: f64, strain_step: f64) -> Self {
        ElementTestSpec {
            kind,
            p0,
            max_axial_strain,
            strain_step,
            iso_strain_step: None,
            output_every: d_every(),
            lateral_tolerance: d_tol(),
        }
    }
    pub fn iso_step(&self) -> f64 {
        self.iso_strain_step.unwrap_or(0.1 * self.strain_step)
    }
    /// Check ranges; messages name the key (`test.<key>`).
    pub fn validate(&self) -> Result<(), MaterialError> {
        let e = |m: String| Err(MaterialError(m));
        let p0_ok = if self.kind == TestKind::Oedometer { self.p0 >= 0.0 } else { self.p0 > 0.0 };
        if !self.p0.is_finite() || !p0_ok {
            return e(format!("test.p0: {} must be positive (Pa)", self.p0));
        }
        if !(self.max_axial_strain > 0.0 && self.max_axial_strain <= 0.5) {
            return e(format!("test.max_axial_strain: {} is outside (0, 0.5]", self.max_axial_strain));
        }
        if !(self.strain_step > 0.0 && self.strain_step <= 1e-3) {
            return e(format!("test.strain_step: {} is outside (0, 1e-3]", self.strain_step));
        }
        if self.strain_step > self.max_axial_strain {
            return e(format!("test.strain_step: {} exceeds max_axial_strain {}", self.strain_step, self.max_axial_strain));
        }
        let is = self.iso_step();
        if !(is > 0.0 && is <= 1e-3) {
            return e(format!("test.iso_strain_step: {is} is outside (0, 1e-3]"));
        }
        if self.output_every == 0 {
            return e("test.output_every: must be at least 1".into());
        }
        if !(self.lateral_tolerance > 0.0 && self.lateral_tolerance < 1e-2) {
            return e(format!("test.lateral_tolerance: {} is outside (0, 1e-2)", self.lateral_tolerance));
        }
        Ok(())
    }
}

/// One output row (stresses compression positive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveRow {
    pub eps_axial: f64,
    pub q_over_p: f64,
    pub eps_vol: f64,
    pub p: f64,
    pub sliding_fraction: f64,
    pub sigma_axial: f64,
    pub sigma_lateral: f64,
    /// Void ratio (NaN for a material without one).
    pub void_ratio: f64,
}

/// The curve and a few facts about the run.
#[derive(Clone, Debug, Default)]
pub struct Curve {
    pub rows: Vec<CurveRow>,
    /// εv at the end of the isotropic stage.
    pub iso_eps_vol: f64,
    /// Largest number of secant iterations in one triaxial step.
    pub max_iterations: usize,
    /// Triaxial steps whose lateral stress missed the tolerance.
    pub unconverged_steps: usize,
    /// Largest |(σ11 + σ22)/2 + p0| / p0 over all triaxial steps.
    pub max_lateral_error: f64,
}

impl Curve {
    /// CSV with the header `eps_axial,q_over_p,eps_vol,p,sliding_fraction,void_ratio`.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("eps_axial,q_over_p,eps_vol,p,sliding_fraction,void_ratio\n");
        for r in &self.rows {
            s.push_str(&format!(
                "{:e},{:e},{:e},{:e},{:e},{:e}\n",
                r.eps_axial, r.q_over_p, r.eps_vol, r.p, r.sliding_fraction, r.void_ratio
            ));
        }
        s
    }
}

/// A material point under test; the loading axes are rotated by `q` (lab = Q·local·Qᵀ).
struct Point<'a, M: Constitutive + ?Sized> {
    m: &'a M,
    q: Mat3,
    state: Vec<f64>,
    trial: Vec<f64>,
    diag: Vec<f64>,
    slide_idx: Option<usize>,
    /// Lab-frame stress (tension +).
    stress: Sym3,
    trial_stress: Sym3,
    j: f64,
    eps_vol: f64,
}

impl<'a, M: Constitutive + ?Sized> Point<'a, M> {
    fn new(m: &'a M, q: Mat3) -> Result<Self, MaterialError> {
        let n = m.state_len();
        let mut state = vec![0.0; n];
        let stress = m.init_state(&Sym3::ZERO, &mut state)?;
        let slide_idx = m.diag_names().iter().position(|s| *s == "sliding_fraction");
        Ok(Point {
            m,
            q,
            trial: state.clone(),
            state,
            diag: vec![0.0; m.diag_len()],
            slide_idx,
            stress,
            trial_stress: stress,
            j: 1.0,
            eps_vol: 0.0,
        })
    }
    /// Trial increment (local axes, tension +); returns the local stress.
    fn trial(&mut self, de: &Sym3) -> Sym3 {
        let de_lab = de.rotate(&self.q);
        let j = self.j * (1.0 + de.trace());
        self.trial_stress = self.m.update(&self.stress, &de_lab, j, &self.state, &mut self.trial, &mut self.diag);
        self.trial_stress.rotate(&self.q.transpose())
    }
    fn commit(&mut self, de: &Sym3) {
        std::mem::swap(&mut self.state, &mut self.trial);
        self.stress = self.trial_stress;
        self.j *= 1.0 + de.trace();
        self.eps_vol -= de.trace();
    }
    fn local_stress(&self) -> Sym3 {
        self.stress.rotate(&self.q.transpose())
    }
    fn sliding(&self) -> f64 {
        self.slide_idx.map(|i| self.diag[i]).unwrap_or(0.0)
    }
    fn row(&self, eps_axial: f64, kind: TestKind) -> CurveRow {
        let s = self.local_stress();
        let p = -s.mean();
        let (sa, sl, q) = if kind == TestKind::PlaneStrain {
            let d = s.dev();
            (-s.0[2], -s.0[0], (1.5 * d.ddot(&d)).sqrt())
        } else {
            let (sa, sl) = (-s.0[2], -0.5 * (s.0[0] + s.0[1]));
            (sa, sl, sa - sl)
        };
        let void_ratio = self.m.void_ratio(&self.state, self.j).unwrap_or(f64::NAN);
        CurveRow {
            eps_axial,
            q_over_p: q / p,
            eps_vol: self.eps_vol,
            p,
            sliding_fraction: self.sliding(),
            sigma_axial: sa,
            sigma_lateral: sl,
            void_ratio,
        }
    }
}

/// Run an element test (axes x1, x2, x3; axial = x3).
pub fn run_element_test<M: Constitutive + ?Sized>(m: &M, spec: &ElementTestSpec) -> Result<Curve, MaterialError> {
    run_element_test_rotated(m, spec, &Mat3::IDENTITY)
}

/// Run an element test whose loading axes are rotated by Q (lab strain Q·δε·Qᵀ, stresses read
/// back as Qᵀ·σ·Q): the frame-invariance check of `docs/h3d-equations.md` §9.4 item 5.
pub fn run_element_test_rotated<M: Constitutive + ?Sized>(m: &M, spec: &ElementTestSpec, q: &Mat3) -> Result<Curve, MaterialError> {
    spec.validate()?;
    let mut pt = Point::new(m, *q)?;
    let mut curve = Curve::default();
    let every = spec.output_every;
    // Isotropic stage from the virgin state.
    if spec.p0 > 0.0 {
        let d = match (spec.iso_strain_step, m.isotropic_strain_step()) {
            (None, Some(h)) => h.min(spec.iso_step()),
            _ => spec.iso_step(),
        };
        let de = Sym3::diag(-d, -d, -d);
        let max_steps = (0.5 / d).ceil() as usize;
        let mut reached = false;
        for step in 1..=max_steps {
            let p_old = -pt.local_stress().mean();
            let p_new = -pt.trial(&de).mean();
            if p_new >= spec.p0 {
                let f = (spec.p0 - p_old) / (p_new - p_old);
                let dei = de * f;
                pt.trial(&dei);
                pt.commit(&dei);
                reached = true;
                break;
            }
            if !p_new.is_finite() {
                break;
            }
            pt.commit(&de);
            if spec.kind == TestKind::Isotropic && step % every == 0 {
                curve.rows.push(pt.row(pt.eps_vol / 3.0, spec.kind));
            }
        }
        if !reached {
            return Err(MaterialError(format!(
                "element test: the isotropic stage did not reach p0 = {} Pa within 50 % volumetric strain",
                spec.p0
            )));
        }
        curve.iso_eps_vol = pt.eps_vol;
        if spec.kind == TestKind::Isotropic {
            curve.rows.push(pt.row(pt.eps_vol / 3.0, spec.kind));
            return Ok(curve);
        }
    }
    let nsteps = (spec.max_axial_strain / spec.strain_step).round() as usize;
    let da = spec.strain_step;
    let tol = spec.lateral_tolerance * spec.p0.max(1.0);
    let mut x_prev = 0.3 * da; // lateral strain increment guess (tension +)
    let mut ea = 0.0;
    for step in 1..=nsteps {
        let de = match spec.kind {
            TestKind::Oedometer => {
                let de = Sym3::diag(0.0, 0.0, -da);
                pt.trial(&de);
                de
            }
            _ => {
                let plane = spec.kind == TestKind::PlaneStrain;
                let (de, iters, ok) = lateral_secant(&mut pt, da, spec.p0, tol, x_prev, plane);
                curve.max_iterations = curve.max_iterations.max(iters);
                if !ok {
                    curve.unconverged_steps += 1;
                }
                let s = pt.trial_stress.rotate(&pt.q.transpose());
                curve.max_lateral_error = curve.max_lateral_error.max((lateral(&s, plane) + spec.p0).abs() / spec.p0);
                x_prev = de.0[0];
                de
            }
        };
        pt.commit(&de);
        ea += da;
        if step % every == 0 || step == nsteps {
            curve.rows.push(pt.row(ea, spec.kind));
        }
    }
    Ok(curve)
}

/// The controlled lateral stress: (σ11 + σ22)/2 (triaxial) or σ11 (plane strain).
#[inline]
fn lateral(s: &Sym3, plane: bool) -> f64 {
    if plane {
        s.0[0]
    } else {
        0.5 * (s.0[0] + s.0[1])
    }
}

/// Find δε11 = δε22 = x with (σ11 + σ22)/2 = −p0 for δε33 = −da (plane strain: δε11 = x,
/// δε22 = 0, σ11 = −p0), by secant, then bisection on a bracket if the secant stalls. Leaves
/// the point's trial at the solution.
fn lateral_secant<M: Constitutive + ?Sized>(pt: &mut Point<M>, da: f64, p0: f64, tol: f64, x0: f64, plane: bool) -> (Sym3, usize, bool) {
    let de = |x: f64| if plane { Sym3::diag(x, 0.0, -da) } else { Sym3::diag(x, x, -da) };
    let g = |pt: &mut Point<M>, x: f64| {
        let s = pt.trial(&de(x));
        lateral(&s, plane) + p0
    };
    let (mut xa, mut ga) = (x0, g(pt, x0));
    if ga.abs() <= tol {
        return (de(xa), 1, true);
    }
    let mut xb = x0 + 0.05 * da.max(x0.abs());
    let mut gb = g(pt, xb);
    let mut iters = 2;
    // Bracket [lo, hi] with g(lo) < 0 < g(hi) once found (g increases with x: extension unloads).
    let mut bracket: Option<(f64, f64)> = None;
    let note = |x: f64, gx: f64, br: &mut Option<(f64, f64)>| {
        let (mut lo, mut hi) = br.unwrap_or((f64::NAN, f64::NAN));
        if gx < 0.0 && (lo.is_nan() || x > lo) {
            lo = x;
        }
        if gx > 0.0 && (hi.is_nan() || x < hi) {
            hi = x;
        }
        *br = Some((lo, hi));
    };
    note(xa, ga, &mut bracket);
    note(xb, gb, &mut bracket);
    let mut best = if ga.abs() < gb.abs() { (xa, ga) } else { (xb, gb) };
    while iters < 80 {
        if gb.abs() <= tol {
            if best.0 != xb {
                g(pt, xb);
            }
            return (de(xb), iters, true);
        }
        let mut xn = if gb != ga { xb - gb * (xb - xa) / (gb - ga) } else { f64::NAN };
        if let Some((lo, hi)) = bracket {
            let inside = xn > lo.min(hi) && xn < lo.max(hi); // false for NaN
            if !lo.is_nan() && !hi.is_nan() && (!inside || iters > 20) {
                xn = 0.5 * (lo + hi);
            }
        }
        if !xn.is_finite() {
            xn = xb + 0.1 * da;
        }
        xa = xb;
        ga = gb;
        xb = xn;
        gb = g(pt, xb);
        iters += 1;
        note(xb, gb, &mut bracket);
        if gb.abs() < best.1.abs() {
            best = (xb, gb);
        }
    }
    g(pt, best.0);
    (de(best.0), iters, false)
}
