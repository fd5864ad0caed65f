"""The study report: one self-contained HTML page of the seed's analyses for the whole grid,
built from extracts alone (``mesosph report STUDY_DIR`` or ``mesosph report EXTRACTS_DIR``).

The page holds what made the results (sand, resolution, loading, version; once, at the top),
the run table, the table of the seed's trends with their verdicts (``trends.py``), the recovery
diagnosis (``recovery.py``) and the figures (``figures.py``). :func:`study_content` is the page's
content as data; ``docs.py`` renders the same content as the docs' result page.
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..post.figstyle import save_figure
from ..post.numfmt import fixed, readable
from ..post.states import FINAL
from . import figures as F
from .execute import STUDY_JSON, read_study_json
from .extract import Extract, ExtractError, find_extracts, load_extract
from .recovery import RecoveryRow, recovery_rows
from .trends import Trend, seed_trends


@dataclass(frozen=True)
class FigureSpec:
    name: str
    caption: str
    draw: Callable[[], object]


def extract_folder(source: str | Path) -> Path:
    """The extract folder of a study folder (``study.json``'s ``extracts``, else ``extracts/``),
    or ``source`` itself when it holds extracts."""
    source = Path(source)
    if find_extracts(source):
        return source
    info = read_study_json(source)
    for cand in (info.get("extracts"), source / "extracts"):
        if cand and find_extracts(cand):
            return Path(cand)
    raise ExtractError(f"{source}: no extracts (*.extract.json) here, in its study.json's folder or in extracts/")


def load_study(source: str | Path) -> tuple[list[Extract], dict, Path]:
    """(extracts sorted by bed, H/B and φg; the study.json beside them, if any; their folder).

    With a ``study.json`` only the extracts of its runs with their current case are used; the
    others are listed in ``info["outdated"]`` (e.g. extracts of an earlier version of a preset)."""
    folder = extract_folder(source)
    extracts = [load_extract(p) for p in find_extracts(folder)]
    info = dict(read_study_json(folder) or read_study_json(Path(source)))
    wanted = {r["name"]: r["case_sha256"] for r in info.get("runs", [])}
    if wanted:
        info["outdated"] = sorted(e.name for e in extracts if wanted.get(e.name) != e.meta.get("case_sha256"))
        extracts = [e for e in extracts if wanted.get(e.name) == e.meta.get("case_sha256")]
    extracts.sort(key=lambda e: (not e.slab, e.h_over_b, e.phi_g or 0.0))
    return extracts, info, folder


def _distinct(values) -> list:
    out = []
    for v in values:
        if v not in out:
            out.append(v)
    return out


#: scenario keys of an extract's "loading" that the page's header leaves out (the door's material and the
#: frictions, the filter); every other key — door speed, ramp, stroke, stage I, and any a later version adds
#: — is listed
NOT_LOADING = ("door_thickness", "door_element_size", "door_young", "door_poisson", "door_density", "door_fe_rigid",
               "wall_friction", "base_friction", "door_friction", "grc_filter_window", "k0")


def provenance_lines(extracts: list[Extract], info: dict) -> list[str]:
    """What made the results, once: sand, resolution, loading, version, threads, wall time."""
    sands = _distinct(e.meta["material"]["name"].split(" with ")[0] for e in extracts)
    res = _distinct((e.slab, e.meta["resolution"]["dx"], e.meta["resolution"]["slab_layers"]) for e in extracts)
    loads = _distinct(tuple((k, v) for k, v in e.meta["loading"].items() if k not in NOT_LOADING) for e in extracts)
    versions = _distinct((e.meta["provenance"].get("mesosph_version"), e.meta["provenance"].get("git_hash"))
                         for e in extracts)
    threads = _distinct(e.meta["provenance"].get("threads") for e in extracts)
    wall = sum(e.meta["provenance"].get("wall_time_s") or 0.0 for e in extracts)
    mat = extracts[0].meta["material"]["parameters"]
    cs = mat.get("critical_state") or {}
    lines = [
        f"Sand: {' and '.join(sands)} (3D-H; {', '.join(f'{k} {v}' for k, v in mat.items() if k in ('kn', 'kt', 'alpha0_deg', 'quadrature'))}"
        + (f"; critical state φcs {cs.get('phi_cs_deg')}°, n_b {cs.get('n_b')}, n_d {cs.get('n_d')}" if cs else "")
        + "), φg varied by material.phi_g_deg only.",
        "Resolution: " + "; ".join(f"{'slab of ' + str(n) + ' spacings (periodic in y)' if slab else 'full 3D box'} at "
                                   f"s = {readable(1e3 * dx)} mm" for slab, dx, n in res) + ".",
        "Loading: " + "; ".join(", ".join(f"{k} = {readable(v) if isinstance(v, float) else v}" for k, v in ld)
                                for ld in loads) + " (the presets' trapdoor cases, with the study grid's door schedule).",
        "Made by mesosph " + "; ".join(f"{v} (git {h})" for v, h in versions) + f" on {', '.join(str(t) for t in threads)} "
        f"thread(s) per run; the runs' wall times add up to {readable(wall / 3600.0)} h",
    ]
    sessions = info.get("sessions") or []
    if sessions:
        el = sum(s.get("elapsed_s") or 0.0 for s in sessions)
        lines[-1] += f", the study's {len(sessions)} session(s) to {readable(el / 3600.0)} h."
    else:
        lines[-1] += "."
    if len(sands) > 1 or len(versions) > 1 or len(loads) > 1:
        lines.append("Note: the extracts come from more than one sand, loading or version (listed above).")
    missing = [r["name"] for r in info.get("runs", []) if r["name"] not in {e.name for e in extracts}]
    if missing:
        lines.append(f"Not yet in the extracts: {len(missing)} run(s) of the study ({', '.join(missing)}).")
    if info.get("outdated"):
        lines.append(f"Left out: {len(info['outdated'])} extract(s) of an earlier case ({', '.join(info['outdated'])}).")
    return lines


RUN_COLUMNS = ("run", "bed", "H/B", "φg (°)", "particles", "wall (s)", "ρ0", "ρmin", "Δ at ρmin (%)", "ρ(20 %)",
               "λrec", "pattern (final)", "Hc/B (final)", "quasi-static", "load transients")


def _qs(summary: dict) -> str:
    v = summary.get("quasi_static")
    if v is None:
        return "—"
    if isinstance(v, dict):
        return ", ".join(f"{k}: {readable(x)}" for k, x in v.items())
    return readable(v)


def run_rows(extracts: list[Extract]) -> list[list[str]]:
    rows = []
    for e in extracts:
        m = e.meta["grc_metrics"]
        fin = e.state(FINAL)
        rows.append([e.name, F.bed(e), F.num(e.h_over_b), F.num(e.phi_g), readable(e.meta["resolution"]["n_particles"]),
                     readable(e.meta["provenance"].get("wall_time_s"), 4), fixed(m["rho0"], 3), fixed(m["rho_min"], 3),
                     fixed(100 * m["Delta_at_min"], 2) if m.get("Delta_at_min") is not None else "—",
                     fixed(e.rho_at(0.2), 3), fixed(m["lambda_rec"], 2) if m.get("lambda_rec") is not None else "—",
                     str(fin["pattern"]), readable(fin["Hc_over_B"]), _qs(e.summary), readable(bool(m["load_transients"]))])
    return rows


def figure_specs(extracts: list[Extract]) -> list[FigureSpec]:
    """The figures of the page (only those the extracts can draw)."""
    slabs = [e for e in extracts if e.slab]
    runs = F.figure_runs(extracts)
    deep_hb = max((e.h_over_b for e in extracts), default=0.0)
    deep = [e for e in extracts if e.h_over_b == deep_hb]
    desc = f"the field runs ({', '.join(e.name for e in runs)})"
    specs = [
        FigureSpec("grc_by_hb", "GRCs per H/B, a curve per φg (slabs; the seed's Fig. 14), with Terzaghi's prism "
                   "(K = 1) at each soil's critical-state angle dashed.",
                   lambda: F.grc_groups(slabs, "h_over_b", "phi_g", "Slabs: GRCs per H/B")),
        FigureSpec("grc_by_phig", "GRCs per φg, a curve per H/B (slabs), with Terzaghi's prism at φcs dashed.",
                   lambda: F.grc_groups(slabs, "phi_g", "h_over_b", "Slabs: GRCs per φg")),
        FigureSpec("grc_box_vs_slab", "The full 3D box against the slab at the same H/B and φg.",
                   lambda: F.grc_box_against_slab(extracts)),
        FigureSpec("characteristics", "ρmin, Δ at ρmin, ρ at Δ = 20 % and λrec against φg and against H/B (the "
                   "seed's Fig. 15b).", lambda: F.characteristics(extracts)),
        FigureSpec("deformation", f"Uz/δz in the mid-plane at maximum arching, load recovery and final, with the "
                   f"pattern of each state (the seed's Fig. 10): {desc}.", lambda: F.deformation(runs)),
        FigureSpec("zones", "The active (Uz/δz ≥ 0.9), disturbed and undisturbed (≤ 0.1) zones of the same maps.",
                   lambda: F.zones(runs)),
        FigureSpec("settlement_profiles", "Settlement along I–I (door centre, solid) and II–II (1.5 B off, dashed) "
                   "at the three states, the field runs.", lambda: F.settlement_profiles(runs)),
        FigureSpec("settlement_profiles_deep", f"The same for H/B = {F.num(deep_hb)}, every φg (the seed's Fig. 12).",
                   lambda: F.settlement_profiles(deep)),
        FigureSpec("esp", f"Height of the plane of equal settlement against Δ, H/B = {F.num(deep_hb)} (the seed's "
                   f"Fig. 13).", lambda: F.esp_history(deep)),
        FigureSpec("base_pressure", "Width-averaged bottom pressure along x at the three states (field runs) and the "
                   "peak's distance from the door edge against H/B (the seed's Fig. 16).",
                   lambda: F.base_pressure(runs, extracts)),
        FigureSpec("pressure_maps", "Contact pressure on the door and bases at the three states (field runs).",
                   lambda: F.pressure_maps(runs)),
        FigureSpec("sigma_z_maps", "σz over the overburden γ(H − z0) at rest, at Δ = 10 % and final (the seed's "
                   "Fig. 17; > 1 red: above the overburden).", lambda: F.sigma_maps(runs)),
        FigureSpec("sigma_z_profiles", f"σz along I–I and II–II against the overburden, H/B = {F.num(deep_hb)}, "
                   f"every φg (the seed's Fig. 18).", lambda: F.sigma_profiles(deep)),
        FigureSpec("plastic", "Equivalent plastic strain at the three states with the tracked points A–F (the seed's "
                   "Figs. 19–20).", lambda: F.plastic(runs)),
    ]
    meso_run = [e for e in runs if e.h_over_b == deep_hb]
    if meso_run and meso_run[0].meso():
        e = meso_run[0]
        specs += [FigureSpec(f"meso_{q}", f"Meso-stress {sym} of A–F at rest, maximum arching, Δ = 10 % and final, "
                             f"{e.name} (the seed's Fig. 21).", (lambda q=q: F.meso(e, q)))
                  for q, sym in (("sn", "σ̃n^I(φ)"), ("st", "σ̃t^I(φ)"))]
    return specs


@dataclass
class StudyContent:
    title: str
    provenance: list[str]
    run_columns: tuple
    runs: list[list[str]]
    trends: list[Trend]
    recovery: list[RecoveryRow]
    recovery_text: list[str]
    figures: list[FigureSpec]


def study_content(extracts: list[Extract], info: dict) -> StudyContent:
    if not extracts:
        raise ExtractError("a study report needs at least one extract")
    from .recovery import recovery_summary

    rec = recovery_rows(extracts)
    name = info.get("study") or "trapdoor"
    return StudyContent(f"The {name} study: {len(extracts)} trapdoor runs", provenance_lines(extracts, info),
                        RUN_COLUMNS, run_rows(extracts), seed_trends(extracts), rec, recovery_summary(rec),
                        figure_specs(extracts))


VERDICT_COLOUR = {"agrees": "#d9f2d9", "partly": "#fff2cc", "disagrees": "#f8d0d0", "not measured": "#eeeeee"}


def _table(head, rows) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{b}</table>"


def render_html(c: StudyContent, figure_paths: dict[str, Path]) -> str:
    trend_rows = "".join(
        f'<tr style="background:{VERDICT_COLOUR.get(t.verdict, "#fff")}"><td>{html.escape(t.claim)}</td>'
        f"<td>{html.escape(t.source)}</td><td>{html.escape(t.measured)}</td><td><b>{html.escape(t.verdict)}</b></td>"
        f"<td>{html.escape(t.rule)}</td></tr>" for t in c.trends)
    figs = []
    for f in c.figures:
        p = figure_paths.get(f.name)
        if p is None:
            continue
        b64 = base64.b64encode(Path(p).read_bytes()).decode("ascii")
        figs.append(f'<figure id="{f.name}"><img alt="{f.name}" src="data:image/png;base64,{b64}">'
                    f"<figcaption>{html.escape(f.caption)}</figcaption></figure>")
    rec = _table(RecoveryRow.COLUMNS, [r.cells() for r in c.recovery]) if c.recovery else ""
    rec_text = "".join(f"<p>{html.escape(t)}</p>" for t in c.recovery_text)
    prov = "".join(f"<li>{html.escape(x)}</li>" for x in c.provenance)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>mesosph study report</title>
<style>body{{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em;color:#222}}
table{{border-collapse:collapse;margin:1em 0;font-size:85%}}td,th{{border:1px solid #ccc;padding:3px 6px;text-align:left;vertical-align:top}}
figure{{margin:1.5em 0}}img{{max-width:100%}}figcaption{{font-size:90%;color:#444}}</style></head>
<body><h1>{html.escape(c.title)}</h1><ul>{prov}</ul>
<h2>Runs</h2>{_table(c.run_columns, c.runs)}
<h2>The seed's trends</h2><table><tr><th>the seed</th><th>where</th><th>measured here</th><th>verdict</th><th>rule</th></tr>{trend_rows}</table>
<h2>Load recovery against φg</h2>{rec_text}{rec}
<h2>Figures</h2>{"".join(figs)}
</body></html>
"""


def draw_figures(c: StudyContent, out_dir: Path, formats=("png",), dpi: int = 110) -> dict[str, Path]:
    """Draw and save every figure the content lists; returns name → PNG path."""
    out = {}
    for f in c.figures:
        fig = f.draw()
        if fig is None:
            continue
        out[f.name] = save_figure(fig, out_dir, f.name, formats, dpi)["png"]
    return out


def make_study_report(source: str | Path, out_dir: str | Path | None = None, formats=("png", "pdf"),
                      dpi: int = 110) -> Path:
    """Write ``out_dir/report.html`` (default: the study folder, or the extract folder) and its
    figures (``out_dir/figures/``) from the extracts of ``source``; returns the page's path."""
    extracts, info, folder = load_study(source)
    out_dir = Path(out_dir) if out_dir is not None else Path(source)
    out_dir.mkdir(parents=True, exist_ok=True)
    c = study_content(extracts, info)
    paths = draw_figures(c, out_dir / "figures", ("png",) + tuple(f for f in formats if f != "png"), dpi)
    page = out_dir / "report.html"
    page.write_text(render_html(c, paths), encoding="utf-8")
    return page


def is_study_folder(path: str | Path) -> bool:
    """A study folder (``study.json``) or a folder of extracts: what ``mesosph report`` turns
    into the study report."""
    p = Path(path)
    return (p / STUDY_JSON).is_file() or bool(find_extracts(p))

