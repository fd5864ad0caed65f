"""The named states of a trapdoor run and their snapshots (issue 24 §2).

The state snapshots of ``scenarios/trapdoor_snapshots.py`` on an analytic GRC (every named state
within 0.2 % of Δ of a kept snapshot, the rest withdrawn), the state selection of
``post/states.py`` on a run folder written on a fixed schedule, and a real trapdoor run: every
named state's snapshot within 0.2 % of Δ, bit for bit the same snapshots after a kill and resume.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from post_fixtures import FAST

from mesosph.post.grc import grc_metrics
from mesosph.post.rundir import load_run
from mesosph.post.states import (
    DELTA_10,
    FINAL,
    INITIAL,
    MAX_ARCHING,
    RECOVERY,
    STATE_TOLERANCE,
    STATES,
    key_states,
    offset_notes,
    state_offsets,
    state_targets,
)
from mesosph.post.synthetic import SyntheticCase, synthetic_rho, write_synthetic_run
from mesosph.scenarios.trapdoor_snapshots import STATE_SPACING, TrapdoorStateSnapshots

B = 0.15


def drive(policy, Delta, rho):
    """Feed the rows to the policy as the runner does; returns the snapshots left {name: Δ} and
    the largest number of candidates alive at once."""
    alive, most = {}, 0
    for k, (d, r) in enumerate(zip(Delta, rho)):
        row = {"delta_mm": d * B * 1000.0, "rho": r}
        if policy.observe("loading", row):
            name = f"snap_{k:06d}.npz"
            alive[name] = policy._delta(row)
            policy.written(name, row, removable=True)
        for n in policy.obsolete():
            del alive[n]
        most = max(most, len(policy.state["candidates"]))
    policy.end_stage("loading")
    for n in policy.obsolete():
        del alive[n]
    return alive, most


def test_state_snapshots_keep_the_named_states_on_an_analytic_grc():
    # ρ(Δ) with its minimum 0.2 at Δ = 3 %, rows every 0.037 % of Δ (as the quick preset), and one
    # frame at ρ = 0 at Δ = 9.4 % (a load transient the filter ignores)
    case = SyntheticCase(grc_filter_window=0.01)
    D = np.arange(0.0, 0.2 + 1e-9, 0.00037)
    rho = synthetic_rho(D, case)
    rho[np.argmin(np.abs(D - 0.094))] = 0.0
    policy = TrapdoorStateSnapshots(B, 0.2, 0.01, "loading")
    alive, most = drive(policy, D, rho)
    m = grc_metrics(D, rho, 0.01)
    assert m.Delta_at_min == pytest.approx(0.03, abs=0.005) and m.rho_min_raw == 0.0  # within w/2 of the kink
    targets = [0.0, m.Delta_at_min, 0.5 * (m.Delta_at_min + m.Delta_final), 0.10, m.Delta_final]
    kept = np.array(sorted(alive.values()))
    for t in targets[:-1]:
        assert np.min(np.abs(kept - t)) <= 0.5 * STATE_SPACING + 0.00037 + 1e-12, t
    # what is left is one snapshot per state (the final state is the runner's last snapshot)
    assert len(kept) <= 4 + 1
    # never more candidates alive than the unsettled half window needs (0.5 % / 0.2 % + 1) plus
    # the states
    assert most <= int(0.005 / STATE_SPACING) + 2 + 4
    assert policy.state["candidates"] and all(c[0] in alive for c in policy.state["candidates"])


def test_a_later_deeper_minimum_moves_the_kept_state():
    # a GRC with a first dip at 1 % and a deeper one at 6 %: the candidate near 1 % is kept while
    # 1 % is the minimum, then withdrawn; the one near 6 % (maximum arching) and near
    # (6 % + 20 %)/2 = 13 % (load recovery) stay
    D = np.arange(0.0, 0.2 + 1e-9, 0.0005)
    rho = 1.0 - 0.7 * np.exp(-((D - 0.01) / 0.004) ** 2) - 0.8 * np.exp(-((D - 0.06) / 0.01) ** 2) + 0.5 * D
    policy = TrapdoorStateSnapshots(B, 0.2, 0.01, "loading")
    alive, _ = drive(policy, D, rho)
    m = grc_metrics(D, rho, 0.01)
    assert m.Delta_at_min == pytest.approx(0.06, abs=0.005)
    kept = np.array(sorted(alive.values()))
    assert np.min(np.abs(kept - m.Delta_at_min)) <= 0.5 * STATE_SPACING + 0.0005
    assert np.min(np.abs(kept - 0.5 * (m.Delta_at_min + 0.2))) <= 0.5 * STATE_SPACING + 0.0005
    assert np.min(np.abs(kept - 0.01)) > 0.003  # the first dip's candidate is gone


def test_a_fixed_schedule_run_folder_picks_moving_snapshots_and_says_how_far(tmp_path):
    # snapshots at Δ = 0, 2, 4, ... % only (a run folder written before the state snapshots):
    # maximum arching at 0.75 % is drawn from the snapshot at 2 %, never from the one at rest,
    # and the report's note names the distance
    case = SyntheticCase(pattern="triangle", H_over_B=1.0, Delta_min=0.0075, rho_min=0.26,
                         snapshot_Deltas=tuple(np.round(np.arange(0.0, 0.201, 0.02), 4)))
    run = load_run(write_synthetic_run(tmp_path / "fixed", case))
    m = grc_metrics(run.grc["Delta"], run.grc["rho"], 0.0)
    key = key_states(run, m, FAST)
    d = run.snapshot_Deltas
    assert list(key) == list(STATES)
    assert d[key[INITIAL]] == 0.0 and d[key[MAX_ARCHING]] == pytest.approx(0.02)
    assert d[key[DELTA_10]] == pytest.approx(0.10) and key[FINAL] == len(d) - 1
    rec = 0.5 * (m.Delta_at_min + m.Delta_final)
    assert state_targets(m, FAST)[RECOVERY] == pytest.approx(rec)
    assert d[key[RECOVERY]] == pytest.approx(0.10)  # 10.4 %: nearest of 10 % and 12 %
    off = state_offsets(run, key, m, FAST)
    assert off[MAX_ARCHING] == pytest.approx(0.02 - m.Delta_at_min)
    notes = offset_notes(run, key, m, FAST)
    assert len(notes) == 2 and notes[0].startswith("maximum arching is at Δ = 0.75 %, but the nearest snapshot with a moving door is at Δ = 2.00 %")
    assert "load recovery" in notes[1]


#: a tiny trapdoor of the presets' sand (320 particles, 3D-H; s = 37.5 mm, slab, door at 5× the
#: quick speed to 12 % of B; about 10 s on 2 threads)
def tiny_sand_case():
    from mesosph import preset

    # CFL 0.2 (the trapdoor presets take 0.4): the run is long enough to be killed after 43 chunks
    return preset("quick", {"sph": {"dx": 0.0375, "cfl": 0.2}, "run": {"progress": False},
                            "output": {"vtu": False, "checkpoint_every_chunks": 5},
                            "scenario": {"door_schedule": "seed", "time_scale": 5.0, "stroke_over_b": 0.12}})


@pytest.fixture(scope="module")
def tiny_runs(tmp_path_factory):
    """The tiny sand run uninterrupted (``a``) and killed after 43 chunks (3 past a checkpoint), then resumed (``b``)."""
    from mesosph.runner import Runner, resume

    import mesosph.runner as runner_mod

    root = tmp_path_factory.mktemp("states")
    case = tiny_sand_case()
    written = []
    real = runner_mod.atomic_write_bytes

    def counting(path, data):
        written.append(Path(path).name)
        real(path, data)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(runner_mod, "atomic_write_bytes", counting)
        Runner(case, root / "a", threads=2).run()
    (root / "a" / "npz_writes.json").write_text(json.dumps([n for n in written if n.startswith("snap_")]))
    assert Runner(case, root / "b", threads=2).run(max_chunks=43) is None
    resume(root / "b", threads=2, progress=False)
    return root / "a", root / "b"


def test_every_named_state_of_a_run_has_its_snapshot_within_0p2_percent(tiny_runs):
    from mesosph.post.analysis import analyse

    a, _ = tiny_runs
    run = load_run(a)
    m = grc_metrics(run.grc["Delta"], run.grc["rho"], run.summary["grc_filter_window"])
    key = key_states(run, m)
    off = state_offsets(run, key, m)
    assert set(off) == set(STATES)
    # Δ = 10 % lies inside the 12 % stroke; every state at most 0.2 % of Δ from its snapshot
    assert max(off.values()) <= STATE_TOLERANCE, off
    assert offset_notes(run, key, m) == []
    assert len({key[MAX_ARCHING], key[RECOVERY], key[DELTA_10]}) == 3
    # and the report's states table shows them: the pattern is determined at maximum arching (the
    # door has moved), unlike at rest
    states = analyse(run, FAST).states
    assert states[MAX_ARCHING]["Delta"] == pytest.approx(m.Delta_at_min, abs=STATE_TOLERANCE)
    assert states[MAX_ARCHING]["pattern"] != "undetermined" and states[INITIAL]["pattern"] == "undetermined"
    # the snapshots withdrawn leave a short list: schedule (every 0.1 s) + states
    ck = json.loads((a / "checkpoint" / "latest.json").read_text())["state"]
    files = sorted(p.name for p in (a / "snapshots").glob("snap_*.npz"))
    assert files == sorted(e[2] for e in ck["snapshots"])
    assert len(files) <= 5 + 5 and ck["snapshot_serial"] > len(files)
    # candidates are held in memory until a checkpoint (here every 5 chunks): a quarter of the
    # snapshots taken are withdrawn unwritten (every one was written when they were not held)
    writes = json.loads((a / "npz_writes.json").read_text())
    assert len(set(writes)) == len(writes) and set(files) <= set(writes)
    assert len(writes) <= 0.75 * ck["snapshot_serial"]


def test_a_killed_and_resumed_run_keeps_the_same_snapshots(tiny_runs):
    a, b = tiny_runs
    fa = sorted(p.name for p in (a / "snapshots").glob("snap_*.npz"))
    fb = sorted(p.name for p in (b / "snapshots").glob("snap_*.npz"))
    assert fa == fb
    for name in fa:
        with np.load(a / "snapshots" / name) as za, np.load(b / "snapshots" / name) as zb:
            assert za.files == zb.files
            for k in za.files:
                assert np.array_equal(za[k], zb[k]), (name, k)
    assert (a / "grc.csv").read_bytes() == (b / "grc.csv").read_bytes()
