"""Ground reaction curve: arching-ratio numbers and Terzaghi's reference solution."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


def k0_jaky(phi_deg: float) -> float:
    """Jaky's at-rest coefficient K0 = 1 − sin φ."""
    return 1.0 - math.sin(math.radians(phi_deg))


def terzaghi_rho(H_over_B: float | np.ndarray, phi_deg: float = 30.0, K: float = 1.0):
    """Terzaghi (1943) arching ratio ρ = σv/(γH) over a yielding strip of width B.

    σv = γB/(2K tanφ)·[1 − exp(−2K tanφ·H/B)] (no cohesion, no surcharge), so
    ρ = [1 − exp(−a)]/a with a = 2K tanφ·H/B.
    """
    a = 2.0 * K * math.tan(math.radians(phi_deg)) * np.asarray(H_over_B, dtype=float)
    rho = -np.expm1(-a) / a
    return float(rho) if rho.ndim == 0 else rho


@dataclass(frozen=True)
class GrcMetrics:
    """Key numbers of a ground reaction curve ρ(Δ)."""

    rho0: float
    rho_min: float
    Delta_at_min: float
    rho_final: float
    Delta_final: float
    lambda_rec: float

    def as_dict(self) -> dict:
        return asdict(self)


def running_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Centred running mean (window in samples, shrinking at the ends)."""
    if window <= 1:
        return np.asarray(values, dtype=float)
    v = np.asarray(values, dtype=float)
    kernel = np.ones(window)
    num = np.convolve(v, kernel, mode="same")
    den = np.convolve(np.ones_like(v), kernel, mode="same")
    return num / den


def stage_two(Delta: np.ndarray, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The loading stage: finite samples from the last one at Δ ≤ 0 (end of the equilibrium
    stage, the ρ0 state) onward, in the order written."""
    Delta, rho = np.asarray(Delta, float), np.asarray(rho, float)
    ok = np.isfinite(Delta) & np.isfinite(rho)
    Delta, rho = Delta[ok], rho[ok]
    if Delta.size == 0:
        raise ValueError("ground reaction curve has no finite samples")
    at_rest = np.flatnonzero(Delta <= 0.0)
    start = int(at_rest[-1]) if at_rest.size else 0
    keep = np.arange(Delta.size) >= start
    keep &= Delta >= 0.0
    if not keep.any():
        raise ValueError("ground reaction curve has no samples with Δ ≥ 0")
    return Delta[keep], rho[keep]


def grc_metrics(Delta: np.ndarray, rho: np.ndarray, smooth: int = 1) -> GrcMetrics:
    """ρ0 (start of loading), ρmin and Δ at ρmin, ρfinal (last sample) and the load recovery index.

    λrec = (ρf − ρm)/(Δf − Δm), the seed's slope from maximum arching to the final state
    (NaN when the minimum is the last sample). ``smooth`` > 1 applies a running mean before
    locating the minimum (noisy SPH curves); ρ0 and ρfinal are read from the same curve.
    """
    Delta, rho = stage_two(Delta, rho)
    r = running_mean(rho, smooth)
    i_min = int(np.argmin(r))
    rho_m, d_m = float(r[i_min]), float(Delta[i_min])
    rho_f, d_f = float(r[-1]), float(Delta[-1])
    lam = (rho_f - rho_m) / (d_f - d_m) if d_f > d_m else math.nan
    return GrcMetrics(float(r[0]), rho_m, d_m, rho_f, d_f, lam)
