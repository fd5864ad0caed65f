//! Thin PyO3 binding of mesosph-core: module `mesosph._core`.
//!
//! Configuration crosses once as JSON (validated by pydantic, deserialised by serde); bulk
//! data crosses as numpy arrays copied at output cadence; the GIL is released while Rust
//! steps. Rust errors map to `ValueError` (bad input) and `InstabilityError` (a run that went
//! unstable, with the step and the offending particles).

use mesosph_core::config::Damping;
use mesosph_core::math::{Sym3, Vec3};
use mesosph_core::{ParticleInit, World, WorldConfig};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

create_exception!(_core, InstabilityError, PyRuntimeError, "The run went unstable (NaN, escape, runaway speed).");

fn value_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn rows<const N: usize>(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<[f64; N]>> {
    let s = a.shape();
    if s[1] != N {
        return Err(value_err(format!("{what}: expected shape (n, {N}), got ({}, {})", s[0], s[1])));
    }
    let v = a.as_array();
    Ok((0..s[0]).map(|i| std::array::from_fn(|k| v[[i, k]])).collect())
}

/// A simulation world owned by Python.
#[pyclass(module = "mesosph._core")]
struct Simulation {
    world: World,
    /// Own thread pool when a thread count was requested (no global state).
    pool: Option<rayon::ThreadPool>,
}

fn make_pool(threads: Option<usize>) -> PyResult<Option<rayon::ThreadPool>> {
    match threads {
        None | Some(0) => Ok(None),
        Some(n) => rayon::ThreadPoolBuilder::new().num_threads(n).build().map(Some).map_err(value_err),
    }
}

#[pymethods]
impl Simulation {
    /// Build from the physics config (JSON) and particle arrays.
    #[new]
    #[pyo3(signature = (config_json, x, volume, stress=None, velocity=None, threads=None))]
    fn new(
        config_json: &str,
        x: PyReadonlyArray2<'_, f64>,
        volume: PyReadonlyArray1<'_, f64>,
        stress: Option<PyReadonlyArray2<'_, f64>>,
        velocity: Option<PyReadonlyArray2<'_, f64>>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let config = WorldConfig::from_json(config_json).map_err(value_err)?;
        let init = ParticleInit {
            x: rows::<3>(&x, "x")?.into_iter().map(Vec3).collect(),
            volume: volume.as_array().to_vec(),
            stress: match stress {
                Some(s) => rows::<6>(&s, "stress")?.into_iter().map(Sym3).collect(),
                None => Vec::new(),
            },
            velocity: match velocity {
                Some(v) => rows::<3>(&v, "velocity")?.into_iter().map(Vec3).collect(),
                None => Vec::new(),
            },
        };
        let pool = make_pool(threads)?;
        let world = match &pool {
            Some(p) => p.install(|| World::new(config, init)),
            None => World::new(config, init),
        }
        .map_err(value_err)?;
        Ok(Simulation { world, pool })
    }

    /// Advance `n` steps with the GIL released.
    fn advance(&mut self, py: Python<'_>, n: usize) -> PyResult<()> {
        let w = &mut self.world;
        let pool = &self.pool;
        py.allow_threads(|| match pool {
            Some(p) => p.install(|| w.advance(n)),
            None => w.advance(n),
        })
        .map_err(|e| {
            let err = InstabilityError::new_err(e.to_string());
            Python::with_gil(|py| {
                let v = err.value(py);
                let _ = v.setattr("step", e.step);
                let _ = v.setattr("time", e.time);
                let _ = v.setattr("particles", e.particles.clone());
                let _ = v.setattr("count", e.count);
                let _ = v.setattr("reason", e.reason.clone());
            });
            err
        })
    }

    #[getter]
    fn time(&self) -> f64 {
        self.world.time
    }
    #[getter]
    fn steps(&self) -> u64 {
        self.world.steps
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.world.dt
    }
    #[getter]
    fn n_particles(&self) -> usize {
        self.world.particles.len()
    }
    #[getter]
    fn sound_speed(&self) -> f64 {
        self.world.sound_speed
    }
    #[getter]
    fn contact_stiffness(&self) -> f64 {
        self.world.contact_law.k_n
    }
    #[getter]
    fn ke_resets(&self) -> u64 {
        self.world.ke_resets
    }

    /// Registered field names (core fields, then material diagnostics).
    fn field_names(&self) -> Vec<String> {
        let mut v: Vec<String> = mesosph_core::particles::FIELDS.iter().map(|f| f.name.to_string()).collect();
        v.extend(self.world.material.diag_names().iter().map(|s| s.to_string()));
        v
    }

    /// One field as an (n, ncomp) array.
    fn field<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (nc, data) = self
            .world
            .field(name)
            .ok_or_else(|| value_err(format!("unknown field '{name}'; known: {:?}", self.field_names())))?;
        let n = self.world.particles.len();
        PyArray1::from_vec(py, data).reshape([n, nc])
    }

    /// (kinetic, potential) energy in J.
    fn energies(&self) -> (f64, f64) {
        self.world.energies()
    }

    /// Work done on the soil by the walls and structures since the start (J).
    fn contact_work(&self) -> f64 {
        self.world.contact_work()
    }

    fn momentum(&self) -> [f64; 3] {
        self.world.momentum().0
    }

    /// {wall name: (fx, fy, fz)} force of the soil on each wall (N).
    fn wall_forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, f) in self.world.wall_forces() {
            d.set_item(name, f.0)?;
        }
        Ok(d)
    }

    /// {wall name: number of particles in contact}.
    fn wall_contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (w, c) in self.world.walls.walls.iter().zip(&self.world.walls.n_contacts) {
            d.set_item(&w.name, *c)?;
        }
        Ok(d)
    }

    /// Current rigid displacement of a wall (m).
    fn wall_displacement(&self, name: &str) -> PyResult<[f64; 3]> {
        self.world
            .walls
            .walls
            .iter()
            .find(|w| w.name == name)
            .map(|w| w.displacement.0)
            .ok_or_else(|| value_err(format!("no wall named '{name}'")))
    }

    /// Replace the velocity curve of a wall (rows [t, vx, vy, vz], absolute time).
    fn set_wall_motion(&mut self, name: &str, rows: Vec<[f64; 4]>) -> PyResult<()> {
        let w = self
            .world
            .walls
            .walls
            .iter_mut()
            .find(|w| w.name == name)
            .ok_or_else(|| value_err(format!("no wall named '{name}'")))?;
        w.motion = mesosph_core::contact::walls::MotionCurve(rows);
        Ok(())
    }

    #[getter]
    fn max_penetration(&self) -> f64 {
        self.world.walls.max_penetration
    }

    /// Set the stage damping from JSON, e.g. '{"type": "kinetic"}'.
    fn set_damping(&mut self, json: &str) -> PyResult<()> {
        let d: Damping = serde_json::from_str(json).map_err(|e| value_err(format!("damping: {e}")))?;
        self.world.damping = d;
        self.world.ke_prev = 0.0;
        Ok(())
    }

    /// Set the CFL number of the time step from now on (it is part of the checkpointed config).
    fn set_cfl(&mut self, cfl: f64) -> PyResult<()> {
        if !(cfl > 0.0 && cfl <= 1.0) {
            return Err(value_err(format!("CFL number {cfl} must be in (0, 1]")));
        }
        self.world.config.sph.cfl = cfl;
        Ok(())
    }

    /// Set the Monaghan viscosity's α (≥ 0) from now on (it is part of the checkpointed config).
    fn set_viscosity_alpha(&mut self, alpha: f64) -> PyResult<()> {
        if !(alpha >= 0.0 && alpha.is_finite()) {
            return Err(value_err(format!("artificial viscosity α = {alpha} must be finite and ≥ 0")));
        }
        self.world.config.sph.artificial_viscosity.alpha = alpha;
        Ok(())
    }

    /// The Monaghan viscosity's α in use.
    #[getter]
    fn viscosity_alpha(&self) -> f64 {
        self.world.config.sph.artificial_viscosity.alpha
    }

    fn set_gravity(&mut self, g: [f64; 3]) {
        self.world.set_gravity(g);
    }

    /// Names of the FE structures, in configuration order.
    fn structure_names(&self) -> Vec<String> {
        self.world.structure_names()
    }

    /// Force of the soil on structure `name`: (Σ face normal forces in N, (fx, fy, fz) in N,
    /// the sum of the contact forces on its nodes).
    fn structure_force(&self, name: &str) -> PyResult<(f64, [f64; 3])> {
        let (n, f) = self.world.structure_force(name).map_err(value_err)?;
        Ok((n, f.0))
    }

    /// Moment of the soil's force on structure `name` about its reference point:
    /// ((mx, my, mz) in N·m, (px, py, pz) the point in m).
    fn structure_moment(&self, name: &str) -> PyResult<([f64; 3], [f64; 3])> {
        let (m, p) = self.world.structure_moment(name).map_err(value_err)?;
        Ok((m.0, p.0))
    }

    /// Replace the curve of motion `index` of structure `name`: rows [t, value] in absolute
    /// time (m/s for a velocity motion, m for a displacement motion), e.g. start the FE door
    /// at the beginning of stage II.
    #[pyo3(signature = (name, rows, index=0))]
    fn set_structure_motion(&mut self, name: &str, rows: Vec<[f64; 2]>, index: usize) -> PyResult<()> {
        self.world.set_structure_motion(name, index, rows).map_err(value_err)
    }

    /// Mesh of structure `name`: (points (n, 3) current positions, connectivity (e, 8) in VTK
    /// hexahedron order, displacement (n, 3), element stress (e, 6) Voigt xx yy zz yz xz xy, Pa, tension positive).
    #[allow(clippy::type_complexity)]
    fn structure_mesh<'py>(
        &self,
        py: Python<'py>,
        name: &str,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let (x, conn, u, sig) = self.world.structure_mesh(name).map_err(value_err)?;
        let (nn, ne) = (x.len(), conn.len());
        let flat3 = |v: Vec<Vec3>| v.into_iter().flat_map(|a| a.0).collect::<Vec<f64>>();
        let c: Vec<i64> = conn.iter().flat_map(|e| e.iter().map(|&k| k as i64)).collect();
        let s: Vec<f64> = sig.iter().flat_map(|t| t.0).collect();
        Ok((
            PyArray1::from_vec(py, flat3(x)).reshape([nn, 3])?,
            PyArray1::from_vec(py, c).reshape([ne, 8])?,
            PyArray1::from_vec(py, flat3(u)).reshape([nn, 3])?,
            PyArray1::from_vec(py, s).reshape([ne, 6])?,
        ))
    }

    /// Node indices (f, 4) of the contact faces of structure `name` (same order as
    /// `structure_face_pressure`), for writing them as quads.
    fn structure_contact_faces<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let f = self.world.structure_contact_faces(name).map_err(value_err)?;
        let n = f.len();
        PyArray1::from_vec(py, f.iter().flat_map(|q| q.iter().map(|&k| k as i64)).collect()).reshape([n, 4])
    }

    /// Contact faces of structure `name`: (face centres (f, 3), current areas (f), normal
    /// contact force per face (f), N; pressure = force / area).
    #[allow(clippy::type_complexity)]
    fn structure_face_pressure<'py>(
        &self,
        py: Python<'py>,
        name: &str,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let (c, a, f) = self.world.structure_face_forces(name).map_err(value_err)?;
        let nf = c.len();
        Ok((
            PyArray1::from_vec(py, c.into_iter().flat_map(|v| v.0).collect()).reshape([nf, 3])?,
            PyArray1::from_vec(py, a),
            PyArray1::from_vec(py, f),
        ))
    }

    fn reset_displacement(&mut self) {
        self.world.reset_displacement();
    }

    fn zero_velocities(&mut self) {
        self.world.zero_velocities();
    }

    /// {stage name: seconds} of the stage timers.
    fn timers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.world.timers.named() {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    fn reset_timers(&mut self) {
        self.world.timers = Default::default();
    }

    /// Meso-stress distributions σ̃n^I(φ), σ̃t^I(φ) (Pa, compression positive) of the given
    /// particles (3D-H only): (φ nodes, σ̃n [particles × nφ], σ̃t [particles × nφ]).
    fn meso_stress(&self, ids: Vec<usize>) -> PyResult<(Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>)> {
        let w = &self.world;
        let m = match &w.material {
            mesosph_core::world::Material::H3d(m) => m,
            _ => return Err(value_err("meso_stress: only the 3D-H material has meso-stresses")),
        };
        let sl = mesosph_core::particles::stride(w.particles.state_len);
        let (mut phi, mut sn, mut st) = (Vec::new(), Vec::new(), Vec::new());
        for &i in &ids {
            if i >= w.particles.len() {
                return Err(value_err(format!("meso_stress: particle {i} does not exist")));
            }
            let jac = w.particles.rho0[i] / w.particles.rho[i];
            let prof = mesosph_core::material::h3d::meso_stress(m, &w.particles.state[i * sl..(i + 1) * sl], jac);
            phi = prof.phi.clone();
            sn.push(prof.sigma_n.clone());
            st.push(prof.sigma_t.clone());
        }
        Ok((phi, sn, st))
    }

    /// Mean number of neighbours within 2h, self included.
    fn mean_neighbours(&self) -> f64 {
        let w = &self.world;
        w.scratch.nl.mean_count_within(&w.particles.x, 2.0 * w.h(), w.periodic())
    }

    /// Full state as bytes (versioned binary).
    fn checkpoint<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.world.checkpoint_bytes())
    }

    /// Restore from `checkpoint()` bytes.
    #[staticmethod]
    #[pyo3(signature = (data, threads=None))]
    fn from_checkpoint(data: &[u8], threads: Option<usize>) -> PyResult<Simulation> {
        let pool = make_pool(threads)?;
        let world = match &pool {
            Some(p) => p.install(|| World::from_checkpoint(data)),
            None => World::from_checkpoint(data),
        }
        .map_err(value_err)?;
        Ok(Simulation { world, pool })
    }

    /// Number of threads this simulation steps with.
    #[getter]
    fn threads(&self) -> usize {
        match &self.pool {
            Some(p) => p.current_num_threads(),
            None => rayon::current_num_threads(),
        }
    }
}

/// Run an element test (isotropic / triaxial / oedometer) of a material; returns the rows
/// (eps_axial, q_over_p, eps_vol, p, sliding_fraction) and εv at the end of the isotropic stage.
#[pyfunction]
/// An element test: (rows eps_axial, q_over_p, eps_vol, p, sliding_fraction, void_ratio; εv after
/// the isotropic stage; the critical-state line as (p, e_c) pairs over the test's pressures, empty
/// for a material without one).
#[allow(clippy::type_complexity)]
fn element_test(py: Python<'_>, material_json: &str, test_json: &str) -> PyResult<(Vec<[f64; 6]>, f64, Vec<[f64; 2]>)> {
    use mesosph_core::config::MaterialConfig;
    use mesosph_core::material::element_test::{run_element_test, ElementTestSpec};
    use mesosph_core::world::Material;
    let mc: MaterialConfig = serde_json::from_str(material_json).map_err(value_err)?;
    let spec: ElementTestSpec = serde_json::from_str(test_json).map_err(|e| value_err(format!("test: {e}")))?;
    let mat = Material::from_config(&mc).map_err(value_err)?;
    let curve = py
        .allow_threads(|| mesosph_core::with_material!(&mat, m => run_element_test(m, &spec)))
        .map_err(value_err)?;
    let rows = curve.rows.iter().map(|r| [r.eps_axial, r.q_over_p, r.eps_vol, r.p, r.sliding_fraction, r.void_ratio]).collect();
    let (lo, hi) = curve.rows.iter().fold((spec.p0.max(1.0), spec.p0.max(1.0)), |(a, b), r| (a.min(r.p), b.max(r.p)));
    let csl = (0..=40)
        .filter_map(|i| {
            let p = 0.5 * lo * (4.0 * hi / lo).powf(i as f64 / 40.0);
            mesosph_core::with_material!(&mat, m => mesosph_core::material::Constitutive::critical_void_ratio(m, p)).map(|e| [p, e])
        })
        .collect();
    Ok((rows, curve.iso_eps_vol, csl))
}

/// Small-strain moduli (K, G) in Pa of a material at mean pressure `p` (Pa, compression
/// positive), as the core uses them for the sound speed (the bed's elastic period, ramps).
#[pyfunction]
fn elastic_moduli(material_json: &str, p: f64) -> PyResult<(f64, f64)> {
    use mesosph_core::config::MaterialConfig;
    use mesosph_core::world::Material;
    let mc: MaterialConfig = serde_json::from_str(material_json).map_err(value_err)?;
    let mat = Material::from_config(&mc).map_err(value_err)?;
    Ok(mat.elastic_moduli(p))
}

/// Frame updates per second of the 3D-H update benchmark (`material::h3d::bench`): `variant`
/// "spec" or "critical_state", `particles` points, `reps` timed updates, on `threads` threads
/// (None: all cores). Returns (frame-updates/s, frames per point, SIMD build name).
#[pyfunction]
#[pyo3(signature = (variant, particles, reps, threads=None))]
fn bench_h3d(py: Python<'_>, variant: &str, particles: usize, reps: usize, threads: Option<usize>) -> PyResult<(f64, usize, String)> {
    use mesosph_core::material::h3d::bench::{Batch, Variant};
    let v = match variant {
        "spec" => Variant::Spec,
        "critical_state" => Variant::CriticalState,
        _ => return Err(value_err(format!("bench_h3d: variant '{variant}' is not 'spec' or 'critical_state'"))),
    };
    let pool = make_pool(threads)?;
    let run = || {
        let b = Batch::new(v, particles);
        (b.frame_updates_per_s(reps), b.m.dirs.nf, mesosph_core::simd::name(b.m.simd_level()).to_string())
    };
    Ok(py.allow_threads(|| match &pool {
        Some(p) => p.install(run),
        None => run(),
    }))
}

/// What this extension was built from: `version` (the crate version) and `git_hash` (the short
/// hash of the source at build time, `-dirty` when tracked files differed from it, or "not built
/// from a git checkout"; recorded by `build.rs`).
#[pyfunction]
fn build_info(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("version", env!("CARGO_PKG_VERSION"))?;
    d.set_item("git_hash", env!("MESOSPH_GIT_HASH"))?;
    Ok(d)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Simulation>()?;
    m.add_function(wrap_pyfunction!(element_test, m)?)?;
    m.add_function(wrap_pyfunction!(build_info, m)?)?;
    m.add_function(wrap_pyfunction!(elastic_moduli, m)?)?;
    m.add_function(wrap_pyfunction!(bench_h3d, m)?)?;
    m.add("InstabilityError", m.py().get_type::<InstabilityError>())?;
    Ok(())
}
