"""Run folders: files, physics of the example cases, resume bit for bit, failure reports."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from mesosph import RunFailed, Simulation, parse_case, preset, resume
from mesosph.outputs import read_series
from mesosph.runner import Runner
from mesosph.scenarios import build

COLUMN = {
    "run": {"name": "t", "chunk_steps": 50, "progress": False},
    "output": {"snapshot_every": 0.05, "checkpoint_every_chunks": 4},
    "sph": {"dx": 0.05},
    "material": {"type": "elastic", "density": 1600.0, "young": 20e6, "poisson": 0.3},
    "scenario": {"type": "column", "width": 0.15, "height": 1.0},
}


def test_column_run_folder_and_geostatic_result(tmp_path):
    # T1 through the whole front end: the base carries the weight (ρgH per area) within 1 %
    # and σzz follows −ρg(H − z) within 3 % away from the ends at this coarse Δx = 5 cm.
    s = Runner(parse_case(COLUMN), tmp_path / "col").run()
    out = tmp_path / "col"
    for f in ("case.resolved.toml", "meta.json", "series/main.csv", "run.pvd", "summary.json"):
        assert (out / f).exists(), f
    meta = json.loads((out / "meta.json").read_text())
    assert meta["n_particles"] == 3 * 3 * 20
    # the installed distribution's version, and the source revision the extension was built from
    import importlib.metadata
    import re

    from mesosph._core import build_info

    assert meta["mesosph_version"] == importlib.metadata.version("mesosph") == build_info()["version"]
    assert meta["git_hash"] == build_info()["git_hash"]
    assert re.fullmatch(r"[0-9a-f]{7,40}(-dirty)?|not built from a git checkout", meta["git_hash"]), meta["git_hash"]
    ser = read_series(out / "series" / "main.csv")
    assert abs(ser["base_pressure_over_gammaH"][-1] - 1.0) < 0.01
    assert s["sigma_zz_max_error_over_gammaH"] < 0.03
    assert abs(s["k0_mean"] / (0.3 / 0.7) - 1) < 0.05
    assert len(list((out / "vtu").glob("*.vtu"))) == len(list((out / "snapshots").glob("*.npz"))) >= 2
    import meshio

    m = meshio.read(sorted((out / "vtu").glob("*.vtu"))[-1])
    assert m.point_data["stress"].shape == (180, 6)


def test_resume_reproduces_uninterrupted_series(tmp_path, record_measure):
    case = parse_case(COLUMN)
    Runner(case, tmp_path / "a").run()
    r = Runner(case, tmp_path / "b")
    assert r.run(max_chunks=7) is None  # "killed" between checkpoints (every 4 chunks)
    resume(tmp_path / "b", progress=False)
    a = (tmp_path / "a" / "series" / "main.csv").read_text()
    b = (tmp_path / "b" / "series" / "main.csv").read_text()
    record_measure("py.column_resume_bitwise", a == b, "bitwise")
    assert a == b


#: a tiny trapdoor (460 particles, Drucker–Prager, door at 10× the seed's speed; about 7 s on 2
#: threads) with a grc.csv, the extra table a resume must continue byte for byte
TINY_TRAPDOOR = {
    "run": {"name": "tiny-trapdoor", "chunk_steps": 20, "progress": False},
    "output": {"snapshot_every": 0.1, "checkpoint_every_chunks": 5, "vtu": False},
    "sph": {"dx": 0.03},
    "material": {"type": "drucker_prager", "density": 1600.0, "young": 10e6, "poisson": 0.3, "phi_deg": 35.0},
    "scenario": {"type": "trapdoor", "h_over_b": 1.0, "slab_layers": 4, "door_schedule": "seed", "time_scale": 10.0,
                 "equilibrium_max_time": 0.3},
}
#: summary.json entries that measure the machine, not the run
WALL_CLOCK = ("wall_time_s", "particle_steps_per_s", "timers_s")


def _chunks(run_dir) -> int:
    try:
        return json.loads((run_dir / "checkpoint" / "latest.json").read_text())["state"]["chunks"]
    except (OSError, ValueError, KeyError):
        return 0


def test_kill_9_and_resume_write_the_same_bytes(tmp_path, record_measure):
    # The uninterrupted run, then the same case killed with SIGKILL at about 60 % of its chunks
    # (wherever the kill lands between two checkpoints) and resumed from the command line.
    import tomli_w

    case = tmp_path / "tiny.toml"
    case.write_text(tomli_w.dumps(TINY_TRAPDOOR))
    cli = [sys.executable, "-m", "mesosph.cli", "run"]
    env = {**os.environ, "RAYON_NUM_THREADS": "2"}
    subprocess.run(cli + [str(case), "--out", str(tmp_path / "a"), "--no-progress"], check=True, env=env,
                   capture_output=True)
    total = _chunks(tmp_path / "a")
    p = subprocess.Popen(cli + [str(case), "--out", str(tmp_path / "b"), "--no-progress"], env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    while _chunks(tmp_path / "b") < 0.6 * total and p.poll() is None:
        time.sleep(0.005)
    p.send_signal(signal.SIGKILL)
    assert p.wait() == -signal.SIGKILL, "the run ended before it could be killed"
    assert not (tmp_path / "b" / "summary.json").exists() and _chunks(tmp_path / "b") < total
    subprocess.run(cli + ["--resume", str(tmp_path / "b"), "--no-progress"], check=True, env=env, capture_output=True)
    a, b = tmp_path / "a", tmp_path / "b"
    same = all((a / f).read_bytes() == (b / f).read_bytes() for f in ("grc.csv", "series/main.csv"))
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    same_summary = {k: v for k, v in sa.items() if k not in WALL_CLOCK} == {k: v for k, v in sb.items() if k not in WALL_CLOCK}
    record_measure("py.kill9_resume_bytes_identical", same and same_summary, "byte-identical")
    for f in ("grc.csv", "series/main.csv"):
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
        assert b"\r" not in (a / f).read_bytes()
    assert sa["rho0"] > 0.9 and len((a / "grc.csv").read_text().splitlines()) > 100
    assert {k: v for k, v in sa.items() if k not in WALL_CLOCK} == {k: v for k, v in sb.items() if k not in WALL_CLOCK}
    assert json.loads((b / "meta.json").read_text())["resumed"] == 1


def test_existing_folder_is_not_overwritten(tmp_path):
    case = parse_case(COLUMN)
    r = Runner(case, tmp_path / "a")
    r.run(max_chunks=1)
    from mesosph import CaseError

    with pytest.raises(CaseError, match="already exists"):
        Runner(case, tmp_path / "a")


def test_a_run_folder_in_use_by_another_process_is_refused_and_freed_by_its_death(tmp_path):
    """A second writer of a live run folder stops before touching it, naming the holder's pid; a
    holder killed with SIGKILL leaves no stale lock (the run then goes ahead)."""
    from mesosph import CaseError

    case = parse_case(COLUMN)
    out = tmp_path / "a"
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time; from pathlib import Path; "
                               "from mesosph.runlock import RunLock; lock = RunLock.acquire(Path(sys.argv[1])); "
                               "print('locked', flush=True); time.sleep(60)", str(out)],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(CaseError, match=f"in use by another mesosph process \\(pid {holder.pid}\\)"):
            Runner(case, out)
        assert not (out / "meta.json").exists()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    r = Runner(case, out)
    r.run(max_chunks=1)
    with pytest.raises(CaseError, match="already exists"):  # released at the end of run(): the next check speaks
        Runner(case, out)


def test_instability_stops_with_report_and_keeps_checkpoint(tmp_path):
    bad = {**COLUMN, "limits": {"max_speed": 1e-4}}  # the settling column exceeds it at once
    with pytest.raises(RunFailed, match="speed"):
        Runner(parse_case(bad), tmp_path / "f").run()
    rep = json.loads((tmp_path / "f" / "failure.json").read_text())
    assert rep["step"] >= 1 and rep["count"] >= 1 and rep["particles"][0]["id"] >= 0
    assert rep["last_checkpoint"] and (tmp_path / "f" / "checkpoint" / "latest.json").exists()
    assert (tmp_path / "f" / "series" / "main.csv").exists()


def test_cli_run_failure_exit_code(tmp_path, root):
    f = tmp_path / "bad.toml"
    f.write_text((root / "examples" / "column.toml").read_text() + "\n[limits]\nmax_speed = 1e-4\n")
    r = subprocess.run([sys.executable, "-m", "mesosph.cli", "run", str(f), "--out", str(tmp_path / "o"), "--no-progress"],
                       capture_output=True, text=True)
    assert r.returncode == 3 and "failure.json" in r.stderr and "Traceback" not in r.stderr


def test_same_result_with_one_and_two_threads(record_measure):
    case = preset("collapse-quick", {"sph": {"dx": 0.01}})
    b = build(case)
    out = []
    for t in (1, 2):
        s = Simulation(json.dumps(b.world), b.x, b.volume, b.stress, b.velocity, threads=t)
        s.advance(60)
        out.append((s.field("position"), s.field("stress"), s.wall_forces()))
    same = np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1]) and out[0][2] == out[1][2]
    record_measure("py.thread_count_independent", same, "bitwise")
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])
    assert out[0][2] == out[1][2]


def test_collapse_coarse_runout(tmp_path, record_measure):
    # T3 coarse (Δx = 1 cm, 800 particles): the toe lands within ±25 % of the measured 0.44 m
    # (a loose bound at this spacing; the validation command checks ±5 % and RMS < 5 mm at
    # 2.5 mm; the measured values are in docs/verification.md).
    case = preset("collapse-quick", {"sph": {"dx": 0.01}, "run": {"progress": False}, "output": {"vtu": False, "snapshot_every": 0.5}})
    s = Runner(case, tmp_path / "c").run()
    record_measure("t3.dx10mm.particles", s["n_particles"], "—")
    record_measure("t3.dx10mm.toe_m", s["toe_m"], "0.44 m", reference=0.44)
    record_measure("t3.dx10mm.toe_error", s["toe_error"], "±25 %")
    record_measure("t3.dx10mm.surface_rms_m", s["surface_rms_m"], "< 10 mm")
    record_measure("t3.dx10mm.farthest_particle_m", s["farthest_particle_m"], "—")
    assert abs(s["toe_error"]) < 0.25, s["toe_m"]
    assert s["surface_rms_m"] < 0.01


def test_stage_switches_when_a_measured_pressure_reaches_its_target(tmp_path):
    # The column settles under viscous damping; the stage must end as soon as the base pressure
    # is within 1 % of γH (and not before), long before its 2 s duration.
    case = parse_case({**COLUMN, "stages": [{"name": "settle", "duration": 2.0, "damping": {"type": "viscous", "xi": 0.05},
                                            "until": {"measure": "base_pressure_over_gammaH", "target": 1.0, "tolerance": 0.01}}]})
    s = Runner(case, tmp_path / "m").run()
    st = s["stages"][0]
    assert st["ended_by"].startswith("base_pressure_over_gammaH within 1 %")
    assert st["t_end"] < 1.0
    ser = read_series(tmp_path / "m" / "series" / "main.csv")
    assert abs(ser["base_pressure_over_gammaH"][-1] - 1.0) <= 0.01
    assert abs(ser["base_pressure_over_gammaH"][-2] - 1.0) > 0.01


def test_a_stage_takes_its_own_cfl_number_and_keeps_it_on_resume(tmp_path):
    # stage I at scenario.equilibrium_cfl = 0.2, stage II at sph.cfl = 0.4: the time step is
    # C·h/(c + |v|max) (the CFL criterion decides it in this bed), so dt·c/h is C within the
    # bed's |v|max/c, and a run resumed in stage I continues at stage I's C
    case = preset("quick", {"sph": {"dx": 0.0375, "cfl": 0.4}, "run": {"progress": False, "chunk_steps": 10},
                            "scenario": {"equilibrium_cfl": 0.2, "stroke_over_b": 0.004, "equilibrium_min_time": 0.04,
                                         "equilibrium_max_time": 0.05},
                            "output": {"vtu": False, "checkpoint_every_chunks": 2}})
    h = case.sph.h_over_dx * case.sph.dx
    seen: dict[str, list[float]] = {}

    def spy(r):
        inner = r.built.before_chunk

        def before(sim, name, t):
            seen.setdefault(name, []).append(sim.dt * sim.sound_speed / h)
            if inner:
                inner(sim, name, t)
        r.built.before_chunk = before
        return r

    assert spy(Runner(case, tmp_path / "r", progress=False)).run(max_chunks=4) is None
    spy(Runner(None, tmp_path / "r", resume=True, progress=False)).run()
    # the first value of each stage is the previous step's, so it is left out
    s1, s2 = np.array(seen["equilibrium"][1:]), np.array(seen["loading"][1:])
    assert len(s1) > 4 and len(s2) > 4
    assert s1.max() <= 0.2 and s1.min() > 0.2 * 0.99, (s1.min(), s1.max())
    assert s2.max() <= 0.4 and s2.min() > 0.4 * 0.99, (s2.min(), s2.max())
