"""The GRC fit: the free parameters against a measured ground reaction curve, one trapdoor run
per evaluation.

* Optimiser: ``scipy.optimize.differential_evolution`` (derivative-free, bounded) with
  ``updating="deferred"``, so that every generation is one batch of candidates; its ``workers``
  map hands the batch to the sweep machinery (:func:`mesosph.sweep.run_one` on a Dask
  ``LocalCluster`` or ``--scheduler``), which runs the candidates in parallel.
* Budget: ``target.max_runs`` evaluations in all (the initial population — a Latin hypercube
  with the start as its first member — and the generations that fit in the budget).
* Cache: every evaluated run is kept in ``DIR/grc_runs/<key>/``, ``key`` a hash of its parameter
  values; a run already there (``grc_eval.json`` for the same resolved case) is read, not run
  again. The optimiser is seeded, so a killed calibration run again proposes the same candidates
  and resumes where it stopped (a run killed half-way resumes from its checkpoint).
* Misfit: RMS of ρ_model(Δ) − ρ_target over the target's points, the model's GRC filtered with
  the case's running median (``scenario.grc_filter_window``) as ``mesosph report`` does.
"""

from __future__ import annotations

import csv
import hashlib
import json
import time
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..outputs import atomic_write_json
from .search import evolve
from .spec import GrcTarget, Param, with_values

#: misfit of a run that failed or whose GRC does not reach the target's last Δ
FAILED_MISFIT = 10.0
RUNS = "grc_runs"
EVAL = "grc_eval.json"

#: runs a batch [(resolved case, run folder)], calling ``done(i, record)`` as each run ends
#: (record: at least "status"; "run_time_s", "error")
BatchRunner = Callable[[list[tuple[dict, Path]], Callable[[int, dict], None]], None]


def param_key(values: dict[str, float]) -> str:
    """The cache key of a parameter set: sha256 of its canonical JSON (full float precision)."""
    text = json.dumps({k: float(v) for k, v in sorted(values.items())}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def model_grc(run_dir: Path, window: float) -> tuple[np.ndarray, np.ndarray]:
    """The loading stage of a run's GRC, running-median filtered over ``window`` (in Δ)."""
    from ..post.grc import running_median, stage_two
    from ..post.rundir import read_csv_columns

    c = read_csv_columns(Path(run_dir) / "grc.csv")
    d, r = stage_two(c["Delta"], c["rho"])
    return d, running_median(d, r, window)


def grc_misfit(d: np.ndarray, r: np.ndarray, target_d: np.ndarray, target_r: np.ndarray) -> float:
    """RMS of ρ_model − ρ_target at the target's Δ; FAILED_MISFIT if the model stops short."""
    if d.size < 2 or d[-1] < target_d[-1] - 1e-3:
        return FAILED_MISFIT
    return float(np.sqrt(np.mean((np.interp(target_d, d, r) - target_r) ** 2)))


def dask_runner(stack: ExitStack, scheduler: str | None, workers: int | None, threads_per_run: int) -> BatchRunner:
    """A batch runner on the sweep machinery: :func:`mesosph.sweep.run_one` per run on Dask."""
    from ..sweep.execute import _client
    from ..sweep.task import run_one

    client = None

    def run(batch: list[tuple[dict, Path]], done: Callable[[int, dict], None]) -> None:
        nonlocal client
        from distributed import as_completed

        if client is None:  # started on the first batch that has runs to do
            client = _client(stack, scheduler, workers, threads_per_run)
        futures = {client.submit(run_one, case, str(folder), threads_per_run, pure=False): i
                   for i, (case, folder) in enumerate(batch)}
        for f in as_completed(futures):
            try:
                rec = f.result()
            except Exception as e:  # noqa: BLE001 - e.g. a killed worker: the run counts as failed
                rec = {"status": "failed", "error": f"{type(e).__name__}: {e}"}
            done(futures[f], rec)

    return run


def serial_runner(evaluate: Callable[[dict, Path], dict]) -> BatchRunner:
    """A batch runner that calls ``evaluate(case, run_dir)`` in turn (tests, custom evaluators)."""

    def run(batch, done):
        for i, (case, folder) in enumerate(batch):
            done(i, evaluate(case, folder))

    return run


@dataclass
class Evaluation:
    n: int
    key: str
    values: dict[str, float]
    misfit: float
    status: str
    cached: bool
    run_time_s: float
    error: str = ""


class GrcProblem:
    """Candidates → cached or fresh trapdoor runs → misfits; the log of every evaluation."""

    def __init__(self, target: GrcTarget, params: list[Param], material: dict, out: Path, runner: BatchRunner,
                 progress=None):
        from ..config import case_to_dict, parse_case

        self.target, self.params, self.material = target, params, material
        self.out = Path(out).absolute()
        self.runs = self.out / RUNS
        self.runs.mkdir(parents=True, exist_ok=True)
        self.runner, self.progress = runner, progress
        self.log: list[Evaluation] = []
        self._resolve = lambda m: case_to_dict(parse_case({**target.case, "material": m}))
        self.window = float(parse_case(target.case).scenario.grc_filter_window)

    def values(self, u) -> dict[str, float]:
        return {p.key: p.to_value(x) for p, x in zip(self.params, u)}

    def case_of(self, values: dict[str, float]) -> dict:
        case = self._resolve(with_values(self.material, values))
        case.setdefault("run", {})["name"] = "grc-" + param_key(values)
        return case

    def _cached(self, folder: Path, sha: str) -> dict | None:
        try:
            rec = json.loads((folder / EVAL).read_text())
        except (OSError, ValueError):
            return None
        return rec if rec.get("case_sha256") == sha else None

    def evaluate(self, us: list[np.ndarray]) -> list[float]:
        """Misfits of a batch of candidates (internal coordinates); runs only the uncached ones."""
        from ..sweep.spec import case_sha256

        items = []
        for u in us:
            values = self.values(u)
            key = param_key(values)
            case = self.case_of(values)
            items.append((values, key, case, case_sha256(case)))
        todo = {}
        for values, key, case, sha in items:
            folder = self.runs / key
            if self._cached(folder, sha) is None and key not in todo:
                todo[key] = (case, folder)
        fresh = {}
        if todo:
            keys = list(todo)
            by_key = {key: (values, sha) for values, key, _, sha in items}

            def done(i: int, run: dict) -> None:  # the record is written as soon as the run ends
                key = keys[i]
                fresh[key] = self._record(self.runs / key, *by_key[key], run)

            self.runner(list(todo.values()), done)
        out, counted = [], set()
        for values, key, case, sha in items:
            folder = self.runs / key
            cached = key not in fresh or key in counted
            counted.add(key)
            rec = fresh.get(key) or self._cached(folder, sha)
            if rec is None:
                rec = self._record(folder, values, sha, {"status": "failed", "error": "not run"})
            ev = Evaluation(len(self.log) + 1, key, values, rec["misfit"], rec["status"], cached,
                            float(rec.get("run_time_s") or 0.0), rec.get("error", ""))
            self.log.append(ev)
            out.append(ev.misfit)
            if self.progress is not None:
                self.progress(ev.n, ev.misfit, min(e.misfit for e in self.log))
        self.write_log()
        return out

    def _record(self, folder: Path, values: dict, sha: str, run: dict) -> dict:
        misfit, error = FAILED_MISFIT, run.get("error", "")
        if run.get("status") == "done":
            try:
                d, r = model_grc(folder, self.window)
                misfit = grc_misfit(d, r, self.target.Delta, self.target.rho)
            except (OSError, ValueError, KeyError) as e:
                error = f"{type(e).__name__}: {e}"
        rec = {"params": values, "case_sha256": sha, "misfit": misfit, "status": run.get("status", "failed"),
               "run_time_s": run.get("run_time_s"), "error": error}
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_json(folder / EVAL, rec)
        return rec

    def write_log(self) -> Path:
        path = self.out / "grc_runs.csv"
        tmp = path.with_name(".grc_runs.csv.tmp")
        keys = [p.key for p in self.params]
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(["n", "run", *keys, "misfit", "status", "cached", "run_time_s", "error"])
            for e in self.log:
                w.writerow([e.n, f"{RUNS}/{e.key}", *(repr(e.values[k]) for k in keys), repr(e.misfit), e.status,
                            str(e.cached).lower(), f"{e.run_time_s:.2f}", e.error.splitlines()[0] if e.error else ""])
        tmp.replace(path)
        return path


@dataclass
class GrcResult:
    fitted: dict[str, float]
    material: dict
    misfit: float
    evaluations: list[Evaluation]
    population: int
    generations: int
    wall_time_s: float
    message: str
    best: list[Evaluation]
    #: the running-median window (in Δ) the model GRCs were filtered with
    window: float = 0.0

    @property
    def fresh_runs(self) -> int:
        return sum(not e.cached for e in self.evaluations)

    def as_json(self, params: list[Param]) -> dict:
        return {"parameters": {p.key: {"start": p.start, "fitted": self.fitted[p.key], "bounds": [p.lo, p.hi],
                                       "log_space": p.log} for p in params},
                "misfit_rms_rho": self.misfit, "runs_evaluated": len(self.evaluations),
                "runs_fresh": self.fresh_runs, "runs_cached": len(self.evaluations) - self.fresh_runs,
                "runs_failed": sum(e.status != "done" for e in self.evaluations),
                "population": self.population, "generations": self.generations,
                "wall_time_s": self.wall_time_s,
                "optimiser": {"method": "scipy.optimize.differential_evolution (updating='deferred', batch map)",
                              "message": self.message},
                "best_runs": [{"run": f"{RUNS}/{e.key}", "params": e.values, "misfit": e.misfit} for e in self.best]}


def fit_grc(target: GrcTarget, out: Path, *, params: list[Param] | None = None, material: dict | None = None,
            runner: BatchRunner | None = None, scheduler: str | None = None, workers: int | None = None,
            progress: bool = True) -> GrcResult:
    """Fit the GRC of ``target`` (see the module docstring); ``runner`` replaces the Dask runs."""
    from .progress import FitProgress

    t0 = time.perf_counter()
    params = params or target.params
    material = material or target.start_material
    spec = target.spec
    pop_size = min(spec.population or max(4, 5 * len(params)), spec.max_runs)
    generations = max(0, spec.max_runs // pop_size - 1)
    with ExitStack() as stack, FitProgress(progress, pop_size * (generations + 1), "GRC fit", "runs") as bar:
        run = runner or dask_runner(stack, scheduler, workers, spec.threads_per_run)
        prob = GrcProblem(target, params, material, out, run, progress=bar.update)
        message = evolve(params, prob.evaluate, pop_size, generations, spec.seed)
    best = sorted(prob.log, key=lambda e: e.misfit)
    unique = list({e.key: e for e in best}.values())
    b = best[0]
    return GrcResult(b.values, with_values(material, b.values), b.misfit, prob.log, pop_size, generations,
                     time.perf_counter() - t0, message, unique[:5], prob.window)
