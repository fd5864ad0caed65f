"""Comparison figures of a trapdoor sweep, in the style of the seed's Figs. 14 and 15.

* ``grc_by_H_over_B`` – one panel per H/B, a GRC per φg (Fig. 14);
* ``grc_by_phi_g``    – one panel per φg, a GRC per H/B;
* ``rho_min_lambda_rec_vs_phi_g`` – ρmin and λrec against φg, a line per H/B (Fig. 15b).

Runs without a ground reaction curve ``grc.csv`` (e.g. column runs) are left out with a note.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

#: where φg is looked for: sweep parameters first, then the resolved case
PHI_KEYS = ("material.phi_g_deg", "material.phi_deg", "scenario.phi_g_deg")
HB_KEYS = ("scenario.h_over_b", "scenario.H_over_B")


def _lookup(params: dict, case: dict, keys) -> float | None:
    for k in keys:
        if k in params:
            return float(params[k])
    for k in keys:
        node = case
        for p in k.split("."):
            node = node.get(p) if isinstance(node, dict) else None
        if isinstance(node, (int, float)) and not isinstance(node, bool):
            return float(node)
    return None


def _H_over_B(params: dict, case: dict, summary: dict) -> float | None:
    """H/B from a sweep parameter, the case, or the geometry in summary.json (top level or nested)."""
    v = _lookup(params, case, HB_KEYS)
    if v is None:
        for g in (summary, summary.get("geometry")):
            if isinstance(g, dict) and g.get("B") and g.get("H"):
                v = float(g["H"]) / float(g["B"])
                break
    return None if v is None else round(v, 6)


def trapdoor_curves(sweep, out: Path, rows: list[dict]) -> tuple[list[dict], list[str]]:
    """Finished runs with a GRC: ``{name, H_over_B, phi_g, Delta, rho, rho_min, lambda_rec}``."""
    import json

    from ..post.rundir import RunFolderError, read_grc

    curves, missing = [], []
    for run, row in zip(sweep.runs, rows):
        if row["status"] != "done":
            continue
        folder = Path(out) / run.name
        try:
            grc = read_grc(folder / "grc.csv")
            summary = json.loads((folder / "summary.json").read_text())
        except (RunFolderError, OSError, ValueError):
            missing.append(run.name)
            continue
        curves.append({"name": run.name, "H_over_B": _H_over_B(run.params, run.case, summary),
                       "phi_g": _lookup(run.params, run.case, PHI_KEYS), "Delta": grc["Delta"], "rho": grc["rho"],
                       "rho_min": _num(row.get("rho_min")), "lambda_rec": _num(row.get("lambda_rec"))})
    return curves, missing


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _label(v: float | None, what: str) -> str:
    return f"{what} = ?" if v is None else f"{what} = {v:g}" + ("°" if what == "φg" else "")


def plot_grc_groups(curves: list[dict], group: str, within: str):
    """GRC panels, one per value of ``group``, a curve per value of ``within``."""
    from ..post.figstyle import new_figure, styled
    from ..post.grc import stage_two

    @styled
    def draw():
        names = {"H_over_B": "H/B", "phi_g": "φg"}
        groups = sorted({c[group] for c in curves}, key=lambda v: (v is None, v or 0))
        n = len(groups)
        cols = min(n, 4)
        rows = math.ceil(n / cols)
        fig = new_figure(3.0 * cols, 2.6 * rows)
        axes = fig.subplots(rows, cols, squeeze=False, sharex=True, sharey=True).ravel()
        inner = sorted({c[within] for c in curves}, key=lambda v: (v is None, v or 0))
        from matplotlib import colormaps

        cmap = colormaps["viridis"]
        colour = {v: cmap(i / max(1, len(inner) - 1) * 0.9) for i, v in enumerate(inner)}
        for ax, g in zip(axes, groups):
            for c in sorted((c for c in curves if c[group] == g), key=lambda c: (c[within] is None, c[within] or 0)):
                d, r = stage_two(c["Delta"], c["rho"])
                ax.plot(100 * d, r, color=colour[c[within]], lw=1.1, label=_label(c[within], names[within]))
            ax.set_title(f"({chr(97 + list(groups).index(g))}) {_label(g, names[group])}")
            ax.set_xlim(left=0.0)
            ax.set_ylim(bottom=0.0)
            ax.legend(loc="upper right")
        for ax in axes[n:]:
            ax.set_visible(False)
        fig.supxlabel("normalized door displacement Δ = δz/B (%)", fontsize=9)
        fig.supylabel("arching ratio ρ (–)", fontsize=9)
        return fig

    return draw()


def plot_rho_min_lambda(curves: list[dict]):
    """ρmin and λrec against φg, one line per H/B (Fig. 15b and the ρmin trend of Fig. 14)."""
    from ..post.figstyle import new_figure, styled

    @styled
    def draw():
        fig = new_figure(7.0, 3.0)
        a, b = fig.subplots(1, 2)
        for hb in sorted({c["H_over_B"] for c in curves}, key=lambda v: (v is None, v or 0)):
            cs = sorted((c for c in curves if c["H_over_B"] == hb), key=lambda c: c["phi_g"])
            phi = np.array([c["phi_g"] for c in cs], float)
            a.plot(phi, [c["rho_min"] for c in cs], "o-", ms=4, label=_label(hb, "H/B"))
            b.plot(phi, [c["lambda_rec"] for c in cs], "s-", ms=4, label=_label(hb, "H/B"))
        a.set_ylabel("minimum arching ratio ρmin (–)")
        b.set_ylabel("load recovery index λrec (–)")
        for ax in (a, b):
            ax.set_xlabel("grain friction angle φg (°)")
            ax.legend()
        return fig

    return draw()


def sweep_figures(sweep, out: Path, rows: list[dict]) -> tuple[list[Path], list[str]]:
    """Write the comparison figures into ``out/figures``; returns (paths, notes)."""
    from ..post.figstyle import save_figure

    curves, missing = trapdoor_curves(sweep, out, rows)
    notes = []
    if missing and not curves:
        note = (f"figures skipped: no finished run has trapdoor results (grc.csv with Delta and rho); "
                f"{len(missing)} run(s) without them")
        return [], [note]
    if not curves:
        return [], ["figures skipped: no finished runs yet"]
    if missing:
        notes.append(f"figures leave out {len(missing)} run(s) without trapdoor results: {', '.join(missing)}")
    figdir = Path(out) / "figures"
    paths = []
    for name, fig in (("grc_by_H_over_B", plot_grc_groups(curves, "H_over_B", "phi_g")),
                      ("grc_by_phi_g", plot_grc_groups(curves, "phi_g", "H_over_B"))):
        paths.append(save_figure(fig, figdir, name)["png"])
    if all(c["phi_g"] is not None for c in curves):
        paths.append(save_figure(plot_rho_min_lambda(curves), figdir, "rho_min_lambda_rec_vs_phi_g")["png"])
    else:
        notes.append("ρmin/λrec against φg skipped: φg not found (sweep parameter or material.phi_g_deg)")
    return paths, notes
