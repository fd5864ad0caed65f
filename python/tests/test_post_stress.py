"""σz profiles against the overburden γ(H − z)."""

import numpy as np
import pytest

from post_fixtures import equal_run  # noqa: F401

from mesosph.post import load_run
from mesosph.post.stress import local_minimum_I, overburden, overstressed, stress_profiles


def test_initial_profiles_equal_overburden(equal_run):
    run = load_run(equal_run)
    sp = stress_profiles(run.snapshot(0), run.geometry)
    np.testing.assert_allclose(sp.sigma_I, sp.overburden_I, rtol=1e-12)
    np.testing.assert_allclose(sp.sigma_II, sp.overburden_II, rtol=1e-12)
    assert sp.z_I.size == 40  # one bin per particle layer, H = 0.6 m, s = 15 mm
    assert not overstressed(run.snapshot(0), run.geometry).any()
    assert overburden(0.0, run.geometry) == pytest.approx(15_000.0 * 0.6)


def test_arching_relieves_profile_one(equal_run):
    run = load_run(equal_run)
    sp = stress_profiles(run.snapshot_at_Delta(0.03), run.geometry)
    # synthetic: σz = γ(H − z)(1 − (1 − ρ) exp(−((z − 0.2H)/0.15H)²)) on I–I with ρ = 0.2
    g = run.geometry
    expected = g.gamma * (g.H - sp.z_I) * (1 - 0.8 * np.exp(-(((sp.z_I - 0.2 * g.H) / (0.15 * g.H)) ** 2)))
    np.testing.assert_allclose(sp.sigma_I, expected, rtol=1e-9)
    np.testing.assert_allclose(sp.sigma_II, sp.overburden_II, rtol=1e-12)
    assert np.all(sp.ratio_I() <= 1.0)
    # the local minimum of the analytic profile, to within one particle layer (15 mm)
    zf = np.linspace(0.0, 0.5 * g.H, 20001)
    ff = g.gamma * (g.H - zf) * (1 - 0.8 * np.exp(-(((zf - 0.2 * g.H) / (0.15 * g.H)) ** 2)))
    z_min, s_min = local_minimum_I(sp)
    assert z_min == pytest.approx(zf[np.argmin(ff)], abs=0.015)
    assert s_min == pytest.approx(ff.min(), rel=0.02)
