"""The provenance of a result file (``docs/results/*.json``): which mesosph, built from which
source, on which machine, when, by which command. The docs print it once under each table made
from the file (``docs/_gen/results_md.py``)."""

from __future__ import annotations

import os
import platform
import subprocess
import time
from pathlib import Path


def cpu_model() -> str | None:
    """The processor's name (``/proc/cpuinfo``; None where there is none)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or None


def checkout_revision(path: Path) -> str | None:
    """The git revision of the checkout holding ``path`` (``-dirty`` when tracked files differ),
    or None outside a checkout. The extension's own hash (``git_hash``) may be older when only
    Python files changed since it was built."""
    git = ["git", "-C", str(path)]
    try:
        rev = subprocess.run([*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run([*git, "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return rev + ("-dirty" if dirty.strip() else "")


def provenance(command: str, threads: int | None = None, checkout: Path | None = None) -> dict:
    """The ``provenance`` table of a result file made now by ``command`` on ``threads`` threads."""
    from . import __version__
    from .runner import git_hash

    return {
        "mesosph_version": __version__,
        "git_hash": git_hash(),
        "source": checkout_revision(checkout) if checkout else None,
        "cores": os.cpu_count(),
        "threads": threads,
        "cpu": cpu_model(),
        "machine": platform.machine(),
        "python": platform.python_version(),
        "date": time.strftime("%Y-%m-%d"),
        "command": command,
    }


def made_by_runs(prov: dict, runs: list[dict]) -> dict:
    """``prov`` with the versions, git revisions and thread counts of the runs a result file
    gathers (each a dict with ``mesosph_version``, ``git_hash``, ``threads``; every distinct value,
    comma-separated), in place of this process's."""
    for key in ("mesosph_version", "git_hash", "threads"):
        prov[key] = ", ".join(sorted({str(r[key]) for r in runs}))
    return prov
