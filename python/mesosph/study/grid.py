"""The seed's parametric study as a list of runs of the presets' trapdoor cases.

Every run is a preset (``hb1`` … ``hb4``, or ``quick`` for the quick study) with overrides for
H/B, φg (``material.phi_g_deg``), the slab (``scenario.slab_layers``) and the spacing
(``sph.dx``) only, and the key paths the grid pins (``StudyGrid.pinned``): the sand, the rest of
the loading, stage I and the output come from the preset, whatever it says at the time. φg is
varied as ``examples/sweep_trapdoor_phig.toml`` does: only the grains' friction angle of the
presets' sand changes; its critical state follows through the network cap of φcs (CS8 of
``docs/h3d.md``), so a weak grain also has a lower φcs.

* ``seed`` — the seed's grid: quasi-2D slabs (4 spacings, periodic in y) at H/B = 1–4 ×
  φg = 5, 10, 20, 25, 30° and the full 3D box at H/B = 1–4, φg = 20° (its Figs. 10–13 and
  16–21), all at the presets' spacing s = 10.5 mm, with the door schedule "fast": 24 runs.
* ``quick`` — a coarse study to try the machinery in minutes: the ``quick`` preset's loading
  at s = 30 mm, slabs at H/B = 1, 2 × φg = 10, 30° and the box at H/B = 1, φg = 20°.
* ``full_3d=True`` runs every (H/B, φg) of the grid in the full 3D box instead of the slab.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass, field
from typing import Any

from ..config import CaseError, case_to_dict, parse_case
from ..presets import PRESETS, _merge
from ..sweep.spec import RunSpec, Sweep, SweepError, case_sha256, format_value, set_path

#: key paths of the study's own overrides (the columns of summary.csv)
KEYS = ("scenario.h_over_b", "material.phi_g_deg", "scenario.slab_layers", "sph.dx")


@dataclass(frozen=True)
class StudyGrid:
    """Slabs over ``slab_h_over_b`` × ``slab_phi_g`` and full 3D boxes over ``box_h_over_b`` ×
    ``box_phi_g``, each a run of ``preset`` (``"hb"``: the preset ``hb<H/B>``, ``hb1`` with an
    H/B override for other depths), at spacing ``dx`` (None: the preset's)."""

    name: str
    slab_h_over_b: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0)
    slab_phi_g: tuple[float, ...] = (5.0, 10.0, 20.0, 25.0, 30.0)
    box_h_over_b: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0)
    box_phi_g: tuple[float, ...] = (20.0,)
    preset: str = "hb"
    dx: float | None = None
    slab_layers: int = 4
    #: (key path, value) set in every run over the preset; the seed grid pins the door's schedule
    #: "fast" at CFL 0.4, the loading its committed extracts (docs/results/study) were made with
    pinned: tuple[tuple[str, Any], ...] = ()

    def base_preset(self, h_over_b: float) -> str:
        if self.preset != "hb":
            return self.preset
        name = f"hb{int(h_over_b)}" if float(h_over_b).is_integer() else "hb1"
        return name if name in PRESETS else "hb1"

    def full_3d(self) -> "StudyGrid":
        """The same grid with every slab run in the full 3D box."""
        from dataclasses import replace

        hb = tuple(dict.fromkeys(self.slab_h_over_b + self.box_h_over_b))
        phi = tuple(sorted(set(self.slab_phi_g + self.box_phi_g)))
        return replace(self, name=self.name + "-3d", slab_h_over_b=(), slab_phi_g=(), box_h_over_b=hb, box_phi_g=phi)

    def points(self) -> list[tuple[str, float, float]]:
        """(bed, H/B, φg) of every run: ``slab`` or ``box``."""
        out = [("slab", hb, phi) for hb in self.slab_h_over_b for phi in self.slab_phi_g]
        return out + [("box", hb, phi) for hb in self.box_h_over_b for phi in self.box_phi_g]


SEED = StudyGrid("seed", pinned=(("scenario.door_schedule", "fast"), ("sph.cfl", 0.4)))
QUICK = StudyGrid("quick", slab_h_over_b=(1.0, 2.0), slab_phi_g=(10.0, 30.0), box_h_over_b=(1.0,), box_phi_g=(20.0,),
                  preset="quick", dx=0.03)
GRIDS = {"seed": SEED, "quick": QUICK}


@dataclass(frozen=True)
class Study:
    """A study: its grid, its runs (a :class:`~mesosph.sweep.Sweep`) and the extra overrides."""

    grid: StudyGrid
    sweep: Sweep
    overrides: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.grid.name

    def describe(self) -> dict:
        """What ``study.json`` records: the grid, the overrides and every run with its hash."""
        return {"study": self.name, "grid": asdict(self.grid), "overrides": self.overrides,
                "runs": [{"name": r.name, "params": r.params, "case_sha256": r.sha256} for r in self.sweep.runs]}


def run_name(bed: str, h_over_b: float, phi_g: float) -> str:
    return f"{bed}-hb{format_value(h_over_b)}-phig{format_value(phi_g)}"


def seed_study(grid: str | StudyGrid = "seed", full_3d: bool = False, overrides: dict[str, Any] | None = None) -> Study:
    """The runs of a study, every case validated (a :class:`SweepError` lists the invalid ones).

    ``grid``: ``"seed"``, ``"quick"`` or a :class:`StudyGrid`; ``overrides``: extra key paths set
    in every run (e.g. ``{"scenario.stroke_over_b": 0.05}`` to try the machinery on a short
    stroke; the study itself needs none).
    """
    if isinstance(grid, str):
        if grid not in GRIDS:
            raise SweepError(f"study: unknown study '{grid}'; known: {', '.join(GRIDS)}")
        grid = GRIDS[grid]
    if full_3d:
        grid = grid.full_3d()
    overrides = dict(overrides or {})
    bad = sorted(set(overrides) & set(KEYS))
    if bad:
        raise SweepError(f"{', '.join(bad)}: set by the study's grid; choose another grid instead of overriding")
    runs, errors = [], []
    for bed, hb, phi in grid.points():
        name = run_name(bed, hb, phi)
        params = {"scenario.h_over_b": hb, "material.phi_g_deg": phi,
                  "scenario.slab_layers": grid.slab_layers if bed == "slab" else None}
        if grid.dx is not None:
            params["sph.dx"] = grid.dx
        case = copy.deepcopy(PRESETS[grid.base_preset(hb)])
        _merge(case, {"run": {"name": name}})
        try:
            for k, v in [*grid.pinned, *params.items(), *overrides.items()]:
                set_path(case, k, v)
            resolved = case_to_dict(parse_case(case))
        except CaseError as e:
            errors.append(f"run '{name}':\n  " + str(e).replace("\n", "\n  "))
            continue
        runs.append(RunSpec(name, {**params, **overrides}, resolved, case_sha256(resolved)))
    if errors:
        raise SweepError(f"{len(errors)} of {len(grid.points())} runs of the study are invalid; nothing was run:\n"
                         + "\n".join(errors))
    return Study(grid, Sweep(runs, [*KEYS, *overrides]), overrides)
