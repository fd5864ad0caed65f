"""Built-in cases (``mesosph run --preset NAME``). Each is a plain dict validated like a file."""

from __future__ import annotations

import copy

from .config import Case, CaseError, parse_case

_BUI2008 = {"type": "drucker_prager", "density": 2650.0, "young": 0.84e6, "poisson": 0.3,
            "phi_deg": 19.8, "cohesion": 0.0, "psi_deg": 0.0}

#: the continuum comparison soil: a Drucker–Prager sand (φ = 35°, ψ = 0) at the seed's unit weight
_SAND_DP = {"type": "drucker_prager", "density": 1600.0, "young": 10e6, "poisson": 0.3, "phi_deg": 35.0,
            "cohesion": 0.0, "psi_deg": 0.0}


#: the 3D-H sand of the earlier sessions, the spec's model without a critical state (kept for
#: the comparison of docs/trapdoor.md): κ = kn/(pD) = 1000 at p = 5 kPa
SAND_H3D_SPEC = {"type": "h3d", "density": 1600.0, "kn": 5.0e3, "kt": 2.5e3, "phi_g_deg": 30.0, "alpha0_deg": 60.0,
                 "grain_diameter": 1.0e-3, "g2": 0, "quadrature": [8, 4, 4]}

#: the hand-calibrated trapdoor sand of issue 13 (sessions 17–21): the sand of the study tables of
#: docs/trapdoor.md made before session 22 (with ``"iso_strain_step": 2e-6`` for their numerics)
SAND_H3D_V1 = {**SAND_H3D_SPEC, "kn": 7.0e3, "kt": 3.5e3,
               "critical_state": {"void_ratio": 0.70, "e_gamma": 0.80, "lambda_c": 0.07, "xi": 1.0,
                                  "phi_cs_deg": 32.0, "n_b": 5.0, "n_d": 6.0, "a_d": 1.0}}

#: the trapdoor sand of every preset: ``mesosph calibrate examples/calibrate_sand_properties.toml``
#: (Bolton's φ_max and ψ_max at 1–10 kPa and a dense and a loose sample; docs/calibration.md), its
#: fitted values rounded to within a tenth of their standard errors (φg 30.0423 ± 0.020, φ_cs 31.9542 ±
#: 0.14, n_b 5.244 ± 0.36, n_d 12.22 ± 1.9): φ_peak 45.5 → 38.0° and ψ_peak 22.5 → 14.0° at 1 → 10 kPa
SAND_H3D = {**SAND_H3D_V1, "phi_g_deg": 30.042,
            "critical_state": {**SAND_H3D_V1["critical_state"], "phi_cs_deg": 31.95, "n_b": 5.24, "n_d": 12.2}}


def _trapdoor(name: str, dx: float, h_over_b: float = 1.0, material: dict | None = None, **scenario) -> dict:
    """A trapdoor case at spacing ``dx``: the default loading ("accel" schedule, the viscosity
    following the door) at CFL 0.3 (docs/trapdoor.md "Loading": the seed's results within the
    realisation scatter at H/B = 1 and 4; at CFL 0.4 the recovery branch comes out off)."""
    return {
        "run": {"name": name, "chunk_steps": 50},
        "output": {"snapshot_every": 0.1},
        "sph": {"dx": dx, "cfl": 0.3},
        "material": dict(material or SAND_H3D),
        "scenario": {"type": "trapdoor", "h_over_b": h_over_b, **scenario},
    }


def _footing(name: str, dx: float, phi: float = 30.0, roughness: str = "smooth", material: dict | None = None,
             **scenario) -> dict:
    """A strip footing B = 1 m on a Drucker–Prager sand matched to plane strain (Bui 2008 cone,
    ψ = 0: associated flow, Martin's assumption, is dynamically unstable at this spacing, see
    docs/footing.md), quasi-2D half model."""
    soil = material or {"type": "drucker_prager", "density": 1600.0, "young": 20e6, "poisson": 0.3, "phi_deg": phi,
                        "cohesion": 0.0, "psi_deg": 0.0}
    return {
        "run": {"name": name, "chunk_steps": 50},
        "output": {"snapshot_every": 0.1},
        "sph": {"dx": dx},
        "material": dict(soil),
        "scenario": {"type": "footing", "roughness": roughness, **scenario},
    }


PRESETS: dict[str, dict] = {
    # The README's main job: a coarse quasi-2D trapdoor, H/B = 1, the default loading.
    "quick": _trapdoor("trapdoor-quick", 0.015, 1.0, slab_layers=4),
    # the same with the Drucker–Prager continuum at φ = 35° (the comparison of docs/trapdoor.md)
    "quick-dp": _trapdoor("trapdoor-quick-dp", 0.015, 1.0, material=_SAND_DP, slab_layers=4),
    # The seed's particle-count study for H/B = 1 (full 3D box 700 × 300 mm):
    # PN11550 (s = 14 mm), PN18850 (11.9 mm), PN27202 (10.5 mm), PN46240 (8.8 mm).
    "seed-pn11550": _trapdoor("trapdoor-pn11550", 0.014),
    "seed-pn18850": _trapdoor("trapdoor-pn18850", 0.0119),
    "seed-pn27202": _trapdoor("trapdoor-pn27202", 0.0105),
    "seed-pn46240": _trapdoor("trapdoor-pn46240", 0.0088),
    # the quasi-2D slab (4 spacings, periodic in y) at the seed's spacing and door speed: the
    # slab-against-3D comparison of docs/trapdoor.md (against seed-pn27202)
    "slab-pn27202": _trapdoor("trapdoor-pn27202-slab", 0.0105, slab_layers=4),
    # H/B = 1–4 at the production spacing s = 10.5 mm (over 100,000 particles for H/B = 4)
    "hb1": _trapdoor("trapdoor-hb1", 0.0105, 1.0),
    "hb2": _trapdoor("trapdoor-hb2", 0.0105, 2.0),
    "hb3": _trapdoor("trapdoor-hb3", 0.0105, 3.0),
    "hb4": _trapdoor("trapdoor-hb4", 0.0105, 4.0),
    # strip footings (docs/footing.md): B = 1 m, Δx = B/8, quasi-2D half model, DP φ = 30°/35°
    "footing-quick": _footing("footing-quick", 0.125, 30.0, "smooth"),
    "footing-rough": _footing("footing-rough", 0.125, 30.0, "rough"),
    "footing-35": _footing("footing-35", 0.125, 35.0, "smooth"),
    "footing-35-rough": _footing("footing-35-rough", 0.125, 35.0, "rough"),
    # retaining walls (docs/retaining_wall.md): H = 1 m, Δx = H/10, DP φ = 30°, ψ = 0, slab, the
    # scenario's smooth base; the active wall moves 1 % of H at 20 mm/s, the passive 4 % at 40 mm/s
    "wall-active": {"run": {"name": "wall-active", "chunk_steps": 50}, "output": {"snapshot_every": 0.1},
                    "sph": {"dx": 0.1}, "material": {"type": "drucker_prager", "density": 1600.0, "young": 20e6,
                                                      "poisson": 0.3, "phi_deg": 30.0, "cohesion": 0.0, "psi_deg": 0.0},
                    "scenario": {"type": "retaining_wall", "mode": "active", "movement_over_h": 0.01}},
    "wall-passive": {"run": {"name": "wall-passive", "chunk_steps": 50}, "output": {"snapshot_every": 0.1},
                     "sph": {"dx": 0.1}, "material": {"type": "drucker_prager", "density": 1600.0, "young": 20e6,
                                                       "poisson": 0.3, "phi_deg": 30.0, "cohesion": 0.0, "psi_deg": 0.0},
                     "scenario": {"type": "retaining_wall", "mode": "passive", "movement_over_h": 0.04,
                                  "speed": 0.04}},
    # Bui 2008 collapse, coarse (~1 min)
    "collapse-quick": {
        "run": {"name": "collapse-quick", "chunk_steps": 100},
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
    # The standard elastic block of docs/performance.md (what `mesosph bench` runs).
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
