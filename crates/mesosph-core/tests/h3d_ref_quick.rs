use mesosph_core::material::element_test::*;
use mesosph_core::material::h3d::*;

fn read(run: usize) -> Vec<[f64; 5]> {
    let p = format!("{}/../../../shared/validation/3dh/ref_R{run}.csv", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(p).unwrap().lines().skip(1).map(|l| {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        [v[0], v[1], v[2], v[3], v[4]]
    }).collect()
}

#[test]
fn quick() {
    let runs = [(30.0, 60.0, 1u8, 1e5), (30.0, 60.0, 0, 1e5), (30.0, 50.0, 1, 1e5), (20.0, 60.0, 1, 1e5), (10.0, 60.0, 1, 1e5), (30.0, 60.0, 1, 2e5)];
    for (i, &(phi, a0, g2, p0)) in runs.iter().enumerate() {
        let p = H3dParams { kn: 1e4, kt: 5e3, phi_g_deg: phi, alpha0_deg: a0, g2, quadrature: [12, 6, 6], ..Default::default() };
        let m = H3d::new(p).unwrap();
        let t = std::time::Instant::now();
        let c = run_element_test(&m, &ElementTestSpec::new(TestKind::Triaxial, p0, 0.10, 2e-5)).unwrap();
        let r = read(i + 1);
        let (mut eq, mut ev) = (0.0f64, 0.0f64);
        for (a, b) in c.rows.iter().zip(&r) {
            if b[0] <= 0.05 + 1e-9 { eq = eq.max(((a.q_over_p - b[1]) / b[1]).abs()); ev = ev.max((a.eps_vol - b[2]).abs()); }
        }
        println!("R{} iso {:.4}% rows {} eq {:.4} ev {:.5} it {} unconv {} {:?}", i+1, c.iso_eps_vol*100.0, c.rows.len(), eq, ev, c.max_iterations, c.unconverged_steps, t.elapsed());
        for k in [0usize, 9, 19, 49, 99] { println!("   {:.3} {:.4}/{:.4}  {:.4}/{:.4} sl {:.3}/{:.3}", r[k][0], c.rows[k].q_over_p, r[k][1], c.rows[k].eps_vol*100.0, r[k][2]*100.0, c.rows[k].sliding_fraction, r[k][4]); }
    }
}
