//! The explicit structure: lumped mass, internal force, central-difference update, critical
//! time step and sub-cycling (`docs/sph-fem-equations.md` §B4, §E1).
//!
//! **Update.** Central difference written in its kick–drift–kick form (identical to the
//! classical half-step-velocity scheme for a constant step, and exact under a change of step
//! between outer steps):
//! v^{n+½} = vⁿ + ½Δt aⁿ,  u^{n+1} = uⁿ + Δt v^{n+½},  a^{n+1} = M⁻¹(f_int(u^{n+1}) + f_ext + M g) − α v^{n+½},
//! v^{n+1} = v^{n+½} + ½Δt a^{n+1}. α ≥ 0 is optional mass-proportional damping (dynamic
//! relaxation); keep it 0 in the loading stage (`docs/sph-fem-equations.md` §E2 item 8).
//!
//! **Lumped mass.** Row-sum of the consistent mass: m_a = Σ_gp ρ N_a(gp) w det J.
//!
//! **Critical step.** Δt_crit = 2/ω_max of the assembled, unconstrained M⁻¹K, estimated at
//! set-up by power iteration (×1.01 margin, the method converges from below). It is never
//! taken below the element bound Δt_e = min_e min(L_e / c_d, 2/ω_e), c_d = √((λ+2G)/ρ),
//! L_e = V_e / A_max,e (LS-DYNA's solid length), ω_e the largest eigenfrequency of M_e⁻¹K_e
//! (by the element eigenvalue inequality ω_max ≤ max_e ω_e, so Δt_e is always stable); the
//! element bound is also the fallback when the power iteration does not converge. For the
//! cubic 2×2×2 hexahedron with ν = 0.3, 2/ω_e = 0.73 L/c_d, while the trapdoor plate's global
//! value is 0.97 L/c_d. The step used is `safety × Δt_crit`, safety = 0.9 by default
//! (LS-DYNA's TSSFAC default).
//!
//! **Damping and the step.** With mass-proportional damping α the update is stable for
//! ω²Δt² ≤ 4 − 2αΔt, i.e. Δt ≤ Δt_crit(√(1+ξ²) − ξ) with ξ = αΔt_crit/4 (Belytschko et al.
//! 2014, §6.3); [`Structure::stable_step`] includes this factor.
//!
//! **Sub-cycling.** [`Structure::advance`] splits one outer (SPH) step into
//! n = ⌈Δt_outer / (safety Δt_crit)⌉ equal sub-steps with the external (contact) forces held.
//!
//! **Internal force.** Linear small strain, so f_int = −K u with the element matrices K_e
//! built once from the 2×2×2 Gauss integral (`hex8`) and shared by congruent elements.
//!
//! **Rigid mode.** Every node carries the motions' dofs (all others fixed): the body
//! translates exactly with the curves; no element work, one step per outer step.
//!
//! **Determinism.** Element forces are computed in parallel into per-element slots and
//! summed into the nodes serially in element order: results do not depend on the thread
//! count.
//!
//! ## References
//! * Belytschko, Liu, Moran & Elkhodary (2014), §6.2 (central difference), §6.3 (stability,
//!   element eigenvalue inequality).
//! * Hughes (2000) *The Finite Element Method*, §9.1–9.3.
//! * LS-DYNA Theory Manual: time-step control for solid elements (V/A_max, TSSFAC = 0.9).

use super::element_ops::{element_stiffnesses, KOp};
pub use super::element_ops::{element_lumped_mass, element_max_frequency};
use super::hex8::{gauss_points, shape, Hex8Geometry};
use super::mesh::Mesh;
use super::motion::{Curve, Dof, LoadConfig, MotionConfig, MotionKind, SupportConfig};
use super::FemMaterial;
use crate::math::{Sym3, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The evolving state of a structure, for checkpoints: restoring it continues the run
/// bit for bit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StructureState {
    pub time: f64,
    pub substeps: u64,
    pub u: Vec<Vec3>,
    pub v: Vec<Vec3>,
    pub a: Vec<Vec3>,
    pub f_ext: Vec<Vec3>,
}

/// What drives a constrained degree of freedom.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Drive {
    Fixed,
    Motion(usize),
}

/// One constrained degree of freedom.
#[derive(Clone, Copy, Debug)]
struct Constraint {
    node: usize,
    dof: usize,
    drive: Drive,
}

/// A prescribed force on a node set: total `curve(t)` N per listed dof, shared in proportion
/// to the lumped masses, i.e. the acceleration curve(t)/M_set on every free dof of the set.
#[derive(Clone, Debug)]
struct Load {
    curve: Curve,
    dofs: [bool; 3],
    nodes: Vec<usize>,
    set_mass: f64,
}

/// A hexahedral linear-elastic structure with its state (plain data + pre-sized scratch).
#[derive(Clone, Debug)]
pub struct Structure {
    pub mesh: Mesh,
    pub material: FemMaterial,
    lambda: f64,
    shear: f64,
    geom: Vec<Hex8Geometry>,
    mass: Vec<f64>,
    u: Vec<Vec3>,
    v: Vec<Vec3>,
    a: Vec<Vec3>,
    x: Vec<Vec3>,
    /// Node positions at the start of the current outer step (scratch of [`Structure::advance`]).
    x_step_start: Vec<Vec3>,
    /// Mean node velocities over the last outer step, (x^{n+1} − x^n)/Δt: the master velocity
    /// of the contact ([`Structure::step_velocities`]).
    v_step: Vec<Vec3>,
    f_int: Vec<Vec3>,
    f_ext: Vec<Vec3>,
    elem_f: Vec<[Vec3; 8]>,
    stress: Vec<Sym3>,
    stress_dirty: bool,
    /// Element stiffness matrices K_e (24 × 24, row-major, dof = 3a + i), one per distinct
    /// element shape (a structured mesh has one), and each element's entry.
    kmat: Vec<f64>,
    kidx: Vec<u32>,
    /// Per-motion displacement increment of the current step (velocity curves).
    motion_du: Vec<f64>,
    free: Vec<[bool; 3]>,
    cons: Vec<Constraint>,
    motions: Vec<MotionConfig>,
    gravity: Vec3,
    damping: f64,
    safety: f64,
    dt_crit: f64,
    rigid: bool,
    /// Rigid mode: translation dofs left free by the motions and driven by loads (the body
    /// moves as one mass under contact + loads + gravity).
    rigid_free: [bool; 3],
    loads: Vec<Load>,
    time: f64,
    substeps: u64,
}

impl Structure {
    /// Build from a mesh. `supports` and `motions` refer to the mesh's node sets; a motion
    /// overrides a support on the same dof. With `rigid`, the whole body translates with the
    /// motions' dofs (their node sets are only checked) and all other dofs are fixed.
    pub fn new(
        mesh: Mesh,
        material: FemMaterial,
        supports: &[SupportConfig],
        motions: &[MotionConfig],
        rigid: bool,
        damping: f64,
        safety: f64,
    ) -> Result<Self, String> {
        mesh.check()?;
        let (young, nu, rho) = (material.young, material.poisson, material.density);
        let lambda = young * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        let shear = young / (2.0 * (1.0 + nu));
        let nn = mesh.nodes.len();
        let ne = mesh.elements.len();
        let mut geom = Vec::with_capacity(ne);
        let mut mass = vec![0.0; nn];
        let gps = gauss_points();
        for (e, conn) in mesh.elements.iter().enumerate() {
            let xe: [Vec3; 8] = std::array::from_fn(|a| mesh.nodes[conn[a]]);
            let g = Hex8Geometry::new(&xe, e).map_err(|err| format!("element {}: det J = {:e} <= 0 (inverted or degenerate)", err.element, err.det))?;
            for (gp, xi) in gps.iter().enumerate() {
                let n = shape(*xi);
                for a in 0..8 {
                    mass[conn[a]] += rho * n[a] * g.wdet[gp];
                }
            }
            geom.push(g);
        }
        // constraints: supports, then motions (later entries win)
        let mut drive: Vec<[Option<Drive>; 3]> = vec![[None; 3]; nn];
        let set = |name: &str| mesh.node_set(name).ok_or_else(|| format!("unknown node set '{name}'"));
        for s in supports {
            for &n in set(&s.node_set)? {
                for d in &s.dofs {
                    drive[n][d.index()] = Some(Drive::Fixed);
                }
            }
        }
        for (mi, m) in motions.iter().enumerate() {
            let nodes: Vec<usize> = if rigid { (0..nn).collect() } else { set(&m.node_set)?.to_vec() };
            for n in nodes {
                for d in &m.dofs {
                    drive[n][d.index()] = Some(Drive::Motion(mi));
                }
            }
        }
        if rigid {
            for dn in drive.iter_mut() {
                for d in dn.iter_mut() {
                    d.get_or_insert(Drive::Fixed);
                }
            }
        }
        let mut cons = Vec::new();
        let mut free = vec![[true; 3]; nn];
        for (n, dn) in drive.iter().enumerate() {
            for (d, dr) in dn.iter().enumerate() {
                if let Some(dr) = dr {
                    cons.push(Constraint { node: n, dof: d, drive: *dr });
                    free[n][d] = false;
                }
            }
        }
        let (kmat, kidx) = element_stiffnesses(&mesh, &geom, lambda, shear);
        let mut s = Structure {
            stress_dirty: false,
            kmat,
            kidx,
            motion_du: vec![0.0; motions.len()],
            x: mesh.nodes.clone(),
            x_step_start: mesh.nodes.clone(),
            v_step: vec![Vec3::ZERO; nn],
            mesh,
            material,
            lambda,
            shear,
            geom,
            mass,
            u: vec![Vec3::ZERO; nn],
            v: vec![Vec3::ZERO; nn],
            a: vec![Vec3::ZERO; nn],
            f_int: vec![Vec3::ZERO; nn],
            f_ext: vec![Vec3::ZERO; nn],
            elem_f: vec![[Vec3::ZERO; 8]; ne],
            stress: vec![Sym3::ZERO; ne],
            free,
            cons,
            motions: motions.to_vec(),
            gravity: Vec3::ZERO,
            damping,
            safety,
            dt_crit: f64::INFINITY,
            rigid,
            rigid_free: [false; 3],
            loads: Vec::new(),
            time: 0.0,
            substeps: 0,
        };
        s.dt_crit = if rigid { f64::INFINITY } else { s.compute_critical_step() };
        s.apply_constraint_velocities();
        Ok(s)
    }

    fn compute_critical_step(&self) -> f64 {
        let cd = self.dilatational_speed();
        let (lambda, shear, rho) = (self.lambda, self.shear, self.material.density);
        let element = self
            .geom
            .par_iter()
            .map(|g| (g.length / cd).min(2.0 / element_max_frequency(g, &element_lumped_mass(g, rho), lambda, shear)))
            .reduce(|| f64::INFINITY, f64::min);
        match self.global_max_frequency() {
            // 1 % margin: the power method converges from below
            Some(w) => (2.0 / (1.01 * w)).max(element),
            None => element,
        }
    }

    /// c_d = √((λ + 2G)/ρ).
    pub fn dilatational_speed(&self) -> f64 {
        ((self.lambda + 2.0 * self.shear) / self.material.density).sqrt()
    }
    /// Bulk modulus K = λ + ⅔G (for the master penalty stiffness k1·K·s²/V).
    pub fn bulk_modulus(&self) -> f64 {
        self.lambda + 2.0 * self.shear / 3.0
    }
    /// Δt_crit (without the safety factor).
    pub fn critical_step(&self) -> f64 {
        self.dt_crit
    }
    /// The sub-step bound safety × Δt_crit × (√(1+ξ²) − ξ), ξ = α Δt_crit / 4 the damping
    /// ratio of the highest mode under mass-proportional damping α (the explicit damping term
    /// shrinks the stable step: ω²Δt² ≤ 4 − 2αΔt); ∞ for a rigid body.
    pub fn stable_step(&self) -> f64 {
        if self.rigid {
            return f64::INFINITY;
        }
        let xi = 0.25 * self.damping * self.dt_crit;
        self.safety * self.dt_crit * ((1.0 + xi * xi).sqrt() - xi)
    }
    /// Number of distinct element stiffness matrices stored (1 for a structured box).
    pub fn distinct_element_shapes(&self) -> usize {
        self.kmat.len() / 576
    }
    pub fn is_rigid(&self) -> bool {
        self.rigid
    }
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Total number of sub-steps taken.
    pub fn substeps(&self) -> u64 {
        self.substeps
    }
    /// Body force per unit mass (gravity) on the structure; zero by default.
    pub fn set_gravity(&mut self, g: Vec3) {
        self.gravity = g;
        self.update_acceleration();
    }
    pub fn set_damping(&mut self, alpha: f64) {
        self.damping = alpha;
    }

    /// Prescribed forces ([`LoadConfig`]). In rigid mode a loaded dof that no motion drives is
    /// freed for the whole body: it translates as one mass M under Σ f_ext + F(t) + M g.
    pub fn set_loads(&mut self, loads: &[LoadConfig]) -> Result<(), String> {
        self.loads.clear();
        for (i, l) in loads.iter().enumerate() {
            let nodes: Vec<usize> = if self.rigid {
                (0..self.mass.len()).collect()
            } else {
                self.mesh.node_set(&l.node_set).ok_or_else(|| format!("[{i}]: unknown node set '{}'", l.node_set))?.to_vec()
            };
            let set_mass: f64 = nodes.iter().map(|&n| self.mass[n]).sum();
            let mut dofs = [false; 3];
            for d in &l.dofs {
                dofs[d.index()] = true;
            }
            self.loads.push(Load { curve: l.curve.clone(), dofs, nodes, set_mass });
        }
        if self.rigid {
            for d in 0..3 {
                let driven = self.cons.iter().any(|c| c.dof == d && matches!(c.drive, Drive::Motion(_)));
                if self.loads.iter().any(|l| l.dofs[d]) && !driven {
                    self.rigid_free[d] = true;
                    self.cons.retain(|c| c.dof != d);
                    for f in self.free.iter_mut() {
                        f[d] = true;
                    }
                }
            }
        }
        self.update_acceleration();
        Ok(())
    }

    // ---- plain accessors (VTU output, contact) ----
    /// Reference node coordinates.
    pub fn reference_positions(&self) -> &[Vec3] {
        &self.mesh.nodes
    }
    /// Current node coordinates X + u.
    pub fn positions(&self) -> &[Vec3] {
        &self.x
    }
    pub fn displacements(&self) -> &[Vec3] {
        &self.u
    }
    /// Instantaneous node velocities (end of the last sub-step).
    pub fn velocities(&self) -> &[Vec3] {
        &self.v
    }
    /// Mean node velocities over the last outer step of [`Structure::advance`],
    /// (x^{n+1} − x^n)/Δt (the velocities at build and after [`Structure::restore`]). The
    /// particle-to-face contact uses these, not [`Structure::velocities`]: the particles carry
    /// their mid-step velocity v^{n+½}, and the end-of-step velocity of a sub-cycled node samples
    /// its elastic vibrations (a plate's thickness modes at 10⁵ Hz) at the outer step, an aliased
    /// noise that the incremental stick spring of the friction integrates into a random walk
    /// (`docs/fem.md` "Master velocity of the contact").
    pub fn step_velocities(&self) -> &[Vec3] {
        &self.v_step
    }
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }
    /// Connectivity in VTK_HEXAHEDRON (cell type 12) order.
    pub fn connectivity(&self) -> &[[usize; 8]] {
        &self.mesh.elements
    }
    /// Per-element Cauchy stress (mean over the 8 Gauss points), tension positive; computed
    /// on demand from the current displacements (the sub-steps use K_e u_e only).
    pub fn stresses(&mut self) -> &[Sym3] {
        if self.stress_dirty {
            let (lambda, shear) = (self.lambda, self.shear);
            let (u, conn) = (&self.u, &self.mesh.elements);
            self.stress.par_iter_mut().zip(self.geom.par_iter()).zip(conn.par_iter()).for_each(|((se, g), c)| {
                let ue: [Vec3; 8] = std::array::from_fn(|a| u[c[a]]);
                let mut f = [Vec3::ZERO; 8];
                *se = g.internal_force(&ue, lambda, shear, &mut f);
            });
            self.stress_dirty = false;
        }
        &self.stress
    }
    /// The same element stresses written into `out` (one per element) from `&self`, for an
    /// output writer that holds a shared reference.
    pub fn stresses_into(&self, out: &mut [Sym3]) {
        let (lambda, shear) = (self.lambda, self.shear);
        let (u, conn) = (&self.u, &self.mesh.elements);
        out.par_iter_mut().zip(self.geom.par_iter()).zip(conn.par_iter()).for_each(|((se, g), c)| {
            let ue: [Vec3; 8] = std::array::from_fn(|a| u[c[a]]);
            let mut f = [Vec3::ZERO; 8];
            *se = if self.rigid { Sym3::ZERO } else { g.internal_force(&ue, lambda, shear, &mut f) };
        });
    }
    /// Reference element volumes.
    pub fn element_volume(&self, e: usize) -> f64 {
        self.geom[e].volume
    }
    pub fn internal_forces(&self) -> &[Vec3] {
        &self.f_int
    }
    /// The external nodal forces currently held.
    pub fn external_forces(&self) -> &[Vec3] {
        &self.f_ext
    }

    /// Snapshot of the evolving state (checkpoint).
    pub fn state(&self) -> StructureState {
        StructureState { time: self.time, substeps: self.substeps, u: self.u.clone(), v: self.v.clone(), a: self.a.clone(), f_ext: self.f_ext.clone() }
    }
    /// Restore a snapshot taken from a structure built from the same configuration.
    pub fn restore(&mut self, st: &StructureState) -> Result<(), String> {
        let n = self.u.len();
        if st.u.len() != n || st.v.len() != n || st.a.len() != n || st.f_ext.len() != n {
            return Err(format!("structure checkpoint has {} nodes, the mesh has {n}", st.u.len()));
        }
        self.time = st.time;
        self.substeps = st.substeps;
        self.u.copy_from_slice(&st.u);
        self.v.copy_from_slice(&st.v);
        self.f_ext.copy_from_slice(&st.f_ext);
        for i in 0..n {
            self.x[i] = self.mesh.nodes[i] + self.u[i];
        }
        self.compute_internal_force();
        self.a.copy_from_slice(&st.a);
        self.v_step.copy_from_slice(&st.v);
        Ok(())
    }

    /// The prescribed motions (in configuration order).
    pub fn motions(&self) -> &[MotionConfig] {
        &self.motions
    }
    /// Replace the curve of motion `index` (e.g. start the door at the beginning of stage II,
    /// `curve` in absolute time). The constrained velocities follow the new curve at once.
    pub fn set_motion_curve(&mut self, index: usize, curve: Curve) -> Result<(), String> {
        let n = self.motions.len();
        let m = self.motions.get_mut(index).ok_or_else(|| format!("motion {index}: the structure has {n} motion(s)"))?;
        curve.validate(&format!("motions[{index}].curve"))?;
        m.curve = curve;
        self.apply_constraint_velocities();
        Ok(())
    }

    /// Overwrite the state (tests, restart): displacement and velocity per node.
    pub fn set_state(&mut self, u: &[Vec3], v: &[Vec3]) {
        self.u.copy_from_slice(u);
        self.v.copy_from_slice(v);
        for i in 0..self.u.len() {
            self.x[i] = self.mesh.nodes[i] + self.u[i];
        }
        self.compute_internal_force();
        self.update_acceleration();
    }

    /// Hold new external nodal forces (e.g. contact) and refresh the acceleration.
    pub fn set_external_forces(&mut self, f: &[Vec3]) {
        self.f_ext.copy_from_slice(f);
        self.update_acceleration();
    }

    /// Sub-cycle one outer step: n = ⌈dt_outer / stable_step⌉ equal sub-steps with the
    /// external forces `f_ext` (one per node) held. Returns n. A rigid structure takes one
    /// exact step. `dt_outer <= 0` only updates the held forces (returns 0).
    pub fn advance(&mut self, dt_outer: f64, f_ext: &[Vec3]) -> usize {
        self.set_external_forces(f_ext);
        if !(dt_outer > 0.0) {
            return 0;
        }
        let n = if self.rigid { 1 } else { (dt_outer / self.stable_step()).ceil().max(1.0) as usize };
        let h = dt_outer / n as f64;
        self.x_step_start.copy_from_slice(&self.x);
        for _ in 0..n {
            self.step(h);
        }
        for ((vs, x), x0) in self.v_step.iter_mut().zip(&self.x).zip(&self.x_step_start) {
            *vs = (*x - *x0) * (1.0 / dt_outer);
        }
        n
    }

    /// One central-difference (sub-)step of size dt > 0 with the held external forces.
    pub fn step(&mut self, dt: f64) {
        debug_assert!(dt > 0.0, "structure step dt = {dt} must be > 0");
        let t = self.time;
        if self.rigid {
            self.rigid_step(t, dt);
            return;
        }
        let half = 0.5 * dt;
        for i in 0..self.v.len() {
            let fr = self.free[i];
            for d in 0..3 {
                if fr[d] {
                    self.v[i].0[d] += half * self.a[i].0[d];
                    self.u[i].0[d] += dt * self.v[i].0[d];
                }
            }
        }
        self.motion_increments(t, dt);
        for c in &self.cons {
            let du = self.constraint_increment(c, t, dt);
            self.u[c.node].0[c.dof] += du;
            self.v[c.node].0[c.dof] = du / dt; // mid-step velocity (damping term)
        }
        for i in 0..self.x.len() {
            self.x[i] = self.mesh.nodes[i] + self.u[i];
        }
        self.time = t + dt;
        self.compute_internal_force();
        self.update_acceleration();
        for i in 0..self.v.len() {
            let fr = self.free[i];
            for d in 0..3 {
                if fr[d] {
                    self.v[i].0[d] += half * self.a[i].0[d];
                }
            }
        }
        self.apply_constraint_velocities();
        self.substeps += 1;
    }

    fn rigid_step(&mut self, t: f64, dt: f64) {
        // free translation dofs (loads): one body, kick–drift–kick with the body acceleration
        let half = 0.5 * dt;
        if self.rigid_free.iter().any(|&f| f) {
            for i in 0..self.v.len() {
                for d in 0..3 {
                    if self.rigid_free[d] {
                        self.v[i].0[d] += half * self.a[i].0[d];
                        self.u[i].0[d] += dt * self.v[i].0[d];
                    }
                }
            }
        }
        // all nodes carry every constraint: move them all by the same increment
        self.motion_increments(t, dt);
        for c in &self.cons {
            let du = self.constraint_increment(c, t, dt);
            self.u[c.node].0[c.dof] += du;
        }
        for i in 0..self.x.len() {
            self.x[i] = self.mesh.nodes[i] + self.u[i];
        }
        self.time = t + dt;
        if self.rigid_free.iter().any(|&f| f) {
            self.update_acceleration();
            for i in 0..self.v.len() {
                for d in 0..3 {
                    if self.rigid_free[d] {
                        self.v[i].0[d] += half * self.a[i].0[d];
                    }
                }
            }
        }
        self.apply_constraint_velocities();
        self.substeps += 1;
    }

    fn motion_increments(&mut self, t: f64, dt: f64) {
        for (du, m) in self.motion_du.iter_mut().zip(&self.motions) {
            *du = if m.rotation.is_some() {
                m.angle(t + dt) // the target angle θ(t + Δt)
            } else if m.kind == MotionKind::Velocity {
                m.increment(0.0, t, dt)
            } else {
                0.0
            };
        }
    }

    #[inline]
    fn constraint_increment(&self, c: &Constraint, t: f64, dt: f64) -> f64 {
        match c.drive {
            Drive::Fixed => 0.0,
            Drive::Motion(m) if self.motions[m].rotation.is_some() => {
                // exact rotation of the reference position: u(t+Δt) = (R(θ) − I)(X − c)
                let r = self.motions[m].rotation.as_ref().expect("rotation");
                r.displacement(self.mesh.nodes[c.node], self.motion_du[m]).0[c.dof] - self.u[c.node].0[c.dof]
            }
            Drive::Motion(m) if self.motions[m].kind == MotionKind::Velocity => self.motion_du[m],
            Drive::Motion(m) => self.motions[m].increment(self.u[c.node].0[c.dof], t, dt),
        }
    }

    fn apply_constraint_velocities(&mut self) {
        for (du, m) in self.motion_du.iter_mut().zip(&self.motions) {
            *du = m.velocity(self.time); // reuse the scratch: velocity per motion
        }
        for c in &self.cons {
            self.v[c.node].0[c.dof] = match c.drive {
                Drive::Fixed => 0.0,
                Drive::Motion(m) => match &self.motions[m].rotation {
                    Some(r) => r.velocity(self.x[c.node], self.motion_du[m]).0[c.dof],
                    None => self.motion_du[m],
                },
            };
            self.a[c.node].0[c.dof] = 0.0;
        }
    }

    /// a = M⁻¹(f_int + f_ext) + g − α v on the free dofs.
    fn update_acceleration(&mut self) {
        let g = self.gravity;
        let alpha = self.damping;
        for i in 0..self.a.len() {
            let f = self.f_int[i] + self.f_ext[i];
            let a = f * (1.0 / self.mass[i]) + g - self.v[i] * alpha;
            for d in 0..3 {
                self.a[i].0[d] = if self.free[i][d] { a.0[d] } else { 0.0 };
            }
        }
        // prescribed forces: F(t)/M_set on every free dof of the set
        for l in &self.loads {
            let acc = l.curve.value(self.time) / l.set_mass;
            for &n in &l.nodes {
                for d in 0..3 {
                    if l.dofs[d] && self.free[n][d] {
                        self.a[n].0[d] += acc;
                    }
                }
            }
        }
        if self.rigid_free.iter().any(|&f| f) {
            // one body: a = (Σ f_ext + Σ loads)/M + g − α v, the same on every node
            let m_tot: f64 = self.mass.iter().sum();
            let f_tot = self.f_ext.iter().fold(Vec3::ZERO, |s, f| s + *f);
            let mut a_body = f_tot * (1.0 / m_tot) + g - self.v[0] * alpha;
            for l in &self.loads {
                for d in 0..3 {
                    if l.dofs[d] {
                        a_body.0[d] += l.curve.value(self.time) / m_tot;
                    }
                }
            }
            for ai in self.a.iter_mut() {
                for d in 0..3 {
                    ai.0[d] = if self.rigid_free[d] { a_body.0[d] } else { 0.0 };
                }
            }
        }
    }

    /// Element loop f_e = −K_e u_e (parallel, per-element slots), then a fixed-order node
    /// gather. (Small strain, linear: identical to −Σ_gp w det J σ ∇N_a, see `hex8`.)
    fn compute_internal_force(&mut self) {
        if self.rigid {
            return;
        }
        self.stress_dirty = true;
        let k = KOp { kmat: &self.kmat, kidx: &self.kidx, conn: &self.mesh.elements };
        k.apply(&self.u, &mut self.elem_f, &mut self.f_int);
    }

    /// Largest eigenfrequency of the assembled, unconstrained M⁻¹K by power iteration on
    /// M^{-½} K M^{-½}; `None` if it has not converged to 1e-4 in 300 iterations.
    fn global_max_frequency(&self) -> Option<f64> {
        let n = self.mass.len();
        let k = KOp { kmat: &self.kmat, kidx: &self.kidx, conn: &self.mesh.elements };
        let mut y: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(((i * 7919) % 101) as f64 - 50.0, ((i * 104_729) % 103) as f64 - 51.0, ((i * 31) % 97) as f64 - 48.0))
            .collect();
        let mut u = vec![Vec3::ZERO; n];
        let mut f = vec![Vec3::ZERO; n];
        let mut ef = vec![[Vec3::ZERO; 8]; self.mesh.elements.len()];
        let mut prev = 0.0;
        for it in 0..300 {
            let nrm: f64 = y.iter().map(|v| v.norm2()).sum::<f64>().sqrt();
            for a in 0..n {
                y[a] = y[a] * (1.0 / nrm);
                u[a] = y[a] * (1.0 / self.mass[a].sqrt());
            }
            k.apply(&u, &mut ef, &mut f);
            let mut rq = 0.0;
            for a in 0..n {
                y[a] = -f[a] * (1.0 / self.mass[a].sqrt()); // y ← M^{-½} K M^{-½} y
                rq += y[a].dot(u[a] * self.mass[a].sqrt());
            }
            if it > 20 && (rq - prev).abs() < 1e-4 * rq {
                return Some(rq.sqrt());
            }
            prev = rq;
        }
        None
    }

    /// ½ Σ m v².
    pub fn kinetic_energy(&self) -> f64 {
        self.mass.iter().zip(&self.v).map(|(m, v)| 0.5 * m * v.norm2()).sum()
    }
    /// Σ_e ½ ∫ σ : ε.
    pub fn strain_energy(&self) -> f64 {
        if self.rigid {
            return 0.0;
        }
        let (l, g) = (self.lambda, self.shear);
        self.geom
            .par_iter()
            .zip(self.mesh.elements.par_iter())
            .map(|(ge, c)| {
                let ue: [Vec3; 8] = std::array::from_fn(|a| self.u[c[a]]);
                ge.strain_energy(&ue, l, g)
            })
            .sum()
    }
    /// Sum of the held external forces (for a rigid door: the door force).
    pub fn total_external_force(&self) -> Vec3 {
        self.f_ext.iter().fold(Vec3::ZERO, |s, f| s + *f)
    }
    /// Reaction of the constrained dofs of a node set: −(f_int + f_ext) summed (quasi-static).
    pub fn reaction(&self, node_set: &str) -> Option<Vec3> {
        let nodes = self.mesh.node_set(node_set)?;
        let mut r = Vec3::ZERO;
        for &n in nodes {
            for d in 0..3 {
                if !self.free[n][d] {
                    r.0[d] -= self.f_int[n].0[d] + self.f_ext[n].0[d] + self.mass[n] * self.gravity.0[d];
                }
            }
        }
        Some(r)
    }
    /// Chokepoint check (architecture habit 12): the first node with a non-finite
    /// displacement or velocity, as an error a user can act on.
    pub fn check_finite(&self) -> Result<(), String> {
        match (0..self.u.len()).find(|&i| !(self.u[i].is_finite() && self.v[i].is_finite())) {
            None => Ok(()),
            Some(i) => Err(format!(
                "structure node {i} at {:?} has a non-finite state at t = {:e} s (sub-step {}); is the outer step or the contact stiffness too large?",
                self.mesh.nodes[i].0, self.time, self.substeps
            )),
        }
    }
    /// Is this dof prescribed (support or motion)?
    pub fn is_constrained(&self, node: usize, dof: Dof) -> bool {
        !self.free[node][dof.index()]
    }
}
