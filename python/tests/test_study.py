"""The seed's study (issue 24): its grid of preset cases, a coarse study end to end on Dask (killed,
resumed, run folders deleted, report from extracts alone), extracts against their run folders,
the trend verdicts on constructed extracts, and the docs' result page against the committed
extracts.

The coarse study is three runs of the presets' sand at s = 37.5 mm (320 and 640 particles), the
door at 5× the quick preset's speed to 6 % of B: about 25 s on two workers.
"""

import json
import math
import logging
import shutil

import numpy as np
import pytest

from mesosph.cli import main
from mesosph.presets import PRESETS
from mesosph.study import (
    StudyGrid,
    find_extracts,
    load_extract,
    run_study,
    seed_study,
    seed_trends,
)
from mesosph.study.extract import SLUG, Extract
from mesosph.study.report import load_study, study_content
from mesosph.sweep import SweepError
from mesosph.sweep.spec import flatten

TINY = StudyGrid("tiny", slab_h_over_b=(1.0,), slab_phi_g=(10.0, 30.0), box_h_over_b=(1.0,), box_phi_g=(20.0,),
                 preset="quick", dx=0.0375)
#: to try the machinery in seconds: the study itself needs no override
SHORT = {"scenario.time_scale": 5.0, "scenario.stroke_over_b": 0.06, "output.vtu": False,
         "output.checkpoint_every_chunks": 5}


def _differences(a: dict, b: dict) -> set[str]:
    fa, fb = flatten(a), flatten(b)
    return {k for k in set(fa) | set(fb) if fa.get(k) != fb.get(k)}


def test_the_seed_grid_is_the_presets_cases_with_four_overrides_and_its_loading():
    from mesosph.config import case_to_dict, parse_case

    s = seed_study()
    names = [r.name for r in s.sweep.runs]
    assert len(names) == 24 and names[0] == "slab-hb1-phig5" and names[-1] == "box-hb4-phig20"
    assert sum(n.startswith("slab-") for n in names) == 20
    for r in s.sweep.runs:
        hb = r.params["scenario.h_over_b"]
        preset = case_to_dict(parse_case(PRESETS[f"hb{int(hb)}"]))
        diff = _differences(preset, r.case)
        # only H/B (the same as the preset's), φg, the slab, the run's name and the seed grid's
        # loading ("fast" at CFL 0.4, the loading of its committed extracts) differ from the preset
        assert diff <= {"material.phi_g_deg", "scenario.slab_layers", "run.name", "scenario.door_schedule",
                        "sph.cfl"}, (r.name, diff)
        assert r.case["scenario"]["door_schedule"] == "fast" and r.case["sph"]["cfl"] == 0.4
        assert preset["sph"]["cfl"] == 0.3
        assert r.case["sph"]["dx"] == 0.0105 and r.case["scenario"]["door_speed"] == preset["scenario"]["door_speed"]
        assert r.case["material"]["phi_g_deg"] == r.params["material.phi_g_deg"]
        assert (r.case["scenario"].get("slab_layers") == 4) == r.name.startswith("slab-")
    q = seed_study("quick")
    quick = case_to_dict(parse_case(PRESETS["quick"]))
    assert [r.name for r in q.sweep.runs] == ["slab-hb1-phig10", "slab-hb1-phig30", "slab-hb2-phig10",
                                              "slab-hb2-phig30", "box-hb1-phig20"]
    for r in q.sweep.runs:
        assert _differences(quick, r.case) <= {"material.phi_g_deg", "scenario.slab_layers", "run.name", "sph.dx",
                                               "scenario.h_over_b"}
        assert r.case["scenario"]["time_scale"] == quick["scenario"]["time_scale"]
    full = seed_study(full_3d=True)
    assert len(full.sweep.runs) == 20 and all(r.name.startswith("box-") for r in full.sweep.runs)
    with pytest.raises(SweepError, match="material.phi_g_deg: set by the study's grid"):
        seed_study(overrides={"material.phi_g_deg": 25.0})
    with pytest.raises(SweepError, match=r"(?s)24 of 24 runs .*scenario.stroke_over_b: 2 is outside"):
        seed_study(overrides={"scenario.stroke_over_b": 2.0})


def test_cli_study_dry_run_and_bad_override(tmp_path, capsys):
    assert main(["study", "seed", "--out", str(tmp_path / "s"), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "study seed: 24 runs validated" in out and "  box-hb4-phig20" in out and not (tmp_path / "s").exists()
    assert main(["study", "seed", "--out", str(tmp_path / "s"), "--set", "sph.dx=0.02", "--dry-run"]) == 2
    assert "sph.dx: set by the study's grid" in capsys.readouterr().err


@pytest.fixture(scope="module")
def scheduler():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster:
        yield cluster.scheduler_address


@pytest.fixture(scope="module")
def coarse_study(scheduler, tmp_path_factory):
    """The tiny study killed after 12 chunks of each run, then resumed to the end."""
    out = tmp_path_factory.mktemp("study")
    study = seed_study(TINY, overrides=SHORT)
    first = run_study(study, out, scheduler=scheduler, progress=False, max_chunks=12, report=False)
    first.extracts_after = find_extracts(out / "extracts")
    second = run_study(study, out, scheduler=scheduler, progress=False, report=False)
    return study, out, first, second


def test_a_killed_coarse_study_resumes_and_repeats_no_finished_run(coarse_study, scheduler):
    study, out, first, second = coarse_study
    names = [r.name for r in study.sweep.runs]
    assert first.status == {n: "interrupted" for n in names} and not first.extracts_after
    assert {n: r["how"] for n, r in second.sweep.records.items()} == {n: "resumed" for n in names}
    assert second.status == {n: "extracted" for n in names} and sorted(second.extracted) == sorted(names)
    for n in names:
        assert json.loads((out / n / "meta.json").read_text())["resumed"] == 1
    mtimes = {p.name: p.stat().st_mtime_ns for p in find_extracts(out / "extracts")}
    # a third session runs nothing; with the run folders gone (another session, another machine)
    # the extracts alone make the runs done, and the study report is drawn from them
    third = run_study(study, out, scheduler=scheduler, progress=False, report=False)
    assert third.sweep is None and third.count("extracted") == 3
    for n in names:
        shutil.rmtree(out / n)
    fourth = run_study(study, out, scheduler=scheduler, progress=False)
    assert fourth.sweep is None and fourth.status == {n: "extracted" for n in names}
    assert {p.name: p.stat().st_mtime_ns for p in find_extracts(out / "extracts")} == mtimes
    sessions = json.loads((out / "extracts" / "study.json").read_text())["sessions"]
    assert len(sessions) == 4 and sessions[0]["extracted_total"] == 0 and sessions[1]["extracted_total"] == 3
    assert sum(s["elapsed_s"] for s in sessions) > 0
    assert fourth.report == out / "report.html"
    page = fourth.report.read_text()
    for text in ("The tiny study: 3 trapdoor runs", "Sand: SAND_H3D", "s = 37.5 mm", "<h2>The seed's trends</h2>",
                 "ρmin falls as φg rises", "box-hb1-phig20", "data:image/png;base64", "4 session(s)"):
        assert text in page, text
    figs = sorted(p.stem for p in (out / "figures").glob("*.png"))
    assert {"grc_by_hb", "characteristics", "deformation", "pressure_maps", "plastic", "meso_sn"} <= set(figs)
    assert page.count("<figure") == len(figs) and (out / "figures" / "grc_by_hb.pdf").is_file()


def test_mesosph_report_on_a_copy_of_the_extracts(coarse_study, tmp_path, capsys, monkeypatch):
    import mesosph.study.report as rep

    study, out, _, _ = coarse_study
    elsewhere = tmp_path / "extracts"  # another machine: the extracts and nothing else
    shutil.copytree(out / "extracts", elsewhere)
    drawn = []
    monkeypatch.setattr(rep, "draw_figures", lambda c, d, *a, **k: drawn.append(d) or {})  # drawn above already
    assert main(["report", str(elsewhere), "--out", str(tmp_path / "rep")]) == 0
    assert "study report:" in capsys.readouterr().out and drawn == [tmp_path / "rep" / "figures"]
    page = (tmp_path / "rep" / "report.html").read_text()
    assert "The tiny study: 3 trapdoor runs" in page and "slab-hb1-phig30" in page
    # an extract of another case (an earlier preset) is left out, and said so
    p = elsewhere / "slab-hb1-phig30.extract.json"
    meta = json.loads(p.read_text())
    meta["case_sha256"] = "0" * 64
    p.write_text(json.dumps(meta))
    extracts, info, _ = load_study(elsewhere)
    c = study_content(extracts, info)
    assert "Left out: 1 extract(s) of an earlier case (slab-hb1-phig30)." in c.provenance
    assert c.title == "The tiny study: 2 trapdoor runs" and [r[0] for r in c.runs] == ["slab-hb1-phig10", "box-hb1-phig20"]
    assert main(["report", str(tmp_path / "nothing")]) == 2  # neither a run folder nor extracts


def test_an_extract_carries_the_runs_numbers_and_provenance(coarse_study):
    from mesosph.post.states import FINAL, STATES

    study, out, _, _ = coarse_study
    for r in study.sweep.runs:
        e = load_extract(out / "extracts" / f"{r.name}.extract.json")
        assert e.meta["case_sha256"] == r.sha256 and e.meta["case"] == r.case
        p = e.meta["provenance"]
        assert p["mesosph_version"] == "0.1.0" and p["git_hash"] and p["threads"] == 1 and p["wall_time_s"] > 0
        assert e.meta["material"]["name"] == f"SAND_H3D with phi_g_deg = {r.params['material.phi_g_deg']}"
        assert e.meta["resolution"]["dx"] == 0.0375 and e.meta["loading"]["time_scale"] == 5.0
        # the GRC numbers are the run's: recomputed from the extract's GRC, equal to the summary's
        m, s = e.metrics, e.summary
        for k in ("rho0", "rho_min", "Delta_at_min", "rho_final", "lambda_rec"):
            assert getattr(m, k) == pytest.approx(s[k], rel=1e-12), k
        assert "quasi_static" in s and list(e.meta["states"]) == list(STATES)
        # invariant: the door's share of the bottom pressure map is the door force of the faces
        g = e.geometry
        pm = e.pressure(FINAL)
        door = pm.force(g.x_door - 0.5 * g.B, g.x_door + 0.5 * g.B)
        assert door == pytest.approx(e.state(FINAL)["door_force_faces_N"], rel=1e-5)
        # physics: the bottom layer over the door settles with the door (Uz/δz = 1 within 5 %)
        uz = e.grid(FINAL, "uz_norm")
        xe, ze = e.arrays["grid_x_edges"], e.arrays["grid_z_edges"]
        xm = 0.5 * (xe[1:] + xe[:-1])
        cols = np.abs(xm - g.x_door) < 0.5 * g.B
        row = int(np.flatnonzero(np.isfinite(uz[cols]).any(axis=0))[0])
        assert np.nanmean(uz[cols, row]) == pytest.approx(1.0, abs=0.05)
        assert len(e.meso()) == 6 and e.tracked(FINAL).keys() == set("ABCDEF")
        size = sum(f.stat().st_size for f in out.glob(f"extracts/{r.name}.extract.*"))
        assert size < 150_000, size  # the extract is light


# --------------------------------------------------------------------------- verdicts on constructed extracts
def fake(name, hb, phi, slab=True, rho_min=0.2, lam=1.0, pattern="triangle", offset=0.5, hc=(), surface=0.3,
         peak_ratio=(1.5, 1.2)) -> Extract:
    """An extract with the given numbers (and a straight GRC through ρmin at Δ = 1 %)."""
    D = np.linspace(0.0, 0.2, 201)
    rho = np.where(D < 0.01, 1.0 - (1.0 - rho_min) * D / 0.01, rho_min + lam * (D - 0.01))
    st = {"pattern": pattern, "surface_settlement_ratio": surface, "Hc_over_B": 2.0, "active_height_over_B": 0.5,
          "base_peak_offset_B": offset, "base_peak_over_mean": peak_ratio[0], "sigma_relief_I": 0.1 * phi / 30,
          "sigma_z_min_I_height_over_B": 0.6, "overstressed_fraction": 0.5, "plastic_fraction_upper": 0.01,
          "plastic_fraction_lower": 0.1, "top_differential_settlement": 0.0, "delta_z": 0.001, "Delta": 0.01}
    states = {s: dict(st) for s in ("initial", "maximum arching", "load recovery", "Δ = 10 %", "final")}
    states["final"].update(base_peak_over_mean=peak_ratio[1], active_height_over_B=1.0)
    meta = {"name": name, "geometry": {"B": 0.15, "H": 0.15 * hb, "gamma": 15e3, "box_length": 0.7, "box_width": 0.042,
                                       "z_base": 0.0, "h_over_b": hb, "slab": slab},
            "material": {"name": "SAND_H3D", "parameters": {"phi_g_deg": phi}},
            "grc_metrics": {"rho0": 1.0, "rho_min": rho_min, "Delta_at_min": 0.01, "rho_final": rho[-1],
                            "lambda_rec": lam, "grc_filter_window": 0.0, "load_transients": False},
            "states": states, "tracked": {}, "meso_states": {}, "summary": {}}
    hcD = np.linspace(0.01, 0.2, len(hc))
    return Extract(None, meta, {"grc_Delta": D, "grc_rho": rho, "esp_Delta": hcD, "esp_Hc_over_B": np.asarray(hc, float)})


def test_trend_verdicts_follow_their_rules():
    from mesosph.study.trends import AGREES, DISAGREES, NOT_MEASURED, PARTLY, direction

    assert [direction(v, 0.01) for v in ([3, 2, 1], [1, 1.005, 2], [1, 2, 1], [1, 1.001], [1])] == \
        ["falls", "rises", "mixed", "flat", "n/a"]
    ex = []
    for hb in (1.0, 2.0, 4.0):
        for phi in (10.0, 20.0, 30.0):
            # ρmin falls with φg and with H/B; λrec falls with φg (the seed says it rises), most at H/B = 1
            ex.append(fake(f"slab-{hb}-{phi}", hb, phi, rho_min=0.4 / hb - 0.005 * phi, lam=(3.0 - phi / 15) / hb,
                           offset=0.3 * hb, pattern="equal settlement" if hb == 4 else "triangle",
                           hc=(1.6, 1.8, 2.4) if hb == 4 else ()))
    ex.append(fake("box-4-20", 4.0, 20.0, slab=False, pattern="equal settlement", hc=(1.5, 1.7, 2.0, 2.6)))
    ex[-1].meta["states"]["maximum arching"]["pattern"] = "triangle"
    t = {x.key: x for x in seed_trends(ex)}
    assert t["rho_min_phi"].verdict == AGREES and t["rho_min_hb"].verdict == AGREES
    assert t["lambda_phi"].verdict == DISAGREES and t["lambda_hb"].verdict == AGREES
    assert t["lambda_spread"].verdict == AGREES and t["lambda_spread"].numbers["1.0"] == pytest.approx(4 / 3)
    assert t["pattern_hb4"].verdict == PARTLY  # equal settlement at two of the three states of the 3D box
    assert t["pattern_hb1"].verdict == DISAGREES and t["pattern_hb23"].verdict == AGREES
    assert t["peak_moves_out"].verdict == AGREES and t["peak_spreads"].verdict == AGREES
    assert t["hc_rises"].verdict == AGREES and t["relief_phi"].verdict == AGREES
    assert t["sigma_min_height"].verdict == AGREES and "90.0 mm" in t["sigma_min_height"].measured  # 0.6 B
    assert t["plastic_hb4"].verdict == AGREES and t["meso"].verdict == NOT_MEASURED
    assert "H/B 1: 0.350 → 0.300 → 0.250 (falls; φg 10, 20, 30)" in t["rho_min_phi"].measured
    assert {x.verdict for x in seed_trends(ex[:1])} <= {NOT_MEASURED, AGREES, PARTLY, DISAGREES}
    # a deep run without an interior minimum of σz along I–I (None in its extract) is "none", not a crash
    for e in ex:
        if e.h_over_b == 4.0:
            e.meta["states"]["Δ = 10 %"]["sigma_z_min_I_height_over_B"] = None
    t = {x.key: x for x in seed_trends(ex)}
    assert t["sigma_min_height"].verdict == DISAGREES and ": none" in t["sigma_min_height"].measured


def test_surface_share_is_the_door_volume_balance():
    from mesosph.post.states import THREE_STATES
    from mesosph.study.trends import surface_share

    e = fake("slab-1-20", 1.0, 20.0)
    assert math.isnan(surface_share(e, THREE_STATES[0]))  # no map: no number
    # a map on 0.7 m in 70 bins: the top layer settles with the door over B = 0.15 m (share 1), then
    # by half over 0.3 m (share 1 again: a wider, shallower trough holds the same volume), then 0.6
    e.arrays["grid_x_edges"], e.arrays["grid_z_edges"] = np.linspace(0.0, 0.7, 71), np.linspace(0.0, 0.15, 11)
    for st, (bins, u) in zip(THREE_STATES, [(range(28, 43), 1.0), (range(20, 50), 0.5), (range(28, 43), 0.6)]):
        m = np.full((70, 10), np.nan)
        m[:, :7] = 0.2  # the map's top is the top layer of each column (NaN above it)
        m[:, 6] = 0.0
        m[list(bins), 6] = u
        e.arrays[f"{SLUG[st]}__grid_uz_norm"] = m
    assert [surface_share(e, st) for st in THREE_STATES] == pytest.approx([1.0, 1.0, 0.6], abs=1e-9)


def test_the_docs_result_page_is_what_the_script_makes_of_the_committed_extracts(root):
    from mesosph.study.docs import write_page

    extracts = root / "docs" / "results" / "study"
    page = root / "docs" / "study-results.md"
    assert find_extracts(extracts), "docs/results/study holds the study's committed extracts"
    text = write_page(extracts, page, root / "docs" / "figures" / "study", draw=False)
    assert page.read_text() == text, "docs/study-results.md is stale: run `make docs-results`"
    for line in text.splitlines():
        if line.startswith("!["):
            assert (page.parent / line.split("](")[1].rstrip(")")).is_file(), line
    assert "## The seed's trends" in text and text.count("**agrees**") + text.count("**disagrees**") + \
        text.count("**partly**") + text.count("**not measured**") == 18
