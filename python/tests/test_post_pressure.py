"""Bottom pressure maps conserve the contact force; the base peak is found where it was put."""

import numpy as np
import pytest

from post_fixtures import SyntheticCase, equal_run  # noqa: F401

from mesosph.post import load_run
from mesosph.post.pressure import (BASE_GROUPS, base_peak, bottom_pressure, door_force, pressure_map,
                                   pressure_map_from_particles)
from mesosph.post.rundir import FACE_DOOR
from mesosph.post.synthetic import door_force as synthetic_door_force


@pytest.mark.parametrize("i", [0, 2, -1])
def test_door_map_integrates_to_door_force(equal_run, i):
    run = load_run(equal_run)
    snap = run.snapshot(i)
    g = run.geometry
    pm = pressure_map(snap.faces, g, groups=(FACE_DOOR,))
    # the door force of grc.csv at the snapshot's Δ
    k = int(np.argmin(np.abs(run.grc["Delta"] - snap.Delta)))
    assert pm.force() == pytest.approx(run.grc["door_force_N"][k], rel=1e-9)
    assert door_force(snap.faces) == pytest.approx(synthetic_door_force(snap.Delta, SyntheticCase()), rel=1e-12)
    # on the full bottom map the door part alone gives the door force; walls are excluded
    full = bottom_pressure(snap, g)
    xl, xr = g.x_door - 0.5 * g.B, g.x_door + 0.5 * g.B
    assert full.force(xl, xr) == pytest.approx(door_force(snap.faces), rel=1e-9)
    bottom = np.isin(snap.faces.group, (0, 1, 2))
    assert full.force() == pytest.approx(snap.faces.force_n[bottom].sum(), rel=1e-12)
    # mean door pressure over γH is the arching ratio
    assert full.force(xl, xr) / (g.door_area * g.overburden) == pytest.approx(run.grc["rho"][k], rel=1e-9)


def test_map_on_a_mismatched_grid_still_conserves_force(equal_run):
    run = load_run(equal_run)
    snap = run.snapshot(-1)
    pm = pressure_map(snap.faces, run.geometry, h=0.0071)
    assert pm.force() == pytest.approx(snap.faces.force_n[snap.faces.group < 3].sum(), rel=1e-12)


def test_peak_base_pressure_location(equal_run):
    run = load_run(equal_run)
    case = SyntheticCase()
    snap = run.snapshot_at_Delta(0.03)
    pk = base_peak(bottom_pressure(snap, run.geometry), run.geometry)
    cell = (0.5 * (case.box_length - case.B) / 19) / case.B  # base face width in B
    assert pk.offset_left_B == pytest.approx(case.peak_offset_B, abs=0.5 * cell)
    assert pk.offset_right_B == pytest.approx(pk.offset_left_B, abs=1e-12)  # symmetric
    peak = case.gamma * case.H * (1 + 0.8 * (1 - case.rho_min))
    assert pk.p_left == pytest.approx(peak, rel=0.1)
    assert set(BASE_GROUPS) == {1, 2}


def test_particle_estimate_at_rest_is_overburden(equal_run):
    run = load_run(equal_run)
    snap = run.snapshot(0)
    pm = pressure_map_from_particles(snap, run.geometry)
    assert not pm.from_faces
    s = SyntheticCase().spacing
    # bottom particle layer sits at z = s/2: σz = γ(H − s/2)
    np.testing.assert_allclose(pm.p[np.isfinite(pm.p)], run.geometry.gamma * (run.geometry.H - 0.5 * s), rtol=1e-9)


def test_door_only_faces_fill_bases_from_particles(equal_run):
    import dataclasses

    from mesosph.post.rundir import Faces

    run = load_run(equal_run)
    snap = run.snapshot(0)
    f = snap.faces
    door = f.group == FACE_DOOR
    only_door = Faces(f.centers[door], f.area[door], f.force_n[door], f.group[door])
    pm = bottom_pressure(dataclasses.replace(snap, faces=only_door), run.geometry)
    assert pm.source == "faces + particles"
    g = run.geometry
    assert pm.force(g.x_door - 0.5 * g.B, g.x_door + 0.5 * g.B) == pytest.approx(door_force(only_door), rel=1e-12)
    x, p = pm.profile_x()
    base = np.abs(x - g.x_door) > 0.5 * g.B
    np.testing.assert_allclose(p[base], g.gamma * (g.H - 0.5 * SyntheticCase().spacing), rtol=1e-9)
