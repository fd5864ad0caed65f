"""Measured curves made by the model itself (known parameters + noise): the round trips of the
tests and of ``validation/calibrate_round_trips.py``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .outputs import write_curve_csv


def noisy_element_data(material: dict, tests: list[dict], out: str | Path, noise: float = 0.01, seed: int = 0,
                       stem: str = "curve", samples: list[dict] | None = None) -> list[dict]:
    """Run each element test of ``material``, add Gaussian noise of ``noise`` × the largest |value|
    of each curve to q/p and εv, write ``out/<stem>_<i>.csv``; returns the ``[[data]]`` tables.
    ``samples``: per test, key paths of the material set for that sample only (its
    ``[[data]] material`` table)."""
    from ..elementtest import element_test
    from .spec import with_values

    rng = np.random.default_rng(seed)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    data = []
    for i, t in enumerate(tests):
        sample = samples[i] if samples else {}
        c = element_test({"material": with_values(material, sample), "test": t})
        cols = {k: np.asarray(c[k][1:], float) for k in ("eps_axial", "q_over_p", "eps_vol")}
        for k in ("q_over_p", "eps_vol"):
            cols[k] = cols[k] + noise * float(np.max(np.abs(cols[k]))) * rng.standard_normal(cols[k].size)
        path = write_curve_csv(out / f"{stem}_{i}.csv", cols)
        test = {k: v for k, v in t.items() if k not in ("max_axial_strain", "output_every")}
        data.append({"file": str(path), "test": test} | ({"material": dict(sample)} if sample else {}))
    return data


def noisy_grc(Delta: np.ndarray, rho: np.ndarray, path: str | Path, noise: float = 0.0, seed: int = 0) -> Path:
    """Write a target GRC (columns Delta, rho), with Gaussian noise of ``noise`` (in ρ) if asked."""
    r = np.asarray(rho, float) + noise * np.random.default_rng(seed).standard_normal(len(rho))
    return write_curve_csv(Path(path), {"Delta": np.asarray(Delta, float), "rho": r})
