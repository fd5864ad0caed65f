"""The 3D-H update of this tree against another checkout's, criterion medians measured alternately.

    python validation/bench_h3d_ratio.py --other PATH_TO_OTHER_CHECKOUT [--rounds 3] [--out docs/results/bench_h3d.json]

Builds the `h3d` criterion bench of both trees (`cargo bench --no-run`), then runs them one after
the other `--rounds` times (this, other, other, this, …) and reads each run's median from
criterion's `estimates.json`; the figures are each tree's fastest round (noise on a shared
machine only adds time), the ratio of the medians over the rounds is kept beside them; also this
tree's update on a batch of 1,000 points (it fits in the
caches: against the 20,000 points it tells whether the update waits for memory). Writes the
fastest and the median times, the ratios (other / this time) and the provenance of both trees.
The benches' names are those of both versions: `update_20k_particles_8x4x4` (the spec's model) and
`…_critical_state` (the trapdoor sand); this version times the update in place (as the stepper
does it), the older one with two buffers (as its stepper did).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

VARIANTS = ("update_20k_particles_8x4x4", "update_20k_particles_8x4x4_critical_state")


def build(tree: Path) -> Path:
    out = subprocess.run(["cargo", "bench", "-p", "mesosph-core", "--bench", "h3d", "--no-run"], cwd=tree,
                         capture_output=True, text=True, check=True)
    m = re.search(r"\((target/release/deps/h3d-[0-9a-f]+)\)", out.stderr + out.stdout)
    if not m:
        raise SystemExit(f"{tree}: no bench binary in cargo's output")
    return tree / m.group(1)


def run(tree: Path, binary: Path, name: str, env: dict | None = None) -> float:
    """Median time (s) of one criterion bench (exact name)."""
    subprocess.run([str(binary), "--bench", "--warm-up-time", "1", "--measurement-time", "4", f"^h3d/{name}$"],
                   cwd=tree, capture_output=True, text=True, check=True, env={**os.environ, **(env or {})})
    est = json.loads((tree / "target" / "criterion" / "h3d" / name / "new" / "estimates.json").read_text())
    return est["median"]["point_estimate"] * 1e-9


def git(tree: Path, *args: str) -> str:
    return subprocess.run(["git", *args], cwd=tree, capture_output=True, text=True).stdout.strip()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--other", required=True, type=Path, help="the other checkout (e.g. a worktree of an older commit)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("docs/results/bench_h3d.json"))
    a = ap.parse_args(argv)
    here = Path(__file__).resolve().parents[1]
    trees = {"this": here, "other": a.other.resolve()}
    bins = {k: build(t) for k, t in trees.items()}
    times: dict = {k: {v: [] for v in VARIANTS} for k in trees}
    small: dict = {v: [] for v in VARIANTS}
    for r in range(a.rounds):
        order = ["this", "other"] if r % 2 == 0 else ["other", "this"]
        for v in VARIANTS:
            for k in order:
                times[k][v].append(run(trees[k], bins[k], v))
                print(f"round {r + 1} {k} {v}: {times[k][v][-1] * 1e3:.2f} ms", flush=True)
            small[v].append(run(here, bins["this"], v, {"H3D_BENCH_NP": "1000"}))
    frames = 128
    res = {"what": "criterion medians of one 3D-H update, 2 threads, (8, 4, 4) quadrature; ratios = other / this time",
           "date": time.strftime("%Y-%m-%d"), "machine": f"{platform.machine()}, {os.cpu_count()} cores",
           "threads": int(os.environ.get("RAYON_NUM_THREADS", os.cpu_count() or 1)), "rounds": a.rounds,
           "this": {"git_hash": git(here, "rev-parse", "--short", "HEAD"), "dirty": bool(git(here, "status", "--porcelain", "-uno"))},
           "other": {"git_hash": git(trees["other"], "rev-parse", "--short", "HEAD")},
           "variants": {}}
    # the fastest round of each tree: on a shared machine noise only adds time, so the minimum
    # estimates each build's own speed; the medians' ratio is kept beside it
    res["statistic"] = "fastest of the rounds"
    for v in VARIANTS:
        t_this, t_other = min(times["this"][v]), min(times["other"][v])
        m_this, m_other = statistics.median(times["this"][v]), statistics.median(times["other"][v])
        t_small = min(small[v])
        res["variants"][v] = {
            "this_s": t_this, "other_s": t_other, "ratio": t_other / t_this, "median_ratio": m_other / m_this,
            "this_frame_updates_per_s": 20_000 * frames / t_this, "other_frame_updates_per_s": 20_000 * frames / t_other,
            "this_1000_points_frame_updates_per_s": 1_000 * frames / t_small,
            "all": {"this": times["this"][v], "other": times["other"][v], "this_1000_points": small[v]},
        }
        print(f"{v}: {t_this * 1e3:.2f} ms against {t_other * 1e3:.2f} ms: {t_other / t_this:.2f}x "
              f"(medians {m_other / m_this:.2f}x)")
    sys.path.append(str(here / "python"))
    from mesosph.provenance import provenance

    res["provenance"] = provenance(f"python validation/bench_h3d_ratio.py --other {a.other} --rounds {a.rounds}",
                                   threads=res["threads"], checkout=here)
    res["provenance"]["git_hash"] = res["this"]["git_hash"] + ("-dirty" if res["this"]["dirty"] else "")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(res, indent=1) + "\n")
    print(f"-> {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
