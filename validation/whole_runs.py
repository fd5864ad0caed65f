"""What whole runs cost: particles, steps, wall time and throughput from their run folders, into
``docs/results/whole_runs.json`` (docs/performance.md "Whole runs").

    python validation/whole_runs.py RUN_DIR [RUN_DIR ...] [--out docs/results/whole_runs.json]

Each run's numbers are its own (``summary.json``, ``meta.json``); the file's provenance is the
version and git revision that made the runs (every one, if they differ). Runs of the same case
(``run.name``) are repetitions: performance.md gives their median wall time and its range, since
the absolute time of one run drifts with the machine.
"""

from __future__ import annotations

import argparse
import json
import tomllib
from pathlib import Path


def record(run: Path) -> dict:
    s = json.loads((run / "summary.json").read_text())
    meta = json.loads((run / "meta.json").read_text())
    case = tomllib.loads((run / "case.resolved.toml").read_text())["run"]["name"]
    return {"name": run.name, "case": case, "n_particles": s["n_particles"], "n_steps": s["n_steps"], "threads": s.get("threads"),
            "wall_time_s": s["wall_time_s"], "particle_steps_per_s": s["particle_steps_per_s"],
            "quasi_static_index": s.get("quasi_static_index"), "rho_min": s.get("rho_min"),
            "made_by": {"mesosph_version": meta.get("mesosph_version"), "git_hash": meta.get("git_hash")}}


def main(argv=None) -> int:
    from mesosph.provenance import made_by_runs, provenance

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, default=Path("docs/results/whole_runs.json"))
    a = ap.parse_args(argv)
    runs = [record(r) for r in a.runs]
    prov = made_by_runs(provenance("python validation/whole_runs.py " + " ".join(r.name for r in a.runs)),
                        [{**r["made_by"], "threads": r["threads"]} for r in runs])
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"runs": runs, "provenance": prov}, indent=1) + "\n")
    print(f"{len(runs)} runs -> {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
