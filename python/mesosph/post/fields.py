"""Deformation: zones, settlement profiles I–I / II–II, the plane of equal settlement, the pattern.

Settlement Uz is downward positive and measured since the start of stage II; particles are
located by their reference position x0 (Lagrangian columns), heights are above the base top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .grc import running_mean
from .options import PostOptions
from .rundir import Geometry, Run, Snapshot
from .sampling import Profile, binned_profile, column_mask, height_edges, particle_spacing

ZONE_UNDISTURBED, ZONE_DISTURBED, ZONE_ACTIVE = 0, 1, 2
ZONE_NAMES = {ZONE_UNDISTURBED: "undisturbed", ZONE_DISTURBED: "disturbed", ZONE_ACTIVE: "active"}

PATTERN_TRAPEZOID = "trapezoid"
PATTERN_TRIANGLE = "triangle"
PATTERN_EQUAL = "equal settlement"
PATTERN_NONE = "undetermined"


def normalized_settlement(snap: Snapshot) -> np.ndarray:
    """Uz/δz of every particle (NaN when the door has not moved)."""
    if snap.delta_z <= 0.0:
        return np.full(snap.n_particles, math.nan)
    return snap.settlement / snap.delta_z


def classify_zones(uz_norm: np.ndarray, active: float = 0.9, undisturbed: float = 0.1) -> np.ndarray:
    """Zone of each particle: active (Uz/δz ≥ active), undisturbed (≤ undisturbed), else disturbed."""
    if not undisturbed < active:
        raise ValueError(f"undisturbed threshold {undisturbed} must be below active {active}")
    zones = np.full(uz_norm.shape, ZONE_DISTURBED, dtype=np.int8)
    zones[uz_norm >= active] = ZONE_ACTIVE
    zones[uz_norm <= undisturbed] = ZONE_UNDISTURBED
    return zones


def zone_fractions(zones: np.ndarray) -> dict[str, float]:
    """Fraction of particles in each zone."""
    n = max(zones.size, 1)
    return {name: float(np.count_nonzero(zones == k)) / n for k, name in ZONE_NAMES.items()}


def _spacing(snap: Snapshot, geometry: Geometry) -> float:
    return particle_spacing(snap.n_particles, geometry)


def column_half_width(snap: Snapshot, geometry: Geometry, options: PostOptions) -> float:
    """Half width of a profile column (m): option in B, else 0.75 particle spacing."""
    if options.profile_half_width_B is not None:
        return options.profile_half_width_B * geometry.B
    return 0.75 * _spacing(snap, geometry)


def profile_masks(snap: Snapshot, geometry: Geometry, options: PostOptions):
    """Particle masks of profile I–I (door centre) and II–II (both sides at the offset)."""
    hw = column_half_width(snap, geometry, options)
    dx = np.abs(snap.x0[:, 0] - geometry.x_door)
    offset = options.profile_offset_B * geometry.B
    return dx <= hw, np.abs(dx - offset) <= hw


def profiles(snap: Snapshot, geometry: Geometry, values: np.ndarray, options: PostOptions):
    """``values`` binned along the reference height in columns I–I and II–II (common bins)."""
    edges = height_edges(geometry, _spacing(snap, geometry))
    m1, m2 = profile_masks(snap, geometry, options)
    z0 = snap.x0[:, 2]
    p1 = binned_profile(z0[m1], values[m1], edges)
    p2 = binned_profile(z0[m2], values[m2], edges)
    common = np.intersect1d(p1.bin, p2.bin)

    def keep(p: Profile) -> Profile:
        k = np.isin(p.bin, common)
        return Profile(p.z[k], p.value[k], p.count[k], p.bin[k])

    return keep(p1), keep(p2)


def settlement_profiles(snap: Snapshot, geometry: Geometry, options: PostOptions = PostOptions()):
    """Settlement Uz (m) along I–I and II–II against height."""
    return profiles(snap, geometry, snap.settlement, options)


def critical_height(z: np.ndarray, distortion: np.ndarray, limit: float = 1e-3) -> float:
    """Lowest height above which the angular distortion stays at or below ``limit``.

    Linear interpolation between the last bin above the limit and the first below; NaN when
    the top bin still exceeds the limit (no plane of equal settlement).
    """
    z, d = np.asarray(z, float), np.asarray(distortion, float)
    if z.size == 0:
        return math.nan
    above = np.flatnonzero(d > limit)
    if above.size == 0:
        return float(z[0])
    k = int(above[-1]) + 1
    if k >= z.size:
        return math.nan
    d0, d1 = d[k - 1], d[k]
    t = (d0 - limit) / (d0 - d1) if d0 != d1 else 1.0
    return float(z[k - 1] + t * (z[k] - z[k - 1]))


@dataclass(frozen=True)
class EspResult:
    """Plane of equal settlement of one state; heights in m above the base (Hc NaN: none)."""

    Hc: float
    z: np.ndarray
    distortion: np.ndarray
    settlement_I: np.ndarray
    settlement_II: np.ndarray


def equal_settlement(snap: Snapshot, geometry: Geometry, options: PostOptions = PostOptions()) -> EspResult:
    """Angular distortion ΔU/S between profiles I–I and II–II and the critical height Hc."""
    p1, p2 = settlement_profiles(snap, geometry, options)
    S = options.profile_offset_B * geometry.B
    z = 0.5 * (p1.z + p2.z) - geometry.z_base
    dist = running_mean(np.abs(p1.value - p2.value) / S, options.esp_smooth)
    return EspResult(critical_height(z, dist, options.distortion_limit), z, dist, p1.value, p2.value)


def esp_history(run: Run, options: PostOptions = PostOptions()) -> tuple[np.ndarray, np.ndarray]:
    """Δ and Hc/B of every snapshot with a moving door (Hc NaN where there is no ESP)."""
    deltas, hc = [], []
    for i in range(len(run.snapshot_paths)):
        snap = run.snapshot(i)
        if snap.delta_z <= 0.0:
            continue
        deltas.append(snap.Delta)
        hc.append(equal_settlement(snap, run.geometry, options).Hc / run.geometry.B)
    return np.asarray(deltas), np.asarray(hc)


@dataclass(frozen=True)
class PatternResult:
    """Deformation pattern of one state and the numbers behind it (heights in m above the base)."""

    pattern: str
    Hc: float
    surface_ratio: float
    active_height: float
    fractions: dict


def deformation_pattern(snap: Snapshot, geometry: Geometry, options: PostOptions = PostOptions()) -> PatternResult:
    """Classify the state as trapezoid, triangle or equal settlement.

    * trapezoid: the surface over the door centre (top layer, |x − xc| ≤ B/4) settles with the
      door (median Uz/δz ≥ active threshold);
    * equal settlement: otherwise, if a plane of equal settlement exists at least one particle
      spacing below the surface;
    * triangle: otherwise (active zone bounded, surface settles differentially).
    """
    if snap.delta_z <= 0.0:
        return PatternResult(PATTERN_NONE, math.nan, math.nan, math.nan, {})
    s = _spacing(snap, geometry)
    un = normalized_settlement(snap)
    zones = classify_zones(un, options.active_threshold, options.undisturbed_threshold)
    centre = column_mask(snap.x0, geometry.x_door, 0.25 * geometry.B)
    z0 = snap.x0[:, 2]
    z_top = z0[centre].max()
    top = centre & (z0 >= z_top - s)
    surface_ratio = float(np.median(un[top]))
    act = centre & (zones == ZONE_ACTIVE)
    active_height = float(z0[act].max() - geometry.z_base) if act.any() else 0.0
    esp = equal_settlement(snap, geometry, options)
    if surface_ratio >= options.active_threshold:
        pattern = PATTERN_TRAPEZOID
    elif math.isfinite(esp.Hc) and esp.Hc <= (z_top - geometry.z_base) - s:
        pattern = PATTERN_EQUAL
    else:
        pattern = PATTERN_TRIANGLE
    return PatternResult(pattern, esp.Hc, surface_ratio, active_height, zone_fractions(zones))
