"""The rigid and the FE door on the same bed (issue 13 §3): the largest and the mean difference of
their GRCs over the stroke, filtered over the runs' window (docs/trapdoor.md "Characteristic
states") and raw, on the rigid run's Δ samples.

    python validation/door_rigid_vs_fe.py RIGID_RUN FE_RUN [--also RIGID_RUN2 ...]

``--also``: further runs of the same bed (a rigid door with a perturbed ramp): the FE run is
compared with each, and the rigid runs with one another (the run-to-run floor).

The FE run: the quick preset with the FE steel door,
    python -c "import mesosph; mesosph.run_case(mesosph.preset('quick', {'scenario': {'door': 'fe'}}), 'runs/quick-fe')"
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from mesosph.post.grc import running_median, stage_two
from mesosph.post.options import PostOptions, for_run
from mesosph.post.rundir import load_run


def differences(rigid: Path, fe: Path, start: float = 0.0) -> dict:
    """max and mean |ρ_FE − ρ_rigid| for Δ ≥ ``start``, filtered and raw."""
    out = {}
    runs = [load_run(p) for p in (rigid, fe)]
    w = for_run(PostOptions(), runs[0].summary).grc_filter_window
    (d0, r0), (d1, r1) = (stage_two(r.grc["Delta"], r.grc["rho"]) for r in runs)
    end = min(d0[-1], d1[-1])
    sel = (d0 >= start) & (d0 <= end)
    for name, f0, f1 in (("filtered", running_median(d0, r0, w), running_median(d1, r1, w)), ("raw", r0, r1)):
        diff = np.abs(np.interp(d0[sel], d1, f1) - f0[sel])
        i = int(np.argmax(diff))
        out[name] = {"max": float(diff[i]), "Delta_at_max": float(d0[sel][i]), "mean": float(diff.mean())}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rigid", type=Path)
    ap.add_argument("fe", type=Path)
    ap.add_argument("--also", type=Path, nargs="*", default=[], help="more rigid runs of the same bed")
    a = ap.parse_args()
    pairs = [(a.rigid, a.fe)] + [(r, a.fe) for r in a.also] + [(a.rigid, r) for r in a.also]
    for r0, r1 in pairs:
        print(f"{r0.name} vs {r1.name}")
        for start in (0.0, 0.005):
            for name, v in differences(r0, r1, start).items():
                print(f"  Δ ≥ {100 * start:.1f} %, {name}: max |Δρ| = {v['max']:.3f} at Δ = {100 * v['Delta_at_max']:.2f} %, "
                      f"mean {v['mean']:.4f}")


if __name__ == "__main__":
    main()
