"""The seed study's full-box points at φg = 20° with the default loading against the study's
pinned one, from their committed extracts, into ``docs/results/study_box.json``
(docs/performance.md "The seed study's box points at the default loading").

    python validation/study_box.py [--default docs/results/study-default] [--pinned docs/results/study]
                                   [--out docs/results/study_box.json]

Each run's numbers are its extract's summary; the file's provenance is the version and git
revision of the default-loading runs (every one, if they differ). ``chains`` is the split of the
four single-thread runs into two chains (one per core) whose longer chain is the shortest.
"""

from __future__ import annotations

import argparse
import json
from itertools import combinations
from pathlib import Path

H_OVER_B = (1, 2, 3, 4)
KEYS = ("n_particles", "n_steps", "wall_time_s", "threads", "quasi_static_index", "rho_min", "Delta_at_min", "rho_final", "lambda_rec")


def point(extract: Path) -> dict:
    e = json.loads(extract.read_text())
    s = e["summary"]
    return {**{k: s[k] for k in KEYS}, "door_schedule": e["loading"]["door_schedule"],
            "made_by": {k: e["provenance"][k] for k in ("mesosph_version", "git_hash", "finished")}}


def two_chains(walls: dict[int, float]) -> tuple[list[list[int]], float]:
    """The split of the runs into two chains with the shortest longer chain, and that chain's time."""
    keys = sorted(walls)
    splits = [(list(a), [k for k in keys if k not in a]) for r in range(1, len(keys)) for a in combinations(keys, r)]
    a, b = min(splits, key=lambda s: max(sum(walls[k] for k in s[0]), sum(walls[k] for k in s[1])))
    return [a, b], max(sum(walls[k] for k in a), sum(walls[k] for k in b))


def main(argv=None) -> int:
    from mesosph.provenance import made_by_runs, provenance

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--default", type=Path, default=Path("docs/results/study-default"))
    ap.add_argument("--pinned", type=Path, default=Path("docs/results/study"))
    ap.add_argument("--out", type=Path, default=Path("docs/results/study_box.json"))
    a = ap.parse_args(argv)
    rows = [{"h_over_b": n, "default": point(a.default / f"box-hb{n}-phig20.extract.json"),
             "pinned": point(a.pinned / f"box-hb{n}-phig20.extract.json")} for n in H_OVER_B]
    walls = {r["h_over_b"]: r["default"]["wall_time_s"] for r in rows}
    chains, span = two_chains(walls)
    made = [{**r["default"]["made_by"], "threads": r["default"]["threads"]} for r in rows]
    prov = made_by_runs(provenance("python validation/study_box.py"), made)
    prov["date"] = " – ".join(sorted({m["finished"][:10] for m in made}))
    out = {"rows": rows, "total_wall_time_s": sum(walls.values()), "chains": chains, "chains_wall_time_s": span, "provenance": prov}
    a.out.write_text(json.dumps(out, indent=1) + "\n")
    print(f"{len(rows)} points -> {a.out}: {sum(walls.values()) / 3600:.2f} h single-thread, {span / 3600:.2f} h as two chains {chains}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
