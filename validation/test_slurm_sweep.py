"""``mesosph sweep --cluster slurm`` through a real Slurm (``make validate-cluster``, root, ~2 min).

A single-node Slurm (``slurm_node.py``: controller and one node with 2 CPUs) runs the four
columns of ``slurm_sweep.toml`` as Slurm jobs of dask-jobqueue's ``SLURMCluster``. Mid-run of the
long column, its job is cancelled with ``scancel``; Dask hands the run to the next worker, which
resumes it from its checkpoint. The sweep must finish with every run done once, and every run's
series must be byte for byte that of the same sweep on a LocalCluster (bitwise restart).
"""

import json
import os
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from slurm_node import slurm_node  # noqa: E402

SWEEP = HERE / "slurm_sweep.toml"
RUNS = ["long", "soft", "stiff", "short"]
#: the long column has 67 chunks; its job is cancelled once its checkpoint is past this many
CANCEL_AFTER_CHUNKS = 24
#: the run of the walltime test: about three times the 1-minute time limit of its jobs at the
#: rate measured by the local sweep (whose runs share the cores: a run alone goes up to twice as fast)
WALLTIME_RUN_S = 180
MESOSPH = [sys.executable, "-m", "mesosph.cli"]


def squeue(env, *args) -> list[str]:
    r = subprocess.run(["squeue", "-h", *args], env=env, capture_output=True, text=True, check=True)
    return [ln.split() for ln in r.stdout.splitlines() if ln.strip()]


def job_of(pid: int) -> str:
    """The Slurm job a process belongs to (its SLURM_JOB_ID)."""
    env = dict(kv.split("=", 1) for kv in Path(f"/proc/{pid}/environ").read_text().split("\0") if "=" in kv)
    return env["SLURM_JOB_ID"]


def checkpoint_chunks(run: Path) -> int:
    try:
        return json.loads((run / "checkpoint" / "latest.json").read_text())["state"]["chunks"]
    except (OSError, ValueError, KeyError):
        return 0


@pytest.fixture(scope="module")
def slurm(tmp_path_factory):
    with slurm_node(tmp_path_factory.mktemp("slurm")) as env:
        yield env


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    """The same sweep on a LocalCluster of 2 workers × 1 thread: the reference."""
    out = tmp_path_factory.mktemp("local") / "sweep"
    r = subprocess.run([*MESOSPH, "sweep", str(SWEEP), "--out", str(out), "--workers", "2", "--threads-per-run", "1",
                        "--no-progress"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out


def test_a_sweep_through_slurm_survives_a_cancelled_job(slurm, local, tmp_path):
    env = {**slurm, "RAYON_NUM_THREADS": "1"}
    out = tmp_path / "sweep"
    t0 = time.perf_counter()
    sweep = subprocess.Popen([*MESOSPH, "sweep", str(SWEEP), "--out", str(out), "--cluster", "slurm", "--no-progress"],
                             env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        long = out / "long"
        while checkpoint_chunks(long) < CANCEL_AFTER_CHUNKS:
            assert sweep.poll() is None, sweep.communicate()
            assert time.perf_counter() - t0 < 240, "the long run did not get going"
            time.sleep(0.1)
        started = json.loads((long / "meta.json").read_text())["started"]
        job = job_of(int((long / ".lock").read_text()))
        assert [job, "RUNNING"] in [j for j in squeue(env, "-o", "%i %T")]
        subprocess.run(["scancel", job], env=env, check=True)
        cancelled_at = checkpoint_chunks(long)
        stdout, stderr = sweep.communicate(timeout=300)
    finally:
        if sweep.poll() is None:
            sweep.kill()
    wall = time.perf_counter() - t0
    assert sweep.returncode == 0, stderr
    assert "done 4/4, failed 0" in stdout
    print(f"\nslurm sweep with one job cancelled at chunk {cancelled_at}/67 of the long run: {wall:.1f} s")
    # the cancelled job is gone, and so is every other once the sweep ended
    assert squeue(env) == []
    assert "CANCELLED" in (out / "slurm-logs" / f"mesosph-{job}.err").read_text()
    for name in RUNS:
        done = json.loads((out / name / "sweep_done.json").read_text())
        meta = json.loads((out / name / "meta.json").read_text())
        if name == "long":  # resumed once, from its checkpoint, not started again
            assert done["how"] == "resumed" and meta["resumed"] == 1 and meta["started"] == started
        else:
            assert done["how"] == "fresh" and "resumed" not in meta
        assert meta["threads"] == 1
        # bitwise the same run as on the LocalCluster, whatever the jobs did
        for f in ("series/main.csv", "case.resolved.toml"):
            assert (out / name / f).read_bytes() == (local / name / f).read_bytes(), (name, f)
        s, ref = (json.loads((d / name / "summary.json").read_text()) for d in (out, local))
        assert {k: v for k, v in s.items() if "time" not in k and "per_s" not in k} == \
               {k: v for k, v in ref.items() if "time" not in k and "per_s" not in k}
    rows = (out / "summary.csv").read_text().splitlines()
    assert len(rows) == 5 and all(",done," in r for r in rows[1:])


def test_a_run_longer_than_the_walltime_resumes_in_the_next_job(slurm, local, tmp_path):
    """One column of ~3 min at 1 thread in jobs of 1 minute: Slurm kills its job at the time
    limit, the sweep submits the next job, which resumes the run from its checkpoint. The column
    is as wide as the machine's speed (the long column of ``local``, particle-steps/s) needs."""
    import tomli_w

    rate = json.loads((local / "long" / "summary.json").read_text())["particle_steps_per_s"]
    # dx = 11 mm, H = 1 m: 91 layers, ~6,100 steps; n_w² columns of them for WALLTIME_RUN_S
    n_w = max(4, round((WALLTIME_RUN_S * rate / (91 * 6100)) ** 0.5))
    print(f"\n{rate:.3g} particle-steps/s at 1 thread: a column of {n_w} × {n_w} × 91 particles")
    data = tomllib.loads(SWEEP.read_text())
    data["runs"] = [{"label": "walltime", "sph.dx": 0.011, "scenario.width": 0.011 * n_w}]
    data["cluster"]["slurm"].update(walltime="1", max_jobs=1)
    f = tmp_path / "walltime.toml"
    f.write_text(tomli_w.dumps(data))
    out = tmp_path / "sweep"
    t0 = time.perf_counter()
    r = subprocess.run([*MESOSPH, "sweep", str(f), "--out", str(out), "--cluster", "slurm", "--no-progress"],
                       env={**slurm, "RAYON_NUM_THREADS": "1"}, capture_output=True, text=True, timeout=600)
    print(f"slurm sweep of one run through 1-minute jobs: {time.perf_counter() - t0:.1f} s")
    assert r.returncode == 0, r.stderr
    logs = [p.read_text() for p in sorted((out / "slurm-logs").glob("mesosph-*.err"))]
    assert sum("DUE TO TIME LIMIT" in t for t in logs) >= 1 and len(logs) >= 2
    meta = json.loads((out / "walltime" / "meta.json").read_text())
    assert meta["resumed"] >= 1 and json.loads((out / "walltime" / "sweep_done.json").read_text())["how"] == "resumed"
    # resumed, not repeated: every series row once, in time order; the column's physics holds
    rows = (out / "walltime" / "series" / "main.csv").read_text().splitlines()
    t = [float(row.split(",")[0]) for row in rows[1:]]
    assert all(b > a for a, b in zip(t, t[1:]))
    s = json.loads((out / "walltime" / "summary.json").read_text())
    assert s["n_particles"] == n_w * n_w * 91
    assert abs(s["k0_mean"] / (0.3 / 0.7) - 1) < 0.05  # K0 = ν/(1 − ν)
    assert s["sigma_zz_max_error_over_gammaH"] < 0.03


def test_sbatch_refusing_the_jobs_is_a_clear_error(slurm, tmp_path):
    text = SWEEP.read_text().replace('queue = "debug"', 'queue = "nosuchpartition"')
    f = tmp_path / "bad.toml"
    f.write_text(text)
    r = subprocess.run([*MESOSPH, "sweep", str(f), "--out", str(tmp_path / "o"), "--cluster", "slurm", "--no-progress"],
                       env=slurm, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert "a Slurm job could not be submitted" in r.stderr and "invalid partition" in r.stderr.lower(), r.stderr
    assert "Traceback" not in r.stderr
