//! One 3D-H update over 20,000 particles × 128 frames ((8, 4, 4), A-only storage), in parallel
//! over particles with rayon (`par_chunks_mut` on the double-buffered state). Throughput is
//! reported in frame updates per second. Run briefly:
//! `cargo bench -p mesosph-core --bench h3d -- --warm-up-time 1 --measurement-time 5`
//! (`RAYON_NUM_THREADS=1` for the single-thread figure).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mesosph_core::material::h3d::{H3d, H3dParams};
use mesosph_core::material::Constitutive;
use mesosph_core::math::Sym3;
use rayon::prelude::*;

const NP: usize = 20_000;

fn bench(c: &mut Criterion) {
    let m = H3d::new(H3dParams { g2: 0, ..Default::default() }).unwrap();
    let n = m.state_len();
    let mut old = vec![0.0; n * NP];
    old.par_chunks_mut(n).enumerate().for_each(|(i, s)| {
        // Stress levels 2–100 kPa (κ = 100–5000), then a little shear so that states differ.
        m.init_isotropic(2e3 + 98e3 * (i as f64 / NP as f64), s);
        let de = Sym3([1e-6, 1e-6, -3e-6, 0.5e-6, 0.0, 0.2e-6]);
        for _ in 0..(i % 50) {
            m.step(&de, s);
        }
    });
    let mut new = old.clone();
    let mut stress = vec![Sym3::ZERO; NP];
    let mut diag = vec![0.0; 3 * NP];
    let de: Vec<Sym3> = (0..NP).map(|i| Sym3([2e-7, 1e-7, -5e-7 * (1.0 + (i % 7) as f64 / 7.0), 1e-7, -0.5e-7, 0.3e-7])).collect();
    let mut g = c.benchmark_group("h3d");
    g.throughput(Throughput::Elements((NP * m.dirs.nf) as u64));
    g.sample_size(20);
    g.bench_function("update_20k_particles_8x4x4", |b| {
        b.iter(|| {
            new.par_chunks_mut(n)
                .zip(old.par_chunks(n))
                .zip(stress.par_iter_mut().zip(diag.par_chunks_mut(3)))
                .zip(de.par_iter())
                .for_each(|(((sn, so), (s, d)), e)| {
                    *s = m.update(&Sym3::ZERO, e, 1.0, so, sn, d);
                });
        })
    });
    g.finish();
    // The machine is shared: also report the CPU time the update actually got (sum over the
    // process's threads from /proc/self/task/*/schedstat), i.e. the throughput per busy core.
    let cpu = || -> f64 {
        std::fs::read_dir("/proc/self/task")
            .map(|d| {
                d.filter_map(|e| std::fs::read_to_string(e.ok()?.path().join("schedstat")).ok())
                    .filter_map(|s| s.split_whitespace().next()?.parse::<f64>().ok())
                    .sum()
            })
            .unwrap_or(f64::NAN)
    };
    let reps = 10;
    let (t0, c0) = (std::time::Instant::now(), cpu());
    for _ in 0..reps {
        new.par_chunks_mut(n).zip(old.par_chunks(n)).zip(stress.par_iter_mut().zip(diag.par_chunks_mut(3))).zip(de.par_iter()).for_each(
            |(((sn, so), (s, d)), e)| {
                *s = m.update(&Sym3::ZERO, e, 1.0, so, sn, d);
            },
        );
    }
    let (wall, cpu_s) = (t0.elapsed().as_secs_f64(), (cpu() - c0) * 1e-9);
    let fu = (reps * NP * m.dirs.nf) as f64;
    let th = rayon::current_num_threads();
    println!(
        "h3d: {th} thread(s): {:.3e} frame-updates/s wall, {:.3e} per busy core-second (×{th} = {:.3e}), load {}",
        fu / wall,
        fu / cpu_s,
        fu / cpu_s * th as f64,
        std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim()
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
