"""The trapdoor test of soil arching (the seed's sections 3–4; `docs/sph-fem-equations.md` §A12, §A14, T7).

A sand bed fills a receptacle (length L along x, width W along y) to height H = (H/B)·B over a
trapdoor of width B centred between two fixed bases. Stage I settles the bed under gravity with
damping until E_k/E_p is small and the door pressure has settled; ρ0 = P_door/(γH) is recorded
with γH = (soil weight)/(L·W) measured on the settled bed (exact for a full box:
γ = weight/volume and H = volume/(L W)). Stage II lowers the door at a prescribed speed to a
stroke of 0.2 B with damping off; every chunk the door force, ρ = P_m/(γH), Δ = δ/B, the base
and wall forces are written to ``grc.csv``.

The container walls (μ = 0.05) and the bases are rigid planes; the door is a rigid moving
patch (``door = "rigid"``) or an explicit FE steel plate (``door = "fe"``: hexahedra of about
``door_element_size``, sub-cycled, particle-to-face penalty contact on its top face; the
bottom face is driven in z), with vertical step faces at its edges so that no particle can
slip under a base. A quasi-2D slab mode (``slab_layers``) makes the box periodic along y.

References: Xiong H, Qiu Y, Shi X et al. (2024) Acta Geotech 19:2419–2443 ("the seed");
Terzaghi K (1943) Theoretical soil mechanics.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Case
from ..outputs import read_series
from ..post.grc import GRC_FILTER_WINDOW, grc_metrics
from .base import STAGE_EQUILIBRIUM, Built, equilibrium_then, geostatic_stress, lattice, plane, world_config
from .loading import Loading, bed_period, rate_similar_alpha
from .trapdoor_snapshots import TrapdoorStateSnapshots

STAGE_I, STAGE_II = STAGE_EQUILIBRIUM, "loading"


def geometry(case: Case) -> dict:
    """Lattice dimensions. The door spans a whole number of particle columns and its edges fall
    between columns (nx − n_B even), so no column straddles an edge: otherwise the edge columns
    would be counted on the door and ρ0 would come out as (n_B + 1)/n_B."""
    sc = case.scenario
    s = case.sph.dx
    n_b = max(1, round(sc.door_width / s))
    nx = round(sc.box_length / s)
    if (nx - n_b) % 2:
        nx += 1
    W = sc.slab_layers * s if sc.slab_layers else sc.box_width
    ny = max(1, round(W / s))
    nz = max(1, round(sc.h_over_b * sc.door_width / s))
    return {"B": n_b * s, "H": nz * s, "box_length": nx * s, "box_width": ny * s, "nx": nx, "ny": ny, "nz": nz,
            "x_door": 0.5 * nx * s, "slab": bool(sc.slab_layers)}


def build(case: Case) -> Built:
    sc = case.scenario
    s = case.sph.dx
    g = geometry(case)
    L, W, H, B, xc = g["box_length"], g["box_width"], g["H"], g["B"], g["x_door"]
    x = lattice(g["nx"], g["ny"], g["nz"], s)
    vol = np.full(len(x), s**3)
    rho = case.material.density
    grav = abs(case.gravity[2])
    k0 = {"isotropic": 1.0, "k0": sc.k0 if sc.k0 is not None else 1.0 - math.sin(math.radians(_phi(case))), "zero": 0.0}[sc.initial_stress]
    stress = None if sc.initial_stress == "zero" else geostatic_stress(x[:, 2], H, rho * grav, k0)
    stroke = sc.stroke_over_b * B
    depth = stroke + 2 * s  # the step faces reach below the full stroke
    mu_w, mu_b, mu_d = sc.wall_friction, sc.base_friction, sc.door_friction
    walls = [
        plane("base_left", [0, 0, 0], [0, 0, 1], mu_b, u=[1, 0, 0], ur=[0.0, xc - B / 2]),
        plane("base_right", [0, 0, 0], [0, 0, 1], mu_b, u=[1, 0, 0], ur=[xc + B / 2, L]),
        # vertical faces of the step between the bases and the lowered door
        plane("step_left", [xc - B / 2, 0, 0], [1, 0, 0], mu_d, u=[0, 0, 1], ur=[-depth, 0.0]),
        plane("step_right", [xc + B / 2, 0, 0], [-1, 0, 0], mu_d, u=[0, 0, 1], ur=[-depth, 0.0]),
        plane("wall_xmin", [0, 0, 0], [1, 0, 0], mu_w),
        plane("wall_xmax", [L, 0, 0], [-1, 0, 0], mu_w),
    ]
    fe = sc.door == "fe"
    if not fe:
        walls.insert(2, plane("door", [0, 0, 0], [0, 0, 1], mu_d, u=[1, 0, 0], ur=[xc - B / 2, xc + B / 2]))
    if not g["slab"]:
        walls += [plane("wall_ymin", [0, 0, 0], [0, 1, 0], mu_w), plane("wall_ymax", [0, W, 0], [0, -1, 0], mu_w)]
    world = world_config(case, walls, domain=((0.0, 0.0, -depth - s), (L, W, 2 * H + 0.1)),
                         periodic_y=(0.0, W) if g["slab"] else None)
    if fe:
        world["structures"] = [fe_door(sc, xc, B, W)]
    load = door_loading(case, B, H)
    stages = equilibrium_then(sc, STAGE_II, load.time_at(stroke), sc.equilibrium_damping)
    area = B * W
    weight = float(vol.sum() * rho * grav)
    state = {"p0": None}

    def gamma_h(sim) -> float:
        # γH = weight / (L W) of the settled bed (mass is conserved: the weight is fixed)
        return weight / (L * W)

    def on_stage_start(sim, stage: str) -> None:
        if stage == STAGE_II:
            curve = load.curve(sim.time)
            if fe:
                sim.set_structure_motion("door", [[t, -v] for t, v in curve])
            else:
                sim.set_wall_motion("door", [[t, 0.0, 0.0, -v] for t, v in curve])

    def door_force(sim) -> float:
        # force of the soil on the door (N, downward positive)
        return sim.structure_force("door")[0] if fe else -sim.wall_forces()["door"][2]

    def door_uz(sim) -> float:
        # door displacement (m): the rigid patch, or the driven bottom face of the FE plate
        return door_bottom_uz(sim) if fe else sim.wall_displacement("door")[2]

    def measure(sim) -> dict:
        f = sim.wall_forces()
        door = door_force(sim)
        return {"door_force_N": door, "door_pressure_Pa": door / area, "rho": door / area / gamma_h(sim),
                "delta_mm": -1000.0 * door_uz(sim),
                "base_left_N": -f["base_left"][2], "base_right_N": -f["base_right"][2]}

    def grc_row(sim, stage: str, row: dict) -> dict | None:
        if stage != STAGE_II:
            return None
        d = row["delta_mm"]
        return {"time": sim.time, "delta_mm": d, "Delta": d / 1000.0 / B, "rho": row["rho"],
                "door_force_N": row["door_force_N"], "door_pressure_Pa": row["door_pressure_Pa"],
                "base_left_N": row["base_left_N"], "base_right_N": row["base_right_N"],
                "kinetic_energy": row["kinetic_energy"], "potential_energy": row["potential_energy"]}

    def finalize(sim, run_dir) -> dict:
        gamma = weight / (L * W * H)
        return {**trapdoor_summary(run_dir, B, H, gamma, L, W, weight, sim, sc.grc_filter_window),
                **macro_friction(case, 0.5 * gamma * H, H / B), "loading": loading_summary(case, load, B)}

    b = Built(world, x, vol, stress, None, stages, measure, finalize,
              {"B": B, "H": H, "box_length": L, "box_width": W, "slab": g["slab"], "door_x": xc})
    b.on_stage_start = on_stage_start
    alpha = case.sph.artificial_viscosity.alpha
    base_speed = sc.door_speed

    def before_chunk(sim, stage: str, t_stage: float) -> None:
        # the viscosity follows the door's speed in stage II (loading.rate_similar_alpha)
        a = rate_similar_alpha(alpha, base_speed, load.speed(t_stage)) if stage == STAGE_II else alpha
        if a != sim.viscosity_alpha:
            sim.set_viscosity_alpha(a)

    if sc.viscosity_follows_door:
        b.before_chunk = before_chunk
    # the quasi-static index is judged from Δ = 1 % on (post/quasistatic.py)
    b.quasi_static_from = {STAGE_II: load.time_at(QS_FROM_DELTA * B)}
    b.tables = [("grc.csv", ["time", "delta_mm", "Delta", "rho", "door_force_N", "door_pressure_Pa", "base_left_N",
                             "base_right_N", "kinetic_energy", "potential_energy"], grc_row)]
    meso_ids = meso_particles(x, xc, B, H) if case.material.type == "h3d" else None

    def snapshot_extra(sim) -> dict:
        uz = door_uz(sim)
        d = {"delta_mm": -1000.0 * uz, "Delta": -uz / B, **_bottom_faces(sim, s, L, W, xc, B, fe)}
        if meso_ids is not None:
            phi, sn, st = sim.meso_stress(list(meso_ids))
            d.update({"meso_particles": np.asarray(meso_ids), "meso_phi": np.asarray(phi),
                      "meso_sn": np.asarray(sn), "meso_st": np.asarray(st)})
        return d

    b.snapshot_extra = snapshot_extra
    # snapshots at the states the analyses name (maximum arching, load recovery, ...), not only
    # on the fixed schedule of output.snapshot_every
    b.snapshot_policy = TrapdoorStateSnapshots(B, sc.stroke_over_b, sc.grc_filter_window, STAGE_II)
    return b


#: the six tracked points of the seed's Fig. 20 style, as (x − x_door)/B and z/H
MESO_POINTS = {"A": (0.0, 0.8), "B": (0.5, 0.3), "C": (1.5, 0.3), "D": (0.0, 0.3), "E": (0.5, 0.8), "F": (1.5, 0.8)}


def meso_particles(x: np.ndarray, xc: float, B: float, H: float) -> list[int]:
    """Particles nearest to the six tracked points (mid-plane in y), for the meso-scale output."""
    ym = 0.5 * (x[:, 1].min() + x[:, 1].max())
    ids = []
    for dxb, zh in MESO_POINTS.values():
        target = np.array([xc + dxb * B, ym, zh * H])
        ids.append(int(np.argmin(np.sum((x - target) ** 2, axis=1))))
    return ids


def _phi(case: Case) -> float:
    return getattr(case.material, "phi_deg", None) or getattr(case.material, "phi_g_deg", 30.0)


def fe_door(sc, xc: float, B: float, W: float) -> dict:
    """The serde ``StructureSpec`` of the FE door: a plate B × W × thickness, top face at
    z = 0, elements of about ``door_element_size``; bottom face held in x, y and driven in z
    by a velocity curve (zero until stage II sets it); contact on the top face only (the step
    faces of the bases are rigid planes at the plate's sides)."""
    t, h = sc.door_thickness, sc.door_element_size
    div = [max(1, round(B / h)), max(1, round(W / h)), max(1, round(t / h))]
    return {
        "structure": {
            "name": "door",
            "mesh": {"type": "box", "origin": [xc - B / 2, 0.0, -t], "size": [B, W, t], "divisions": div},
            "material": {"young": sc.door_young, "poisson": sc.door_poisson, "density": sc.door_density},
            "rigid": sc.door_fe_rigid,
            "supports": [{"node_set": "bottom", "dofs": ["x", "y"]}],
            "motions": [{"node_set": "bottom", "dofs": ["z"], "kind": "velocity", "curve": [[0.0, 0.0]]}],
            "contact_faces": ["top"],
        },
        "friction": sc.door_friction,
    }


def door_bottom_uz(sim) -> float:
    """Mean z displacement of the bottom nodes of the FE door (the driven face)."""
    x, _, u, _ = sim.structure_mesh("door")
    z0 = x[:, 2] - u[:, 2]
    bottom = z0 <= z0.min() + 1e-9
    return float(u[bottom, 2].mean())


def _bottom_faces(sim, s: float, L: float, W: float, xc: float, B: float, fe: bool = False) -> dict:
    """Contact forces of the particles on the bottom binned into s × s pseudo-faces
    (face_group 0 door, 1 left base, 2 right base), for the pressure maps. With the FE door
    the door group is the FE plate's contact faces (centre, area, normal force per face)."""
    x = sim.field("position")
    f = sim.field("contact_force")
    nx, ny = max(1, round(L / s)), max(1, round(W / s))
    ix = np.clip((x[:, 0] / s).astype(int), 0, nx - 1)
    iy = np.clip((x[:, 1] / s).astype(int), 0, ny - 1)
    on = f[:, 2] > 0
    fn = np.zeros((nx, ny))
    np.add.at(fn, (ix[on], iy[on]), f[on, 2])
    cx, cy = np.meshgrid((np.arange(nx) + 0.5) * s, (np.arange(ny) + 0.5) * s, indexing="ij")
    grp = np.where(np.abs(cx - xc) <= B / 2, 0, np.where(cx < xc, 1, 2))
    centers = np.stack([cx.ravel(), cy.ravel(), np.zeros(cx.size)], axis=1)
    out = {"face_centers": centers, "face_area": np.full(cx.size, s * s), "face_force_n": fn.ravel(),
           "face_group": grp.ravel()}
    if fe:
        keep = out["face_group"] != 0
        c, a, f = sim.structure_face_pressure("door")
        out = {"face_centers": np.concatenate([np.asarray(c), centers[keep]]),
               "face_area": np.concatenate([np.asarray(a), out["face_area"][keep]]),
               "face_force_n": np.concatenate([np.asarray(f), out["face_force_n"][keep]]),
               "face_group": np.concatenate([np.zeros(len(a), int), out["face_group"][keep]])}
    return out


def macro_friction(case: Case, p_mid: float, h_over_b: float) -> dict:
    """The soil's macroscopic friction angles for the Terzaghi comparison (``mesosph report``):
    Drucker–Prager its φ; 3D-H the peak of a drained triaxial element test at the bed's
    mid-depth stress p = γH/2 (the model is barotropic, docs/calibration.md) and, with the
    critical-state extension, its critical-state angle: the end of the same test at 30 % axial
    strain (φ_cs, or the hexagons' capacity where that is lower, docs/h3d.md). With them,
    Terzaghi's ρ (K = 1 and K = K0 = 1 − sin φ) at each angle."""
    from ..post.grc import terzaghi_rho

    mat = case.material
    out: dict = {}
    if mat.type == "drucker_prager":
        out = {"phi_macro_deg": float(mat.phi_deg), "phi_macro_basis": "material.phi_deg",
               "phi_cs_deg": float(mat.phi_deg), "phi_cs_basis": "material.phi_deg"}
    elif mat.type == "h3d":
        from ..elementtest import triaxial_friction_angles

        cs = mat.critical_state is not None
        peak, end = triaxial_friction_angles(mat.model_dump(mode="json"), p_mid, 0.30 if cs else 0.10)
        out = {"phi_macro_deg": peak, "phi_macro_basis": f"3D-H drained triaxial peak at p = γH/2 = {p_mid:.0f} Pa"}
        if cs:
            out |= {"phi_cs_deg": end, "phi_cs_basis": f"3D-H drained triaxial at 30 % axial strain, p0 = γH/2 = {p_mid:.0f} Pa"}
    for key, name in (("phi_macro_deg", "peak"), ("phi_cs_deg", "cs")):
        if key in out:
            phi = out[key]
            out[f"terzaghi_{name}"] = {"phi_deg": phi, "rho_K1": terzaghi_rho(h_over_b, phi, 1.0),
                                       "rho_K0": terzaghi_rho(h_over_b, phi, 1.0 - math.sin(math.radians(phi)))}
    return out


#: the quasi-static index of stage II is judged from Δ = 1 % on (5 % of the seed's stroke)
QS_FROM_DELTA = 0.01

#: named door schedules, [(Δ, speed factor)]: ``"seed"``, the seed's constant speed; ``"fast"``,
#: twice the seed's speed through the arching, then an acceleration to five times the seed's speed
#: by Δ = 6 % (the default of mesosph 0.1.0 up to this version's ``"accel"``, and the loading of
#: the seed study's committed runs, ``study/grid.py``). Chosen on ensembles of realisations
#: against the seed's constant speed (docs/performance.md "Loading")
SCHEDULES = {"seed": [(0.0, 1.0)], "fast": [(0.0, 2.0), (0.02, 2.0), (0.06, 5.0)]}

#: the default ``"accel"`` schedule: the seed's speed (× ACCEL_START) through the arching, to
#: Δ = ACCEL_FROM (ρ falls to its minimum at Δ ≈ 0.6 %), then one constant acceleration
#: ACCEL_G · g to the end of the stroke (3.7× the seed's speed at Δ = 20 % for the presets' door).
#: A door that accelerates at a takes up to (a/g) × the weight of the soil that follows it off
#: the door, i.e. up to a/g off ρ = P/(γH) (d'Alembert: that soil is at most the bed above the
#: door, weight γHB per unit width): 0.005 g keeps this bias at half of the 0.01 the ensembles
#: resolve. Twice the seed's speed at the start lags the steep first per cent (ρ 0.012 high at
#: Δ = 0.5 %, 4 standard errors, and ρmin 0.007 low at H/B = 1). Ensembles in docs/trapdoor.md
#: "Loading"
ACCEL_START = 1.0
ACCEL_FROM = 0.01
ACCEL_G = 0.005


def accel_schedule(v_base: float, B: float, stroke_over_b: float, g: float = 9.81) -> list[tuple[float, float]]:
    """The ``"accel"`` schedule for a base speed ``v_base`` (m/s) and door width ``B`` (m):
    [(0, f0), (Δ1, f0), (stroke, f)] with f0 = ACCEL_START, Δ1 = ACCEL_FROM and
    f² = f0² + 2 a (stroke − Δ1) B / v², a = ACCEL_G · g (the constant acceleration of the last
    piece, `Loading.build`)."""
    f0 = ACCEL_START
    if stroke_over_b <= ACCEL_FROM:
        return [(0.0, f0)]
    f = math.sqrt(f0 * f0 + 2.0 * ACCEL_G * g * (stroke_over_b - ACCEL_FROM) * B / v_base**2)
    return [(0.0, f0), (ACCEL_FROM, f0), (stroke_over_b, f)]


def schedule_points(schedule, v_base: float, B: float, stroke_over_b: float, g: float) -> list[tuple[float, float]]:
    """[(Δ, speed factor)] of ``scenario.door_schedule``: a named schedule (:data:`SCHEDULES`,
    ``"accel"``) or the points given."""
    if schedule == "accel":
        return accel_schedule(v_base, B, stroke_over_b, g)
    return SCHEDULES[schedule] if isinstance(schedule, str) else schedule


def door_loading(case: Case, B: float, H: float) -> Loading:
    """The door's velocity curve: a smooth start over ``ramp_time`` (default ``ramp_periods``
    periods 4H/c_s of the bed, c_s from the material's small-strain shear modulus at the bed's
    mid-depth stress), then ``door_schedule`` in Δ = δ/B, every speed × ``time_scale``."""
    sc = case.scenario
    v = sc.door_speed * sc.time_scale
    sched = schedule_points(sc.door_schedule, v, B, sc.stroke_over_b, abs(case.gravity[2]))
    ramp = sc.ramp_time if sc.ramp_time is not None else sc.ramp_periods * bed_period(case, H)
    return Loading.build(v, sched, B, ramp)


def loading_summary(case: Case, load: Loading, B: float) -> dict:
    """What the door did (provenance of a run's GRC): schedule, speeds, smooth start, duration."""
    sc = case.scenario
    return {"door_schedule": sc.door_schedule if isinstance(sc.door_schedule, str) else [list(p) for p in sc.door_schedule],
            "door_speed": sc.door_speed, "time_scale": sc.time_scale, "ramp_time_s": load.ramp_time,
            "max_speed": float(load.v.max()), "peak_acceleration": load.peak_acceleration(),
            "stage_duration_s": load.time_at(sc.stroke_over_b * B)}


def trapdoor_summary(run_dir, B, H, gamma, L, W, weight, sim, window: float = GRC_FILTER_WINDOW) -> dict:
    """ρ0, ρmin, Δ at ρmin, ρfinal, λrec = (ρf − ρm)/(Δf − Δm) on the GRC filtered over
    ``window`` (in B) and on the raw samples (``*_raw``), the load-transient flag and the stage-I
    balance (the quasi-static index of every run is the runner's, ``post/quasistatic.py``)."""
    g = read_series(run_dir / "grc.csv")
    out = {"B": B, "H": H, "gamma": gamma, "box_length": L, "box_width": W, "weight_N": weight}
    if len(g.get("rho", [])) == 0:
        return out
    rho, D = g["rho"], g["Delta"]
    m = grc_metrics(D, rho, window)
    # stage-I balance: base + door + wall reactions against the weight
    ser = read_series(run_dir / "series" / "main.csv")
    i_end = int(np.nonzero(ser["stage"] == STAGE_I)[0][-1]) if np.any(ser["stage"] == STAGE_I) else 0
    fz = sum(-ser[c][i_end] for c in ser if c.endswith("_fz"))
    out.update({k: (v if not isinstance(v, float) or math.isfinite(v) else None) for k, v in m.as_dict().items()})
    out.update({
        "stage1_reaction_over_weight": float(fz / weight),
    })
    below = np.nonzero(rho < 0.8)[0]
    out["Delta_rho_below_0p8"] = float(D[below[0]]) if len(below) else None
    return out
