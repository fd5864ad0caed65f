"""Typed case files: one pydantic model, defaults in one place, models chosen by ``type``.

A case is one TOML file. Unknown or misspelled keys, wrong types and out-of-range values are
rejected before any work starts, with the key path and the allowed range
(``material.alpha0_deg: 40 is outside 45–90``). The physics sections are mirrored by serde
structs in ``crates/mesosph-core/src/config`` and cross to Rust once, as JSON.
"""

from __future__ import annotations

import difflib
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError, model_validator

from .post.grc import GRC_FILTER_WINDOW
from .structures.config import StructureCase


class CaseError(ValueError):
    """A case that cannot run; the message names every offending key path."""


def _range(lo: float | None, hi: float | None, lo_open: bool = False, hi_open: bool = False):
    """Validator: value within [lo, hi] (open ends where asked), with a readable message."""

    def check(v):
        bad = (
            lo is not None and (v <= lo if lo_open else v < lo)
        ) or (hi is not None and (v >= hi if hi_open else v > hi))
        if bad and hi is None:
            raise ValueError(f"{v:g} must be {'>' if lo_open else '≥'} {lo:g}")
        if bad:
            a = "(" if lo_open else "["
            b = ")" if hi_open else "]"
            lo_s = "−∞" if lo is None else f"{lo:g}"
            hi_s = "∞" if hi is None else f"{hi:g}"
            if lo is not None and hi is not None and not lo_open and not hi_open:
                raise ValueError(f"{v:g} is outside {lo_s}–{hi_s}")
            raise ValueError(f"{v:g} is outside {a}{lo_s}, {hi_s}{b}")
        return v

    return AfterValidator(check)


Positive = Annotated[float, _range(0.0, None, lo_open=True)]
NonNegative = Annotated[float, _range(0.0, None)]
Fraction = Annotated[float, _range(0.0, 1.0)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


# --------------------------------------------------------------------------- run control
class RunConfig(Strict):
    name: str = "run"
    #: steps per chunk between progress/criteria/series updates (fixed: results depend on it
    #: only through where stages switch, never on wall-clock time)
    chunk_steps: Annotated[int, Field(ge=1, le=100000)] = 50
    #: threads per run (None = all cores)
    threads: Annotated[int, Field(ge=1, le=1024)] | None = None
    progress: bool = True


class RealisationConfig(Strict):
    """One realisation of the initial particle lattice, for ensembles of runs: every particle
    moves by an offset drawn uniformly from [−jitter·Δx, +jitter·Δx] per coordinate, reproducible
    from ``seed`` (numpy's default generator). jitter = 0, the default, is the perfect lattice
    (docs/trapdoor.md "The rigid and the FE door": the start of a GRC depends on it)."""

    jitter_over_dx: Annotated[float, _range(0.0, 0.05)] = 0.0
    seed: Annotated[int, Field(ge=0)] = 0


class OutputConfig(Strict):
    #: simulated seconds between VTU/npz snapshots (0 = only first and last)
    snapshot_every: NonNegative = 0.05
    #: chunks between checkpoints
    checkpoint_every_chunks: Annotated[int, Field(ge=1)] = 20
    vtu: bool = True


# --------------------------------------------------------------------------- SPH
class ArtificialViscosity(Strict):
    alpha: NonNegative = 0.1
    beta: NonNegative = 0.0


class ArtificialStress(Strict):
    enabled: bool = False
    epsilon: Annotated[float, _range(0.0, 1.0)] = 0.5
    exponent: Positive | None = None


class SphConfig(Strict):
    kernel: Literal["cubic_spline", "wendland_c2"] = "cubic_spline"
    #: initial particle spacing Δx (m)
    dx: Positive = 0.01
    h_over_dx: Annotated[float, _range(1.0, 2.0)] = 1.2
    cfl: Annotated[float, _range(0.0, 1.0, lo_open=True)] = 0.2
    fixed_dt: Positive | None = None
    artificial_viscosity: ArtificialViscosity = ArtificialViscosity()
    artificial_stress: ArtificialStress = ArtificialStress()
    gradient_correction: bool = True
    density: Literal["continuity", "strain_rate"] = "continuity"
    neighbour_skin: Annotated[float, _range(0.0, 1.0)] = 0.2


# --------------------------------------------------------------------------- materials
class Elastic(Strict):
    type: Literal["elastic"]
    density: Positive = 1600.0
    young: Positive = 20e6
    poisson: Annotated[float, _range(-1.0, 0.5, lo_open=True, hi_open=True)] = 0.3


class DruckerPrager(Strict):
    type: Literal["drucker_prager"]
    density: Positive = 1600.0
    young: Positive = 20e6
    poisson: Annotated[float, _range(-1.0, 0.5, lo_open=True, hi_open=True)] = 0.3
    phi_deg: Annotated[float, _range(0.0, 90.0, hi_open=True)] = 30.0
    cohesion: NonNegative = 0.0
    psi_deg: Annotated[float, _range(0.0, 90.0, hi_open=True)] = 0.0


class H3dCriticalState(Strict):
    """``[material.critical_state]``: the critical-state extension of the 3D-H model (docs/h3d.md,
    "Critical state"). Absent: the spec's model, bit for bit."""

    #: void ratio of the stress-free packing (None: e0(α0) of Eq. 17)
    void_ratio: Annotated[float, _range(0.1, 3.0)] | None = None
    #: critical-state line e_c = e_Γ − λ_c (p/p_ref)^ξ (Li & Wang 1998)
    e_gamma: Annotated[float, _range(0.1, 3.0)]
    lambda_c: Annotated[float, _range(0.0, 1.0)] = 0.07
    xi: Annotated[float, _range(0.0, 1.0, lo_open=True)] = 1.0
    p_ref: Positive = 101325.0
    #: critical-state friction angle φ_cs (degrees)
    phi_cs_deg: Annotated[float, _range(0.0, 60.0, lo_open=True)] = 32.0
    #: interlocking exponent of the bounding friction, tan φ_b = (e_c/e)^n_b tan φ_cs
    n_b: Annotated[float, _range(0.0, 20.0)] = 5.0
    #: exponent of the dilatancy angle, tan φ_d = (e/e_c)^n_d tan φ_cs
    n_d: Annotated[float, _range(0.0, 20.0)] = 6.0
    #: dilatancy magnitude (1 = Rowe's stress–dilatancy)
    a_d: Annotated[float, _range(0.0, 20.0, lo_open=True)] = 1.0
    #: exponent of the share of the loading shear taken by rearrangement
    n_chi: Annotated[int, Field(ge=1, le=32)] = 8
    capacity_guard: bool = True
    probe_strain: Annotated[float, _range(0.0, 1.0, lo_open=True)] = 0.01
    release_drop: Annotated[float, _range(0.0, 1.0, lo_open=True)] = 0.05
    capacity_hardening: Annotated[float, _range(0.0, 100.0)] = 0.02
    #: cap φ_cs by the hexagon network's own peak friction in triaxial compression (CS8)
    cap_phi_cs: bool = True
    #: κ = kn/(pD) of that capacity test
    capacity_kappa: Annotated[float, _range(10.0, 1e6)] = 1000.0


class H3d(Strict):
    """The 3D-H micromechanical model (`docs/h3d-equations.md`; parameters of issue 5, key names public)."""

    type: Literal["h3d"]
    density: Positive = 1600.0
    #: normal and tangential contact stiffness (N/m)
    kn: Positive = 1.0e4
    kt: Positive = 5.0e3
    #: inter-particle friction angle φg (degrees), in (0, 60)
    phi_g_deg: Annotated[float, _range(0.0, 60.0, lo_open=True, hi_open=True)] = 30.0
    #: initial opening angle α0 (degrees), 45–90
    alpha0_deg: Annotated[float, _range(45.0, 90.0)] = 60.0
    grain_diameter: Positive = 1.0e-3
    #: hexagon closure flag G2 (0 = Nicot & Darve 2011, default; 1 = moment balance)
    g2: Literal[0, 1] = 0
    #: (nθ, nφ, nψ) on the reduced domain; (8, 4, 4) for SPH, (12, 6, 6) for element tests
    quadrature: tuple[Annotated[int, Field(ge=1, le=64)], Annotated[int, Field(ge=1, le=64)], Annotated[int, Field(ge=1, le=64)]] = (8, 4, 4)
    storage: Literal["a_only", "full"] = "a_only"
    keep_c: bool = True
    contact_loss: Literal["springs_off", "keep_springs", "tension"] = "springs_off"
    volume: Literal["initial_j", "current"] = "initial_j"
    #: isotropic strain step of the tabulated isotropic path (the beds' initial state) and the
    #: K0 path; default 2e-6 (the spec's reference runs), 1e-7 with the critical state (docs/h3d.md)
    iso_strain_step: Annotated[Annotated[float, _range(0.0, 1e-3, lo_open=True)] | None,
                               Field(json_schema_extra={"numerical": True})] = None
    #: the critical-state extension (None: the spec's model)
    critical_state: H3dCriticalState | None = None

    @model_validator(mode="after")
    def _even_npsi(self):
        if self.storage == "a_only" and self.quadrature[2] % 2:
            raise ValueError(f"quadrature: nψ = {self.quadrature[2]} must be even with storage = 'a_only' (Hexagon B ≡ A(ψ + π/2))")
        return self


Material = Annotated[Union[Elastic, DruckerPrager, H3d], Field(discriminator="type")]


# --------------------------------------------------------------------------- contact, limits
class ContactConfig(Strict):
    #: penalty scale k1 of k = k1·K·Δx (docs/sph-fem-equations.md §B3)
    k1: Positive = 0.1
    stiffness: Positive | None = None
    tangential_ratio: Positive = 1.0
    damping_ratio: NonNegative = 0.1
    offset_over_dx: Fraction = 0.5


class LimitsConfig(Strict):
    max_speed: Positive = 50.0
    #: margin around the scenario's container beyond which a particle counts as escaped (m)
    escape_margin: NonNegative = 0.05


class ExtraWall(Strict):
    type: Literal["plane"] = "plane"
    name: str
    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    friction: NonNegative = 0.0


# --------------------------------------------------------------------------- stages
class DampingConfig(Strict):
    type: Literal["none", "viscous", "local", "kinetic"] = "none"
    #: viscous damping ratio ξ of c_d = ξ √(E/(ρh²))
    xi: NonNegative = 0.02
    #: Cundall local damping α
    alpha: Fraction = 0.7

    def to_rust(self) -> dict:
        if self.type == "viscous":
            return {"type": "viscous", "xi": self.xi}
        if self.type == "local":
            return {"type": "local", "alpha": self.alpha}
        return {"type": self.type}


class UntilConfig(Strict):
    """Stage-switching criteria, checked at every chunk end after ``min_time``; the stage ends
    when every criterion given is met."""

    #: E_k/E_p below this
    ke_ratio: Positive | None = None
    #: a measured quantity (a column of series/main.csv, e.g. "rho" or "base_pressure_over_gammaH")
    #: within ``tolerance`` (relative) of ``target``
    measure: str | None = None
    target: float | None = None
    tolerance: Annotated[float, _range(0.0, 1.0, lo_open=True)] = 0.02
    #: ... but not before this much simulated time
    min_time: NonNegative = 0.0

    @model_validator(mode="after")
    def _measure_needs_target(self):
        if (self.measure is None) != (self.target is None):
            raise ValueError("measure and target must be given together")
        return self


class StageConfig(Strict):
    name: str
    duration: Positive
    damping: DampingConfig = DampingConfig()
    until: UntilConfig = UntilConfig()
    #: reset the displacement reference and zero the velocities when the stage ends
    reset_after: bool = False
    #: CFL number of the time step during this stage (None: ``sph.cfl``)
    cfl: Annotated[float, _range(0.0, 1.0, lo_open=True)] | None = None


# --------------------------------------------------------------------------- scenarios
class ColumnScenario(Strict):
    """T1/T1b: a laterally confined column under gravity (docs/sph-fem-equations.md §E3)."""

    type: Literal["column"]
    width: Positive = 0.1
    height: Positive = 1.0
    #: initial stress: zero (gravity applied suddenly) or geostatic with lateral ratio k0
    initial_stress: Literal["zero", "geostatic"] = "zero"
    k0: Annotated[float, _range(0.0, 2.0)] = 0.5


class CollapseScenario(Strict):
    """T3: Bui et al. 2008 aluminium-bar collapse, plane strain as a periodic slab."""

    type: Literal["collapse"]
    length: Positive = 0.2
    height: Positive = 0.1
    #: slab thickness in particle spacings (periodic in y)
    layers: Annotated[int, Field(ge=4, le=64)] = 4
    floor_friction: NonNegative = 0.5
    k0: Annotated[float, _range(0.0, 2.0)] = 0.66


class BlockScenario(Strict):
    """The standard elastic block of docs/performance.md (free surfaces, no walls)."""

    type: Literal["block"]
    n: Annotated[int, Field(ge=2, le=200)] = 37
    #: velocity amplitude U / c0
    amplitude: Positive = 0.01


class TrapdoorScenario(Strict):
    """The trapdoor test (the seed's §3): receptacle, soil bed, door between two bases."""

    type: Literal["trapdoor"]
    #: receptacle length along x and width along y (m)
    box_length: Positive = 0.7
    box_width: Positive = 0.3
    #: trapdoor width B (m), centred between the two fixed bases
    door_width: Positive = 0.15
    #: soil height H over B
    h_over_b: Annotated[float, _range(0.25, 8.0)] = 1.0
    #: quasi-2D slab: periodic along y, this many spacings thick (None = full 3D box)
    slab_layers: Annotated[int, Field(ge=4, le=200)] | None = None
    #: the door: a rigid moving plane patch, or an explicit FE steel plate (hexahedra,
    #: sub-cycled, particle-to-face penalty contact; ``docs/fem.md``)
    door: Literal["rigid", "fe"] = "rigid"
    #: FE door: plate thickness (m; the plate spans door_width × box width, or the slab width,
    #: top face at z = 0), element size (m) and steel E (Pa), ν, ρ (kg/m³)
    door_thickness: Positive = 0.03
    door_element_size: Positive = 0.01
    door_young: Positive = 210e9
    door_poisson: Annotated[float, _range(-1.0, 0.5, lo_open=True, hi_open=True)] = 0.3
    door_density: Positive = 7850.0
    #: FE door in rigid-body mode (moves as one body: no element work, no sub-steps)
    door_fe_rigid: bool = False
    wall_friction: NonNegative = 0.05
    base_friction: NonNegative = 0.5
    door_friction: NonNegative = 0.5
    #: initial stress: isotropic p = γ(H − z) (K = 1), a K0 state, or zero
    initial_stress: Literal["isotropic", "k0", "zero"] = "isotropic"
    #: K0 of the "k0" initial state (None = Jaky 1 − sin φ)
    k0: Annotated[float, _range(0.0, 2.0)] | None = None
    #: stage I: damping, stop criterion E_k/E_p, limits (simulated s)
    equilibrium_damping: Literal["kinetic", "viscous", "local"] = "kinetic"
    equilibrium_ke_ratio: Positive = 1e-5
    equilibrium_min_time: NonNegative = 0.1
    equilibrium_max_time: Positive = 1.0
    #: stage I's CFL number (None: ``sph.cfl`` throughout)
    equilibrium_cfl: Annotated[float, _range(0.0, 1.0, lo_open=True)] | None = None
    #: stage II: the door's base speed (m/s; the seed's 15 mm/s) and stroke over B
    door_speed: Positive = 0.015
    stroke_over_b: Annotated[float, _range(0.0, 1.0, lo_open=True)] = 0.2
    #: the door's speed schedule: "accel" (the default: the seed's speed to Δ = 1 %, then a
    #: constant 0.005 g; the seed's results in a third of its steps at CFL 0.3, docs/trapdoor.md
    #: "Loading"), "fast" (2× to Δ = 2 %, then 5× by Δ = 6 %: the seed study's runs), "seed"
    #: (the seed's constant speed), or [[Δ, factor], …]
    #: (speed factor × door_speed reached at Δ = δ/B counted from the end of the smooth start,
    #: the first at Δ = 0, Δ increasing; constant acceleration between points)
    door_schedule: Literal["accel", "fast", "seed"] | list[tuple[NonNegative, Positive]] = "accel"
    #: smooth start of the door (smoothstep from rest): its duration (s), or None for
    #: ``ramp_periods`` fundamental periods 4H/c_s of the bed
    ramp_time: NonNegative | None = None
    #: duration of the door's smooth start in fundamental periods 4H/c_s of the bed (when
    #: ``ramp_time`` is None; c_s from the soil's small-strain shear modulus at γH/2)
    ramp_periods: Annotated[float, _range(0.0, 20.0)] = 3.0
    #: speed-up factor of the whole schedule (every speed × time_scale), for trying things out
    time_scale: Annotated[float, _range(1.0, 100.0)] = 1.0
    #: during stage II the Monaghan viscosity's α follows the door: α · door_speed / v_door when
    #: the door is faster than door_speed, so its viscous stress stays what it is at the seed's
    #: speed (docs/trapdoor.md "Loading"); false: α of [sph.artificial_viscosity] throughout
    viscosity_follows_door: bool = True
    #: width (in units of B, i.e. of Δ) of the running-median window over which the ground
    #: reaction curve is filtered before ρmin, Δ at ρmin, ρfinal and λrec are read
    #: (docs/trapdoor.md "Characteristic states"); 0 = the raw samples
    grc_filter_window: Annotated[float, _range(0.0, 0.1)] = GRC_FILTER_WINDOW


class _TwoStages(Strict):
    """Stage I (gravity equilibrium under kinetic damping until E_k/E_p is small) and the smooth
    start of stage II's constant speed, shared by the footing and the retaining wall (the keys
    of the trapdoor's door)."""

    equilibrium_ke_ratio: Positive = 1e-5
    equilibrium_min_time: NonNegative = 0.1
    equilibrium_max_time: Positive = 1.0
    #: stage I's CFL number (None: ``sph.cfl`` throughout)
    equilibrium_cfl: Annotated[float, _range(0.0, 1.0, lo_open=True)] | None = None
    #: smooth start of the structure (smoothstep from rest to ``speed``): its duration (s), or
    #: None for ``ramp_periods`` fundamental periods 4H/c_s of the soil layer
    ramp_time: NonNegative | None = None
    #: duration of the smooth start in fundamental periods 4H/c_s of the soil layer (when
    #: ``ramp_time`` is None; H the bed depth or backfill height, c_s from the soil's
    #: small-strain shear modulus at γH/2)
    ramp_periods: Annotated[float, _range(0.0, 20.0)] = 3.0


class FootingScenario(_TwoStages):
    """A strip footing pushed into a soil bed (``docs/footing.md``; N_γ against Martin 2005)."""

    type: Literal["footing"]
    #: footing width B (m)
    width: Positive = 1.0
    #: bed depth and half-width (from the centre line) over B
    depth_over_b: Annotated[float, _range(0.5, 10.0)] = 1.5
    half_width_over_b: Annotated[float, _range(1.0, 20.0)] = 4.0
    #: model half the problem (smooth symmetry wall at the centre line)
    symmetric: bool = True
    #: quasi-2D slab periodic in y, this many spacings thick (None = 3D box with smooth y walls)
    slab_layers: Annotated[int, Field(ge=4, le=200)] | None = 4
    #: 3D box: its length along y (m)
    length: Positive = 1.0
    roughness: Literal["smooth", "rough"] = "smooth"
    #: Coulomb μ of the rough footing (above tan φ: the soil fails before the interface slips)
    rough_friction: NonNegative = 1.0
    base_friction: NonNegative = 0.5
    #: the footing: a rigid body, or elastic hexahedra (E, ν, ρ; the rigid body uses E for its contact stiffness)
    footing: Literal["rigid", "fe"] = "rigid"
    young: Positive = 30e9
    poisson: Annotated[float, _range(-1.0, 0.5, lo_open=True, hi_open=True)] = 0.2
    density: Positive = 2400.0
    thickness_over_b: Positive = 0.25
    element_size_over_b: Positive = 0.125
    initial_stress: Literal["k0", "isotropic"] = "k0"
    #: stage II: footing speed (m/s), settlement over B
    speed: Positive = 0.1
    settlement_over_b: Annotated[float, _range(0.0, 1.0, lo_open=True)] = 0.1
    #: running-median window (in B of settlement) of the curve q_u is read on
    qu_filter_window: Annotated[float, _range(0.0, 0.1)] = 0.01


class RetainingWallScenario(_TwoStages):
    """A rigid wall moved away from (active) or into (passive) its backfill (``docs/retaining_wall.md``)."""

    type: Literal["retaining_wall"]
    #: wall (= backfill) height H (m) and backfill length over H
    height: Positive = 1.0
    backfill_length_over_h: Annotated[float, _range(0.5, 20.0)] = 2.5
    slab_layers: Annotated[int, Field(ge=4, le=200)] | None = 4
    length: Positive = 1.0
    mode: Literal["active", "passive"] = "active"
    movement: Literal["translation", "rotation"] = "translation"
    #: wall friction angle δ (deg): μ = tan δ
    wall_friction_deg: Annotated[float, _range(0.0, 60.0)] = 0.0
    #: Coulomb μ of the rigid base under the backfill: smooth by default (a rough base, e.g.
    #: 0.5, adds friction on the soil column at the wall's heel and a shear mode of the
    #: backfill; docs/retaining_wall.md "The base")
    base_friction: NonNegative = 0.0
    #: Coulomb μ of the base under the soil column at the wall's heel (one spacing wide, plus
    #: the wall's travel in passive mode); None = ``base_friction``. With a rough base, 0 removes
    #: the friction on that column, which moves with the wall (docs/retaining_wall.md "The base")
    heel_friction: NonNegative | None = None
    thickness_over_h: Positive = 0.1
    #: K0 of the initial state (None = Jaky 1 − sin φ)
    k0: Annotated[float, _range(0.0, 2.0)] | None = None
    #: stage II: speed of the wall top (m/s), movement of the top over H
    speed: Positive = 0.02
    movement_over_h: Annotated[float, _range(0.0, 0.5, lo_open=True)] = 0.01


Scenario = Annotated[Union[ColumnScenario, CollapseScenario, BlockScenario, TrapdoorScenario, FootingScenario,
                           RetainingWallScenario], Field(discriminator="type")]


class Case(Strict):
    """A validated case: the whole content of one case file, every default filled in.

    Made by :func:`load_case` (a TOML file), :func:`parse_case` (a dict) or
    :func:`mesosph.preset`; every key is listed in the case-file reference of the documentation.
    """

    run: RunConfig = RunConfig()
    output: OutputConfig = OutputConfig()
    sph: SphConfig = SphConfig()
    #: the initial lattice's realisation (perturbed positions for ensembles)
    realisation: RealisationConfig = RealisationConfig()
    material: Material
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    contact: ContactConfig = ContactConfig()
    limits: LimitsConfig = LimitsConfig()
    walls: list[ExtraWall] = []
    scenario: Scenario
    #: stages in order; empty = the scenario's defaults
    stages: list[StageConfig] = []
    #: structures from mesh files or the box mesher, in any scenario (docs/fem.md §7)
    structures: list[StructureCase] = []


# --------------------------------------------------------------------------- loading
def _all_field_names(model: type[BaseModel], seen: set | None = None) -> set[str]:
    seen = set() if seen is None else seen
    names: set[str] = set()
    if model in seen:
        return names
    seen.add(model)
    for name, f in model.model_fields.items():
        names.add(name)
        for t in _types_in(f.annotation):
            if isinstance(t, type) and issubclass(t, BaseModel):
                names |= _all_field_names(t, seen)
    return names


def _types_in(ann) -> list:
    out = [ann]
    for a in getattr(ann, "__args__", ()) or ():
        out += _types_in(a)
    meta = getattr(ann, "__metadata__", None)
    if meta is not None:
        out += _types_in(ann.__origin__)
    return out


def did_you_mean(key: str, keys: list[str]) -> str:
    """' (did you mean 'KEY'?)' for the closest of ``keys``, or ''."""
    close = difflib.get_close_matches(key, keys, n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def format_errors(err: ValidationError, root: type[BaseModel] = Case) -> str:
    """One line per problem: ``key.path: message``."""
    known = sorted(_all_field_names(root))
    lines = []
    for e in err.errors():
        loc = [str(p) for p in e["loc"] if not (isinstance(p, str) and p in {"elastic", "drucker_prager", "column", "collapse", "block", "trapdoor", "footing", "retaining_wall", "file", "box", "h3d", "function-after"})]
        # pydantic puts the union tag in the path; drop tags and list indices stay as [i]
        path = ""
        for p in loc:
            path += f"[{p}]" if p.isdigit() else (("." if path else "") + p)
        kind = e["type"]
        if kind == "extra_forbidden":
            key = loc[-1] if loc else "?"
            msg = f"unknown key{did_you_mean(key, known)}"
        elif kind == "value_error":
            msg = str(e["ctx"]["error"])
        elif kind == "missing":
            msg = "required key is missing"
        elif kind in ("union_tag_invalid", "union_tag_not_found"):
            tags = e.get("ctx", {}).get("expected_tags", "")
            got = e.get("ctx", {}).get("tag", e.get("input"))
            msg = f"unknown type {got!r}; allowed: {tags}" if kind == "union_tag_invalid" else f"missing 'type'; allowed: {tags}"
        else:
            msg = f"{e['msg']} (got {e.get('input')!r})"
        lines.append(f"{path or '<case>'}: {msg}")
    return "\n".join(lines)


def parse_case(data: dict[str, Any]) -> Case:
    """Validate a case given as a dict; raises :class:`CaseError`."""
    try:
        case = Case.model_validate(data)
    except ValidationError as e:
        raise CaseError(format_errors(e)) from None
    from .scenarios import check_case

    check_case(case)
    return case


def read_toml(path: str | Path, what: str = "case", error: type[Exception] = CaseError) -> dict:
    """Read a TOML file into a dict; a missing file or bad TOML raises ``error`` naming the file."""
    p = Path(path)
    if not p.is_file():
        raise error(f"{p}: no such {what} file")
    try:
        return tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as e:
        raise error(f"{p}: not valid TOML: {e}") from None


def load_case(path: str | Path) -> Case:
    """Read and validate a TOML case file; raises :class:`CaseError`. Relative mesh paths of
    ``[[structures]]`` are taken relative to the case file."""
    data = read_toml(path)
    for st in data.get("structures", []) if isinstance(data.get("structures"), list) else []:
        mesh = st.get("mesh") if isinstance(st, dict) else None
        if isinstance(mesh, dict) and isinstance(mesh.get("path"), str) and not Path(mesh["path"]).is_absolute():
            mesh["path"] = str((Path(path).parent / mesh["path"]).resolve())
    return parse_case(data)


def case_to_dict(case: Case) -> dict:
    """The fully resolved case (every default filled in), TOML-serialisable."""
    d = case.model_dump(mode="json", exclude_none=True)
    return d
