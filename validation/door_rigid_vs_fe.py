"""The rigid and the FE door on the same bed (issue 13 §3): how far their GRCs differ over the
stroke, filtered over the runs' window (docs/trapdoor.md "Characteristic states") and raw, on the
first rigid run's Δ samples.

    python validation/door_rigid_vs_fe.py --rigid RUN [RUN ...] --fe RUN [RUN ...] [--fig FIG] [--labels A B]

(``--labels``: any two ensembles of one bed, e.g. two sands: ``--rigid`` is the first, ``--fe``
the second.)

RUN: a run folder, or an archived run of docs/results by its stem (``docs/results/quick``): the
study's six runs, without their folders,
    python validation/door_rigid_vs_fe.py --rigid docs/results/quick docs/results/quick-ramp docs/results/quick-ramp2 \
        --fe docs/results/quick-fe docs/results/quick-fe-ramp docs/results/quick-fe-ramp2

Each group is an ensemble of realisations of the same bed: the quick preset with door ramps of
10.00, 10.01 and 10.02 ms, or on lattices jittered by 10⁻⁴ Δx (``[realisation]``, seeds 1–3;
``docs/results/quick-j1`` ..., ``quick-fe-j1`` ...), both in `validation/trapdoor_study.sh`. Printed: every FE run against every
rigid run; the rigid runs against one another and the FE runs against one another (the
run-to-run floor: two realisations that differ by a 0.1 % longer ramp drift apart where the
loosened prism collapses in discrete events); and the ensemble means of the filtered curves
against each other, with the standard error of that difference from the spread of the members.

The FE run: the quick preset with the FE steel door,
    python -c "import mesosph; mesosph.run_case(mesosph.preset('quick', {'scenario': {'door': 'fe'}}), 'runs/quick-fe')"
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np

from mesosph.post.grc import running_median, stage_two
from mesosph.post.options import PostOptions, for_run
from mesosph.post.rundir import load_run

from archive_runs import load_archived

#: the ranges of Δ compared: the whole stroke, the door's start (before the filter window has
#: filled: Δ < w/2) and the rest
RANGES = ((0.0, np.inf, "whole stroke"), (0.0, 0.005, "Δ < 0.5 %"), (0.005, np.inf, "Δ ≥ 0.5 %"))


def _summary_and_grc(p: Path) -> tuple[dict, dict]:
    """A run folder, or an archived run (``docs/results/NAME``, validation/archive_runs.py)."""
    if p.is_dir():
        r = load_run(p)
        return r.summary, r.grc
    return load_archived(p)


def curves(runs: list[Path]) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(Δ, raw ρ, filtered ρ) of stage II of each run, filtered over the first run's window."""
    loaded = [_summary_and_grc(p) for p in runs]
    w = for_run(PostOptions(), loaded[0][0]).grc_filter_window
    out = []
    for _, grc in loaded:
        d, rho = stage_two(grc["Delta"], grc["rho"])
        out.append((d, rho, running_median(d, rho, w)))
    return out


def _stats(diff: np.ndarray, d: np.ndarray) -> dict:
    i = int(np.argmax(diff))
    return {"max": float(diff[i]), "Delta_at_max": float(d[i]), "mean": float(diff.mean())}


def _window(grid: np.ndarray, start: float, stop: float, ends) -> np.ndarray:
    """The samples of ``grid`` in [start, stop) that every curve reaches."""
    end = min(min(ends), grid[-1])
    return grid[(grid >= start) & (grid < stop) & (grid <= end)]


def _on_grid(group, g: np.ndarray, k: int) -> np.ndarray:
    """Column ``k`` of every curve of ``group`` (1 raw, 2 filtered) on the samples ``g``: runs × samples."""
    return np.array([np.interp(g, c[0], c[k]) for c in group])


def differences(a, b, grid: np.ndarray, start: float, stop: float = np.inf) -> dict:
    """max and mean |ρ_b − ρ_a| on ``grid`` for start ≤ Δ < stop, filtered and raw (curves of `curves`)."""
    g = _window(grid, start, stop, (a[0][-1], b[0][-1]))
    return {name: _stats(np.abs(np.interp(g, b[0], b[k]) - np.interp(g, a[0], a[k])), g)
            for name, k in (("filtered", 2), ("raw", 1))}


def ensemble_difference(rigid, fe, grid: np.ndarray, start: float, stop: float = np.inf) -> dict:
    """|mean FE − mean rigid| of the filtered curves on ``grid`` (start ≤ Δ < stop), with the
    standard error of the difference of the two means at the Δ of its maximum (from the groups
    of two or more runs: a single run adds no spread of its own)."""
    g = _window(grid, start, stop, [c[0][-1] for c in rigid + fe])
    m = [_on_grid(group, g, 2) for group in (rigid, fe)]
    diff = np.abs(m[1].mean(axis=0) - m[0].mean(axis=0))
    out = _stats(diff, g)
    i = int(np.argmax(diff))
    var = sum(x[:, i].var(ddof=1) / len(x) for x in m if len(x) > 1) if any(len(x) > 1 for x in m) else np.nan
    out["stderr_at_max"] = float(np.sqrt(var))
    return out


def _print(label: str, stats: dict) -> None:
    for name, v in stats.items():
        print(f"  {label}, {name}: max |Δρ| = {v['max']:.3f} at Δ = {100 * v['Delta_at_max'] + 0.0:.2f} %, mean {v['mean']:.4f}")


def figure(rigid, fe, path: Path, labels: tuple[str, str] = ("rigid door", "FE door")) -> None:
    """Every run's filtered GRC (thin) and each door's ensemble mean (thick), over the stroke
    and over its first 2 %."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = _window(rigid[0][0], 0.0, np.inf, [c[0][-1] for c in rigid + fe])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    for ax, xmax in zip(axes, (g[-1], 0.02)):
        for group, colour, label in ((rigid, "C0", labels[0]), (fe, "C3", labels[1])):
            ys = _on_grid(group, g, 2)
            for y in ys:
                ax.plot(100 * g, y, color=colour, lw=0.6, alpha=0.45)
            ax.plot(100 * g, ys.mean(axis=0), color=colour, lw=2.0, label=f"{label}: mean of {len(group)}")
            if xmax < g[-1]:  # the start: the raw mean too (the filter is one-sided before Δ = w/2)
                raw = _on_grid(group, g, 1).mean(axis=0)
                ax.plot(100 * g, raw, color=colour, lw=0.9, ls="--", label=f"{label}: raw mean")
                ax.set_ylim(0.0, 1.05)
        ax.set_xlim(0, 100 * xmax)
        ax.set_xlabel("Δ = δ/B (%)")
        ax.set_ylabel("ρ = p/γH (filtered)")
        ax.grid(alpha=0.3)
    axes[0].legend()
    axes[1].legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path.with_suffix(".png"), dpi=150)
    fig.savefig(path.with_suffix(".pdf"))
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rigid", type=Path, nargs="+", required=True, help="runs of the bed with the rigid door")
    ap.add_argument("--fe", type=Path, nargs="+", required=True, help="runs of the bed with the FE door")
    ap.add_argument("--fig", type=Path, help="write the filtered curves and the two means (PNG and PDF)")
    ap.add_argument("--labels", nargs=2, default=("rigid door", "FE door"),
                    help="names of the two ensembles (any two ensembles of one bed: e.g. two sands)")
    a = ap.parse_args()
    rigid, fe = curves(a.rigid), curves(a.fe)
    if a.fig:
        figure(rigid, fe, a.fig, tuple(a.labels))
    grid = rigid[0][0]
    named = dict(zip(a.rigid + a.fe, rigid + fe))
    pairs = list(itertools.product(a.rigid, a.fe)) + list(itertools.combinations(a.rigid, 2)) \
        + list(itertools.combinations(a.fe, 2))
    for p0, p1 in pairs:
        print(f"{p0.name} vs {p1.name}")
        for start, stop, label in RANGES:
            _print(label, differences(named[p0], named[p1], grid, start, stop))
    print(f"ensemble means: {len(fe)} {a.labels[1]} against {len(rigid)} {a.labels[0]} runs (filtered)")
    for start, stop, label in RANGES:
        v = ensemble_difference(rigid, fe, grid, start, stop)
        print(f"  {label}: max |Δρ| = {v['max']:.3f} at Δ = {100 * v['Delta_at_max'] + 0.0:.2f} % "
              f"(standard error there {v['stderr_at_max']:.3f}), mean {v['mean']:.4f}")


if __name__ == "__main__":
    main()
