"""Prescribed loading of a moving boundary: a smooth start, then a speed schedule in displacement.

A driven boundary (the trapdoor, a footing, a retaining wall) moves with a velocity curve v(t),
piecewise linear in t (what the core takes). It is built here from

* a **smooth start**: from rest to the first speed v_0 over ``ramp_time``, along the smoothstep
  v = v_0 s²(3 − 2s), s = t/ramp_time, sampled at :data:`RAMP_SEGMENTS` points. The
  acceleration rises from zero and falls back to zero, so the start puts far less energy into
  the bed's modes than a linear ramp (Abaqus/Explicit's guidance for quasi-static analyses:
  smooth amplitude curves, a loading time long against the fundamental period); the scenarios
  take ``ramp_time`` as a multiple of the bed's fundamental period (:func:`layer_period`);
* a **schedule** [(u_i, f_i)]: speed factor f_i (× the base speed) reached at displacement u_i
  (in units of a length L, e.g. Δ = δ/B) **counted from the end of the smooth start** (which
  covers ½ v_0 ramp_time, more for a deeper bed or a faster start: counting from its end, the
  schedule holds whatever the ramp). Between two points the speed changes linearly in time
  (constant acceleration a = (v²_{i+1} − v²_i)/(2 (u_{i+1} − u_i) L)), so every point is
  reached exactly at t_{i+1} = t_i + 2 (u_{i+1} − u_i) L/(v_i + v_{i+1}); after the last point
  the speed stays constant.

Named schedules: ``"seed"`` is the seed's constant speed ([(0, 1)]); the trapdoor's default
``"accel"`` and ``"fast"`` are in ``scenarios/trapdoor.py``, with the ensemble comparison that
chose them in docs/trapdoor.md "Loading".

References: Dassault Systèmes, Abaqus/Explicit: Getting Started, "Quasi-static analysis with
Abaqus/Explicit" (loading rates, smooth step amplitudes).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..config import Case

#: linear pieces of the smooth start
RAMP_SEGMENTS = 16


def layer_period(height: float, shear_modulus: float, density: float) -> float:
    """Fundamental period T1 = 4H/c_s of a soil layer of height H on a rigid base (its first
    shear mode), c_s = √(G/ρ)."""
    return 4.0 * height / math.sqrt(shear_modulus / density)


@dataclass(frozen=True)
class Loading:
    """A velocity curve built from a smooth start and a speed schedule (see the module docs).

    ``t``, ``v``, ``d``: times (s, from the start of loading), speeds (m/s, along the motion)
    and displacements (m) at the knots of the piecewise-linear curve."""

    t: np.ndarray
    v: np.ndarray
    d: np.ndarray
    #: duration of the smooth start (s)
    ramp_time: float = 0.0

    @classmethod
    def build(cls, base_speed: float, schedule, length: float, ramp_time: float) -> "Loading":
        """``schedule``: [(u, factor), …] with u increasing from 0 (in units of ``length``, from
        the end of the smooth start), factors > 0; speeds are factor × ``base_speed``."""
        pts = [(float(u), float(f)) for u, f in schedule]
        if not pts or pts[0][0] != 0.0:
            raise ValueError("the schedule must start at displacement 0")
        if any(b[0] <= a[0] for a, b in zip(pts, pts[1:])):
            raise ValueError("the schedule's displacements must increase")
        v0 = pts[0][1] * base_speed
        ts, vs, ds = [0.0], [0.0], [0.0]
        if ramp_time > 0:
            for k in range(1, RAMP_SEGMENTS + 1):
                s = k / RAMP_SEGMENTS
                t, v = ramp_time * s, v0 * s * s * (3.0 - 2.0 * s)
                ds.append(ds[-1] + 0.5 * (vs[-1] + v) * (t - ts[-1]))
                ts.append(t)
                vs.append(v)
        else:
            vs[0] = v0
        d_ramp = ds[-1]
        for u, f in pts[1:]:
            d, v = d_ramp + u * length, f * base_speed
            ts.append(ts[-1] + 2.0 * (d - ds[-1]) / (vs[-1] + v))
            vs.append(v)
            ds.append(d)
        return cls(np.array(ts), np.array(vs), np.array(ds), float(ramp_time))

    def time_at(self, d: float) -> float:
        """Time (s from the start of loading) at which the displacement reaches ``d`` (m)."""
        t, v, dd = self.t, self.v, self.d
        if d <= dd[-1]:
            i = min(int(np.searchsorted(dd, d, side="right")) - 1, len(dd) - 2)
            i = max(i, 0)
            # within a piece the speed is linear in time: d − d_i = v_i τ + ½ a τ²
            dt = t[i + 1] - t[i]
            a = (v[i + 1] - v[i]) / dt if dt > 0 else 0.0
            rem = d - dd[i]
            if abs(a) < 1e-300:
                return float(t[i] + rem / v[i])
            return float(t[i] + (math.sqrt(max(v[i] ** 2 + 2.0 * a * rem, 0.0)) - v[i]) / a)
        return float(t[-1] + (d - dd[-1]) / v[-1])

    def speed(self, t: float) -> float:
        """Speed (m/s) at time t from the start of loading (the piecewise-linear curve; the last
        speed after its end)."""
        return float(np.interp(t, self.t, self.v))

    def curve(self, t0: float = 0.0) -> list[tuple[float, float]]:
        """The knots as (t0 + t, v) rows."""
        return [(t0 + float(a), float(b)) for a, b in zip(self.t, self.v)]

    def peak_acceleration(self) -> float:
        """Largest |dv/dt| of the curve (m/s²)."""
        dt = np.diff(self.t)
        return float(np.max(np.abs(np.diff(self.v)) / np.where(dt > 0, dt, np.inf))) if len(dt) else 0.0


def bed_period(case: "Case", H: float) -> float:
    """Fundamental shear period 4H/c_s of a case's soil layer of height H (s), the shear modulus
    at the mid-depth mean stress γH/2 (the core's small-strain moduli of the material)."""
    from .._core import elastic_moduli

    mat = case.material
    gamma = mat.density * abs(case.gravity[2])
    _, g = elastic_moduli(json.dumps(mat.model_dump(mode="json", exclude_none=True)), 0.5 * gamma * H)
    return layer_period(H, g, mat.density)


def rate_similar_alpha(alpha: float, base_speed: float, speed: float) -> float:
    """The Monaghan viscosity's α for a boundary moving at ``speed`` whose results should equal
    those at ``base_speed``: α · base_speed/speed when faster, α otherwise. The viscous stress of
    the soil flowing after the boundary is about α ρ c h ∇v with ∇v ∝ the boundary's speed, so it
    stays what it is at the base speed; its damping of the particle-scale noise per unit of the
    boundary's displacement stays too (a faster boundary needs fewer steps for the same
    displacement). The trapdoor's ensembles show the viscosity to be the part of the response
    that depends on the door's speed (docs/performance.md "Loading")."""
    return alpha * min(1.0, base_speed / speed) if speed > 0 else alpha
