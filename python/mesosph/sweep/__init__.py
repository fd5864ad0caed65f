"""Parameter sweeps on Dask ``distributed`` (``mesosph sweep SWEEP.toml --out DIR``).

* :func:`load_sweep` / :func:`parse_sweep` – expand a base case and overrides, validate all
* :func:`run_sweep` – run them on a LocalCluster or a given scheduler, resumably
* :func:`run_one` – the task: one resolved case in one run folder (pure, remote-safe)
* :func:`write_summary` – ``DIR/summary.csv`` and the comparison figures

See ``docs/sweeps.md``.
"""

from .execute import SweepResult, default_workers, run_sweep
from .spec import RunSpec, Sweep, SweepError, case_sha256, load_sweep, parse_sweep
from .summary import read_summary, write_summary
from .task import DONE, FAILED, run_one

__all__ = ["DONE", "FAILED", "RunSpec", "Sweep", "SweepError", "SweepResult", "case_sha256", "default_workers",
           "load_sweep", "parse_sweep", "read_summary", "run_one", "run_sweep", "write_summary"]
