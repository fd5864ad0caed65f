//! One time step as an ordered list of named, timed stages (architecture habit 2):
//!
//! 1. kick ½Δt and drift (KDK leapfrog, `docs/sph-fem-equations.md` §A11); FE structures sub-cycle over Δt
//!    with the held contact node forces (`structures.rs`, timer 6)
//! 2. neighbour list (rebuilt when a particle moved more than skin/2)
//! 3. velocity gradient and density rate (§A2, §A3)
//! 4. density and constitutive update, objective (Jaumann or corotational, §A5 / 3D-H §13)
//! 5. forces: momentum equation (§A4) with viscosity and artificial stress (§A6, §A7)
//! 6. contact with rigid walls (§B3), particle-to-face contact with the FE structures (timer 6),
//!    damping of quasi-static stages (§A12)
//! 7. kick ½Δt, checks (quarantine)

use crate::config::{Damping, DensityUpdate};
use crate::diagnostics::{offenders, Instability};
use crate::kernels::{CubicSpline, Kernel, KernelKind, WendlandC2};
use crate::material::{Constitutive, Objectivity};
use crate::math::{Mat3, Sym3, Vec3};
use crate::particles::stride;
use crate::sph::artificial::artificial_stress;
use crate::sph::gradient::velocity_gradient;
use crate::sph::momentum::{accelerations, MomentumParams};
use crate::sph::PairGeometry;
use crate::with_material;
use crate::world::World;
use rayon::prelude::*;
use std::time::Instant;

impl World {
    /// Stable time step: CFL on the P-wave speed, the force criterion and the contact spring.
    pub fn stable_dt(&self) -> f64 {
        if let Some(dt) = self.config.sph.fixed_dt {
            return dt;
        }
        let h = self.h();
        let p = &self.particles;
        // one pass for both maxima (max is exact in any order: the same for any thread count)
        let (vmax, amax) = p
            .v
            .par_iter()
            .zip(p.a.par_iter())
            .map(|(v, a)| (v.norm(), a.norm()))
            .reduce(|| (0.0, 0.0), |x, y| (x.0.max(y.0), x.1.max(y.1)));
        let mut dt = self.config.sph.cfl * h / (self.sound_speed + vmax);
        if amax > 0.0 {
            dt = dt.min(0.25 * (h / amax).sqrt());
        }
        let mmin = p.m.iter().copied().fold(f64::INFINITY, f64::min);
        if mmin.is_finite() && self.contact_law.k_n > 0.0 {
            dt = dt.min(0.2 * 2.0 * (mmin / self.contact_law.k_n).sqrt());
        }
        dt
    }

    /// Advance `n` steps; stops at the first instability.
    pub fn advance(&mut self, n: usize) -> Result<(), Instability> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// One KDK step.
    pub fn step(&mut self) -> Result<(), Instability> {
        let dt = self.stable_dt();
        self.dt = dt;
        let mut t0 = Instant::now();
        // 1. kick + drift
        let per = self.periodic();
        {
            let p = &mut self.particles;
            p.v.par_iter_mut().zip(p.x.par_iter_mut()).zip(p.a.par_iter()).for_each(|((v, x), a)| {
                *v += *a * (0.5 * dt);
                *x += *v * dt;
                *x = per.wrap(*x);
            });
        }
        t0 = self.timers.lap(0, t0);
        self.time += dt;
        self.steps += 1;
        // 1b. FE structures: sub-cycle over Δt with the held contact node forces
        if !self.structures.is_empty() {
            self.advance_structures(dt)?;
            t0 = self.timers.lap(6, t0);
        }
        // 2–4. neighbours, velocity gradient, constitutive update
        self.update_neighbours(&mut t0);
        self.rates(0.5 * dt);
        t0 = self.timers.lap(2, t0);
        self.constitutive(dt)?;
        t0 = self.timers.lap(3, t0);
        // 5–6. forces, contact, damping; the contact forces' work on the particles over the step
        self.evaluate_forces_timed(dt, &mut t0);
        // 7. kick (after the contact work with the velocity it acted on) and checks
        {
            let p = &mut self.particles;
            p.w_contact.par_iter_mut().zip(p.f_contact.par_iter()).zip(p.v.par_iter_mut().zip(p.a.par_iter())).for_each(|((w, f), (v, a))| {
                *w += f.dot(*v) * dt;
                *v += *a * (0.5 * dt);
            });
        }
        if self.damping == Damping::Kinetic {
            let ek = self.particles.kinetic_energy();
            if ek < self.ke_prev {
                self.zero_velocities();
                self.ke_resets += 1;
            } else {
                self.ke_prev = ek;
            }
        }
        self.timers.lap(0, t0);
        self.check_motion()
    }

    pub fn update_neighbours(&mut self, t0: &mut Instant) {
        let skin = self.config.sph.neighbour_skin * self.h();
        let per = self.periodic();
        if self.scratch.nl.needs_rebuild(&self.particles.x, skin, per) {
            let r = 2.0 * self.h() + skin;
            self.scratch.nl.build(&self.particles.x, r, per);
        }
        *t0 = self.timers.lap(1, *t0);
    }

    fn geometry(&self) -> PairGeometry<'_> {
        PairGeometry {
            x: &self.particles.x,
            nl: &self.scratch.nl,
            lens: self.periodic().lengths(),
            h: self.h(),
            simd: self.simd,
        }
    }

    /// Velocity gradient and density rate into the scratch buffers, with the pair geometry
    /// taken back by `half_dt` (½Δt in the KDK step, see `sph::gradient`).
    pub fn rates(&mut self, half_dt: f64) {
        let n = self.particles.len();
        let mut grad = std::mem::take(&mut self.scratch.grad);
        let mut drho = std::mem::take(&mut self.scratch.drho);
        grad.resize(n, Mat3::ZERO);
        drho.resize(n, 0.0);
        let mut packed = std::mem::take(&mut self.scratch.packed1);
        let p = &self.particles;
        crate::sph::gradient::pack(&p.x, &p.v, &p.m, &p.rho, &mut packed);
        let g = self.geometry();
        let corr = self.config.sph.gradient_correction;
        match self.config.sph.kernel {
            KernelKind::CubicSpline => velocity_gradient(CubicSpline, g, half_dt, &packed, corr, &mut grad, &mut drho),
            KernelKind::WendlandC2 => velocity_gradient(WendlandC2, g, half_dt, &packed, corr, &mut grad, &mut drho),
        }
        self.scratch.packed1 = packed;
        self.scratch.grad = grad;
        self.scratch.drho = drho;
    }

    /// Density update and objective constitutive update of every particle.
    pub fn constitutive(&mut self, dt: f64) -> Result<(), Instability> {
        let density = self.config.sph.density;
        let grad = &self.scratch.grad;
        let drho = &self.scratch.drho;
        let p = &mut self.particles;
        let pool = &mut self.scratch.update_pool;
        with_material!(&self.material, m => update_points(m, p, grad, drho, density, dt, pool));
        let (list, count) = offenders(p.sigma.iter().map(|s| !s.is_finite()));
        if count > 0 {
            return Err(Instability {
                step: self.steps,
                time: self.time,
                reason: "non-finite stress after the constitutive update".into(),
                particles: list,
                count,
            });
        }
        Ok(())
    }

    /// Evaluate accelerations (stress divergence, gravity, contact, damping) at the current
    /// state; used at set-up and by each step.
    pub fn evaluate_forces(&mut self, dt: f64) {
        let mut t0 = Instant::now();
        if self.scratch.nl.builds == 0 {
            self.update_neighbours(&mut t0);
        }
        self.evaluate_forces_timed(dt, &mut t0);
    }

    fn evaluate_forces_timed(&mut self, dt: f64, t0: &mut Instant) {
        let n = self.particles.len();
        let art = self.config.sph.artificial_stress;
        let mut packed = std::mem::take(&mut self.scratch.packed2);
        let mut r_art = std::mem::take(&mut self.scratch.r_art);
        {
            let p = &self.particles;
            crate::sph::momentum::pack(&p.x, &p.v, &p.m, &p.rho, &p.sigma, &mut packed);
            if art.enabled {
                r_art.resize(n, Sym3::ZERO);
                r_art
                    .par_iter_mut()
                    .enumerate()
                    .for_each(|(i, r)| *r = artificial_stress(&p.sigma[i], p.rho[i], art.epsilon));
            }
        }
        let h = self.h();
        let dx = self.config.sph.dx;
        let av = self.config.sph.artificial_viscosity;
        let mut acc = std::mem::take(&mut self.particles.a);
        acc.resize(n, Vec3::ZERO);
        {
            let g = self.geometry();
            macro_rules! run {
                ($k:expr) => {{
                    let k = $k;
                    let art_stress = if art.enabled {
                        let n_exp = art.exponent.unwrap_or(k.w(0.0, h) / k.w(dx, h));
                        Some((n_exp, k.w(dx, h)))
                    } else {
                        None
                    };
                    let mp = MomentumParams {
                        alpha: av.alpha,
                        beta: av.beta,
                        c: self.sound_speed,
                        gravity: Vec3(self.config.gravity),
                        art_stress,
                    };
                    accelerations(k, g, &packed, &r_art, mp, &mut acc);
                }};
            }
            match self.config.sph.kernel {
                KernelKind::CubicSpline => run!(CubicSpline),
                KernelKind::WendlandC2 => run!(WendlandC2),
            }
        }
        self.scratch.packed2 = packed;
        self.scratch.r_art = r_art;
        *t0 = self.timers.lap(4, *t0);
        // contact with rigid walls
        self.walls.move_to(self.time);
        {
            let p = &mut self.particles;
            let fc = &mut p.f_contact;
            fc.iter_mut().for_each(|f| *f = Vec3::ZERO);
            let offset = self.config.contact.offset_over_dx * dx;
            self.walls.apply(&p.x, &p.v, &p.m, &self.contact_law, offset, dt, fc, &mut self.scratch.wall_tmp);
        }
        // particle-to-face contact with the FE structures (timed as stage 6)
        if !self.structures.is_empty() {
            *t0 = self.timers.lap(5, *t0);
            let mut fc = std::mem::take(&mut self.particles.f_contact);
            self.structure_contact(dt, &mut fc);
            self.particles.f_contact = fc;
            *t0 = self.timers.lap(6, *t0);
        }
        {
            let p = &self.particles;
            let fc = &p.f_contact;
            acc.par_iter_mut().zip(fc.par_iter()).zip(p.m.par_iter()).for_each(|((a, f), m)| *a += *f * (1.0 / m));
        }
        // damping of quasi-static stages
        match self.damping {
            Damping::Viscous { xi } => {
                let (k, g) = self.material.elastic_moduli(1e3);
                let e = 9.0 * k * g / (3.0 * k + g);
                let p = &self.particles;
                acc.par_iter_mut().zip(p.v.par_iter()).zip(p.rho.par_iter()).for_each(|((a, v), r)| {
                    let cd = xi * (e / (r * h * h)).sqrt();
                    *a -= *v * cd;
                });
            }
            Damping::Local { alpha } => {
                let p = &self.particles;
                acc.par_iter_mut().zip(p.v.par_iter()).for_each(|(a, v)| {
                    for k in 0..3 {
                        a.0[k] -= alpha * a.0[k].abs() * v.0[k].signum() * (v.0[k] != 0.0) as u8 as f64;
                    }
                });
            }
            Damping::None | Damping::Kinetic => {}
        }
        self.particles.a = acc;
        *t0 = self.timers.lap(5, *t0);
    }

    /// Quarantine after integration: non-finite motion, escapes, runaway speed. The checks
    /// are one parallel `any` (no allocation); offenders are listed only when one fails.
    fn check_motion(&self) -> Result<(), Instability> {
        let p = &self.particles;
        let lim = &self.config.limits;
        let lo = lim.domain_min.unwrap_or([f64::NEG_INFINITY; 3]);
        let hi = lim.domain_max.unwrap_or([f64::INFINITY; 3]);
        let vmax2 = lim.max_speed * lim.max_speed;
        let non_finite = |i: usize| !(p.x[i].is_finite() && p.v[i].is_finite());
        let left = |i: usize| (0..3).any(|k| p.x[i].0[k] < lo[k] || p.x[i].0[k] > hi[k]);
        let too_fast = |i: usize| p.v[i].norm2() > vmax2;
        if !(0..p.len()).into_par_iter().any(|i| non_finite(i) || left(i) || too_fast(i)) {
            return Ok(());
        }
        // the first check that fails names its offenders
        let checks: [(&str, &(dyn Fn(usize) -> bool + Sync)); 3] = [
            ("non-finite position or velocity", &non_finite),
            ("particle left the domain", &left),
            ("particle speed above limits.max_speed (exploding kinetic energy)", &too_fast),
        ];
        for (reason, bad) in checks {
            let (list, count) = offenders((0..p.len()).map(bad));
            if count > 0 {
                return Err(Instability { step: self.steps, time: self.time, reason: reason.into(), particles: list, count });
            }
        }
        Ok(())
    }
}

/// Particles per block of the constitutive loop: each block is one rayon task with its own slot
/// of the scratch pool (the copy of the old state the in-place update reads).
const UPDATE_BLOCK: usize = 64;

/// Density update and objective constitutive update of all points with a statically dispatched
/// model, in place (`Constitutive::update_in_place`), in blocks of [`UPDATE_BLOCK`] particles,
/// each block its own rayon task (`with_max_len(1)`: the blocks' costs differ, and a few large
/// tasks leave one thread idle at the end of the loop).
#[allow(clippy::too_many_arguments)]
fn update_points<M: Constitutive>(
    m: &M,
    p: &mut crate::particles::Particles,
    grad: &[Mat3],
    drho: &[f64],
    density: DensityUpdate,
    dt: f64,
    pool: &mut Vec<f64>,
) {
    let sl = stride(m.state_len());
    let dl = stride(m.diag_len());
    let obj = m.objectivity();
    let k_mod = m;
    let rho0 = &p.rho0;
    let n = p.sigma.len();
    pool.resize(n.div_ceil(UPDATE_BLOCK).max(1) * sl, 0.0);
    p.sigma
        .par_chunks_mut(UPDATE_BLOCK)
        .zip(p.rot.par_chunks_mut(UPDATE_BLOCK))
        .zip(p.eps_pl.par_chunks_mut(UPDATE_BLOCK))
        .zip(p.rho.par_chunks_mut(UPDATE_BLOCK))
        .zip(p.state.par_chunks_mut(UPDATE_BLOCK * sl))
        .zip(p.diag.par_chunks_mut(UPDATE_BLOCK * dl))
        .zip(pool.par_chunks_mut(sl))
        .with_max_len(1)
        .enumerate()
        .for_each(|(blk, ((((((sigs, rots), epls), rhos), states), diags), scratch))| {
            for (j, ((((sig, q), epl), r), (st, dg))) in sigs
                .iter_mut()
                .zip(rots.iter_mut())
                .zip(epls.iter_mut())
                .zip(rhos.iter_mut())
                .zip(states.chunks_mut(sl).zip(diags.chunks_mut(dl)))
                .enumerate()
            {
                let i = blk * UPDATE_BLOCK + j;
                let l = grad[i];
                // density (§A3): continuity, or from the strain rate
                *r += dt
                    * match density {
                        DensityUpdate::Continuity => drho[i],
                        DensityUpdate::StrainRate => -*r * l.trace(),
                    };
                let de = l.sym() * dt;
                let w = l.skew();
                let jac = rho0[i] / *r;
                let (s_new, ds_mat, de_mat, p_mean) = match obj {
                    Objectivity::Jaumann => {
                        let s_m = k_mod.update_in_place(sig, &de, jac, st, scratch, dg);
                        let ds = s_m - *sig;
                        // Jaumann spin terms added outside the material routine: W σ − σ W
                        let sm = sig.to_mat();
                        let spin = w.matmul(&sm).add(&sm.matmul(&w).scale(-1.0)).scale(dt).sym();
                        (s_m + spin, ds, de, -s_m.mean())
                    }
                    Objectivity::Corotational => {
                        // Hughes–Winget: Q ← (I − ½WΔt)⁻¹ (I + ½WΔt) Q  (docs/h3d-equations.md §13)
                        let half = w.scale(0.5 * dt);
                        let a = Mat3::IDENTITY.add(&half.scale(-1.0));
                        let b = Mat3::IDENTITY.add(&half);
                        if let Some(ai) = a.inverse(1e-14) {
                            *q = ai.matmul(&b).matmul(q);
                        }
                        let qt = q.transpose();
                        let de_loc = de.rotate(&qt);
                        let s_loc_old = sig.rotate(&qt);
                        let s_loc = k_mod.update_in_place(&s_loc_old, &de_loc, jac, st, scratch, dg);
                        (s_loc.rotate(q), s_loc - s_loc_old, de_loc, -s_loc.mean())
                    }
                };
                // equivalent plastic strain: dεp = dε − Cₑ⁻¹ dσ, ε̄pl += √(2/3 dεp:dεp)
                let (kb, gs) = k_mod.elastic_moduli(p_mean.max(0.0));
                let de_el = ds_mat.dev() * (1.0 / (2.0 * gs)) + Sym3::IDENTITY * (ds_mat.trace() / (9.0 * kb));
                let dep = de_mat - de_el;
                *epl += (2.0 / 3.0 * dep.ddot(&dep)).sqrt();
                *sig = s_new;
            }
        });
}
