"""Meso-stress curves, surfaces of revolution and the tracked particles."""

import math

import numpy as np
import pytest

from post_fixtures import equal_run  # noqa: F401

from mesosph.post import load_run
from mesosph.post.mesostress import anisotropy, full_range, particle_curves, surface_of_revolution
from mesosph.post.plastic import plastic_fraction, select_tracked


def test_sphere_for_isotropic_state():
    phi = np.linspace(0, math.pi, 19)
    X, Y, Z = surface_of_revolution(phi, np.full(19, -2.5), n_theta=13)
    np.testing.assert_allclose(np.sqrt(X**2 + Y**2 + Z**2), 2.5, rtol=1e-12)
    np.testing.assert_allclose(Z[0], 2.5)  # φ = 0 is the top (vertical axis)
    assert anisotropy(np.full((2, 19), 7.0)).tolist() == [0.0, 0.0]
    assert anisotropy(np.array([[1.0, 3.0]]))[0] == pytest.approx(1.0)


def test_hemisphere_mirrored():
    phi = np.linspace(0, 0.5 * math.pi, 4)
    p2, v2 = full_range(phi, np.array([1.0, 2.0, 3.0, 4.0]))
    np.testing.assert_allclose(p2, np.linspace(0, math.pi, 7))
    assert v2[0].tolist() == [1, 2, 3, 4, 3, 2, 1]


def test_meso_curves_and_labels(equal_run):
    run = load_run(equal_run)
    final = run.snapshot(-1)
    tracked = select_tracked(final, run.geometry)
    assert list(tracked) == ["A", "B", "C", "D", "E", "F"]
    assert list(tracked.values()) == final.meso.particles.tolist()
    phi, sn, st = particle_curves(run.snapshot(0).meso, tracked["A"])
    assert anisotropy(sn)[0] == pytest.approx(0.0, abs=1e-12)  # isotropic before the door moves
    phi, sn, st = particle_curves(final.meso, tracked["F"])
    # σ̃n = p(1 + a cos 2φ), a = 3·0.2, on 19 points of [0, π]: mean of cos 2φ is 1/19
    a = 0.6
    assert anisotropy(sn)[0] == pytest.approx(2 * a / (1 + a / 19), rel=1e-9)
    with pytest.raises(KeyError):
        particle_curves(final.meso, -1)


def test_automatic_selection_without_meso(equal_run):
    import dataclasses

    run = load_run(equal_run)
    snap = dataclasses.replace(run.snapshot(-1), meso=None)
    tracked = select_tracked(snap, run.geometry)
    assert sorted(tracked) == list("ABCDEF")
    eps = snap.eps_pl
    high = [eps[tracked[k]] for k in "BDE"]
    low = [eps[tracked[k]] for k in "ACF"]
    assert min(high) > 0.9 * eps.max() and max(low) == 0.0
    assert plastic_fraction(eps, 1e-3) == pytest.approx(np.mean(eps > 1e-3))


def test_gauss_nodes_descending_are_sorted_and_poles_closed():
    from mesosph.post.rundir import Meso

    phi = np.arccos(np.array([0.34, 0.86]))  # hemisphere nodes in μ = cos φ: φ descending
    meso = Meso(np.array([7]), phi, np.array([[2.0, 1.0]]), np.array([[5.0, 6.0]]))
    p, sn, st = particle_curves(meso, 7)
    assert np.all(np.diff(p) > 0) and p.size == 4
    np.testing.assert_allclose(sn, [1.0, 2.0, 2.0, 1.0])  # sorted by φ, then mirrored
    X, Y, Z = surface_of_revolution(p, sn, n_theta=5)
    assert Z[0, 0] == pytest.approx(1.0) and Z[-1, 0] == pytest.approx(-1.0)  # poles closed
