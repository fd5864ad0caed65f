"""Command line: ``mesosph run | validate | bench | validate-case``.

Bad input exits with status 2 and a message naming the key path; never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .config import CaseError, case_to_dict, load_case


def _case(args):
    from .presets import preset

    if getattr(args, "preset", None):
        return preset(args.preset)
    if not args.case:
        raise CaseError("give a CASE.toml or --preset NAME")
    return load_case(args.case)


def cmd_run(args) -> int:
    from .runner import RunFailed, Runner

    if args.resume:
        r = Runner(None, Path(args.resume), resume=True, threads=args.threads, progress=not args.no_progress)
        out = Path(args.resume)
    else:
        if not args.out:
            raise CaseError("--out DIR is required")
        case = _case(args)
        r = Runner(case, Path(args.out), force=args.force, threads=args.threads, progress=not args.no_progress)
        out = Path(args.out)
    try:
        summary = r.run()
    except RunFailed as e:
        print(f"mesosph: run failed: {e}", file=sys.stderr)
        return 3
    keys = [k for k in summary if not isinstance(summary[k], (dict, list))]
    print(f"run folder: {out}")
    for k in keys:
        print(f"  {k}: {summary[k]}")
    return 0


def _is_element_case(path) -> bool:
    import tomllib

    try:
        return "test" in tomllib.loads(Path(path).read_text())
    except Exception:
        return False


def cmd_element_test(args) -> int:
    from .elementtest import element_test

    c = element_test(args.case, Path(args.out))
    print(f"element test: {len(c['eps_axial'])} rows -> {Path(args.out) / 'curve.csv'}, {Path(args.out) / 'curve.png'}")
    return 0


def cmd_validate(args) -> int:
    import tomli_w

    if args.case and _is_element_case(args.case):
        from .elementtest import load_element_case

        print(tomli_w.dumps(load_element_case(args.case).model_dump(mode="json", exclude_none=True)), end="")
        return 0
    case = _case(args)
    print(tomli_w.dumps(case_to_dict(case)), end="")
    return 0


def cmd_bench(args) -> int:
    from .bench import bench_block, bench_trapdoor, run_peer

    results = {}
    if args.what == "trapdoor":
        for t in args.threads:
            r = bench_trapdoor(t)
            results[t] = r
            fu = f", {r['frame_updates_per_s']:.3g} frame-updates/s" if r["frame_updates_per_s"] else ""
            print(f"mesosph trapdoor {r['case']} N={r['n_particles']} threads={r['threads']}: {r['particle_steps_per_s']:.4g} "
                  f"particle-steps/s{fu}; dt = {r['dt']:.3g} s, {r['projected_steps']:.3g} steps, projected whole run "
                  f"{r['projected_wall_time_h']:.2f} h")
            print("  stage costs (s): " + ", ".join(f"{k} {v:.3f}" for k, v in r["timers_s"].items()))
        if args.out:
            Path(args.out).write_text(json.dumps({str(k): v for k, v in results.items()}, indent=2))
        return 0
    for t in args.threads:
        r = bench_block(t, n=args.n)
        results[t] = r
        print(f"mesosph block N={r['n_particles']} threads={r['threads']} neighbours={r['mean_neighbours_incl_self']:.1f}: "
              f"{r['particle_steps_per_s']:.4g} particle-steps/s")
    if 1 in results and 2 in results:
        print(f"speed-up 1 -> 2 threads: {results[2]['particle_steps_per_s'] / results[1]['particle_steps_per_s']:.2f}x")
    if args.peer:
        script = Path(args.peer)
        v = run_peer(script)
        if v is None:
            print("pysph: the peer script failed", file=sys.stderr)
        else:
            best = max(r["particle_steps_per_s"] for r in results.values())
            print(f"pysph (same session): {v:.4g} particle-steps/s; mesosph/pysph = {best / v:.2f}")
            results["pysph"] = v
    if args.out:
        Path(args.out).write_text(json.dumps({str(k): v for k, v in results.items()}, indent=2))
    return 0


def cmd_validate_case(args) -> int:
    from .validation import run_validation

    return run_validation(args.name, Path(args.out), threads=args.threads)


def cmd_report(args) -> int:
    from .post.report import make_report

    path = make_report(Path(args.run_dir), measured_csv=args.measured)
    print(f"report: {path}")
    return 0


def cmd_compare(args) -> int:
    from .post.compare import compare

    path = compare([Path(d) for d in args.run_dirs], Path(args.out))
    print(f"comparison: {path}")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="mesosph", description="Multi-scale SPH–FEM simulator for soil–structure interaction")
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a case into a run folder")
    r.add_argument("case", nargs="?", help="CASE.toml")
    r.add_argument("--preset", help="a built-in case (quick, collapse, column, block)")
    r.add_argument("--out", help="run folder")
    r.add_argument("--resume", metavar="DIR", help="continue a killed run from its last checkpoint")
    r.add_argument("--force", action="store_true", help="overwrite an existing run folder")
    r.add_argument("--threads", type=int, help="threads for this run (default: all cores)")
    r.add_argument("--no-progress", action="store_true")
    r.set_defaults(func=cmd_run)
    v = sub.add_parser("validate", help="check a case and print it fully resolved")
    v.add_argument("case", nargs="?")
    v.add_argument("--preset")
    v.set_defaults(func=cmd_validate)
    b = sub.add_parser("bench", help="particle-steps/s on the standard elastic block")
    b.add_argument("what", nargs="?", default="block", choices=["block", "trapdoor"])
    b.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    b.add_argument("--n", type=int, default=37, help="particles per block edge")
    b.add_argument("--peer", help="path of ../shared/peer/run.sh to measure PySPH in the same run")
    b.add_argument("--out", help="write the figures as JSON")
    b.set_defaults(func=cmd_bench)
    vc = sub.add_parser("validate-case", help="run a long validation against reference data")
    vc.add_argument("name", choices=["collapse", "column"])
    vc.add_argument("--out", default="runs/validation")
    vc.add_argument("--threads", type=int)
    vc.set_defaults(func=cmd_validate_case)
    et = sub.add_parser("element-test", help="isotropic / triaxial / oedometer test of a material")
    et.add_argument("case", help="CASE.toml with [material] and [test]")
    et.add_argument("--out", required=True)
    et.set_defaults(func=cmd_element_test)
    rp = sub.add_parser("report", help="figures, numbers and report.html of a trapdoor run folder")
    rp.add_argument("run_dir")
    rp.add_argument("--measured", help="CSV of measured Delta,rho to overlay on the GRC")
    rp.set_defaults(func=cmd_report)
    cp = sub.add_parser("compare", help="overlay the GRCs and tabulate the summaries of several runs")
    cp.add_argument("run_dirs", nargs="+")
    cp.add_argument("--out", default="runs/compare")
    cp.set_defaults(func=cmd_compare)
    args = p.parse_args(argv)
    try:
        return args.func(args)
    except CaseError as e:
        print(f"mesosph: invalid case:\n{e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mesosph: interrupted; resume with `mesosph run --resume DIR`", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
