"""One sweep task: run (or skip, or resume) one resolved case in its run folder.

:func:`run_one` is a pure function of (resolved case dict, run folder, threads), so it runs on
any Dask worker that sees the same file system. Its markers make a sweep resumable:

* ``sweep_done.json``   – finished; holds the sha256 of the resolved case (skip if unchanged)
  and, for trapdoor runs, Hc/B and the deformation pattern (``post``)
* ``sweep_failed.json`` – failed; holds the error message (not retried unless asked)
* ``checkpoint/latest.json`` without a done marker – interrupted; resumed if the case is unchanged
"""

from __future__ import annotations

import json
import shutil
import time
import tomllib
import traceback
from pathlib import Path

from ..outputs import atomic_write_json
from .spec import case_sha256

DONE = "sweep_done.json"
FAILED = "sweep_failed.json"
TOPIC = "mesosph-sweep"
#: files and folders of a run folder (what a fresh start clears)
RUN_FILES = ("case.resolved.toml", "meta.json", "summary.json", "failure.json", "run.pvd", "grc.csv",
             "series", "vtu", "snapshots", "checkpoint", DONE, FAILED)


def read_marker(path: Path) -> dict | None:
    """A marker's content, or None when absent or unreadable."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def folder_sha256(out: Path) -> str | None:
    """sha256 of the case a run folder was started with (from ``case.resolved.toml``)."""
    try:
        return case_sha256(tomllib.loads((out / "case.resolved.toml").read_text()))
    except (OSError, ValueError):
        return None


def marker_status(out: Path, sha: str, retry_failed: bool = False) -> str | None:
    """'done' or 'failed' when a marker for this very case means the run is not to be started."""
    done = read_marker(out / DONE)
    if done and done.get("case_sha256") == sha:
        return "done"
    failed = read_marker(out / FAILED)
    if failed and failed.get("case_sha256") == sha and not retry_failed:
        return "failed"
    return None


def _event(out: Path, what: str) -> None:
    """Tell the client (through the scheduler's event log) that a run started."""
    try:
        from distributed import get_worker

        get_worker().log_event(TOPIC, {"sweep": str(out.parent), "run": out.name, "event": what})
    except ValueError:  # not on a worker (called directly)
        pass


def _clear(out: Path) -> None:
    for n in RUN_FILES:
        p = out / n
        if p.is_dir():
            shutil.rmtree(p)
        else:
            p.unlink(missing_ok=True)


def record_failure(out: Path, sha: str, error: BaseException | str, run_time_s: float = 0.0, tb: str = "") -> dict:
    """Write ``sweep_failed.json`` and return the task record."""
    kind = type(error).__name__ if isinstance(error, BaseException) else "Error"
    msg = str(error) or kind
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / FAILED, {"case_sha256": sha, "kind": kind, "error": msg, "run_time_s": run_time_s,
                                     "failed": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "traceback": tb})
    return {"run": out.name, "status": "failed", "how": "failed", "error": msg, "run_time_s": run_time_s}


def trapdoor_post(out: Path) -> dict:
    """Hc/B and the deformation pattern of a finished trapdoor run (last snapshot, ``mesosph.post``);
    empty for runs without a GRC, ``{"post_error": ...}`` when the analysis fails."""
    if not (out / "grc.csv").is_file():
        return {}
    try:
        from ..post.fields import deformation_pattern
        from ..post.rundir import load_run

        run = load_run(out)
        pr = deformation_pattern(run.snapshot(-1), run.geometry)
        return {"Hc_over_B": pr.Hc / run.geometry.B, "pattern": pr.pattern}
    except Exception as e:  # noqa: BLE001 - a post-processing problem must not fail the run
        return {"post_error": f"{type(e).__name__}: {e}"}


def run_one(case: dict, out_dir: str, threads: int | None = None, *, retry_failed: bool = False,
            max_chunks: int | None = None) -> dict:
    """Run one resolved case in ``out_dir``; returns ``{run, status, how, run_time_s, error}``.

    ``status`` is 'done', 'failed' or 'interrupted' (``max_chunks`` reached, a test hook);
    ``how`` is 'skipped', 'resumed' or 'fresh'. Never raises for a failing run.
    """
    from ..config import parse_case
    from ..runner import Runner

    out = Path(out_dir)
    sha = case_sha256(case)
    known = marker_status(out, sha, retry_failed)
    if known:
        m = read_marker(out / (DONE if known == "done" else FAILED)) or {}
        return {"run": out.name, "status": known, "how": "skipped", "error": m.get("error", ""),
                "run_time_s": m.get("run_time_s", 0.0)}
    out.mkdir(parents=True, exist_ok=True)
    failed = read_marker(out / FAILED) or {}
    resumable = ((out / "checkpoint" / "latest.json").exists() and folder_sha256(out) == sha
                 and not (failed.get("case_sha256") == sha and failed.get("kind") == "RunFailed"))
    t0 = time.perf_counter()
    _event(out, "started")
    try:
        if resumable:
            (out / FAILED).unlink(missing_ok=True)
            runner, how = Runner(None, out, resume=True, threads=threads, progress=False), "resumed"
        else:
            _clear(out)
            runner, how = Runner(parse_case(case), out, force=True, threads=threads, progress=False), "fresh"
        summary = runner.run(max_chunks=max_chunks)
    except Exception as e:  # noqa: BLE001 - any failure is recorded, never propagated
        tb = "".join(traceback.format_exception(e)[-6:])
        return record_failure(out, sha, e, time.perf_counter() - t0, tb)
    dt = time.perf_counter() - t0
    if summary is None:
        return {"run": out.name, "status": "interrupted", "how": how, "error": "", "run_time_s": dt}
    atomic_write_json(out / DONE, {"case_sha256": sha, "how": how, "run_time_s": summary.get("wall_time_s", dt),
                                   "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                                   "post": trapdoor_post(out)})
    return {"run": out.name, "status": "done", "how": how, "error": "", "run_time_s": summary.get("wall_time_s", dt)}
