"""Long validations (`mesosph validate-case NAME`, `make validate`): run at validation
resolution and compare with the reference data; prints the numbers and exits non-zero when a
pass criterion fails."""

from __future__ import annotations

import json
from pathlib import Path

from .presets import preset
from .runner import run_case


def run_validation(name: str, out: Path, threads: int | None = None) -> int:
    out = Path(out) / name
    if name == "collapse":
        s = run_case(preset("collapse"), out, force=True, threads=threads)
        ok = abs(s["toe_error"]) <= 0.05 and s["surface_rms_m"] < 0.005
        print(f"T3 Bui 2008 collapse: toe {s['toe_m']:.4f} m (error {100 * s['toe_error']:+.1f} %, pass ±5 %), "
              f"surface RMS {1000 * s['surface_rms_m']:.2f} mm (pass < 5 mm): {'PASS' if ok else 'FAIL'}")
    elif name == "column":
        s = run_case(preset("column", {"sph": {"dx": 0.0125}}), out, force=True, threads=threads)
        ok = s["sigma_zz_max_error_over_gammaH"] < 0.02 and abs(s["k0_mean"] / (0.3 / 0.7) - 1) < 0.05
        print(f"T1 elastic column: max |σzz − ρgz|/ρgH = {100 * s['sigma_zz_max_error_over_gammaH']:.2f} % (pass < 2 %), "
              f"K0 = {s['k0_mean']:.4f} vs 0.4286 (pass ±5 %): {'PASS' if ok else 'FAIL'}")
    else:
        raise ValueError(name)
    (out / "validation.json").write_text(json.dumps({"name": name, "pass": ok, **{k: v for k, v in s.items() if not isinstance(v, (dict, list))}}, indent=2))
    return 0 if ok else 1
