//! FE structures wired into the World (issue 2, `docs/sph-fem-equations.md` §B3–B4): an SPH column resting
//! on an FE plate under gravity, the same column on a rigid plane, action = reaction between
//! particles and FE nodes, prescribed door motion at run time, bitwise restart with a
//! structure, thread-count independence and key-path errors.

use mesosph_core::config::{Damping, MaterialConfig, SphConfig, StructureSpec, WallConfig, WorldConfig};
use mesosph_core::fem::{BoxMesh, Dof, FemMaterial, MeshConfig, MotionConfig, MotionKind, StructureConfig, SupportConfig, Curve};
use mesosph_core::math::Vec3;
use mesosph_core::{ParticleInit, World};

const DX: f64 = 0.02;
const NXY: usize = 4;
const NZ: usize = 10;
const G: f64 = 9.81;

fn lattice() -> Vec<Vec3> {
    let mut v = Vec::new();
    for i in 0..NXY {
        for j in 0..NXY {
            for k in 0..NZ {
                v.push(Vec3::new((i as f64 + 0.5) * DX, (j as f64 + 0.5) * DX, (k as f64 + 0.5) * DX));
            }
        }
    }
    v
}

/// A steel plate under the whole periodic cell, top face at z = 0, bottom face held (x, y, z),
/// or rigid. Its bottom face carries a (zero) velocity motion in z so the door can be started.
fn plate(rigid: bool) -> StructureConfig {
    let l = NXY as f64 * DX;
    StructureConfig {
        name: "door".into(),
        mesh: MeshConfig::Box(BoxMesh { origin: [0.0, 0.0, -0.02], size: [l, l, 0.02], divisions: Some([4, 4, 2]), element_size: None }),
        material: FemMaterial::STEEL,
        rigid,
        time_step_safety: 0.9,
        damping: 0.0,
        supports: vec![SupportConfig { node_set: "bottom".into(), dofs: vec![Dof::X, Dof::Y] }],
        motions: vec![MotionConfig { node_set: "bottom".into(), dofs: vec![Dof::Z], kind: MotionKind::Velocity, curve: Curve(vec![[0.0, 0.0]]), rotation: None }],
        contact_faces: vec!["top".into()],
        loads: vec![],
        reference_point: None,
    }
}

fn world(material: MaterialConfig, fe: Option<StructureConfig>, friction: f64) -> World {
    let l = NXY as f64 * DX;
    let walls = if fe.is_some() {
        vec![]
    } else {
        vec![WallConfig::Plane { name: "door".into(), point: [0.0; 3], normal: [0.0, 0.0, 1.0], friction, u_axis: None, u_range: None, v_range: None, motion: vec![] }]
    };
    let cfg = WorldConfig {
        sph: SphConfig { dx: DX, periodic_x: Some([0.0, l]), periodic_y: Some([0.0, l]), ..Default::default() },
        material,
        gravity: [0.0, 0.0, -G],
        contact: Default::default(),
        walls,
        limits: Default::default(),
        structures: fe.map(|s| vec![StructureSpec { structure: s, friction, max_depth: None }]).unwrap_or_default(),
    };
    let x = lattice();
    let n = x.len();
    World::new(cfg, ParticleInit { x, volume: vec![DX * DX * DX; n], stress: vec![], velocity: vec![] }).unwrap()
}

fn elastic() -> MaterialConfig {
    MaterialConfig::Elastic { density: 1600.0, young: 20e6, poisson: 0.3 }
}

fn weight(w: &World) -> f64 {
    w.particles.m.iter().sum::<f64>() * G
}

/// Settle with viscous damping, then average the door force over the last `avg` steps.
fn settle(w: &mut World, t_end: f64, avg: usize, door: impl Fn(&World) -> f64) -> f64 {
    w.damping = Damping::Viscous { xi: 0.05 };
    while w.time < t_end {
        w.advance(100).unwrap();
    }
    let mut s = 0.0;
    for _ in 0..avg {
        w.step().unwrap();
        s += door(w);
    }
    s / avg as f64
}

fn fe_door(w: &World) -> f64 {
    w.structure_force("door").unwrap().0
}

#[test]
fn column_on_fe_plate_carries_its_weight_like_a_rigid_plane() {
    let t0 = std::time::Instant::now();
    let mut fe = world(elastic(), Some(plate(false)), 0.5);
    let f_fe = settle(&mut fe, 0.3, 200, fe_door);
    let wgt = weight(&fe);
    // penetration = F/k per particle in contact, k = min(k_master, k_slave) = k_slave here
    let b = &fe.structures[0];
    let c = &b.contact.contact;
    let active: Vec<usize> = (0..fe.particles.len()).filter(|&i| c.pairs[i].face != u32::MAX).collect();
    let k = fe.contact_law.k_n;
    let kmin = b.contact.stiffness.iter().fold(f64::INFINITY, |a, &v| a.min(v));
    assert!(kmin > 100.0 * k, "master stiffness {kmin} vs slave {k}");
    let pen: f64 = active.iter().map(|&i| c.penetration[i]).sum::<f64>() / active.len() as f64;
    let f_per = fe_door(&fe) / active.len() as f64;
    // Σ forces on particles = −Σ forces on FE nodes (round-off)
    let fp = c.point_force.iter().fold(Vec3::ZERO, |s, f| s + *f);
    let fn_ = c.total_master_force();
    let (fnorm, fvec) = fe.structure_force("door").unwrap();
    let mut rigid = world(elastic(), None, 0.5);
    let f_rig = settle(&mut rigid, 0.3, 200, |w| -w.wall_forces()[0].1 .0[2]);
    eprintln!(
        "FE plate: door/weight {:.5}, rigid: {:.5}, FE/rigid {:.5}; {} in contact, mean penetration {:.4e} m vs F/k {:.4e} m; \
         Σf_particles + Σf_nodes = {:.2e} N; substeps {}; {:.1} s",
        f_fe / wgt, f_rig / weight(&rigid), f_fe / f_rig, active.len(), pen, f_per / k, (fp + fn_).norm(),
        fe.structures[0].structure.substeps(), t0.elapsed().as_secs_f64()
    );
    assert_eq!(active.len(), NXY * NXY, "the bottom layer is in contact");
    assert!((f_fe / wgt - 1.0).abs() < 0.01, "FE door force / weight = {}", f_fe / wgt);
    assert!((f_rig / weight(&rigid) - 1.0).abs() < 0.01);
    assert!((f_fe / f_rig - 1.0).abs() < 0.01, "FE / rigid door force = {}", f_fe / f_rig);
    assert!((pen / (f_per / k) - 1.0).abs() < 0.02, "penetration {pen} vs F/k {}", f_per / k);
    assert!((fp + fn_).norm() < 1e-12 * wgt, "action ≠ reaction: {:?}", fp + fn_);
    assert!((fvec.0[2] + fnorm).abs() < 1e-3 * fnorm, "force vector {fvec:?} vs normal {fnorm}");
    // the particle contact forces seen by the World include the FE ones
    let fz: f64 = fe.particles.f_contact.iter().map(|f| f.0[2]).sum();
    assert!((fz - fp.0[2]).abs() < 1e-12 * wgt);
}

#[test]
fn door_motion_started_at_run_time_lowers_the_plate_exactly() {
    let mut w = world(elastic(), Some(plate(true)), 0.5);
    let f0 = settle(&mut w, 0.2, 50, fe_door);
    w.damping = Damping::None;
    let t0 = w.time;
    let v = 0.05;
    w.set_structure_motion("door", 0, vec![[t0, 0.0], [t0 + 0.01, -v]]).unwrap();
    assert!(w.set_structure_motion("door", 1, vec![[0.0, 0.0]]).is_err());
    assert!(w.set_structure_motion("nope", 0, vec![[0.0, 0.0]]).unwrap_err().contains("no structure named 'nope'"));
    let steps = 400;
    w.advance(steps).unwrap();
    let t = w.time - t0;
    let expected = -v * (t - 0.005);
    let uz = w.structure_mesh("door").unwrap().2[0].0[2];
    let f1 = fe_door(&w);
    let zmin = w.particles.x.iter().map(|x| x.0[2]).fold(f64::INFINITY, f64::min);
    eprintln!("door lowered by {uz:.6e} m (exact {expected:.6e}) in {t:.4} s; force {f0:.3} → {f1:.3} N; lowest particle z {zmin:.5e}");
    assert!((uz / expected - 1.0).abs() < 1e-9, "displacement {uz} vs {expected}");
    // the column follows the door (a = 5 m/s² < g): it stays in contact and above the plate
    assert!(f1 > 0.0 && zmin > uz, "force {f1}, lowest particle {zmin} vs plate top {uz}");
}

fn dp() -> MaterialConfig {
    MaterialConfig::DruckerPrager { density: 1600.0, young: 20e6, poisson: 0.3, phi_deg: 30.0, cohesion: 0.0, psi_deg: 0.0 }
}

#[test]
fn checkpoint_with_a_structure_is_bitwise_and_thread_independent() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut w = world(dp(), Some(plate(false)), 0.5);
            w.damping = Damping::Kinetic;
            w.advance(300).unwrap();
            w.set_structure_motion("door", 0, vec![[w.time, 0.0], [w.time + 0.05, -0.02]]).unwrap();
            w.damping = Damping::None;
            w.advance(37).unwrap();
            w
        })
    };
    let mut a = run(2);
    let bytes = a.checkpoint_bytes();
    a.advance(150).unwrap();
    let mut b = World::from_checkpoint(&bytes).unwrap();
    b.advance(150).unwrap();
    let same = |a: &World, b: &World| {
        assert_eq!(a.particles.x, b.particles.x);
        assert_eq!(a.particles.v, b.particles.v);
        assert_eq!(a.particles.sigma, b.particles.sigma);
        assert_eq!(a.time, b.time);
        assert_eq!(a.structure_mesh("door").unwrap(), b.structure_mesh("door").unwrap());
        assert_eq!(a.structure_force("door").unwrap(), b.structure_force("door").unwrap());
        assert_eq!(a.structures[0].state(), b.structures[0].state());
    };
    same(&a, &b);
    assert!(a.structure_force("door").unwrap().0 > 0.0);
    let mut c = run(1);
    c.advance(150).unwrap();
    same(&a, &c);
}

#[test]
fn bad_structure_config_names_the_key_path() {
    let w = world(elastic(), Some(plate(false)), 0.5);
    let mut v: serde_json::Value = serde_json::to_value(&w.config).unwrap();
    v["structures"][0]["structure"]["material"]["young"] = (-1.0).into();
    let e = WorldConfig::from_json(&v.to_string()).unwrap_err();
    assert!(e.0.starts_with("structures[0].structure.material.young"), "{e}");
    let mut v: serde_json::Value = serde_json::to_value(&w.config).unwrap();
    v["structures"][0]["friction"] = (-0.5).into();
    assert!(WorldConfig::from_json(&v.to_string()).unwrap_err().0.starts_with("structures[0].friction"));
    let mut v: serde_json::Value = serde_json::to_value(&w.config).unwrap();
    v["structures"][0]["mu"] = 0.5.into();
    assert!(WorldConfig::from_json(&v.to_string()).unwrap_err().0.contains("unknown field `mu`"));
}

/// Checkpoints carry the configuration as JSON (the run-time door curve included), so every
/// f64 must survive print → parse exactly (serde_json `float_roundtrip`; without it 18 394 of
/// these 200 000 values came back one ulp off and the FE-door restart of the Python runner
/// drifted in the last digits).
#[test]
fn config_floats_survive_the_json_round_trip() {
    let mut bad = 0;
    let mut z: u64 = 0x9E3779B97F4A7C15;
    for i in 0..200_000 {
        z ^= z << 13;
        z ^= z >> 7;
        z ^= z << 17;
        let x = (z >> 11) as f64 / (1u64 << 53) as f64 * 10f64.powi((i % 9) as i32 - 4);
        let y: f64 = serde_json::from_str(&serde_json::to_string(&x).unwrap()).unwrap();
        bad += (x != y) as usize;
    }
    assert_eq!(bad, 0, "{bad} of 200000 values changed in the JSON round trip");
}

#[test]
fn stick_on_a_vibrating_sub_cycled_plate_is_k_t_times_the_relative_displacement() {
    // A point held in space presses on the top face of an elastic steel plate whose top nodes
    // vibrate laterally (initial velocity pattern, no damping; ~30 sub-steps per outer step).
    // No slip (μ = 10): the incremental stick spring must integrate to k_t × the face's
    // tangential displacement under the point since the first contact. With the end-of-step
    // node velocities (before `step_velocities`) it integrated the aliased vibration into a
    // random walk: the soil on the FE door felt a different friction than on a rigid door
    // (docs/fem.md "Master velocity of the contact").
    use mesosph_core::contact::face::{FaceContactParams, SlavePoints, StructureContact};
    let cfg = plate(false);
    let mut s = cfg.build("plate").unwrap();
    let faces = cfg.master_faces(&s);
    let mut st = s.state();
    let top: Vec<usize> = (0..st.v.len()).filter(|&i| s.reference_positions()[i].0[2] > -1e-12).collect();
    for (k, &i) in top.iter().enumerate() {
        let sign = if (k * 7 + i) % 3 == 0 { 1.0 } else { -0.6 };
        st.v[i] = Vec3::new(2e-3 * sign, -1e-3 * sign, 0.0);
    }
    s.restore(&st).unwrap();
    let params = FaceContactParams { mu: 10.0, damping_ratio: 0.0, ..FaceContactParams::new(10.0) };
    let mut c = StructureContact::new(params, &s, faces, 1);
    let (k, g) = (1.0e5, 1.0e-4);
    let x = [Vec3::new(0.031, 0.047, -g)];
    let slaves = SlavePoints { x: &x, v: &[Vec3::ZERO], mass: &[0.01], stiffness: &[k] };
    let zero = vec![Vec3::ZERO; st.v.len()];
    let dt = 5.0e-5;
    c.compute(&s, &slaves, dt);
    let pair = c.contact.pairs[0];
    assert_ne!(pair.face, u32::MAX, "the point is in contact");
    let nodes = c.face_nodes[pair.face as usize];
    let at_point = |s: &mesosph_core::fem::Structure| {
        let p = s.positions();
        (0..4).fold(Vec3::ZERO, |a, j| a + p[nodes[j]] * pair.weights[j])
    };
    // the reference: the stick force and the face position of the first evaluation
    let (x0, f0) = (at_point(&s), c.contact.point_force[0]);
    let (mut worst, mut amp) = (0.0f64, 0.0f64);
    let mut substeps = 0;
    for _ in 0..400 {
        substeps += s.advance(dt, &zero);
        c.compute(&s, &slaves, dt);
        assert_eq!(c.contact.pairs[0].face, pair.face);
        let d = at_point(&s) - x0;
        let f = c.contact.point_force[0];
        let expected = Vec3::new(f0.0[0] + k * d.0[0], f0.0[1] + k * d.0[1], 0.0);
        worst = worst.max((Vec3::new(f.0[0], f.0[1], 0.0) - expected).norm());
        amp = amp.max(k * (d.0[0].hypot(d.0[1])));
    }
    eprintln!("stick force error {worst:.3e} N against a largest k_t·|Δx_t| of {amp:.3e} N; {} sub-steps per step", substeps / 400);
    assert!(substeps >= 10 * 400, "the plate is sub-cycled");
    assert!(amp > 1e-6, "the face vibrates under the point: {amp}");
    // (the residual, ~1 %, is the point sliding over the face: its weights move with the face)
    assert!(worst < 0.05 * amp, "stick force off by {worst} N (vibration k_t·|Δx| {amp} N)");
}
