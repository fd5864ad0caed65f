"""`mesosph bench trapdoor`: the projection is the stage durations over Δt times the measured step."""

import pytest

from mesosph.bench import bench_trapdoor
from mesosph.presets import preset
from mesosph.scenarios import build


def test_trapdoor_bench_projects_the_stage_durations():
    r = bench_trapdoor(1, "quick", warmup=1, timed=2)
    stages = build(preset("quick")).stages
    # quick: stage I 0.1–1 s (min_time … max); stage II the 30 mm stroke of the default "accel"
    # schedule: the smooth start to v (covering v·ramp/2), v to Δ = 1 %, then a constant
    # acceleration a = 0.005 g to the end of the stroke (v = 15 mm/s, B = 0.15 m, Δ counted after
    # the start): v τ + a τ²/2 = 0.19 B − v·ramp/2
    t_max = sum(s.duration for s in stages)
    t_min = stages[0].until.min_time + stages[1].duration
    assert stages[0].duration == 1.0 and stages[0].until.min_time == 0.1
    v, B, ramp = 0.015, 0.15, _ramp("quick")
    a = 0.005 * abs(preset("quick").gravity[2])
    want = ramp + 0.01 * B / v + ((v * v + 2 * a * (0.19 * B - v * ramp / 2)) ** 0.5 - v) / a
    assert stages[1].duration == pytest.approx(want, rel=1e-9)
    assert r["projected_steps"] * r["dt"] == pytest.approx(t_max, rel=1e-12)
    assert r["projected_steps_min"] * r["dt"] == pytest.approx(t_min, rel=1e-12)
    per_step = r["n_particles"] / r["particle_steps_per_s"]
    assert r["projected_wall_time_h"] * 3600 == pytest.approx(r["projected_steps"] * per_step, rel=1e-9)
    # 128 frames per particle at (8, 4, 4)
    assert r["frame_updates_per_s"] == pytest.approx(128 * r["particle_steps_per_s"], rel=1e-12)


def _ramp(name: str) -> float:
    from mesosph.scenarios.trapdoor import door_loading

    g = build(preset(name)).geometry
    return door_loading(preset(name), g["B"], g["H"]).ramp_time
