//! The critical-state extension of the 3D-H model (issue 13, `docs/h3d.md` "Critical state"):
//! drained triaxial tests of the trapdoor sand to 30 % axial strain. Asserted against the
//! definition of a critical state (stationary volume and stress ratio, the same end state from
//! dense and loose starts, e = e_c(p) with q/p = M(φ_cs)), Bolton's trend and the key paths of
//! bad parameters.

use mesosph_core::material::element_test::{run_element_test, Curve, ElementTestSpec, TestKind};
use mesosph_core::material::h3d::CriticalState;
use mesosph_core::material::{Constitutive, H3d, H3dParams};

/// The hand-calibrated trapdoor sand of issue 13 (`SAND_H3D_V1` of `python/mesosph/presets.py`; the
/// presets now use its calibrated successor `SAND_H3D`, n_d 12.2) with initial void ratio `e`.
fn sand(e: f64) -> H3d {
    let cs: CriticalState = serde_json::from_value(serde_json::json!({
        "void_ratio": e, "e_gamma": 0.80, "lambda_c": 0.07, "xi": 1.0,
        "phi_cs_deg": 32.0, "n_b": 5.0, "n_d": 6.0, "a_d": 1.0
    }))
    .unwrap();
    let p = H3dParams { kn: 7.0e3, kt: 3.5e3, phi_g_deg: 30.0, alpha0_deg: 60.0, critical_state: Some(cs), ..Default::default() };
    H3d::new(p).unwrap()
}

fn triaxial(m: &H3d, p0: f64) -> Curve {
    let mut spec = ElementTestSpec::new(TestKind::Triaxial, p0, 0.30, 2e-5);
    spec.output_every = 50;
    run_element_test(m, &spec).unwrap()
}

/// The row nearest to axial strain `ea`.
fn at(c: &Curve, ea: f64) -> mesosph_core::material::element_test::CurveRow {
    *c.rows.iter().min_by(|a, b| (a.eps_axial - ea).abs().total_cmp(&(b.eps_axial - ea).abs())).unwrap()
}

/// M of a triaxial-compression friction angle: 6 sin φ/(3 − sin φ).
fn m_of(phi_deg: f64) -> f64 {
    let s = phi_deg.to_radians().sin();
    6.0 * s / (3.0 - s)
}

/// Dilatancy angle at the peak of q/p, from the volume rate over ±0.5 % around it:
/// sin ψ = −ε̇v/(2ε̇a − ε̇v) (ε̇v compression positive).
fn peak_dilatancy_deg(c: &Curve) -> f64 {
    let pk = c.rows.iter().max_by(|a, b| a.q_over_p.total_cmp(&b.q_over_p)).unwrap();
    let (a, b) = (at(c, pk.eps_axial - 0.005), at(c, pk.eps_axial + 0.005));
    let rate = (b.eps_vol - a.eps_vol) / (b.eps_axial - a.eps_axial);
    (-rate / (2.0 - rate)).asin().to_degrees()
}

fn peak_phi_deg(c: &Curve) -> f64 {
    let m = c.rows.iter().map(|r| r.q_over_p).fold(0.0, f64::max);
    (3.0 * m / (6.0 + m)).asin().to_degrees()
}

#[test]
fn stationary_between_25_and_30_percent_at_2_5_10_100_kpa() {
    let m = sand(0.70);
    for p0 in [2e3, 5e3, 10e3, 100e3] {
        let c = triaxial(&m, p0);
        let (a, b) = (at(&c, 0.25), at(&c, 0.30));
        let dev = (b.eps_vol - a.eps_vol).abs();
        let dq = (b.q_over_p / a.q_over_p - 1.0).abs();
        assert!(dev < 0.0025, "p0 = {p0}: εv changes by {:.3} % between 25 and 30 %", dev * 100.0);
        assert!(dq < 0.05, "p0 = {p0}: q/p changes by {:.2} % between 25 and 30 %", dq * 100.0);
        // The end state: on the critical-state line at the end pressure, at q/p = M(φ_cs), where
        // the hexagons are stronger than φ_cs (κ ≥ 700 here; at 100 kPa, κ = 70, within 1°).
        let ec = m.critical_void_ratio(b.p).unwrap();
        if p0 <= 10e3 {
            assert!((b.void_ratio - ec).abs() < 0.01, "p0 = {p0}: e = {:.4}, e_c(p) = {ec:.4}", b.void_ratio);
            assert!((b.q_over_p / m_of(32.0) - 1.0).abs() < 0.02, "p0 = {p0}: q/p = {:.4}", b.q_over_p);
        } else {
            assert!((b.void_ratio - ec).abs() < 0.05, "p0 = {p0}: e = {:.4}, e_c(p) = {ec:.4}", b.void_ratio);
            assert!((peak_phi_deg(&c) - 32.0).abs() < 1.0);
        }
    }
}

#[test]
fn dense_and_loose_reach_the_same_critical_state() {
    let (dense, loose) = (triaxial(&sand(0.60), 5e3), triaxial(&sand(0.90), 5e3));
    let (d, l) = (at(&dense, 0.30), at(&loose, 0.30));
    assert!((d.q_over_p / l.q_over_p - 1.0).abs() < 0.05, "q/p {:.4} vs {:.4}", d.q_over_p, l.q_over_p);
    assert!((d.void_ratio - l.void_ratio).abs() < 0.02, "e {:.4} vs {:.4}", d.void_ratio, l.void_ratio);
    // The dense one dilated by more than 10 %, the loose one contracted by more than 5 %.
    let iso = |c: &Curve| c.iso_eps_vol;
    assert!(d.eps_vol - iso(&dense) < -0.10, "dense εv {:.3}", d.eps_vol);
    assert!(l.eps_vol - iso(&loose) > 0.05, "loose εv {:.3}", l.eps_vol);
}

#[test]
fn peak_dilatancy_grows_with_density_and_a_loose_state_contracts() {
    // Bolton (1986): the denser (the more negative ψ), the larger the peak dilatancy and strength.
    let curves: Vec<Curve> = [0.75, 0.70, 0.65].iter().map(|&e| triaxial(&sand(e), 5e3)).collect();
    let dil: Vec<f64> = curves.iter().map(peak_dilatancy_deg).collect();
    let phi: Vec<f64> = curves.iter().map(peak_phi_deg).collect();
    assert!(dil[0] < dil[1] && dil[1] < dil[2], "peak dilatancy {dil:?}");
    assert!(phi[0] < phi[1] && phi[1] <= phi[2] + 0.1, "peak friction {phi:?}");
    // The calibration targets of docs/calibration.md at 5 kPa (e = 0.70).
    assert!((38.0..44.0).contains(&phi[1]) && (10.0..20.0).contains(&dil[1]), "φ {:.1}, ψ {:.1}", phi[1], dil[1]);
    // A loose sand contracts all the way: the void ratio never rises.
    let loose = triaxial(&sand(0.90), 5e3);
    assert!(loose.rows.windows(2).all(|w| w[1].void_ratio <= w[0].void_ratio + 1e-4));
    assert!(peak_dilatancy_deg(&loose) < 0.5);
}

#[test]
fn void_ratio_follows_the_volume_change() {
    // e = (1 + e_v)·J − 1 with J = Π (1 + tr δε) ≈ 1 − εv: a conservation check of the bookkeeping.
    let c = triaxial(&sand(0.70), 5e3);
    for r in &c.rows {
        let e_lin = 1.70 * (1.0 - r.eps_vol) - 1.0;
        assert!((r.void_ratio - e_lin).abs() < 2e-3 * (1.0 + r.eps_vol.abs() * 10.0), "e {} vs {}", r.void_ratio, e_lin);
    }
}

#[test]
fn bad_parameters_name_their_key() {
    let bad = |k: &str, v: f64| {
        let mut j = serde_json::json!({"e_gamma": 0.8});
        j[k] = serde_json::json!(v);
        let cs: CriticalState = serde_json::from_value(j).unwrap();
        let p = H3dParams { critical_state: Some(cs), ..Default::default() };
        H3d::new(p).err().expect("must be rejected").0
    };
    assert!(bad("phi_cs_deg", 70.0).contains("material.critical_state.phi_cs_deg: 70 is outside"));
    assert!(bad("void_ratio", -0.5).contains("material.critical_state.void_ratio"));
    assert!(bad("xi", 0.0).contains("material.critical_state.xi"));
    assert!(bad("a_d", 0.0).contains("material.critical_state.a_d"));
    assert!(bad("capacity_kappa", 1.0).contains("material.critical_state.capacity_kappa: 1 is outside"));
    let unknown = serde_json::from_value::<CriticalState>(serde_json::json!({"e_gamma": 0.8, "phi_cs": 30.0}));
    assert!(unknown.unwrap_err().to_string().contains("unknown field `phi_cs`"));
}

/// The trapdoor sand with grain friction `phig` and the cap of φ_cs (CS8) on or off.
fn sand_phig(phig: f64, cap: bool) -> H3d {
    let cs: CriticalState = serde_json::from_value(serde_json::json!({
        "void_ratio": 0.70, "e_gamma": 0.80, "lambda_c": 0.07, "xi": 1.0,
        "phi_cs_deg": 32.0, "n_b": 5.0, "n_d": 6.0, "a_d": 1.0, "cap_phi_cs": cap
    }))
    .unwrap();
    let p = H3dParams { kn: 7.0e3, kt: 3.5e3, phi_g_deg: phig, alpha0_deg: 60.0, critical_state: Some(cs), ..Default::default() };
    H3d::new(p).unwrap()
}

/// Mobilised friction (σ1 − σ3)/(σ1 + σ3) of a row, in degrees.
fn phi_row_deg(r: &mesosph_core::material::element_test::CurveRow) -> f64 {
    ((r.sigma_axial - r.sigma_lateral) / (r.sigma_axial + r.sigma_lateral)).asin().to_degrees()
}

#[test]
fn phi_cs_is_capped_by_the_network_and_a_weak_grain_flows_weaker_in_plane_strain() {
    // (CS8): φ_cs,eff = min(φ_cs, φ_H), φ_H the network's peak in triaxial compression at κ = 1000.
    let caps: Vec<f64> = [5.0, 10.0, 20.0, 30.0].iter().map(|&g| sand_phig(g, true).phi_cs_eff.unwrap()).collect();
    assert!(caps.windows(2).all(|w| w[1] > w[0]), "φ_cs,eff must grow with φg: {caps:?}");
    assert!((19.5..22.5).contains(&caps[0]), "φg = 5°: φ_H = {:.2}°", caps[0]);
    assert_eq!(caps[3], 32.0, "the trapdoor sand (φg = 30°, φ_H ≈ 39.5°) keeps φ_cs");
    // The trapdoor's loading is plane strain, where the hexagons are far stronger than in
    // compression: uncapped, a φg = 5° soil flows at the sand's 32° (the bug this rule fixes).
    let mut spec = ElementTestSpec::new(TestKind::PlaneStrain, 5e3, 0.30, 5e-5);
    spec.output_every = 20;
    let end = |m: &H3d| phi_row_deg(&at(&run_element_test(m, &spec).unwrap(), 0.30));
    let (capped, uncapped) = (end(&sand_phig(5.0, true)), end(&sand_phig(5.0, false)));
    assert!((uncapped - 32.0).abs() < 2.0, "uncapped φg = 5° in plane strain ends at {uncapped:.1}°");
    assert!((capped - caps[0]).abs() < 2.0, "capped φg = 5° in plane strain ends at {capped:.1}°, φ_cs,eff {:.1}°", caps[0]);
    // The sand itself: the cap is inactive, the curve bit for bit the uncapped one.
    let (a, b) = (triaxial(&sand_phig(30.0, true), 5e3), triaxial(&sand_phig(30.0, false), 5e3));
    assert_eq!(at(&a, 0.3).q_over_p.to_bits(), at(&b, 0.3).q_over_p.to_bits());
}

/// A sand whose peak sits near the branch boundary: the properties fit with Rowe-consistent
/// dilatancy targets (docs/calibration.md), φg 30.32°, φ_cs 31.64°, n_b 4.43, n_d 3.27.
fn sand_near_the_branch_boundary(iso_strain_step: Option<f64>) -> H3d {
    let cs: CriticalState = serde_json::from_value(serde_json::json!({
        "void_ratio": 0.70, "e_gamma": 0.80, "lambda_c": 0.07, "xi": 1.0,
        "phi_cs_deg": 31.64, "n_b": 4.43, "n_d": 3.27, "a_d": 1.0
    }))
    .unwrap();
    let p = H3dParams { kn: 7.0e3, kt: 3.5e3, phi_g_deg: 30.32, alpha0_deg: 60.0, critical_state: Some(cs), iso_strain_step, ..Default::default() };
    H3d::new(p).unwrap()
}

fn peak_at(m: &H3d, p0: f64, step: f64) -> f64 {
    let mut spec = ElementTestSpec::new(TestKind::Triaxial, p0, 0.08, step);
    spec.output_every = 5;
    peak_phi_deg(&run_element_test(m, &spec).unwrap())
}

#[test]
fn the_peak_does_not_depend_on_the_strain_step_once_the_isotropic_stage_is_resolved() {
    // Before the fix the isotropic stage ran at strain_step/10: at 1 kPa the peak was 44.2° at a
    // step of 5e-5 and 46.3° at 1e-5, at 5 kPa 40.1° and 43.6° (a coarse isotropic compression
    // lets inclined contacts slide and starts the shearing from a weaker fabric). With the
    // critical state the isotropic stage now runs at the material's 1e-7.
    let m = sand_near_the_branch_boundary(None);
    for (p0, want) in [(1e3, 46.3), (5e3, 43.6)] {
        let (coarse, fine) = (peak_at(&m, p0, 5e-5), peak_at(&m, p0, 1e-5));
        assert!((coarse - fine).abs() < 0.3, "p0 = {p0}: peak {coarse:.2}° at 5e-5, {fine:.2}° at 1e-5");
        assert!((fine - want).abs() < 0.3, "p0 = {p0}: peak {fine:.2}°, converged value {want}°");
    }
    // The material's own isotropic path (the SPH beds' initial state): at the default 1e-7 the
    // network sheared from it behaves as from the path at 5e-8; at the old 2e-6 it did not.
    let fine = sand_near_the_branch_boundary(Some(5e-8));
    for p0 in [1e3, 5e3] {
        let peaks: Vec<f64> = [&sand_near_the_branch_boundary(None), &fine, &sand_near_the_branch_boundary(Some(2e-6))]
            .iter()
            .map(|m| {
                let mut st = vec![0.0; m.state_len()];
                m.init_isotropic(p0, &mut st);
                peak_after_init(m, &st)
            })
            .collect();
        println!("p0 = {p0}: hexagon peak from the isotropic path at 1e-7 / 5e-8 / 2e-6: {peaks:.3?}");
        assert!((peaks[0] - peaks[1]).abs() < 0.1, "p0 = {p0}: {peaks:?}");
    }
}

/// Drained-triaxial-like strain path from a given state (no lateral stress control): the largest
/// mobilised friction over 4 % of axial strain with lateral strain −½ of the axial one (isochoric).
fn peak_after_init(m: &H3d, st: &[f64]) -> f64 {
    let mut s = st.to_vec();
    let de = mesosph_core::math::Sym3::diag(0.5e-5, 0.5e-5, -1e-5);
    let mut j = 1.0;
    let mut best = 0.0f64;
    for _ in 0..4000 {
        let r = m.step(&de, &mut s);
        j *= 1.0 + de.trace();
        let sig = m.stress_from_sums(&r, &s, j);
        let (s1, s3) = (-sig.0[2], -sig.0[0]);
        best = best.max(((s1 - s3) / (s1 + s3)).asin().to_degrees());
    }
    best
}

/// (CS2) sin φ_m from the invariants equals (σ1 − σ3)/(σ1 + σ3) of the principal stresses, for
/// stresses given in rotated axes, every Lode angle (compression, shear, extension).
#[test]
fn mobilised_friction_from_the_invariants_equals_the_principal_stresses() {
    use mesosph_core::material::h3d::critical_state::sin_mobilised;
    use mesosph_core::math::{Mat3, Sym3};
    let (a, b) = (0.7f64, -0.4f64);
    let rz = Mat3([[a.cos(), -a.sin(), 0.0], [a.sin(), a.cos(), 0.0], [0.0, 0.0, 1.0]]);
    let rx = Mat3([[1.0, 0.0, 0.0], [0.0, b.cos(), -b.sin()], [0.0, b.sin(), b.cos()]]);
    let q = rz.matmul(&rx);
    for (s1, s2, s3) in [(30.0, 10.0, 10.0), (30.0, 20.0, 10.0), (30.0, 30.0, 10.0), (100.0, 47.0, 3.0), (12.0, 11.9, 11.8)] {
        // any order of the principal values on the axes
        for d in [Sym3::diag(s1, s2, s3), Sym3::diag(s3, s1, s2), Sym3::diag(s2, s3, s1)] {
            let got = sin_mobilised(&d.rotate(&q));
            let want = (s1 - s3) / (s1 + s3);
            // 1e-8: with two equal principal stresses (Lode angle at ±30°) acos(±1 − ε) keeps
            // half the digits
            assert!((got - want).abs() < 1e-8, "{s1} {s2} {s3}: {got} vs {want}");
        }
    }
    // isotropic and tensile states carry no friction
    assert_eq!(sin_mobilised(&Sym3::diag(5.0, 5.0, 5.0)), 0.0);
    assert_eq!(sin_mobilised(&Sym3::diag(-5.0, -1.0, -2.0)), 0.0);
}
