"""The trapdoor's default ``"accel"`` schedule: the seed's speed to Δ = 1 %, then one constant
acceleration of ACCEL_G · g to the end of the stroke (``scenarios.trapdoor.accel_schedule``)."""

import math

import numpy as np
import pytest

from mesosph.presets import preset
from mesosph.scenarios import build
from mesosph.scenarios.trapdoor import ACCEL_FROM, ACCEL_G, ACCEL_START, accel_schedule, door_loading


def test_accel_schedule_ends_where_a_constant_acceleration_takes_the_door():
    # the presets' door: v = 15 mm/s, B = 150 mm, stroke 20 %: v_end² = v1² + 2 a (0.19 B)
    v, B = 0.015, 0.15
    sched = accel_schedule(v, B, 0.2)
    assert sched[:2] == [(0.0, ACCEL_START), (ACCEL_FROM, ACCEL_START)] and sched[2][0] == 0.2
    v_end = math.sqrt((ACCEL_START * v) ** 2 + 2 * ACCEL_G * 9.81 * (0.2 - ACCEL_FROM) * B)
    assert sched[2][1] * v == pytest.approx(v_end, rel=1e-14)
    assert sched[2][1] == pytest.approx(3.664, abs=1e-3)  # the loading study's "q05" (3.66×)
    assert accel_schedule(v, B, 0.005) == [(0.0, ACCEL_START)]  # a stroke within the first piece


def test_the_default_door_keeps_the_seed_speed_through_the_arching_then_accelerates_at_g_over_200():
    case = preset("quick")
    assert case.scenario.door_schedule == "accel"
    b = build(case)
    g = b.geometry
    load = door_loading(case, g["B"], g["H"])
    # the velocity curve of the core: after the smooth start, Δ = 1 % at the seed's 15 mm/s (no
    # acceleration), then a = 0.005 g to the end of the stroke
    acc = np.diff(load.v) / np.diff(load.t)
    assert load.d[-2] - load.d[-3] == pytest.approx(ACCEL_FROM * g["B"], rel=1e-12)
    assert load.v[-2] == load.v[-3] == pytest.approx(0.015, rel=1e-12) and acc[-2] == 0.0
    assert acc[-1] == pytest.approx(ACCEL_G * 9.81, rel=1e-9)
    assert load.d[-1] - load.d[-3] == pytest.approx(0.2 * g["B"], rel=1e-12)
    # the "fast" schedule's acceleration (2× → 5× between Δ 2 % and 6 %) is eight times as large
    fast = door_loading(preset("quick", {"scenario": {"door_schedule": "fast"}}), g["B"], g["H"])
    a_fast = np.diff(fast.v[-2:]) / np.diff(fast.t[-2:])
    assert a_fast[0] / (ACCEL_G * 9.81) == pytest.approx(8.0, abs=0.1)
