"""Built-in cases (``mesosph run --preset NAME``). Each is a plain dict validated like a file."""

from __future__ import annotations

import copy

from .config import Case, CaseError, parse_case

_BUI2008 = {"type": "drucker_prager", "density": 2650.0, "young": 0.84e6, "poisson": 0.3,
            "phi_deg": 19.8, "cohesion": 0.0, "psi_deg": 0.0}

PRESETS: dict[str, dict] = {
    # The README's main job until the trapdoor lands: a coarse Bui 2008 collapse (~1 min).
    "quick": {
        "run": {"name": "quick-collapse", "chunk_steps": 100},
        "output": {"snapshot_every": 0.1},
        "sph": {"dx": 0.005, "kernel": "cubic_spline"},
        "material": _BUI2008,
        "scenario": {"type": "collapse", "layers": 4},
        "stages": [{"name": "collapse", "duration": 1.0}],
    },
    # T3 at validation resolution (Δx = 2.5 mm, 12,800 particles).
    "collapse": {
        "run": {"name": "collapse-bui2008", "chunk_steps": 100},
        "output": {"snapshot_every": 0.05},
        "sph": {"dx": 0.0025, "kernel": "cubic_spline"},
        "material": _BUI2008,
        "scenario": {"type": "collapse", "layers": 4},
        "stages": [{"name": "collapse", "duration": 1.0}],
    },
    # T1: elastic column under gravity (ρ = 1600, E = 20 MPa, ν = 0.3, H = 1 m).
    "column": {
        "run": {"name": "elastic-column"},
        "output": {"snapshot_every": 0.05},
        "sph": {"dx": 0.025},
        "material": {"type": "elastic", "density": 1600.0, "young": 20e6, "poisson": 0.3},
        "scenario": {"type": "column", "width": 0.1, "height": 1.0},
    },
    # The standard elastic block of ../shared/peer (what `mesosph bench` runs).
    "block": {
        "run": {"name": "elastic-block", "chunk_steps": 5},
        "output": {"snapshot_every": 0.0, "vtu": False},
        "sph": {"dx": 0.01, "kernel": "cubic_spline", "h_over_dx": 1.2},
        "material": {"type": "elastic", "density": 1800.0, "young": 10e6, "poisson": 0.3},
        "scenario": {"type": "block", "n": 37},
    },
}


def preset(name: str, overrides: dict | None = None) -> Case:
    """A built-in case by name, optionally with nested overrides."""
    if name not in PRESETS:
        raise CaseError(f"--preset: unknown preset '{name}'; available: {', '.join(sorted(PRESETS))}")
    d = copy.deepcopy(PRESETS[name])
    if overrides:
        _merge(d, overrides)
    return parse_case(d)


def _merge(a: dict, b: dict) -> None:
    for k, v in b.items():
        if isinstance(v, dict) and isinstance(a.get(k), dict):
            _merge(a[k], v)
        else:
            a[k] = v
