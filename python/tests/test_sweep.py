"""Parameter sweeps on Dask: expansion, validation, execution, resume, failures, summary, figures.

Every run is a tiny elastic column (90–360 particles, about a second); the Dask tests share
one two-worker LocalCluster and reach it through its address (the ``--scheduler`` path).
"""

import copy
import json
import logging
import tomllib

import pytest

from mesosph.cli import main
from mesosph.outputs import read_series
from mesosph.sweep import (
    DONE,
    FAILED,
    RunSpec,
    Sweep,
    SweepError,
    load_sweep,
    parse_sweep,
    read_summary,
    run_sweep,
)
from mesosph.sweep.spec import format_value
from mesosph.sweep.summary import write_summary

BASE = {
    "run": {"chunk_steps": 50, "progress": False},
    "output": {"snapshot_every": 0.05, "checkpoint_every_chunks": 4},
    "sph": {"dx": 0.05},
    "material": {"type": "elastic", "density": 1600.0, "young": 20e6, "poisson": 0.3},
    "scenario": {"type": "column", "width": 0.15, "height": 1.0},
}
GRID = {"base": BASE, "grid": {"scenario.height": [0.5, 1.0], "material.young": [1e7, 2e7]}}
NAMES = ["height=0.5__young=1e+07", "height=0.5__young=2e+07", "height=1__young=1e+07", "height=1__young=2e+07"]
K0 = 0.3 / 0.7


@pytest.fixture(scope="module")
def scheduler():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster:
        yield cluster.scheduler_address


def mtimes(out, names, marker=DONE):
    return {n: (out / n / marker).stat().st_mtime_ns for n in names}


def test_grid_and_runs_expand_to_named_validated_cases(root):
    s = parse_sweep({**GRID, "runs": [{"material": {"poisson": 0.2}}, {"material.poisson": 0.25}]})
    assert len(s.runs) == 8 and s.keys == ["material.poisson", "scenario.height", "material.young"]
    assert s.runs[0].name == "poisson=0.2__height=0.5__young=1e+07"
    assert s.runs[-1].case["material"] == {"type": "elastic", "density": 1600.0, "young": 2e7, "poisson": 0.25}
    assert s.runs[-1].case["scenario"]["height"] == 1.0 and s.runs[-1].case["run"]["name"] == s.runs[-1].name
    assert len({r.sha256 for r in s.runs}) == 8
    assert [format_value(v) for v in (1e7, 0.5, 3, 0.1 + 0.2, True, "a b")] == ["1e+07", "0.5", "3", "0.30000000000000004", "true", "a b"]
    ex = load_sweep(root / "examples" / "sweep_column.toml")  # base = "column.toml" beside it
    assert [r.name for r in ex.runs] == NAMES and ex.runs[0].case["sph"]["dx"] == 0.025


def test_an_ensemble_of_realisations_is_a_grid_over_the_seed():
    import numpy as np

    from mesosph.config import parse_case
    from mesosph.scenarios import build

    base = {**BASE, "realisation": {"jitter_over_dx": 1e-3}}
    s = parse_sweep({"base": base, "grid": {"realisation.seed": [1, 2, 3]}})
    assert [r.name for r in s.runs] == ["seed=1", "seed=2", "seed=3"]
    xs = [build(parse_case(r.case)).x for r in s.runs]
    x0 = build(parse_case(BASE)).x
    for x in xs:
        assert 0.0 < np.abs(x - x0).max() <= 1e-3 * BASE["sph"]["dx"]
    assert not np.array_equal(xs[0], xs[1]) and not np.array_equal(xs[1], xs[2])


def test_labelled_runs_name_their_folders(root):
    s = parse_sweep({**GRID, "runs": [{"label": "soft", "material.poisson": 0.2}, {"material.poisson": 0.25}]})
    names = [r.name for r in s.runs]
    assert names[0] == "soft__height=0.5__young=1e+07" and names[4] == "poisson=0.25__height=0.5__young=1e+07"
    assert s.keys == ["material.poisson", "scenario.height", "material.young"]
    assert s.runs[0].case["material"]["poisson"] == 0.2 and "label" not in s.runs[0].case
    assert s.runs[0].case["run"]["name"] == "soft__height=0.5__young=1e+07"
    with pytest.raises(SweepError, match=r"runs\[0\]\.label"):
        parse_sweep({**GRID, "runs": [{"label": "a/b", "material.poisson": 0.2}]})
    with pytest.raises(SweepError, match="appears twice"):
        parse_sweep({**GRID, "runs": [{"label": "x", "material.poisson": 0.2}, {"label": "x", "material.poisson": 0.3}]})


def test_invalid_combination_is_rejected_before_anything_runs(tmp_path, capsys):
    bad = copy.deepcopy(GRID)
    bad["grid"]["material.young"] = [2e7, -5.0]
    with pytest.raises(SweepError) as e:
        parse_sweep(bad)
    msg = str(e.value)
    assert "2 of 4 combinations are invalid" in msg
    assert "run 'height=0.5__young=-5'" in msg and "material.young: -5 must be > 0" in msg
    f = tmp_path / "bad.toml"
    f.write_text('base = "nowhere.toml"\n')
    assert main(["sweep", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "no such case file" in capsys.readouterr().err
    import tomli_w

    f.write_text(tomli_w.dumps(bad))
    # a scheduler nobody listens on: validation must fail before any connection is tried
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert "height=1__young=-5" in err and "material.young" in err
    assert not (tmp_path / "o").exists()
    with pytest.raises(SweepError, match="scenario.height: set both"):
        parse_sweep({**GRID, "runs": [{"scenario.height": 2.0}]})


def test_four_runs_on_two_workers(scheduler, tmp_path, root):
    # the example sweep in quick mode: its base and grid, plus one [[runs]] table coarsening Δx
    data = tomllib.loads((root / "examples" / "sweep_column.toml").read_text())
    data["runs"] = [{"sph.dx": 0.05, "scenario.width": 0.15, "run.chunk_steps": 50}]
    sweep = parse_sweep(data, root / "examples")
    res = run_sweep(sweep, tmp_path, scheduler=scheduler, progress=False)
    assert res.count("done") == 4 and not res.stopped
    rows = read_summary(tmp_path / "summary.csv")
    assert [(float(r["scenario.height"]), float(r["material.young"])) for r in rows] == [
        (0.5, 1e7), (0.5, 2e7), (1.0, 1e7), (1.0, 2e7)]
    for r in rows:
        assert r["status"] == "done" and float(r["run_time_s"]) > 0 and r["rho_min"] == "" and r["pattern"] == ""
        assert int(r["n_particles"]) == 9 * round(float(r["scenario.height"]) / 0.05)
        assert float(r["sigma_zz_max_error_over_gammaH"]) < 0.03  # σzz = −ρg(H − z) within 3 %
        assert abs(float(r["k0_mean"]) / K0 - 1) < 0.05  # K0 = ν/(1 − ν)
        base = read_series(tmp_path / r["run"] / "series" / "main.csv")["base_pressure_over_gammaH"][-1]
        # the base carries the weight: within 1 % at 20 layers; 2.8 % short at 10 (both E)
        assert abs(base - 1) < (0.01 if r["scenario.height"] == "1.0" else 0.03)
    assert any("figures skipped" in n for n in res.notes) and not res.figures


def test_interrupted_sweep_resumes_without_redoing_finished_runs(scheduler, tmp_path):
    sweep = parse_sweep(GRID)
    a, b, c, d = NAMES
    run_sweep(sweep, tmp_path, scheduler=scheduler, only=[a, b], progress=False)
    first = mtimes(tmp_path, [a, b])
    # c is "killed" after 5 chunks (a checkpoint every 4), d never started
    res = run_sweep(sweep, tmp_path, scheduler=scheduler, only=[c], max_chunks=5, progress=False)
    assert res.records[c]["status"] == "interrupted" and not (tmp_path / c / DONE).exists()
    assert [r["status"] for r in read_summary(tmp_path / "summary.csv")] == ["done", "done", "interrupted", "not run"]
    res = run_sweep(sweep, tmp_path, scheduler=scheduler, progress=False)
    assert {n: r["how"] for n, r in res.records.items()} == {a: "skipped", b: "skipped", c: "resumed", d: "fresh"}
    assert mtimes(tmp_path, [a, b]) == first
    assert json.loads((tmp_path / c / "meta.json").read_text())["resumed"] == 1
    rows = read_summary(tmp_path / "summary.csv")
    assert [r["status"] for r in rows] == ["done"] * 4
    assert all(float(r["sigma_zz_max_error_over_gammaH"]) < 0.03 for r in rows)
    # same folder name, different resolved case (a base key outside the name): a run again
    changed = copy.deepcopy(GRID)
    changed["base"]["output"]["snapshot_every"] = 0.1
    res = run_sweep(parse_sweep(changed).by_name([a]), tmp_path, scheduler=scheduler, progress=False)
    assert res.records[a]["how"] == "fresh" and mtimes(tmp_path, [a])[a] != first[a]
    write_summary(sweep, tmp_path, figures=False)  # seen from the original sweep, a is now outdated
    assert [r["status"] for r in read_summary(tmp_path / "summary.csv")] == ["outdated", "done", "done", "done"]


def test_run_failing_at_run_time_is_recorded_and_others_finish(scheduler, tmp_path):
    data = {"base": BASE, "runs": [{"scenario.height": 0.5}, {"scenario.height": 0.5, "limits.max_speed": 1e-4},
                                   {"scenario.height": 1.0}]}
    sweep = parse_sweep(data)
    ok1, bad, ok2 = (r.name for r in sweep.runs)
    assert bad == "height=0.5__max_speed=0.0001"
    res = run_sweep(sweep, tmp_path, scheduler=scheduler, progress=False)
    assert res.count("done") == 2 and res.count("failed") == 1 and "speed" in res.records[bad]["error"]
    failed = json.loads((tmp_path / bad / FAILED).read_text())
    assert failed["kind"] == "RunFailed" and failed["case_sha256"] == sweep.runs[1].sha256
    rows = {r["run"]: r for r in read_summary(tmp_path / "summary.csv")}
    assert rows[bad]["status"] == "failed" and "speed" in rows[bad]["error"] and rows[bad]["limits.max_speed"] == "0.0001"
    assert rows[ok1]["status"] == rows[ok2]["status"] == "done" and rows[ok1]["limits.max_speed"] == ""
    before = mtimes(tmp_path, [bad], FAILED)
    res = run_sweep(sweep, tmp_path, scheduler=scheduler, progress=False)  # a failure is not retried...
    assert all(r["how"] == "skipped" for r in res.records.values()) and mtimes(tmp_path, [bad], FAILED) == before
    res = run_sweep(sweep, tmp_path, scheduler=scheduler, retry_failed=True, progress=False)  # ...unless asked
    assert res.records[bad]["how"] == "failed" and res.records[ok1]["how"] == "skipped"


def test_stop_midway_then_restart(scheduler, tmp_path):
    # own two-worker LocalCluster; it stops once the two short runs are done and is shut down,
    # killing the two long ones in flight; the restart must not redo what had finished
    data = copy.deepcopy(GRID)
    data["grid"]["scenario.height"] = [0.5, 2.0]
    sweep = parse_sweep(data)
    res = run_sweep(sweep, tmp_path, workers=2, stop_after=2, progress=False)
    assert res.stopped
    done1 = [r.name for r in sweep.runs if (tmp_path / r.name / DONE).exists()]
    assert {"height=0.5__young=1e+07", "height=0.5__young=2e+07"} <= set(done1)
    first = mtimes(tmp_path, done1)
    res = run_sweep(sweep, tmp_path, scheduler=scheduler, progress=False)
    assert res.count("done") == 4
    assert all(res.records[n]["how"] == "skipped" for n in done1) and mtimes(tmp_path, done1) == first
    assert all(res.records[r.name]["how"] in ("resumed", "fresh") for r in sweep.runs if r.name not in done1)


def test_cli_sweep_against_a_scheduler(scheduler, tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text('base = "case.toml"\n[grid]\n"scenario.height" = [0.5]\n"material.poisson" = [0.2, 0.3]\n')
    import tomli_w

    (tmp_path / "case.toml").write_text(tomli_w.dumps(BASE))
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--dry-run"]) == 0
    assert "height=0.5__poisson=0.2" in capsys.readouterr().out and not (tmp_path / "o").exists()
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--scheduler", scheduler, "--no-progress"]) == 0
    assert "done 2/2, failed 0" in capsys.readouterr().out
    rows = read_summary(tmp_path / "o" / "summary.csv")
    for r, nu in zip(rows, (0.2, 0.3)):
        assert abs(float(r["k0_mean"]) / (nu / (1 - nu)) - 1) < 0.05


def test_trapdoor_summary_and_comparison_figures(tmp_path):
    # synthetic trapdoor folders with known GRCs and settlement fields stand in for solver runs
    from mesosph.post.synthetic import SyntheticCase, write_synthetic_run
    from mesosph.sweep.figures import _H_over_B
    from mesosph.sweep.task import trapdoor_post

    runs = []
    for hb, pattern in ((1.0, "trapezoid"), (2.0, "equal")):
        for phi, rho_min, lam in ((10.0, 0.4 / hb, 2.0 * hb), (30.0, 0.2 / hb, 1.0 * hb)):
            name = f"h_over_b={hb:g}__phi_g_deg={phi:g}"
            case = SyntheticCase(pattern=pattern, H_over_B=hb, Hm_over_B=1.5, rho_min=rho_min, lambda_rec=lam,
                                 spacing=0.03, snapshot_Deltas=(0.0, 0.2))
            write_synthetic_run(tmp_path / name, case)
            summary = json.loads((tmp_path / name / "summary.json").read_text())
            for k in ("rho_min", "lambda_rec"):  # the numbers must come from grc.csv
                summary.pop(k)
            (tmp_path / name / "summary.json").write_text(json.dumps(summary))
            marker = {"case_sha256": name, "run_time_s": 2.0, "post": trapdoor_post(tmp_path / name)}
            (tmp_path / name / DONE).write_text(json.dumps(marker))
            runs.append(RunSpec(name, {"scenario.h_over_b": hb, "material.phi_g_deg": phi}, {}, name))
    sweep = Sweep(runs, ["scenario.h_over_b", "material.phi_g_deg"])
    csv_path, figs, notes = write_summary(sweep, tmp_path)
    rows = read_summary(csv_path)
    assert [float(r["rho_min"]) for r in rows] == pytest.approx([0.4, 0.2, 0.2, 0.1], abs=1e-6)
    assert [float(r["lambda_rec"]) for r in rows] == pytest.approx([2.0, 1.0, 4.0, 2.0], rel=1e-3)
    assert [r["pattern"] for r in rows] == ["trapezoid"] * 2 + ["equal settlement"] * 2
    assert all(0.5 < float(r["Hc_over_B"]) < 1.5 for r in rows[2:])  # the ESP lies below Hm = 1.5 B
    assert all(r["status"] == "done" and "post_error" not in r for r in rows)
    assert sorted(p.name for p in figs) == ["grc_by_H_over_B.png", "grc_by_phi_g.png", "rho_min_lambda_rec_vs_phi_g.png"]
    assert all(p.stat().st_size > 10_000 for p in figs) and not notes
    assert _H_over_B({}, {}, {"geometry": {"H": 0.3, "B": 0.15}}) == 2.0  # the Runner's nested geometry
    assert _H_over_B({}, {"scenario": {"h_over_b": 3}}, {"H": 0.3, "B": 0.15}) == 3.0
    assert trapdoor_post(tmp_path / "nowhere") == {}


def test_summary_shows_filtered_states_and_flags_load_transients(tmp_path):
    # two synthetic runs with the same GRC, one with a frame at ρ = 0 (the door losing contact):
    # summary.csv gives both the filtered numbers of the clean curve; only the dip is flagged
    import numpy as np

    from mesosph.post.grc import grc_metrics
    from mesosph.post.synthetic import SyntheticCase, synthetic_rho, write_synthetic_run

    runs = []
    for name, dips in (("clean", ()), ("dip", (0.12,))):
        case = SyntheticCase(pattern="triangle", H_over_B=1.0, spacing=0.03, snapshot_Deltas=(0.0, 0.2),
                             grc_filter_window=0.01, grc_dips=dips)
        write_synthetic_run(tmp_path / name, case)
        (tmp_path / name / DONE).write_text(json.dumps({"case_sha256": name, "run_time_s": 1.0}))
        runs.append(RunSpec(name, {"scenario.h_over_b": 1.0}, {}, name))
    csv_path, _, _ = write_summary(Sweep(runs, ["scenario.h_over_b"]), tmp_path, figures=False)
    rows = {r["run"]: r for r in read_summary(csv_path)}
    d = np.arange(0.0, case.Delta_final + 0.5 * case.grc_step, case.grc_step)
    clean = grc_metrics(d, synthetic_rho(d, case), 0.01)
    for name in ("clean", "dip"):
        for k in ("rho_min", "Delta_at_min", "rho_final", "lambda_rec"):
            assert float(rows[name][k]) == pytest.approx(getattr(clean, k), rel=1e-9), (name, k)
    assert rows["dip"]["load_transients"] == "true" and float(rows["dip"]["rho_min_raw"]) == 0.0
    assert rows["clean"]["load_transients"] == "false"
    assert float(rows["clean"]["rho_min_raw"]) == pytest.approx(0.2, abs=1e-12)
