"""Vertical stress: σz in the mid-plane and along profiles I–I / II–II against γ(H − z)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fields import profiles
from .options import PostOptions
from .rundir import Geometry, Snapshot


def overburden(z: np.ndarray, geometry: Geometry) -> np.ndarray:
    """Theoretical geostatic vertical stress γ(H − z) at height z above the base (Pa)."""
    return geometry.gamma * (geometry.H - np.asarray(z, float))


@dataclass(frozen=True)
class StressProfiles:
    """σz (Pa, compression +) along I–I and II–II at bin heights (m above the base)."""

    z_I: np.ndarray
    sigma_I: np.ndarray
    z_II: np.ndarray
    sigma_II: np.ndarray
    overburden_I: np.ndarray
    overburden_II: np.ndarray

    def ratio_I(self) -> np.ndarray:
        """σz/γ(H − z) along I–I (below 1 where arching relieves the door)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.sigma_I / self.overburden_I


def stress_profiles(snap: Snapshot, geometry: Geometry, options: PostOptions = PostOptions()) -> StressProfiles:
    """Binned −σzz along the two profiles, with the overburden at the reference heights."""
    p1, p2 = profiles(snap, geometry, snap.sigma_z, options)
    z1, z2 = p1.z - geometry.z_base, p2.z - geometry.z_base
    return StressProfiles(z1, p1.value, z2, p2.value, overburden(z1, geometry), overburden(z2, geometry))


def local_minimum_I(sp: StressProfiles) -> tuple[float, float]:
    """Height (m) and value (Pa) of the deepest interior local minimum of σz along I–I.

    The seed's arch: below the surface σz grows, falls to a local minimum some distance above
    the door, then grows faster than γ(H − z). NaN when the profile has no interior minimum.
    """
    s = sp.sigma_I
    if s.size < 3:
        return float("nan"), float("nan")
    interior = np.flatnonzero((s[1:-1] <= s[:-2]) & (s[1:-1] < s[2:])) + 1
    if interior.size == 0:
        return float("nan"), float("nan")
    i = int(interior[np.argmin(s[interior])])
    return float(sp.z_I[i]), float(s[i])


def overstressed(snap: Snapshot, geometry: Geometry) -> np.ndarray:
    """Particles whose σz exceeds the overburden γ(H − z0) at their reference height."""
    return snap.sigma_z > overburden(snap.x0[:, 2] - geometry.z_base, geometry)
