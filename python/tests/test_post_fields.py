"""Zones, settlement profiles, plane of equal settlement and pattern on fields with known answers."""

import math

import numpy as np
import pytest

from post_fixtures import SyntheticCase, equal_run, pattern_runs  # noqa: F401

from mesosph.post import PostOptions, load_run
from mesosph.post.fields import (PATTERN_EQUAL, PATTERN_TRAPEZOID, PATTERN_TRIANGLE, ZONE_ACTIVE,
                                 ZONE_DISTURBED, ZONE_UNDISTURBED, classify_zones, critical_height,
                                 deformation_pattern, equal_settlement, esp_history, zone_fractions)
from mesosph.post.sampling import particle_spacing
from mesosph.post.synthetic import synthetic_Hc


def test_zones_of_hand_made_values():
    un = np.array([1.0, 0.95, 0.9, 0.89, 0.5, 0.11, 0.1, 0.0, -0.02])
    z = classify_zones(un)
    assert z.tolist() == [2, 2, 2, 1, 1, 1, 0, 0, 0]
    f = zone_fractions(z)
    assert f == {"undisturbed": 3 / 9, "disturbed": 3 / 9, "active": 3 / 9}


def test_zone_thresholds_configurable():
    un = np.array([0.95, 0.7, 0.3, 0.05])
    assert classify_zones(un, active=0.6, undisturbed=0.4).tolist() == [
        ZONE_ACTIVE, ZONE_ACTIVE, ZONE_UNDISTURBED, ZONE_UNDISTURBED]
    assert classify_zones(un, active=0.99, undisturbed=0.01).tolist() == [ZONE_DISTURBED] * 4
    with pytest.raises(ValueError):
        classify_zones(un, active=0.1, undisturbed=0.5)


def test_critical_height_linear_distortion():
    z = np.linspace(0.0, 1.0, 11)
    d = 0.01 * (1.0 - z)  # falls to the limit 1e-3 at z = 0.9
    assert critical_height(z, d, 1e-3) == pytest.approx(0.9)
    assert math.isnan(critical_height(z, d + 0.01, 1e-3))  # never below the limit: no ESP
    assert critical_height(z, np.zeros_like(z), 1e-3) == 0.0


def test_critical_height_ignores_dips_below_an_exceedance():
    z = np.arange(6.0)
    d = np.array([5, 0.5, 5, 2, 0.5, 0.1]) * 1e-3  # dips at z = 1, but exceeds again at z = 2, 3
    assert critical_height(z, d, 1e-3) == pytest.approx(3 + (2 - 1) / (2 - 0.5))


def test_esp_of_synthetic_field_known_hc(equal_run):
    run = load_run(equal_run)
    case = SyntheticCase()
    s = particle_spacing(run.snapshot(0).n_particles, run.geometry)
    # Δ = 3 %: Hc = Hm (1 − 1e-3·1.5/0.03) = 0.95 Hm, inside the linear part: exact
    snap = run.snapshot_at_Delta(0.03)
    esp = equal_settlement(snap, run.geometry)
    assert esp.Hc == pytest.approx(synthetic_Hc(0.03, case), abs=1e-9)
    assert esp.Hc / case.B == pytest.approx(2.375, abs=1e-9)
    # Δ = 20 %: crossing in the bin of the kink at Hm, known to within half a spacing
    esp = equal_settlement(run.snapshot(-1), run.geometry)
    assert esp.Hc == pytest.approx(synthetic_Hc(0.2, case), abs=0.5 * s)
    d, hc = esp_history(run)
    assert d.tolist() == [0.01, 0.03, 0.06, 0.1, 0.15, 0.2]
    assert np.all(np.diff(hc) > 0)  # the ESP rises with the door movement


def test_esp_distance_option_changes_hc(equal_run):
    run = load_run(equal_run)
    snap = run.snapshot_at_Delta(0.03)
    opt = PostOptions(distortion_limit=2e-3)
    hc = equal_settlement(snap, run.geometry, opt).Hc
    assert hc == pytest.approx(SyntheticCase().Hm * (1 - 2e-3 * 1.5 / 0.03), abs=1e-9)


@pytest.mark.parametrize("pattern, expected", [
    ("trapezoid", PATTERN_TRAPEZOID), ("triangle", PATTERN_TRIANGLE), ("equal", PATTERN_EQUAL)])
def test_pattern_classification(pattern_runs, pattern, expected):
    path, case = pattern_runs[pattern]
    run = load_run(path)
    pr = deformation_pattern(run.snapshot(-1), run.geometry)
    assert pr.pattern == expected
    if pattern == "trapezoid":
        assert pr.surface_ratio == pytest.approx(1.0)
        assert math.isnan(pr.Hc)
    if pattern == "triangle":
        assert pr.surface_ratio == pytest.approx(0.3 * case.H / case.Hm + 1 - case.H / case.Hm, abs=0.05)
        assert math.isnan(pr.Hc)
        # active zone bounded: 1 − 0.7 z/Hm ≥ 0.9 up to z = Hm/7
        assert pr.active_height <= case.Hm / 7
    if pattern == "equal":
        assert pr.Hc / case.B == pytest.approx(2.5 * (1 - 1.5e-3 / 0.2), abs=0.05)


def test_initial_state_is_undetermined(pattern_runs):
    run = load_run(pattern_runs["equal"][0])
    assert deformation_pattern(run.snapshot(0), run.geometry).pattern == "undetermined"


def test_esp_smoothing_removes_a_noise_spike(equal_run):
    import dataclasses

    run = load_run(equal_run)
    snap = run.snapshot_at_Delta(0.03)
    g = run.geometry
    # one particle layer near the surface settles 1 mm more over the door: a spike in ΔU/S
    u = snap.u.copy()
    layer = (np.abs(snap.x0[:, 2] - 0.5325) < 1e-6) & (np.abs(snap.x0[:, 0] - g.x_door) < 0.01)
    u[layer, 2] -= 1e-3
    noisy = dataclasses.replace(snap, u=u)
    # ΔU/S = 1 mm / 225 mm at z = 0.5325 m: the ESP can only start above the spike
    assert 0.5325 < equal_settlement(noisy, g).Hc < 0.5475
    hc = equal_settlement(noisy, g, PostOptions(esp_smooth=5)).Hc  # spike spread to 0.89/1000
    assert hc == pytest.approx(synthetic_Hc(0.03, SyntheticCase()), abs=0.03)
