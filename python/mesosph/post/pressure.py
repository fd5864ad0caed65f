"""Contact pressure on the bottom (door and fixed bases): maps, door force, peak base pressure.

Pressures are compression positive (Pa). Maps bin the face forces onto an x–y grid whose x
edges fall on the door edges, dividing by the cell area, so a map integrates to the contact force
it was built from. Without face data the map is estimated from −σz of the bottom particle layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .rundir import FACE_DOOR, FACE_LEFT_BASE, FACE_RIGHT_BASE, Faces, Geometry, Snapshot
from .sampling import particle_spacing

BOTTOM_GROUPS = (FACE_DOOR, FACE_LEFT_BASE, FACE_RIGHT_BASE)
BASE_GROUPS = (FACE_LEFT_BASE, FACE_RIGHT_BASE)


@dataclass(frozen=True)
class PressureMap:
    """Pressure p[i, j] (Pa) on cells [x_edges[i], x_edges[i+1]] × [y_edges[j], y_edges[j+1]]."""

    x_edges: np.ndarray
    y_edges: np.ndarray
    p: np.ndarray
    source: str = "faces"
    """"faces", "particles" (−σz of the bottom layer) or "faces + particles" (regions without faces)."""

    @property
    def from_faces(self) -> bool:
        return self.source == "faces"

    @property
    def cell_area(self) -> np.ndarray:
        return np.outer(np.diff(self.x_edges), np.diff(self.y_edges))

    def force(self, x_min: float = -math.inf, x_max: float = math.inf) -> float:
        """∫ p dA over the cells whose centres lie in [x_min, x_max] (N)."""
        xm = 0.5 * (self.x_edges[1:] + self.x_edges[:-1])
        sel = (xm >= x_min) & (xm <= x_max)
        return float(np.sum((self.p * self.cell_area)[sel]))

    def profile_x(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell-centre x and the pressure averaged over the width y."""
        xm = 0.5 * (self.x_edges[1:] + self.x_edges[:-1])
        w = np.where(np.isfinite(self.p), np.diff(self.y_edges)[None, :], 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            return xm, np.nansum(self.p * w, axis=1) / w.sum(axis=1)


def door_force(faces: Faces) -> float:
    """Sum of the normal forces on the door faces (N)."""
    return float(np.sum(faces.force_n[faces.group == FACE_DOOR]))


def face_size(faces: Faces, groups=BOTTOM_GROUPS) -> float:
    """Typical face edge length sqrt(median area) of the chosen groups (m)."""
    sel = np.isin(faces.group, groups)
    return float(np.sqrt(np.median(faces.area[sel])))


def bottom_edges(geometry: Geometry, h: float) -> tuple[np.ndarray, np.ndarray]:
    """x edges with cells of about ``h`` falling on the door edges; uniform y edges."""
    xl, xr = geometry.x_door - 0.5 * geometry.B, geometry.x_door + 0.5 * geometry.B
    parts = []
    for a, b in ((0.0, xl), (xl, xr), (xr, geometry.box_length)):
        n = max(1, math.ceil((b - a) / h - 1e-9))
        parts.append(np.linspace(a, b, n + 1))
    x_edges = np.unique(np.concatenate(parts))
    ny = max(1, math.ceil(geometry.box_width / h - 1e-9))
    return x_edges, np.linspace(0.0, geometry.box_width, ny + 1)


def _bin_sum(x_edges, y_edges, xy: np.ndarray, w: np.ndarray) -> np.ndarray:
    ix = np.clip(np.searchsorted(x_edges, xy[:, 0], side="right") - 1, 0, len(x_edges) - 2)
    iy = np.clip(np.searchsorted(y_edges, xy[:, 1], side="right") - 1, 0, len(y_edges) - 2)
    out = np.zeros((len(x_edges) - 1, len(y_edges) - 1))
    np.add.at(out, (ix, iy), w)
    return out


def axis_edges(centres: np.ndarray, lo: float, hi: float, h: float) -> np.ndarray:
    """Cell edges on [lo, hi]: midway between the distinct face centres of a structured mesh,
    else uniform cells of about ``h``."""
    u = np.unique(np.round(centres[(centres >= lo) & (centres <= hi)], 9))
    if 0 < u.size <= 2.0 * (hi - lo) / h + 2:
        return np.concatenate([[lo], 0.5 * (u[1:] + u[:-1]), [hi]])
    return np.linspace(lo, hi, max(1, math.ceil((hi - lo) / h - 1e-9)) + 1)


def regions(geometry: Geometry) -> dict[int, tuple[float, float]]:
    """x range of each bottom face group: left base, door, right base."""
    xl, xr = geometry.x_door - 0.5 * geometry.B, geometry.x_door + 0.5 * geometry.B
    return {FACE_LEFT_BASE: (0.0, xl), FACE_DOOR: (xl, xr), FACE_RIGHT_BASE: (xr, geometry.box_length)}


def face_edges(faces: Faces, geometry: Geometry, groups, h: float) -> tuple[np.ndarray, np.ndarray]:
    """x edges per bottom region (on the door edges; uniform where a region has no faces), y edges."""
    parts = []
    for g, (a, b) in regions(geometry).items():
        sel = faces.group == g
        if g in groups and sel.any():
            parts.append(axis_edges(faces.centers[sel, 0], a, b, h))
        else:
            parts.append(np.linspace(a, b, max(1, math.ceil((b - a) / h - 1e-9)) + 1))
    sel = np.isin(faces.group, groups)
    return np.unique(np.concatenate(parts)), axis_edges(faces.centers[sel, 1], 0.0, geometry.box_width, h)


def pressure_map(faces: Faces, geometry: Geometry, groups=BOTTOM_GROUPS, h: float | None = None) -> PressureMap:
    """Force-conserving pressure map of the chosen face groups (default door and both bases)."""
    sel = np.isin(faces.group, groups)
    if not sel.any():
        raise ValueError(f"no faces in groups {groups}")
    x_edges, y_edges = face_edges(faces, geometry, groups, h or face_size(faces, groups))
    force = _bin_sum(x_edges, y_edges, faces.centers[sel], faces.force_n[sel])
    area = np.outer(np.diff(x_edges), np.diff(y_edges))
    return PressureMap(x_edges, y_edges, force / area, "faces")


def pressure_map_from_particles(snap: Snapshot, geometry: Geometry, h: float | None = None,
                                edges: tuple[np.ndarray, np.ndarray] | None = None) -> PressureMap:
    """Estimate of the bottom pressure: mean −σz of particles within one spacing of the base."""
    s = particle_spacing(snap.n_particles, geometry)
    near = snap.x[:, 2] <= snap.x[:, 2].min() + s
    x_edges, y_edges = edges if edges is not None else bottom_edges(geometry, h or 2.0 * s)
    total = _bin_sum(x_edges, y_edges, snap.x[near], snap.sigma_z[near])
    count = _bin_sum(x_edges, y_edges, snap.x[near], np.ones(np.count_nonzero(near)))
    with np.errstate(invalid="ignore", divide="ignore"):
        p = np.where(count > 0, total / count, np.nan)
    return PressureMap(x_edges, y_edges, p, "particles")


def bottom_pressure(snap: Snapshot, geometry: Geometry) -> PressureMap:
    """Pressure map from the contact faces; regions (door, bases) without faces, or a snapshot
    without face data, are filled with the particle-stress estimate."""
    if snap.faces is None or not np.isin(snap.faces.group, BOTTOM_GROUPS).any():
        return pressure_map_from_particles(snap, geometry)
    pm = pressure_map(snap.faces, geometry)
    missing = [g for g in BOTTOM_GROUPS if not np.any(snap.faces.group == g)]
    if not missing:
        return pm
    xe, pe = pressure_map_from_particles(snap, geometry).profile_x()
    ok = np.isfinite(pe)
    xm = 0.5 * (pm.x_edges[1:] + pm.x_edges[:-1])
    p = pm.p.copy()
    for g in missing:
        a, b = regions(geometry)[g]
        rows = (xm > a) & (xm < b)
        p[rows] = np.interp(xm[rows], xe[ok], pe[ok])[:, None]
    return PressureMap(pm.x_edges, pm.y_edges, p, "faces + particles")


@dataclass(frozen=True)
class BasePeak:
    """Peak base pressure on each side: position x (m), distance from the door edge in B, value (Pa)."""

    x_left: float
    x_right: float
    offset_left_B: float
    offset_right_B: float
    p_left: float
    p_right: float

    @property
    def offset_B(self) -> float:
        """Mean distance of the two peaks from their door edges, in B."""
        return 0.5 * (self.offset_left_B + self.offset_right_B)


def base_peak(pmap: PressureMap, geometry: Geometry) -> BasePeak:
    """Location of the maximum of the width-averaged base pressure on both sides of the door."""
    x, p = pmap.profile_x()
    xl, xr = geometry.x_door - 0.5 * geometry.B, geometry.x_door + 0.5 * geometry.B
    out = []
    for side in (x < xl, x > xr):
        pp = np.where(side & np.isfinite(p), p, -np.inf)
        i = int(np.argmax(pp))
        out.append((float(x[i]), float(p[i])))
    (x1, p1), (x2, p2) = out
    return BasePeak(x1, x2, (xl - x1) / geometry.B, (x2 - xr) / geometry.B, p1, p2)
