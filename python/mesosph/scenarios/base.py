"""What a scenario hands to the runner: the Rust world config, particle arrays, stages,
and per-chunk measurements."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..config import Case, DampingConfig, StageConfig, UntilConfig


@dataclass
class Built:
    #: physics config for the Rust world (serde ``WorldConfig``)
    world: dict
    x: np.ndarray
    volume: np.ndarray
    stress: np.ndarray | None
    velocity: np.ndarray | None
    stages: list[StageConfig]
    #: measurement columns added to ``series/main.csv`` every chunk: sim -> {name: value}
    measure: Callable[[object], dict] | None = None
    #: scenario results for ``summary.json``: (sim, run_dir) -> dict
    finalize: Callable[[object, object], dict] | None = None
    #: free-form geometry for post-processing
    geometry: dict = field(default_factory=dict)
    #: called when a stage starts: (sim, stage name) -> None (e.g. start the door motion)
    on_stage_start: Callable[[object, str], None] | None = None
    #: extra tables at the run folder's root: (file name, columns, fn(sim, stage, main row) -> row | None)
    tables: list = field(default_factory=list)
    #: extra arrays for the npz snapshots: sim -> {name: array}
    snapshot_extra: Callable[[object], dict] | None = None
    #: {stage name: stage time (s) from which its quasi-static index is judged} (default: 5 %
    #: of the stage, ``post/quasistatic.py``)
    quasi_static_from: dict = field(default_factory=dict)
    #: snapshots beyond the fixed schedule (``runner.SnapshotPolicy``), e.g. the trapdoor's states
    snapshot_policy: object | None = None
    #: called before every chunk: (sim, stage name, time since the stage started) -> None, e.g.
    #: a parameter that follows the loading; it must depend on these only, so that a resumed run
    #: makes the same calls as the uninterrupted one
    before_chunk: Callable[[object, str, float], None] | None = None


def lattice(nx: int, ny: int, nz: int, dx: float, origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Cell-centred simple-cubic lattice, x fastest-varying last (i, j, k) -> row."""
    i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    pts = np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1).astype(float)
    return (pts + 0.5) * dx + np.asarray(origin, float)


def geostatic_stress(z: np.ndarray, top: float, gamma: float, k0: float) -> np.ndarray:
    """σzz = −γ(top − z), σxx = σyy = k0 σzz (tension positive, Voigt order)."""
    s = np.zeros((len(z), 6))
    szz = -gamma * np.clip(top - z, 0.0, None)
    s[:, 0] = k0 * szz
    s[:, 1] = k0 * szz
    s[:, 2] = szz
    return s


def world_config(case: Case, walls: list[dict], domain: tuple | None = None, periodic_y=None) -> dict:
    """The serde WorldConfig from the validated case plus scenario walls."""
    sph = case.sph.model_dump(mode="json", exclude_none=True)
    if periodic_y is not None:
        sph["periodic_y"] = list(periodic_y)
    limits = {"max_speed": case.limits.max_speed}
    if domain is not None:
        m = case.limits.escape_margin
        limits["domain_min"] = [v - m for v in domain[0]]
        limits["domain_max"] = [v + m for v in domain[1]]
    extra = [w.model_dump(mode="json") for w in case.walls]
    return {
        "sph": sph,
        "material": case.material.model_dump(mode="json", exclude_none=True),
        "gravity": list(case.gravity),
        "contact": case.contact.model_dump(mode="json", exclude_none=True),
        "walls": walls + extra,
        "limits": limits,
    }


def stages_or_default(case: Case, default: list[StageConfig]) -> list[StageConfig]:
    return list(case.stages) if case.stages else default


def plane(name, point, normal, mu, u=None, ur=None) -> dict:
    """A rigid plane wall of the serde WorldConfig (Coulomb μ), optionally bounded to
    ``ur`` = [lo, hi] along the in-plane axis ``u``."""
    d = {"type": "plane", "name": name, "point": [float(v) for v in point], "normal": [float(v) for v in normal],
         "friction": float(mu)}
    if u is not None:
        d["u_axis"] = [float(v) for v in u]
        d["u_range"] = [float(v) for v in ur]
    return d


#: name of stage I of the two-stage scenarios (trapdoor, footing, retaining wall)
STAGE_EQUILIBRIUM = "equilibrium"


def equilibrium_then(sc, name: str, duration: float, damping: str = "kinetic") -> list[StageConfig]:
    """Stage I (gravity equilibrium under ``damping`` until E_k/E_p < ``sc.equilibrium_ke_ratio``,
    after ``sc.equilibrium_min_time``, at most ``sc.equilibrium_max_time``; velocities reset after
    it), then stage ``name`` of ``duration`` without damping."""
    return [
        StageConfig(name=STAGE_EQUILIBRIUM, duration=sc.equilibrium_max_time, damping=DampingConfig(type=damping),
                    until=UntilConfig(ke_ratio=sc.equilibrium_ke_ratio, min_time=sc.equilibrium_min_time), reset_after=True,
                    cfl=sc.equilibrium_cfl),
        StageConfig(name=name, duration=duration),
    ]


def ramped(t0: float, ramp: float, v: float) -> list[list[float]]:
    """A velocity curve from 0 at t0 to v at t0 + ramp, then constant (a curve needs strictly
    increasing times: no ramp = constant v from t0)."""
    return [[t0, 0.0], [t0 + ramp, v]] if ramp > 0 else [[t0, v]]
