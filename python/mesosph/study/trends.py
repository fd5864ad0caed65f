"""Every trend the seed states in its results and conclusions, with the study's verdict.

Each check reads the extracts (numbers written at extraction, ``study/extract.py``) and returns a
:class:`Trend`: the seed's claim and where it makes it, what the study measured (the numbers),
and a verdict — ``agrees``, ``partly``, ``disagrees`` or ``not measured`` (the study lacks the
runs) — decided by the rule stated with it. Nothing here is typed by hand from a result: the
table of the report and of the docs is :func:`seed_trends` of the extracts.

A step of a series counts as flat within a tolerance (:data:`TOL`); a series "falls" when no step
rises by more than it.

References: Xiong H, Qiu Y, Shi X et al. (2024) Acta Geotech 19:2419–2443 ("the seed"), §5 and §6;
Terzaghi K (1936); Horgan GJ, Sarsby RW (2002).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..post.numfmt import fixed, readable
from ..post.states import DELTA_10, FINAL, INITIAL, MAX_ARCHING, THREE_STATES
from .extract import Extract
from .figures import characteristic, figure_runs, num

AGREES, PARTLY, DISAGREES, NOT_MEASURED = "agrees", "partly", "disagrees", "not measured"
#: steps smaller than this count as flat: ρ, λrec, offsets in B, fractions
TOL = {"rho": 0.005, "lambda": 0.02, "offset": 0.05, "fraction": 0.01, "relief": 0.01}
#: the least rise of Hc/B over the stroke that counts as rising
HC_RISE = 0.1
#: the six tracked points: in the seed B, D, E lie in the plastic zones, A, C, F outside
PLASTIC_POINTS, ELASTIC_POINTS = ("B", "D", "E"), ("A", "C", "F")


@dataclass(frozen=True)
class Trend:
    key: str
    claim: str
    source: str
    measured: str
    verdict: str
    rule: str
    numbers: dict = field(default_factory=dict)


def _finite(v) -> bool:
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)


def direction(values, tol: float) -> str:
    """``rises``, ``falls``, ``flat`` or ``mixed`` of a series (steps within ``tol`` are flat)."""
    v = [x for x in values if _finite(x)]
    if len(v) < 2:
        return "n/a"
    d = np.diff(v)
    up, down = bool(np.any(d > tol)), bool(np.any(d < -tol))
    if up and down:
        return "mixed"
    return "rises" if up else "falls" if down else "flat"


def _series(extracts, over: str, by: str, value) -> dict[float, list[tuple[float, float]]]:
    """{by value: [(over value, value(e)), …]} sorted by ``over``."""
    out: dict = {}
    for e in extracts:
        out.setdefault(getattr(e, by), []).append((getattr(e, over), value(e)))
    return {k: sorted(v) for k, v in sorted(out.items())}


def _fmt_series(pairs, fmt=lambda v: fixed(v, 3)) -> str:
    return " → ".join(fmt(v) for _, v in pairs)


def _count_verdict(ok: int, n: int) -> str:
    if n == 0:
        return NOT_MEASURED
    return AGREES if ok == n else PARTLY if 2 * ok >= n else DISAGREES


def _monotone(extracts, over, by, value, want: str, tol: float, sym_by: str, sym_over: str, fmt=None):
    """A trend of ``value`` along ``over`` for each ``by``: verdict by the share that go ``want``."""
    series = {k: s for k, s in _series(extracts, over, by, value).items() if len(s) >= 2}
    dirs = {k: direction([v for _, v in s], tol) for k, s in series.items()}
    ok = sum(d == want for d in dirs.values())
    parts = []
    for k, s in series.items():
        overs = ", ".join(num(o) for o, _ in s)
        parts.append(f"{sym_by} {num(k)}: {_fmt_series(s, fmt) if fmt else _fmt_series(s)} ({dirs[k]}; "
                     f"{sym_over} {overs})")
    return _count_verdict(ok, len(series)), "; ".join(parts), {str(k): d for k, d in dirs.items()}


# --------------------------------------------------------------------------- the GRC
def rho_min_with_phi(ex) -> Trend:
    slabs = [e for e in ex if e.slab]
    v, text, dirs = _monotone(slabs, "phi_g", "h_over_b", lambda e: characteristic(e, "rho_min"), "falls",
                              TOL["rho"], "H/B", "φg")
    return Trend("rho_min_phi", "ρmin falls as φg rises (a stronger arch)", "§5, Fig. 14; conclusion 3", text, v,
                 f"per H/B (slabs), ρmin against φg; steps below {TOL['rho']} are flat; agrees when every depth falls",
                 dirs)


def rho_min_with_depth(ex) -> Trend:
    slabs = [e for e in ex if e.slab]
    v, text, dirs = _monotone(slabs, "h_over_b", "phi_g", lambda e: characteristic(e, "rho_min"), "falls",
                              TOL["rho"], "φg", "H/B")
    return Trend("rho_min_hb", "ρmin falls as H/B rises (the arch transfers more in a deeper bed; the seed notes "
                 "exceptions where the pattern changes)", "§5, Fig. 14; conclusion 3", text, v,
                 "per φg (slabs), ρmin against H/B; agrees when every φg falls", dirs)


def recovery_with_depth(ex) -> Trend:
    slabs = [e for e in ex if e.slab]
    v, text, dirs = _monotone(slabs, "h_over_b", "phi_g", lambda e: characteristic(e, "lambda_rec"), "falls",
                              TOL["lambda"], "φg", "H/B", fmt=lambda x: fixed(x, 2))
    return Trend("lambda_hb", "the load recovers more at smaller H/B (λrec falls with depth)",
                 "§5, Fig. 15b; conclusion 3", text, v, "per φg (slabs), λrec against H/B; agrees when every φg falls",
                 dirs)


def recovery_with_phi(ex) -> Trend:
    slabs = [e for e in ex if e.slab]
    v, text, dirs = _monotone(slabs, "phi_g", "h_over_b", lambda e: characteristic(e, "lambda_rec"), "rises",
                              TOL["lambda"], "H/B", "φg", fmt=lambda x: fixed(x, 2))
    return Trend("lambda_phi", "the load recovers more at higher φg (λrec rises with φg)", "conclusion 3", text, v,
                 "per H/B (slabs), λrec against φg; agrees when every depth rises", dirs)


def recovery_sensitivity(ex) -> Trend:
    slabs = [e for e in ex if e.slab]
    spread = {}
    for hb, s in _series(slabs, "phi_g", "h_over_b", lambda e: characteristic(e, "lambda_rec")).items():
        vals = [v for _, v in s if _finite(v)]
        if len(vals) >= 2:
            spread[hb] = max(vals) - min(vals)
    text = "; ".join(f"H/B {num(k)}: {fixed(v, 2)}" for k, v in spread.items())
    if 1.0 not in spread or len(spread) < 2:
        verdict = NOT_MEASURED
    else:
        others = [v for k, v in spread.items() if k != 1.0]
        tol = TOL["lambda"]
        verdict = (AGREES if spread[1.0] > max(others) + tol else
                   PARTLY if spread[1.0] > float(np.median(others)) - tol else DISAGREES)
    return Trend("lambda_spread", "λrec depends on φg mainly at H/B = 1, less in the deeper beds", "§5, Fig. 15b",
                 "spread of λrec over φg (max − min): " + text, verdict,
                 f"agrees when H/B = 1 has the largest spread (by more than {TOL['lambda']}); partly when it is not below "
                 f"the median of the others",
                 {str(k): v for k, v in spread.items()})


# --------------------------------------------------------------------------- deformation
def _deepest(ex) -> float:
    return max((x.h_over_b for x in ex), default=0.0)


def _seed_depth(ex, seed_hb: float = 4.0) -> str:
    """The caveat of a claim the seed makes at H/B = 4, measured on a study whose deepest bed differs."""
    hb = _deepest(ex)
    return "" if hb == seed_hb else f"(H/B = {num(hb)}, this study's deepest bed; the seed's is {num(seed_hb)}) "


def _fig_run(ex, hb):
    runs = [e for e in figure_runs(ex) if e.h_over_b == hb]
    return runs[0] if runs else None


def _patterns(e: Extract) -> str:
    return ", ".join(f"{st}: {e.state(st)['pattern']} ({fixed(e.state(st)['surface_settlement_ratio'], 2)})"
                     for st in THREE_STATES)


def surface_share(e: Extract, state: str) -> float:
    """The share of the door's volume that reaches the surface at ``state``: the top layer's
    Uz/δz of the binned mid-plane map integrated along x, over B. The bed's sides and base are
    fixed, so 1 − share is the bed's volume growth (dilation) per unit of the door's volume;
    NaN without a map."""
    try:
        uz = e.grid(state, "uz_norm")
    except KeyError:
        return math.nan
    dx = np.diff(np.asarray(e.arrays["grid_x_edges"], float))
    top = np.array([c[np.flatnonzero(np.isfinite(c))[-1]] if np.isfinite(c).any() else 0.0 for c in uz])
    return float(np.sum(top * dx) / e.geometry.B)


def pattern_shallow(ex) -> Trend:
    e = _fig_run(ex, 1.0)
    claim, src = "H/B = 1: the active zone reaches the surface, a trapezoid, when the door has moved little", "§5, Fig. 10; conclusion 2"
    rule = ("the pattern of the field run (3D box at the box runs' φg, else the slab nearest 20°) at maximum arching; "
            "partly when the surface over the door settles by at least half the door's movement; the surface's Uz/δz "
            "in brackets")
    if e is None:
        return Trend("pattern_hb1", claim, src, "no run at H/B = 1", NOT_MEASURED, rule)
    st = e.state(MAX_ARCHING)
    v = AGREES if st["pattern"] == "trapezoid" else PARTLY if (st["surface_settlement_ratio"] or 0) >= 0.5 else DISAGREES
    shares = [surface_share(e, s) for s in THREE_STATES]
    vol = ("; the surface trough holds " + ", ".join(fixed(x, 2) for x in shares) + " of the door's volume at the three "
           "states (the rest is the bed's dilation)") if all(_finite(x) for x in shares) else ""
    return Trend("pattern_hb1", claim, src, f"{e.name}: {_patterns(e)}{vol}", v, rule,
                 {"surface_share": dict(zip(THREE_STATES, shares))})


def pattern_middle(ex) -> Trend:
    runs = [r for r in (_fig_run(ex, 2.0), _fig_run(ex, 3.0)) if r is not None]
    claim, src = "H/B = 2 and 3: a triangle, the active zone does not reach the surface", "§5, Fig. 10; conclusion 2"
    rule = "the patterns of the field runs at the three states; agrees when all are triangles, partly when most are"
    pats = [e.state(st)["pattern"] for e in runs for st in THREE_STATES]
    v = _count_verdict(sum(p == "triangle" for p in pats), len(pats))
    return Trend("pattern_hb23", claim, src, "; ".join(f"{e.name}: {_patterns(e)}" for e in runs) or "no run", v, rule)


def pattern_deep(ex) -> Trend:
    e = _fig_run(ex, 4.0)
    claim, src = "H/B = 4: a plane of equal settlement (the differential settlement vanishes high in the bed)", \
        "§5, Figs. 10–11; conclusion 2"
    rule = "equal settlement at all three states agrees, at some of them partly"
    if e is None:
        return Trend("pattern_hb4", claim, src, "no run at H/B = 4", NOT_MEASURED, rule)
    pats = [e.state(st)["pattern"] for st in THREE_STATES]
    n = sum(p == "equal settlement" for p in pats)
    hc = ", ".join(f"{st}: {readable(e.state(st)['Hc_over_B'])}" for st in THREE_STATES)
    v = AGREES if n == 3 else PARTLY if n else DISAGREES
    return Trend("pattern_hb4", claim, src, f"{e.name}: {_patterns(e)}; Hc/B {hc}", v, rule)


def active_zone_grows(ex) -> Trend:
    pairs = [(e, e.state(MAX_ARCHING)["active_height_over_B"], e.state(FINAL)["active_height_over_B"]) for e in ex]
    pairs = [p for p in pairs if _finite(p[1]) and _finite(p[2])]
    ok = sum(b > a + 0.05 for _, a, b in pairs)
    text = f"{ok} of {len(pairs)} runs; " + "; ".join(
        f"{e.name}: {fixed(a, 2)} → {fixed(b, 2)} B" for e, a, b in pairs if e in figure_runs(ex))
    return Trend("active_grows", "the active zone extends upward as the door moves on", "§5, Fig. 10", text,
                 _count_verdict(ok, len(pairs)),
                 "height of the active zone over the door from maximum arching to final, every run; "
                 "agrees when all rise by more than 0.05 B (the field runs listed)")


def differential_with_phi(ex) -> Trend:
    deep = [e for e in ex if e.slab and e.h_over_b == _deepest(ex)]
    s = sorted((e.phi_g, e.state(FINAL)["top_differential_settlement"]) for e in deep)
    d = direction([v for _, v in s], TOL["fraction"])
    v = NOT_MEASURED if len(s) < 2 else AGREES if d == "rises" else PARTLY if d == "mixed" and s[-1][1] > s[0][1] else DISAGREES
    hb = num(deep[0].h_over_b) if deep else "—"
    return Trend("differential_phi", "a larger φg leaves more differential settlement between I–I and II–II at the top "
                 "of a deep bed (converged for φg = 5–25°, not quite for 30°)", "§5, Fig. 12",
                 f"{_seed_depth(ex)}H/B {hb}, final, (Uz,I − Uz,II)/δz at the top: {_fmt_series(s)} ({d}; φg "
                 f"{', '.join(num(p) for p, _ in s)})", v,
                 "slabs of the deepest bed; agrees when it rises with φg", {"direction": d})


def hc_rises(ex) -> Trend:
    deep = [e for e in ex if e.h_over_b == _deepest(ex)]
    parts, ok, n = [], 0, 0
    for e in deep:
        d, h = e.arrays["esp_Delta"], e.arrays["esp_Hc_over_B"]
        good = np.isfinite(h)
        if good.sum() < 2:
            parts.append(f"{e.name}: no plane of equal settlement at {int((~good).sum())} of {h.size} snapshots")
            n += 1
            continue
        dd, hh = d[good], h[good]
        r = float(np.corrcoef(dd, hh)[0, 1]) if np.ptp(hh) > 0 else 0.0
        within = np.mean((hh >= 1.545) & (hh <= 2.5))
        n += 1
        ok += r > 0.5 and hh[-1] - hh[0] > HC_RISE
        parts.append(f"{e.name}: Hc/B {fixed(hh[0], 2)} at Δ = {fixed(100 * dd[0], 1)} % → {fixed(hh[-1], 2)} at "
                     f"{fixed(100 * dd[-1], 1)} % (correlation with Δ {fixed(r, 2)}; {fixed(100 * within, 0)} % of the "
                     f"states within 1.545–2.5 B)")
    return Trend("hc_rises", "the plane of equal settlement rises with the door's movement, within the experimental "
                 "ranges (Terzaghi 1936: 2–2.5 B; Horgan & Sarsby 2002: 1.545–1.92 B)", "§5, Fig. 13; conclusion 2",
                 (_seed_depth(ex) + "; ".join(parts)) if parts else "no run", _count_verdict(ok, n),
                 f"runs of the deepest bed; agrees when Hc/B correlates with Δ (r > 0.5) and rises by more than "
                 f"{HC_RISE} B in every run")


# --------------------------------------------------------------------------- pressure and stress
def peak_moves_out(ex) -> Trend:
    value = lambda e: e.state(MAX_ARCHING)["base_peak_offset_B"]  # noqa: E731
    texts, dirs = [], {}
    for slab, name in ((True, "slabs"), (False, "3D boxes")):
        _, text, d = _monotone([e for e in ex if e.slab == slab], "h_over_b", "phi_g", value, "rises", TOL["offset"],
                               "φg", "H/B", fmt=lambda x: fixed(x, 2))
        if d:
            texts.append(f"{name}: {text}")
            dirs.update({f"{name} {k}": v for k, v in d.items()})
    v = _count_verdict(sum(d == "rises" for d in dirs.values()), len(dirs))
    return Trend("peak_moves_out", "the stress concentration on the bases moves away from the door as H/B rises",
                 "§5, Fig. 16; conclusion 3", "distance of the peak base pressure from the door edge (B) at maximum "
                 "arching — " + " / ".join(texts), v,
                 "per bed and φg, against H/B; agrees when every series rises", dirs)


def peak_spreads(ex) -> Trend:
    pairs = [(e, e.state(MAX_ARCHING)["base_peak_over_mean"], e.state(FINAL)["base_peak_over_mean"]) for e in ex]
    pairs = [p for p in pairs if _finite(p[1]) and _finite(p[2])]
    ok = sum(b < a for _, a, b in pairs)
    text = f"{ok} of {len(pairs)} runs: " + "; ".join(f"{e.name} {fixed(a, 2)} → {fixed(b, 2)}" for e, a, b in pairs)
    return Trend("peak_spreads", "as the door descends the stress concentration on the bases becomes less concentrated",
                 "§5, Fig. 16", "peak over mean base pressure, maximum arching → final: " + text,
                 _count_verdict(ok, len(pairs)), "every run; agrees when the ratio falls in all, partly in most")


def relief_with_phi(ex) -> Trend:
    slabs = [e for e in ex if e.slab]
    v, text, dirs = _monotone(slabs, "phi_g", "h_over_b", lambda e: e.state(DELTA_10)["sigma_relief_I"], "rises",
                              TOL["relief"], "H/B", "φg", fmt=lambda x: fixed(x, 2))
    return Trend("relief_phi", "σz along the centre line deviates more from the overburden the larger φg",
                 "§5, Fig. 18; conclusion 3", "mean of 1 − σz/γ(H − z) along I–I at Δ = 10 % — " + text, v,
                 "per H/B (slabs), against φg; agrees when every depth rises (the seed shows H/B = 4)", dirs)


def _times(v, factor: float):
    return None if v is None else v * factor


def sigma_minimum_height(ex) -> Trend:
    deep = [e for e in ex if e.h_over_b == _deepest(ex)]
    # no interior minimum along I–I (None in the extract) counts as "none"
    hs = [(e, _times(e.state(DELTA_10)["sigma_z_min_I_height_over_B"], e.geometry.B)) for e in deep]
    ok = sum(_finite(h) and 0.05 <= h <= 0.15 for _, h in hs)
    text = "; ".join(f"{e.name}: {readable(1e3 * h) + ' mm' if _finite(h) else 'none'}" for e, h in hs)
    return Trend("sigma_min_height", "σz along I–I has a local minimum about 100 mm above the door (H/B = 4)",
                 "§5, Fig. 18", _seed_depth(ex) + "height of the interior minimum of σz along I–I at Δ = 10 %: " + (text or "no run"),
                 _count_verdict(ok, len(hs)), "runs of the deepest bed; agrees when every minimum lies 50–150 mm up")


def overstress_region(ex) -> Trend:
    shallow, deep = _fig_run(ex, 1.0), _fig_run(ex, _deepest(ex))
    rule = ("share of particles with σz > 1.1 γ(H − z0), Δ = 10 % → final, for the field runs at H/B = 1 and the deepest; "
            "agrees when it shrinks at H/B = 1 and changes less at the deepest")
    claim = "the region where σz exceeds the overburden shrinks after the arch degrades in a shallow bed, hardly " \
            "changes in a deep one"
    if shallow is None or deep is None or shallow is deep:
        return Trend("overstress", claim, "§5, Fig. 17", "needs H/B = 1 and a deeper bed", NOT_MEASURED, rule)

    def change(e):
        a, b = e.state(DELTA_10)["overstressed_fraction"], e.state(FINAL)["overstressed_fraction"]
        return a, b, (b - a) / a if a else math.nan

    a1, b1, c1 = change(shallow)
    a4, b4, c4 = change(deep)
    v = AGREES if c1 < 0 and abs(c1) > abs(c4) else PARTLY if c1 < 0 or abs(c1) > abs(c4) else DISAGREES
    text = (f"{shallow.name}: {fixed(a1, 3)} → {fixed(b1, 3)} ({readable(100 * c1)} %); {deep.name}: {fixed(a4, 3)} → "
            f"{fixed(b4, 3)} ({readable(100 * c4)} %)")
    return Trend("overstress", claim, "§5, Fig. 17", text, v, rule)


# --------------------------------------------------------------------------- plastic and meso
def plastic_deep(ex) -> Trend:
    deep, shallow = _fig_run(ex, _deepest(ex)), _fig_run(ex, 1.0)
    rule = (f"share of particles with ε̄pl > 5 % in the upper and lower half of the bed at the final state; agrees when "
            f"the deepest bed's upper half has less than half its lower half's share")
    claim = "at H/B = 4 the plastic zones stay low and localised: the upper part of the bed does not yield"
    if deep is None:
        return Trend("plastic_hb4", claim, "§5, Figs. 19–20", "no run", NOT_MEASURED, rule)
    u, lo = deep.state(FINAL)["plastic_fraction_upper"], deep.state(FINAL)["plastic_fraction_lower"]
    text = f"{_seed_depth(ex)}{deep.name}: upper {fixed(u, 3)}, lower {fixed(lo, 3)}"
    if shallow is not None and shallow is not deep:
        text += (f"; {shallow.name}: upper {fixed(shallow.state(FINAL)['plastic_fraction_upper'], 3)}, lower "
                 f"{fixed(shallow.state(FINAL)['plastic_fraction_lower'], 3)}")
    v = NOT_MEASURED if not (_finite(u) and _finite(lo)) else AGREES if u < 0.5 * lo else PARTLY if u < lo else DISAGREES
    return Trend("plastic_hb4", claim, "§5, Figs. 19–20", text, v, rule)


def meso_anisotropy(ex) -> Trend:
    from ..post.mesostress import anisotropy

    e = _fig_run(ex, _deepest(ex))
    claim = ("the meso-stress is isotropic at rest and grows anisotropic as the door moves (to Δ = 10 %); σ̃t is far "
             "more anisotropic at B, D, E (plastic zone) than at A, C, F")
    rule = ("anisotropy (max − min)/mean over φ of the field run at the deepest bed: agrees when σ̃n's mean is below "
            "0.1 at rest, larger at Δ = 10 %, and σ̃t's mean over B, D, E exceeds A, C, F's at Δ = 10 %; partly with "
            "two of the three")
    curves = e.meso() if e is not None else {}
    if not curves or INITIAL not in next(iter(curves.values())) or DELTA_10 not in next(iter(curves.values())):
        return Trend("meso", claim, "§5, Fig. 21", "no meso-scale data", NOT_MEASURED, rule)

    def an(label, state, k):
        return float(anisotropy(curves[label][state][k])[0])

    labs = list(curves)
    sn0 = float(np.mean([an(x, INITIAL, 1) for x in labs]))
    sn10 = float(np.mean([an(x, DELTA_10, 1) for x in labs]))
    st_p = float(np.mean([an(x, DELTA_10, 2) for x in PLASTIC_POINTS if x in curves]))
    st_e = float(np.mean([an(x, DELTA_10, 2) for x in ELASTIC_POINTS if x in curves]))
    hits = [sn0 < 0.1, sn10 > sn0, st_p > st_e]
    eps = e.tracked(FINAL)
    text = (f"{_seed_depth(ex)}{e.name}: σ̃n anisotropy {fixed(sn0, 3)} at rest → {fixed(sn10, 3)} at Δ = 10 %; σ̃t at Δ = 10 %: "
            f"B, D, E {fixed(st_p, 2)}, A, C, F {fixed(st_e, 2)}; final ε̄pl "
            + ", ".join(f"{k} {readable(v[2])}" for k, v in eps.items()))
    v = AGREES if all(hits) else PARTLY if sum(hits) == 2 else DISAGREES
    return Trend("meso", claim, "§5, Fig. 21", text, v, rule)


CHECKS = (rho_min_with_phi, rho_min_with_depth, recovery_with_depth, recovery_with_phi, recovery_sensitivity,
          pattern_shallow, pattern_middle, pattern_deep, active_zone_grows, differential_with_phi, hc_rises,
          peak_moves_out, peak_spreads, relief_with_phi, sigma_minimum_height, overstress_region, plastic_deep,
          meso_anisotropy)


def seed_trends(extracts: list[Extract]) -> list[Trend]:
    """The verdict of every trend of the seed on these extracts."""
    return [check(extracts) for check in CHECKS]
