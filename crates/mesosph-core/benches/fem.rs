//! Trapdoor FE sub-cycling and particle-to-face contact cost per SPH step (issue 2, item 4).
//! Run: `cargo bench -p mesosph-core --bench fem`.

use criterion::{criterion_group, criterion_main, Criterion};
use mesosph_core::contact::face::{face_nodes, master_stiffness, FaceContact, FaceContactParams, MasterFaces, SlavePoints};
use mesosph_core::fem::StructureConfig;
use mesosph_core::math::Vec3;

const DT_SPH: f64 = 1.85e-5;

fn fem(c: &mut Criterion) {
    let cfg = StructureConfig::trapdoor(0.03, 0.015, 0.0, false);
    let mut s = cfg.build("structure").unwrap();
    let nn = s.positions().len();
    let f: Vec<Vec3> = s.mesh.node_set("top").unwrap().iter().fold(vec![Vec3::ZERO; nn], |mut f, &n| {
        f[n] = Vec3::new(0.0, 0.0, -0.94);
        f
    });
    let nsub = (DT_SPH / s.stable_step()).ceil();
    c.bench_function(&format!("trapdoor 1218 hex8: advance(1.85e-5 s) = {nsub} sub-steps"), |b| b.iter(|| s.advance(DT_SPH, &f)));

    let mut r = StructureConfig::trapdoor(0.03, 0.015, 0.0, true).build("structure").unwrap();
    c.bench_function("trapdoor rigid: advance(1.85e-5 s)", |b| b.iter(|| r.advance(DT_SPH, &f)));

    // soil block over the door and the bases: 0.7 m × 0.3 m × 0.13 m at Δx = 10 mm ≈ 27 300 points,
    // the bottom layer resting on the door top (z = 0) with a small penetration
    let mut x = Vec::new();
    let dx = 0.01;
    for k in 0..13 {
        for j in 0..30 {
            for i in 0..70 {
                x.push(Vec3::new(-0.35 + dx * (i as f64 + 0.5), dx * (j as f64 + 0.5), dx * k as f64 - 5e-5));
            }
        }
    }
    let np = x.len();
    let v = vec![Vec3::new(0.0, 0.0, -0.015); np];
    let m = vec![1.6e-3; np];
    let k = vec![0.1 * 16.7e6 * dx; np];
    let p = FaceContactParams::new(0.5);
    let s = cfg.build("structure").unwrap(); // fresh (the door above has moved)
    let faces = cfg.master_faces(&s);
    let fnodes = face_nodes(&faces);
    let kf = master_stiffness(p.k1, &s, &faces);
    let mut fc = FaceContact::new(np, nn, faces.len());
    let slaves = SlavePoints { x: &x, v: &v, mass: &m, stiffness: &k };
    let master = MasterFaces { faces: &fnodes, stiffness: &kf, x: s.positions(), v: s.velocities() };
    fc.compute(&p, &slaves, &master, DT_SPH);
    let active = fc.active();
    c.bench_function(&format!("face contact: {np} points, {} faces, {active} active", faces.len()), |b| {
        b.iter(|| fc.compute(&p, &slaves, &master, DT_SPH))
    });
    // the same points lifted 1 m: pure pass cost (no candidate faces)
    let far: Vec<Vec3> = x.iter().map(|q| *q + Vec3::new(0.0, 0.0, 1.0)).collect();
    let slaves_far = SlavePoints { x: &far, v: &v, mass: &m, stiffness: &k };
    c.bench_function(&format!("face contact: {np} points, none near the faces"), |b| b.iter(|| fc.compute(&p, &slaves_far, &master, DT_SPH)));
}

/// The SPH step of the same 27 300-particle soil block (elastic, gravity, no walls), for the
/// cost share of FE + contact (issue 2, item 4: under 15 %).
fn sph_reference(c: &mut Criterion) {
    use mesosph_core::config::{MaterialConfig, SphConfig, WorldConfig};
    use mesosph_core::{ParticleInit, World};
    let dx = 0.01;
    let mut x = Vec::new();
    for k in 0..13 {
        for j in 0..30 {
            for i in 0..70 {
                x.push(Vec3::new(-0.35 + dx * (i as f64 + 0.5), dx * (j as f64 + 0.5), dx * (k as f64 + 0.5)));
            }
        }
    }
    let (e, nu, rho): (f64, f64, f64) = (20e6, 0.3, 1600.0);
    let cfg = WorldConfig {
        sph: SphConfig { dx, fixed_dt: Some(DT_SPH), ..Default::default() },
        material: MaterialConfig::Elastic { density: rho, young: e, poisson: nu },
        gravity: [0.0, 0.0, -9.81],
        contact: Default::default(),
        walls: vec![],
        limits: Default::default(),
        structures: vec![],
    };
    let nn = x.len();
    let mut w = World::new(cfg, ParticleInit { x, volume: vec![dx * dx * dx; nn], stress: vec![], velocity: vec![] }).unwrap();
    let mut g = c.benchmark_group("sph_reference");
    g.sample_size(10);
    g.bench_function(format!("sph step, {nn} particles (elastic block, no walls)"), |b| b.iter(|| w.step().unwrap()));
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(3));
    targets = fem, sph_reference
}
criterion_main!(benches);
