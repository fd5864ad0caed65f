"""The trapdoor's ``"accel"`` schedule: twice the seed's speed to Δ = 2 %, then one constant
acceleration of ACCEL_G · g to the end of the stroke (``scenarios.trapdoor.accel_schedule``)."""

import math

import numpy as np
import pytest

from mesosph.presets import preset
from mesosph.scenarios import build
from mesosph.scenarios.trapdoor import ACCEL_FROM, ACCEL_G, accel_schedule, door_loading


def test_accel_schedule_ends_where_a_constant_acceleration_takes_the_door():
    # the presets' door: v = 15 mm/s, B = 147 mm, stroke 20 %: v_end² = v1² + 2 a (0.18 B)
    v, B = 0.015, 0.147
    sched = accel_schedule(v, B, 0.2)
    assert sched[:2] == [(0.0, 2.0), (ACCEL_FROM, 2.0)] and sched[2][0] == 0.2
    v_end = math.sqrt((2 * v) ** 2 + 2 * ACCEL_G * 9.81 * 0.18 * B)
    assert sched[2][1] * v == pytest.approx(v_end, rel=1e-14)
    assert sched[2][1] == pytest.approx(5.203, abs=1e-3)  # the loading study's "a1" (5.2×)
    assert accel_schedule(v, B, 0.01) == [(0.0, 2.0)]  # a stroke within the first piece


def test_the_door_accelerates_at_a_hundredth_of_g_after_two_per_cent():
    case = preset("quick", {"scenario": {"door_schedule": "accel"}})
    b = build(case)
    g = b.geometry
    load = door_loading(case, g["B"], g["H"])
    # the velocity curve of the core: after the smooth start, Δ = 2 % at 2× (no acceleration),
    # then a = 0.01 g to the end of the stroke
    acc = np.diff(load.v) / np.diff(load.t)
    assert load.d[-2] - load.d[-3] == pytest.approx(ACCEL_FROM * g["B"], rel=1e-12)
    assert load.v[-2] == load.v[-3] == pytest.approx(0.03, rel=1e-12) and acc[-2] == 0.0
    assert acc[-1] == pytest.approx(ACCEL_G * 9.81, rel=1e-9)
    assert load.d[-1] - load.d[-3] == pytest.approx(0.2 * g["B"], rel=1e-12)
    # the default's acceleration (2× → 5× between Δ 2 % and 6 %) is four times as large
    fast = door_loading(preset("quick"), g["B"], g["H"])
    a_fast = np.diff(fast.v[-2:]) / np.diff(fast.t[-2:])
    assert a_fast[0] / (ACCEL_G * 9.81) == pytest.approx(4.1, abs=0.1)
