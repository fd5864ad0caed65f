"""The generated tables of docs/performance.md: the 3D-H update against another build, the f32
state experiment, a trapdoor step and the block against another install, the PySPH peer, the
loading ensembles and whole runs. Registered in ``result_tables.TABLES``."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from results_md import MISSING, duration, fixed, md_table, percent, provenance_line, readable, sci  # noqa: E402

BENCH_H3D = "bench_h3d.json"
H3D_F32 = "h3d_f32_state.json"
BENCH_COMPARE = "bench_compare.json"
BENCH_PEER = "bench_peer.json"
LOADING = ("loading/quick.json", "loading/quick-hb4.json", "loading/quick-box.json")
WHOLE_RUNS = "whole_runs.json"
#: the study's full-box points at φg = 20°: the default loading (study-default/) against the pinned one (study/)
STUDY_BOX = "study_box.json"

_VARIANT = {"update_20k_particles_8x4x4": "the spec's model", "update_20k_particles_8x4x4_critical_state": "with its critical state (the presets' sand)"}


def bench_h3d(data: dict) -> str:
    """Criterion medians of this build's 3D-H update and of the other one's, and their ratio."""
    rows = []
    for name, v in data["variants"].items():
        rows.append((_VARIANT.get(name, name), f"{1e3 * v['this_s']:.2f} ms", f"{1e3 * v['other_s']:.2f} ms",
                     f"{v['ratio']:.2f}×", sci(v["this_frame_updates_per_s"]), sci(v["other_frame_updates_per_s"]),
                     sci(v["this_1000_points_frame_updates_per_s"])))
    head = ("3D-H update", "this build", f"git {data['other']['git_hash']}", "speed-up", "frame-updates/s",
            f"frame-updates/s (git {data['other']['git_hash']})", "frame-updates/s, 1,000 points")
    if data.get("statistic") == "fastest of the rounds":
        med = ", ".join(f"{v['median_ratio']:.2f}×" for v in data["variants"].values())
        note = (f"Each build's fastest of {data['rounds']} alternating rounds (criterion medians; timing noise only "
                f"adds time); the ratios of the rounds' medians: {med}.")
    else:
        note = f"Medians of {data['rounds']} alternating rounds."
    return (md_table(head, rows) + f"\n{note}\n\n"
            + provenance_line(data, f"docs/results/{BENCH_H3D}", "python validation/bench_h3d_ratio.py --other OTHER"))


def h3d_f32(data: dict) -> str:
    """The sand's triaxial curves with the state stored in f32, plainly and as offsets, against f64."""
    rows = [(readable(r["p0_kPa"]), r["encoding"], sci(100.0 * r["max_rel_diff_q_over_p"]), sci(r["max_abs_diff_eps_vol"]),
             fixed(r["peak_f64_deg"], 2), fixed(r["peak_f32_deg"], 2)) for r in data["rows"]]
    head = ("p0 (kPa)", "f32 state", "largest difference of q/p (%)", "largest difference of εv", "φ peak, f64 (°)", "φ peak, f32 (°)")
    return md_table(head, rows) + "\n" + provenance_line(data, f"docs/results/{H3D_F32}", data["provenance"]["command"])


_FIGURE = {"block": "elastic block, a step", "trapdoor": "a step of `seed-pn27202`", "h3d_spec": "3D-H update, the spec's model",
           "h3d_critical_state": "3D-H update, critical state"}


def bench_compare(data: dict) -> str:
    """This install against another one, medians of alternating rounds."""
    rows, absent = [], []
    for k, r in data.items():
        if k == "provenance":
            continue
        if r.get("other") is None:
            absent.append(_FIGURE.get(k, k))
            continue
        unit = r["unit"].replace("_per_s", "/s").replace("_", "-")
        ratio = MISSING if r.get("ratio") is None else f"{r['ratio']:.2f}×"
        rows.append((_FIGURE.get(k, k), sci(r["this"], 3), sci(r["other"], 3), unit, ratio))
    o = data["provenance"].get("other") or {}
    other = f"mesosph built from git {o['git_hash']}" if o.get("git_hash") else "another install"
    return (md_table(("figure", "this install", "the other install", "unit", "this / other"), rows)
            + f"\nThe other install: {other}"
            + (f" (it cannot measure: {', '.join(absent)})" if absent else "") + ".\n\n"
            + provenance_line(data, f"docs/results/{BENCH_COMPARE}", "mesosph bench compare --against OTHER --out FILE"))


def bench_peer(data: dict) -> str:
    """mesosph's block on 1 and 2 threads and PySPH's on 2 OpenMP threads, the same invocation."""
    rows = [(f"mesosph, {data[t]['threads']} thread{'s' if data[t]['threads'] > 1 else ''}", f"{data[t]['n_particles']:,}",
             sci(data[t]["particle_steps_per_s"], 3)) for t in ("1", "2") if t in data]
    best = max(data[t]["particle_steps_per_s"] for t in ("1", "2") if t in data)
    if data.get("pysph"):
        rows.append(("PySPH 2 OpenMP threads", rows[-1][1], sci(data["pysph"], 3)))
        ratio = f"mesosph on 2 threads is {best / data['pysph']:.1f}× PySPH's throughput.\n\n"
    else:
        ratio = "The peer script failed in this invocation.\n\n"
    return (md_table(("code", "particles", "particle-steps/s"), rows) + "\n" + ratio
            + provenance_line(data, f"docs/results/{BENCH_PEER}", "mesosph bench block --threads 1 2 --peer SCRIPT --out FILE"))


def _ms(v, decimals: int = 3) -> str:
    m, s = v if isinstance(v, list) else (v, None)
    if m is None:
        return MISSING
    return fixed(m, decimals) + ("" if s is None else f" ± {fixed(s, decimals)}")


def _loading_rows(data: dict) -> list[tuple]:
    rows = []
    for name, L in data["loadings"].items():
        se = "" if L["se_of_diff_at_max"] is None else f" ± {fixed(L['se_of_diff_at_max'], 3)}"
        worst = MISSING if name == "seed" else f"{fixed(L['max_abs_mean_diff'], 3)}{se} at {fixed(100 * L['Delta_at_max_diff'], 1)} %"
        share = MISSING if name == "seed" else f"{percent(L.get('share_within_0p01'), 0)} %"
        s2 = L.get("share_within_0p01_or_2se")
        share2 = MISSING if name == "seed" or s2 is None else f"{percent(s2, 0)} %"
        rows.append((f"`{name}`", len(L["members"]), worst, share, share2, _ms(L["rho_min"]), _ms([100 * x if x is not None else None for x in L["Delta_at_min"]], 2),
                     _ms(L["rho_20"]), _ms(L["lambda_rec"], 2), _ms([100 * x if x is not None else None for x in L["quasi_static_index"]], 1),
                     f"{round(L['n_steps'][0]):,}"))
    return rows


def loading(*files: dict) -> str:
    """The ensembles of each bed: every loading against the seed's constant speed."""
    head = ("loading", "members", "largest |Δρ̄| (Δ ≥ 0.5 %)", "share within 0.01", "within max(0.01, 2 SE)", "ρmin", "Δ at ρmin (%)", "ρ(20 %)", "λrec",
            "quasi-static index (%)", "steps")
    out = []
    for name, data in zip(LOADING, files):
        out.append(f"**{data.get('bed', name)}**\n")
        out.append(md_table(head, _loading_rows(data)))
        out.append(provenance_line(data, f"docs/results/{name}", "python validation/loading_study.py compare ... --json FILE"))
    return "\n".join(out)


def whole_runs(data: dict) -> str:
    """Particles, steps, wall time and throughput of whole runs with the default loading; the
    repetitions of a case (``case``) as their median wall time and range."""
    groups: dict[str, list] = {}
    for r in data["runs"]:
        groups.setdefault(r["case"], []).append(r)
    rows = []
    for runs in groups.values():
        by_time = sorted(runs, key=lambda r: r["wall_time_s"])
        r = by_time[(len(by_time) - 1) // 2]  # the median run (the lower one of an even count)
        wall = duration(r["wall_time_s"])
        if len(runs) > 1:
            wall += f" (median of {len(runs)}: {duration(by_time[0]['wall_time_s'])} – {duration(by_time[-1]['wall_time_s'])})"
        rows.append((f"`{runs[0]['name']}`", f"{r['n_particles']:,}", f"{r['n_steps']:,}", r["threads"], wall,
                     sci(r["particle_steps_per_s"], 3), fixed(100 * r["quasi_static_index"], 1) if r.get("quasi_static_index") is not None else MISSING))
    return (md_table(("run", "particles", "steps", "threads", "wall time", "particle-steps/s", "quasi-static index (%)"), rows)
            + "\n" + provenance_line(data, f"docs/results/{WHOLE_RUNS}", "python validation/whole_runs.py RUN ..."))


def study_box(data: dict) -> str:
    """The study's four full-box points at φg = 20°: the default loading against the study's
    pinned one (`"fast"` at CFL 0.4), run for run, and their wall times on one thread."""
    pairs = (("n_steps", lambda v: f"{v:,}"), ("wall_time_s", duration), ("quasi_static_index", lambda v: fixed(100 * v, 1)),
             ("rho_min", lambda v: fixed(v, 3)), ("rho_final", lambda v: fixed(v, 3)), ("lambda_rec", lambda v: fixed(v, 2)))
    rows = [(r["h_over_b"], f"{r['default']['n_particles']:,}", *(f"{fmt(r['default'][k])} / {fmt(r['pinned'][k])}" for k, fmt in pairs))
            for r in data["rows"]]
    head = ("H/B", "particles", "steps (default / pinned)", "wall time, 1 thread", "quasi-static index (%)", "ρmin", "ρ(20 %)", "λrec")
    chains = " and ".join(" + ".join(f"H/B = {k}" for k in c) for c in data["chains"])
    return (md_table(head, rows) + f"\nWith the default loading the four take {duration(data['total_wall_time_s'])} of single-thread "
            + f"wall time together; as two single-thread chains on the two cores ({chains}), {duration(data['chains_wall_time_s'])}.\n\n"
            + provenance_line(data, f"docs/results/{STUDY_BOX}", "python validation/study_box.py"))


TABLES = {
    "bench-h3d": (bench_h3d, [BENCH_H3D]),
    "h3d-f32": (h3d_f32, [H3D_F32]),
    "bench-compare": (bench_compare, [BENCH_COMPARE]),
    "bench-peer": (bench_peer, [BENCH_PEER]),
    "loading": (loading, list(LOADING)),
    "whole-runs": (whole_runs, [WHOLE_RUNS]),
    "study-box": (study_box, [STUDY_BOX]),
}
