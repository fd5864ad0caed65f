"""Selecting particles (mid-plane slab, vertical columns) and binning them into profiles."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rundir import Geometry


def particle_spacing(n_particles: int, geometry: Geometry) -> float:
    """Mean particle spacing s = (L·W·H / N)^(1/3) of the soil body (m)."""
    if n_particles <= 0:
        raise ValueError("no particles")
    volume = geometry.box_length * geometry.box_width * geometry.H
    return (volume / n_particles) ** (1.0 / 3.0)


def midplane_mask(x: np.ndarray, geometry: Geometry, half_thickness: float) -> np.ndarray:
    """Particles with |y − W/2| ≤ half_thickness (the x–z mid-plane slab)."""
    mask = np.abs(x[:, 1] - geometry.y_mid) <= half_thickness
    if not mask.any():
        # coarse runs: take the nearest layer of particles
        dist = np.abs(x[:, 1] - geometry.y_mid)
        mask = dist <= dist.min() + 1e-12
    return mask


def column_mask(x: np.ndarray, x_line: float, half_width: float) -> np.ndarray:
    """Particles with |x − x_line| ≤ half_width (a vertical column over the full width y)."""
    return np.abs(x[:, 0] - x_line) <= half_width


@dataclass(frozen=True)
class Profile:
    """A quantity binned along the height: bin-mean height ``z`` (m above the base) and value."""

    z: np.ndarray
    value: np.ndarray
    count: np.ndarray
    bin: np.ndarray


def binned_profile(z: np.ndarray, value: np.ndarray, edges: np.ndarray) -> Profile:
    """Mean of ``value`` and of ``z`` in each height bin; empty bins are dropped."""
    idx = np.digitize(z, edges) - 1
    ok = (idx >= 0) & (idx < len(edges) - 1)
    nb = len(edges) - 1
    count = np.bincount(idx[ok], minlength=nb).astype(float)
    zsum = np.bincount(idx[ok], weights=z[ok], minlength=nb)
    vsum = np.bincount(idx[ok], weights=value[ok], minlength=nb)
    keep = count > 0
    return Profile(zsum[keep] / count[keep], vsum[keep] / count[keep], count[keep],
                   np.flatnonzero(keep))


def height_edges(geometry: Geometry, spacing: float) -> np.ndarray:
    """Bin edges from the base to the surface, one spacing per bin."""
    n = max(2, int(round(geometry.H / spacing)))
    edges = geometry.z_base + np.linspace(0.0, geometry.H, n + 1)
    edges[0] -= 0.5 * spacing  # keep particles sitting just below the base or above the surface
    edges[-1] += 0.5 * spacing
    return edges
