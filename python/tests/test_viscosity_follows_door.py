"""The trapdoor's artificial viscosity following the door (``scenario.viscosity_follows_door``):
α · v₀/v while the door is faster than the seed's speed v₀ (``loading.rate_similar_alpha``)."""

import copy
import json

import numpy as np
import pytest

from mesosph._core import Simulation
from mesosph.presets import preset
from mesosph.scenarios import build
from mesosph.scenarios.loading import rate_similar_alpha
from mesosph.scenarios.trapdoor import STAGE_I, STAGE_II, door_loading


def test_rate_similar_alpha_keeps_alpha_times_speed():
    assert rate_similar_alpha(0.1, 0.015, 0.075) == pytest.approx(0.02, rel=1e-15)
    assert rate_similar_alpha(0.1, 0.015, 0.030) * 0.030 == pytest.approx(0.1 * 0.015, rel=1e-15)
    # slower than the base speed (the smooth start) and at rest: α itself
    assert rate_similar_alpha(0.1, 0.015, 0.005) == 0.1 and rate_similar_alpha(0.1, 0.015, 0.0) == 0.1


def _sim(b) -> Simulation:
    return Simulation(json.dumps(b.world), b.x, b.volume, b.stress, b.velocity, threads=1)


def test_the_quick_trapdoor_viscosity_follows_its_schedule():
    case = preset("quick")
    b = build(case)
    g = b.geometry
    load = door_loading(case, g["B"], g["H"])
    alpha = case.sph.artificial_viscosity.alpha
    sim = _sim(b)
    assert sim.viscosity_alpha == alpha
    # the default "accel" schedule: at Δ = 19 % the door is at v(t) of its constant acceleration
    # (α v₀/v); through the arching (Δ < 1 %) at the seed's speed: α
    t = load.time_at(0.19 * g["B"])
    b.before_chunk(sim, STAGE_II, t)
    assert sim.viscosity_alpha == pytest.approx(alpha * case.scenario.door_speed / load.speed(t), rel=1e-12)
    assert load.speed(t) / case.scenario.door_speed == pytest.approx(3.6, abs=0.1)
    b.before_chunk(sim, STAGE_II, load.time_at(0.005 * g["B"]))
    assert sim.viscosity_alpha == alpha
    # the "fast" schedule ends at five times the seed's speed: α/5; at twice it (Δ < 2 %): α/2
    fast_case = preset("quick", {"scenario": {"door_schedule": "fast"}})
    fast, fl = build(fast_case), door_loading(fast_case, g["B"], g["H"])
    fast.before_chunk(sim, STAGE_II, fl.time_at(0.19 * g["B"]))
    assert sim.viscosity_alpha == pytest.approx(alpha / 5, rel=1e-12)
    fast.before_chunk(sim, STAGE_II, fl.time_at(0.01 * g["B"]))
    assert sim.viscosity_alpha == pytest.approx(alpha / 2, rel=1e-12)
    # the smooth start (slower than the seed) and stage I: α
    b.before_chunk(sim, STAGE_II, 0.1 * load.ramp_time)
    assert sim.viscosity_alpha == alpha
    b.before_chunk(sim, STAGE_I, load.time_at(0.19 * g["B"]))
    assert sim.viscosity_alpha == alpha
    off = build(preset("quick", {"scenario": {"viscosity_follows_door": False}}))
    assert off.before_chunk is None


def test_setting_alpha_gives_the_run_of_a_world_made_with_it():
    """set_viscosity_alpha(a) on a running world = a world configured with α = a, bitwise; and α
    does change the motion (the two differ from the world left at the preset's α)."""
    b = build(preset("quick"))
    b2 = copy.copy(b)
    b2.world = copy.deepcopy(b.world)
    b2.world["sph"]["artificial_viscosity"]["alpha"] = 0.02
    made, set_, left = _sim(b2), _sim(b), _sim(b)
    set_.set_viscosity_alpha(0.02)
    for s in (made, set_, left):
        s.advance(200)
    v = [s.field("velocity") for s in (made, set_, left)]
    assert np.array_equal(v[0], v[1])
    assert not np.array_equal(v[1], v[2])
    with pytest.raises(ValueError, match="α"):
        left.set_viscosity_alpha(-0.1)
