"""Ensembles of trapdoor runs under different door loadings, against the seed's constant speed.

The door's default schedule (``scenario.door_schedule = "fast"``) is chosen here: every loading
runs on the same realisations (lattices jittered by 10⁻⁴ Δx, seeds 1…n, ``[realisation]``), and
each ensemble's mean ground reaction curve is compared with that of the seed's constant speed
(``"seed"``): the largest difference of the means for Δ ≥ 0.5 %, its standard error from the
members' scatter, and ρmin, Δ at ρmin, ρ(20 %), λrec, the quasi-static index, steps and wall
time (mean ± standard deviation over the realisations).

    python validation/loading_study.py run PRESET --out DIR [--seeds 4] [--loadings seed fast ...]
                                          [--set KEY=VALUE ...] [--workers 2]
    python validation/loading_study.py compare DIR [DIR ...] [--json OUT.json] [--fig OUT.png]

``run`` is a sweep (``mesosph.sweep``: resumable, one run folder per loading × seed);
``compare`` reads the run folders (or, with ``--json`` of an earlier compare, nothing else is
needed to print the table again: ``compare OUT.json``). The compare JSON is what
docs/trapdoor.md "Loading" and docs/performance.md show (``make docs-loading``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

#: the loadings compared: name → overrides by key path
LOADINGS = {
    "seed": {"scenario.door_schedule": "seed", "sph.cfl": 0.2, "scenario.viscosity_follows_door": False},
    "x2": {"scenario.door_schedule": [[0.0, 2.0]], "sph.cfl": 0.2, "scenario.viscosity_follows_door": False},
    "x4": {"scenario.door_schedule": [[0.0, 4.0]], "sph.cfl": 0.2, "scenario.viscosity_follows_door": False},
    # 2× to Δ 2 %, then to 5× at Δ 8 % (the default schedule of 0.1.0)
    "f2-8": {"scenario.door_schedule": [[0.0, 2.0], [0.02, 2.0], [0.08, 5.0]], "sph.cfl": 0.2, "scenario.viscosity_follows_door": False},
    "f8": {"scenario.door_schedule": [[0.0, 2.0], [0.02, 2.0], [0.10, 8.0]], "sph.cfl": 0.2, "scenario.viscosity_follows_door": False},
    # the same with a 1.5 times longer time step (CFL 0.3 instead of 0.2)
    "f2-8-cfl3": {"scenario.door_schedule": [[0.0, 2.0], [0.02, 2.0], [0.08, 5.0]], "sph.cfl": 0.3, "scenario.viscosity_follows_door": False},
    # constant speeds with the artificial viscosity α scaled by 1/speed (α·v as at the seed's speed)
    "x2-a05": {"scenario.door_schedule": [[0.0, 2.0]], "sph.artificial_viscosity.alpha": 0.05, "sph.cfl": 0.2, "scenario.viscosity_follows_door": False},
    "x4-a025": {"scenario.door_schedule": [[0.0, 4.0]], "sph.artificial_viscosity.alpha": 0.025, "sph.cfl": 0.2, "scenario.viscosity_follows_door": False},
    "seed-a05": {"scenario.door_schedule": "seed", "sph.artificial_viscosity.alpha": 0.05, "sph.cfl": 0.2, "scenario.viscosity_follows_door": False},
    # longer time steps: CFL 0.3 and 0.4 (instead of 0.2) at the seed's and at twice its speed
    "seed-cfl4": {"scenario.door_schedule": "seed", "sph.cfl": 0.4, "scenario.viscosity_follows_door": False},
    "x2-cfl3": {"scenario.door_schedule": [[0.0, 2.0]], "sph.cfl": 0.3, "scenario.viscosity_follows_door": False},
    "x2-cfl4": {"scenario.door_schedule": [[0.0, 2.0]], "sph.cfl": 0.4, "scenario.viscosity_follows_door": False},
    "x15-cfl3": {"scenario.door_schedule": [[0.0, 1.5]], "sph.cfl": 0.3, "scenario.viscosity_follows_door": False},
    # faster doors with the artificial viscosity's α scaled by 1/speed and CFL 0.4
    "x2-a05-cfl4": {"scenario.door_schedule": [[0.0, 2.0]], "sph.artificial_viscosity.alpha": 0.05, "sph.cfl": 0.4, "scenario.viscosity_follows_door": False},
    "x3-a033-cfl4": {"scenario.door_schedule": [[0.0, 3.0]], "sph.artificial_viscosity.alpha": 0.1 / 3, "sph.cfl": 0.4, "scenario.viscosity_follows_door": False},
    # schedules with the viscosity following the door (trapdoor.viscosity_follows_door) and CFL 0.4;
    # f2-5 is the presets' default ("fast", CFL 0.4 of the trapdoor presets)
    "f2-5": {"scenario.door_schedule": [[0.0, 2.0], [0.02, 2.0], [0.06, 5.0]], "sph.cfl": 0.4},
    "f1-4": {"scenario.door_schedule": [[0.0, 1.0], [0.01, 1.0], [0.04, 4.0]], "sph.cfl": 0.4},
    "x2-f-cfl4": {"scenario.door_schedule": [[0.0, 2.0]], "sph.cfl": 0.4},
    # 2× to Δ 2 %, then one constant acceleration to the end of the stroke ("accel" is a1: its
    # 5.203× from a = 0.01 g exactly, tests/test_door_accel.py): 5.2× at Δ 20 % is
    # a ≈ 0.01 g for the presets' door (B = 147 mm, 15 mm/s), 3.9× is a ≈ 0.005 g
    "a1": {"scenario.door_schedule": [[0.0, 2.0], [0.02, 2.0], [0.2, 5.2]], "sph.cfl": 0.4},
    "a05": {"scenario.door_schedule": [[0.0, 2.0], [0.02, 2.0], [0.2, 3.9]], "sph.cfl": 0.4},
    # the seed's speed through the arching (to Δ 1 %, past ρmin at ≈ 0.65 %), then one constant
    # acceleration of 0.01 g (5.08× at Δ 20 % for B = 150 mm, 15 mm/s); q0: 0.01 g from Δ = 0
    "q1": {"scenario.door_schedule": [[0.0, 1.0], [0.01, 1.0], [0.2, 5.08]], "sph.cfl": 0.4},
    "q0": {"scenario.door_schedule": [[0.0, 1.0], [0.2, 5.21]], "sph.cfl": 0.4},
    # the same at 0.005 g (3.66× at Δ 20 %)
    "q05": {"scenario.door_schedule": [[0.0, 1.0], [0.01, 1.0], [0.2, 3.66]], "sph.cfl": 0.4},
    # ... at CFL 0.3
    "q05-cfl3": {"scenario.door_schedule": [[0.0, 1.0], [0.01, 1.0], [0.2, 3.66]], "sph.cfl": 0.3},
    # ... at CFL 0.4 after stage I at the seed's CFL 0.2 (its members settle as the seed's do)
    "q05-s1c2": {"scenario.door_schedule": [[0.0, 1.0], [0.01, 1.0], [0.2, 3.66]], "sph.cfl": 0.4,
                 "scenario.equilibrium_cfl": 0.2},
}
#: Δ samples of the comparison (the first 0.5 % is the door's smooth start)
GRID = np.linspace(0.0, 0.2, 801)
FROM = 0.005


def _set(d: dict, path: str, value) -> None:
    keys = path.split(".")
    for k in keys[:-1]:
        d = d.setdefault(k, {})
    d[keys[-1]] = value


def cmd_run(a) -> int:
    from mesosph.config import case_to_dict
    from mesosph.presets import preset
    from mesosph.sweep import run_sweep
    from mesosph.sweep.spec import parse_sweep

    base = case_to_dict(preset(a.preset))
    base.setdefault("output", {})["vtu"] = False
    base["realisation"] = {"jitter_over_dx": 1e-4, "seed": 1}
    # a loading's sph.cfl applies to both stages unless it sets scenario.equilibrium_cfl itself
    base["scenario"]["equilibrium_cfl"] = None
    for kv in a.set or []:
        k, v = kv.split("=", 1)
        _set(base, k, json.loads(v))
    runs = [{"label": name, **LOADINGS[name]} for name in a.loadings]
    sweep = parse_sweep({"base": base, "runs": runs, "grid": {"realisation.seed": list(range(a.first_seed, a.first_seed + a.seeds))}})
    res = run_sweep(sweep, a.out, threads_per_run=a.threads_per_run, workers=a.workers, progress=not a.no_progress)
    bad = [k for k, r in res.records.items() if r["status"] != "done"]
    print(f"{len(res.records) - len(bad)} runs done, {len(bad)} not: {bad}")
    return 0 if not bad else 3


def _member(run: Path) -> dict | None:
    from mesosph.post.grc import running_median, stage_two
    from mesosph.post.rundir import load_run

    if not (run / "summary.json").exists():
        return None
    r = load_run(run)
    s = r.summary
    meta = json.loads((run / "meta.json").read_text()) if (run / "meta.json").exists() else {}
    d, rho = stage_two(r.grc["Delta"], r.grc["rho"])
    filt = running_median(d, rho, s.get("grc_filter_window", 0.01))
    return {"run": run.name, "curve": np.interp(GRID, d, filt, right=np.nan),
            **{k: s.get(k) for k in ("rho_min", "Delta_at_min", "rho_final", "lambda_rec", "quasi_static_index",
                                     "quasi_static", "load_transients", "n_steps", "wall_time_s", "n_particles", "threads")},
            "rho_20": float(np.interp(0.2, d, filt)),
            "made_by": f"{meta.get('mesosph_version')} (git {meta.get('git_hash')})"}


def _mean_sd(v) -> list:
    v = [x for x in v if x is not None and not (isinstance(x, float) and math.isnan(x))]
    if not v:
        return [None, None]
    a = np.asarray(v, float)
    return [float(a.mean()), float(a.std(ddof=1)) if len(a) > 1 else None]


def compare(folders: list[Path]) -> dict:
    groups: dict[str, list] = {}
    for folder in folders:
        for run in sorted(p for p in folder.iterdir() if p.is_dir()):
            m = _member(run)
            if m is not None:
                groups.setdefault(run.name.split("__")[0], []).append(m)
    if "seed" not in groups:
        raise SystemExit(f"{folders}: no finished 'seed' runs to compare against")
    ref = np.array([m["curve"] for m in groups["seed"]])
    ref_mean = ref.mean(axis=0)
    keep = GRID >= FROM
    out = {"folders": [str(f) for f in folders], "from_Delta": FROM, "loadings": {}}
    for name, ms in groups.items():
        cur = np.array([m["curve"] for m in ms])
        mean = cur.mean(axis=0)
        diff = mean - ref_mean
        ok = keep & np.isfinite(diff)
        # standard error of the difference of two ensemble means, from the members' scatter
        se = np.sqrt(cur.var(axis=0, ddof=1) / len(cur) + ref.var(axis=0, ddof=1) / len(ref)) if len(cur) > 1 and len(ref) > 1 else None
        i = int(np.nanargmax(np.where(ok, np.abs(diff), -1.0)))
        out["loadings"][name] = {
            "members": [m["run"] for m in ms],
            "max_abs_mean_diff": float(abs(diff[i])), "Delta_at_max_diff": float(GRID[i]),
            "mean_abs_mean_diff": float(np.nanmean(np.abs(diff[ok]))),
            # the share of the Δ ≥ FROM samples where the means differ by less than 0.01
            "share_within_0p01": float(np.mean(np.abs(diff[ok]) < 0.01)),
            # … or by less than two standard errors of the difference, where those exceed 0.005:
            # the share where the ensembles cannot tell the two means apart at the 0.01 level
            "share_within_0p01_or_2se": None if se is None else float(np.mean((np.abs(diff) < np.maximum(0.01, 2.0 * se))[ok])),
            "se_of_diff_at_max": None if se is None else float(se[i]),
            "member_sd_mean": float(np.nanmean(cur.std(axis=0, ddof=1)[ok])) if len(cur) > 1 else None,
            **{k: _mean_sd([m[k] for m in ms]) for k in ("rho_min", "Delta_at_min", "rho_20", "lambda_rec",
                                                         "quasi_static_index", "n_steps", "wall_time_s")},
            "quasi_static": [m["quasi_static"] for m in ms], "load_transients": [m["load_transients"] for m in ms],
            "mean_curve": [None if not math.isfinite(x) else round(float(x), 5) for x in mean[::8]],
            "overrides": LOADINGS.get(name), "made_by": sorted({m["made_by"] for m in ms}),
        }
    out["grid_every_8"] = [round(float(x), 5) for x in GRID[::8]]
    from mesosph.provenance import provenance

    made = sorted({m["made_by"] for ms in groups.values() for m in ms})
    prov = provenance("python validation/loading_study.py compare " + " ".join(f.name for f in folders), threads=1)
    # the numbers are the runs': their versions (every one that made a member), one thread each
    prov["mesosph_version"] = ", ".join(sorted({v.split(" (git ")[0] for v in made}))
    prov["git_hash"] = ", ".join(sorted({v.split(" (git ")[1].rstrip(")") for v in made}))
    out["provenance"] = prov
    return out


def _fmt(ms) -> str:
    m, s = ms
    if m is None:
        return "–"
    return f"{m:.3g}" if s is None else f"{m:.3g} ± {s:.2g}"


def print_table(res: dict) -> None:
    print(f"{', '.join(res['folders'])}: ensemble means against the seed's speed for Δ ≥ {100 * res['from_Delta']:g} %")
    cols = ("rho_min", "Delta_at_min", "rho_20", "lambda_rec", "quasi_static_index", "n_steps", "wall_time_s")
    print("loading | n | max |Δρ̄| (at Δ) ± se | " + " | ".join(cols))
    for name, L in res["loadings"].items():
        se = "" if L["se_of_diff_at_max"] is None else f" ± {L['se_of_diff_at_max']:.3f}"
        print(f"{name} | {len(L['members'])} | {L['max_abs_mean_diff']:.3f} ({100 * L['Delta_at_max_diff']:.1f} %){se} | "
              + " | ".join(_fmt(L[c]) for c in cols))


def figure(res: dict, path: Path, only: list[str] | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = np.asarray(res["grid_every_8"])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    ref = np.asarray([np.nan if v is None else v for v in res["loadings"]["seed"]["mean_curve"]])
    for name, L in res["loadings"].items():
        if only and name not in only and name != "seed":
            continue
        c = np.asarray([np.nan if v is None else v for v in L["mean_curve"]])
        ax.plot(100 * g, c, label=f"{name} ({_fmt(L['n_steps'])} steps)")
        bx.plot(100 * g, c - ref, label=name)
    ax.set(xlabel="Δ = δ/B (%)", ylabel="ensemble mean ρ (filtered)", xscale="symlog", title="ground reaction curves")
    bx.axhspan(-0.01, 0.01, color="0.9")
    bx.set(xlabel="Δ = δ/B (%)", ylabel="mean ρ − mean ρ of 'seed'", xscale="symlog", title="difference of the means")
    for a_ in (ax, bx):
        a_.legend(fontsize=8)
        a_.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=150)


def cmd_compare(a) -> int:
    ps = [Path(f) for f in a.folder]
    res = json.loads(ps[0].read_text()) if ps[0].suffix == ".json" else compare(ps)
    print_table(res)
    if a.bed:
        res["bed"] = a.bed
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1) + "\n")
    if a.fig:
        figure(res, Path(a.fig), a.plot)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("preset")
    r.add_argument("--out", required=True)
    r.add_argument("--seeds", type=int, default=4)
    r.add_argument("--first-seed", type=int, default=1, help="realisation seed of the first member")
    r.add_argument("--loadings", nargs="+", default=["seed", "f2-5"], choices=sorted(LOADINGS))
    r.add_argument("--set", nargs="*", help="KEY=JSON overrides of the base case, e.g. sph.cfl=0.3")
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--threads-per-run", type=int, default=1)
    r.add_argument("--no-progress", action="store_true")
    c = sub.add_parser("compare")
    c.add_argument("folder", nargs="+", help="loading-study folders (runs of one preset), or one compare JSON")
    c.add_argument("--json")
    c.add_argument("--plot", nargs="+", metavar="LOADING", help="the loadings drawn in --fig (default: all; 'seed' always)")
    c.add_argument("--bed", help="what the ensembles ran on, for the docs' table (e.g. 'quick: slab, H/B = 1')")
    c.add_argument("--fig")
    a = ap.parse_args(argv)
    return cmd_run(a) if a.cmd == "run" else cmd_compare(a)


if __name__ == "__main__":
    sys.exit(main())
