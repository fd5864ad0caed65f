//! The drained triaxial curves a change of the 3D-H frame loop must keep (issue 23, "precision is
//! measured, not assumed"): the spec's runs R1–R6 (`data/3dh/ref_R*.csv` settings, to 10 %) and the
//! presets' trapdoor sand with its critical state at 2–100 kPa (to 20 %). The f64 result of the
//! kernel before its division-free predictor and single square root is kept in
//! `data/3dh/kernel_f64_reference.csv` (`cargo run --release --example h3d_kernel_reference`
//! writes it); `tests/h3d.rs` holds today's kernel within 0.5 % of it over every curve.

use super::{CriticalState, H3d, H3dParams};
use crate::material::element_test::{run_element_test, Curve, ElementTestSpec, TestKind};

/// One curve: its name, the material and the test.
pub struct Case {
    pub name: String,
    pub model: H3d,
    pub test: ElementTestSpec,
}

/// The presets' trapdoor sand (SAND_H3D of `python/mesosph/presets.py`).
pub fn sand() -> H3d {
    let cs: CriticalState = serde_json::from_value(serde_json::json!({
        "void_ratio": 0.70, "e_gamma": 0.80, "lambda_c": 0.07, "xi": 1.0, "phi_cs_deg": 31.95, "n_b": 5.24, "n_d": 12.2, "a_d": 1.0
    }))
    .expect("the sand's critical state is valid");
    H3d::new(H3dParams { kn: 7e3, kt: 3.5e3, phi_g_deg: 30.042, alpha0_deg: 60.0, critical_state: Some(cs), ..Default::default() })
        .expect("the sand's parameters are valid")
}

/// Every case, in the order of the reference file.
pub fn cases() -> Vec<Case> {
    let mut v = vec![];
    // R1…R6: (φg, α0, G2, p0); kn = 1e4, kt = 5e3, D = 1 mm, (12, 6, 6) (data/README.md)
    let runs = [(30.0, 60.0, 1u8, 1e5), (30.0, 60.0, 0, 1e5), (30.0, 50.0, 1, 1e5), (20.0, 60.0, 1, 1e5), (10.0, 60.0, 1, 1e5), (30.0, 60.0, 1, 2e5)];
    for (i, &(phi_g_deg, alpha0_deg, g2, p0)) in runs.iter().enumerate() {
        let p = H3dParams { kn: 1e4, kt: 5e3, phi_g_deg, alpha0_deg, g2, grain_diameter: 1e-3, quadrature: [12, 6, 6], ..Default::default() };
        let mut test = ElementTestSpec::new(TestKind::Triaxial, p0, 0.10, 2e-5);
        test.output_every = 50;
        v.push(Case { name: format!("R{}", i + 1), model: H3d::new(p).expect("R1–R6 are valid"), test });
    }
    for p0 in [2e3, 5e3, 20e3, 100e3] {
        let mut test = ElementTestSpec::new(TestKind::Triaxial, p0, 0.20, 2e-5);
        test.output_every = 100;
        v.push(Case { name: format!("sand-{}kPa", p0 / 1e3), model: sand(), test });
    }
    v
}

/// The curve of one case.
pub fn curve(c: &Case) -> Curve {
    run_element_test(&c.model, &c.test).expect("the reference element tests run")
}
