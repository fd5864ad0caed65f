"""Plastic zones: equivalent plastic strain and the six tracked particles (seed Fig. 20)."""

from __future__ import annotations

import string

import numpy as np

from .rundir import Geometry, Snapshot
from .sampling import midplane_mask, particle_spacing

HIGH_LABELS = ("B", "D", "E")
LOW_LABELS = ("A", "C", "F")


def plastic_fraction(eps_pl: np.ndarray, threshold: float = 1e-3) -> float:
    """Fraction of particles with ε̄pl above ``threshold``."""
    return float(np.count_nonzero(eps_pl > threshold)) / max(eps_pl.size, 1)


def _spread_pick(order: np.ndarray, pos: np.ndarray, n: int, min_dist: float) -> list[int]:
    """Greedy pick of ``n`` entries of ``order`` at least ``min_dist`` apart."""
    picked: list[int] = []
    for i in order:
        if all(np.linalg.norm(pos[i] - pos[j]) >= min_dist for j in picked):
            picked.append(int(i))
            if len(picked) == n:
                break
    return picked


def select_tracked(snap: Snapshot, geometry: Geometry, half_thickness: float | None = None) -> dict[str, int]:
    """Particle ids of six particles labelled A–F.

    If the snapshot carries meso-scale data, its particles are used in order (A, B, ... F).
    Otherwise three of highest ε̄pl (B, D, E) and three of lowest (A, C, F) are picked in the
    mid-plane within 1.5 B of the door centre, at least B/3 apart; each triple labelled top down.
    """
    if snap.meso is not None and snap.meso.particles.size:
        ids = [int(i) for i in snap.meso.particles[:6]]
        return dict(zip(string.ascii_uppercase, ids))
    return {lab: int(snap.id_of(row)[0]) for lab, row in _pick_rows(snap, geometry, half_thickness).items()}


def _pick_rows(snap: Snapshot, geometry: Geometry, half_thickness: float | None) -> dict[str, int]:
    s = particle_spacing(snap.n_particles, geometry)
    ht = half_thickness if half_thickness is not None else 0.75 * s
    region = midplane_mask(snap.x0, geometry, ht) & (np.abs(snap.x0[:, 0] - geometry.x_door) <= 1.5 * geometry.B)
    idx = np.flatnonzero(region)
    pos = snap.x0[idx]
    eps = snap.eps_pl[idx]
    min_dist = geometry.B / 3.0
    high = _spread_pick(np.argsort(-eps, kind="stable"), pos, 3, min_dist)
    low = _spread_pick(np.argsort(eps, kind="stable"), pos, 3, min_dist)
    out: dict[str, int] = {}
    for labels, picks in ((HIGH_LABELS, high), (LOW_LABELS, low)):
        picks = sorted(picks, key=lambda k: -pos[k, 2])
        out.update({lab: int(idx[k]) for lab, k in zip(labels, picks)})
    return dict(sorted(out.items()))
