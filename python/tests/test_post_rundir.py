"""The run-folder loader: contract checks and clear errors."""

import json
import shutil

import numpy as np
import pytest

from post_fixtures import equal_run  # noqa: F401

from mesosph.post import RunFolderError, load_run, load_snapshot


def test_loads_synthetic_run(equal_run):
    run = load_run(equal_run)
    assert run.geometry.H == pytest.approx(0.6) and run.geometry.x_door == pytest.approx(0.35)
    assert run.snapshot_Deltas.tolist() == [0.0, 0.01, 0.03, 0.06, 0.1, 0.15, 0.2]
    snap = run.snapshot(-1)
    assert snap.delta_mm == pytest.approx(30.0) and snap.delta_z == pytest.approx(0.03)
    assert snap.sigma.shape == (snap.n_particles, 6) and snap.faces is not None and snap.meso is not None
    assert run.index_at_Delta(0.11) == 4
    assert "extra" in run.grc  # tolerant of additional columns


def test_missing_pieces_are_named(equal_run, tmp_path):
    with pytest.raises(RunFolderError, match="summary.json"):
        load_run(tmp_path)
    d = tmp_path / "run"
    shutil.copytree(equal_run, d)
    s = json.loads((d / "summary.json").read_text())
    del s["box_width"]
    (d / "summary.json").write_text(json.dumps(s))
    with pytest.raises(RunFolderError, match="box_width"):
        load_run(d)
    bad = tmp_path / "snap_000000.npz"
    np.savez(bad, x=np.zeros((2, 3)))
    with pytest.raises(RunFolderError, match="sigma"):
        load_snapshot(bad)
    np.savez(bad, x=np.zeros((2, 3)), x0=np.zeros((2, 3)), u=np.zeros((2, 3)), sigma=np.zeros((2, 3)),
             eps_pl=np.zeros(2), time=0.0, delta_mm=0.0, Delta=0.0)
    with pytest.raises(RunFolderError, match="shape"):
        load_snapshot(bad)


def test_grc_without_rho_column_is_an_error(tmp_path):
    from mesosph.post.rundir import read_grc

    p = tmp_path / "grc.csv"
    p.write_text("time,Delta\n0,0\n")
    with pytest.raises(RunFolderError, match="rho"):
        read_grc(p)


def test_snapshot_cache_is_bounded(equal_run):
    run = load_run(equal_run)
    run.cache_size = 2
    first = run.snapshot(0)
    assert run.snapshot(0) is first
    run.snapshot(1), run.snapshot(2)
    assert len(run._cache) == 2 and run.snapshot(0) is not first
    assert np.array_equal(run.snapshot(0).x, first.x)


def test_particle_ids_map_to_rows(tmp_path):
    p = tmp_path / "snap_000001.npz"
    ids = np.array([30, 10, 20])
    np.savez(p, x=np.zeros((3, 3)), x0=np.zeros((3, 3)), u=np.zeros((3, 3)), sigma=np.zeros((3, 6)),
             eps_pl=np.zeros(3), time=0.0, delta_mm=0.0, Delta=0.0, id=ids)
    snap = load_snapshot(p)
    assert snap.rows([10, 30]).tolist() == [1, 0]
    assert snap.id_of([2]).tolist() == [20]
    with pytest.raises(KeyError):
        snap.rows([11])


def test_tolerates_missing_scalars_and_stage_one_displacement(equal_run, tmp_path):
    """A solver counting u from t = 0 and writing neither delta_mm nor Delta still gives the
    stage-II settlement: u is rebased on the last snapshot at Δ = 0, Δ comes from grc.csv time."""
    d = tmp_path / "run"
    shutil.copytree(equal_run, d)
    u_stage1 = np.array([0.0, 0.0, -0.002])  # 2 mm of settlement during the equilibrium stage
    for p in sorted((d / "snapshots").glob("snap_*.npz")):
        with np.load(p) as z:
            arrays = {k: z[k] for k in z.files if k not in ("delta_mm", "Delta", "x0")}
        arrays["u"] = arrays["u"] + u_stage1
        arrays["x"] = arrays["x"] + u_stage1
        np.savez(p, **arrays)
    run, ref = load_run(d), load_run(equal_run)
    np.testing.assert_allclose(run.snapshot_Deltas, ref.snapshot_Deltas, atol=1e-9)
    a, b = run.snapshot(-1), ref.snapshot(-1)
    np.testing.assert_allclose(a.u, b.u, atol=1e-12)
    np.testing.assert_allclose(a.x0, b.x0 + u_stage1, atol=1e-12)
    assert a.delta_mm == pytest.approx(30.0)


def test_grc_from_series_when_grc_csv_is_absent(equal_run, tmp_path):
    d = tmp_path / "run"
    shutil.copytree(equal_run, d)
    lines = (d / "grc.csv").read_text().splitlines()
    (d / "grc.csv").unlink()
    # a series file with a text column (stage) and the GRC as door force only
    rows = ["time,stage,delta_mm,door_force_N"] + [
        ",".join([r.split(",")[0], "loading", r.split(",")[1], r.split(",")[4]]) for r in lines[1:]]
    (d / "series" / "main.csv").write_text("\n".join(rows) + "\n")
    run, ref = load_run(d), load_run(equal_run)
    np.testing.assert_allclose(run.grc["rho"], ref.grc["rho"], rtol=1e-9)
    np.testing.assert_allclose(run.grc["Delta"], ref.grc["Delta"], rtol=1e-9, atol=1e-12)
    shutil.rmtree(d / "series")
    with pytest.raises(RunFolderError, match="grc.csv"):
        load_run(d)
