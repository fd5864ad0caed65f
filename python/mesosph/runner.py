"""Run a case into a run folder: stages, series, snapshots, checkpoints, resume.

The folder carries its own metadata (architecture habit 13)::

    case.resolved.toml   the fully resolved case        meta.json     version, git hash, timings
    series/main.csv      time series (energies, wall forces, scenario measurements)
    vtu/*.vtu + run.pvd  ParaView snapshots             snapshots/*.npz  the same as arrays
    vtu/<name>_*.vtu + <name>.pvd  FE structures (hexahedra with displacement and stress,
                         contact faces as quads with their pressure)
    checkpoint/          last good checkpoint + runner state   summary.json  results
    failure.json         only when the run went unstable

Stages advance in fixed chunks of ``run.chunk_steps`` steps; criteria, series rows,
snapshots and checkpoints happen at chunk ends only, so a resumed run retraces the
uninterrupted one exactly (``mesosph run --resume DIR``).

Snapshots come from two sources: the fixed schedule ``output.snapshot_every`` (plus the first
and the last state), and the scenario's :class:`SnapshotPolicy`, if it has one, which asks for
snapshots at the states its analyses use and may later withdraw the ones it no longer needs
(the trapdoor's states, ``scenarios/trapdoor_snapshots.py``). The policy's state is part of
the checkpoint, so a resumed run writes and withdraws the same snapshots. A policy's candidate
is held in memory until the next checkpoint (or until :data:`MAX_PENDING` are held), so the
many it withdraws soon after are never written; a checkpoint is taken only after the pending
ones are on disk, so a run killed in between retraces and writes them again.
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
import tomli_w

from . import __version__
from ._core import InstabilityError, Simulation
from .config import Case, CaseError, case_to_dict, parse_case
from .outputs import Series, atomic_write_bytes, atomic_write_json, atomic_write_text, write_fe_vtu, write_pvd, write_vtu
from .runlock import RunLock
from .scenarios import build


class RunFailed(RuntimeError):
    """The run stopped (instability); the folder keeps its last checkpoint and all output."""


@dataclass
class RunnerState:
    """Everything besides the world needed to continue a run exactly."""

    stage_index: int = 0
    stage_t0: float = 0.0
    chunks: int = 0
    next_snapshot: float = 0.0
    snapshots: list = field(default_factory=list)  # [(time, vtu name, npz name)]
    #: number of the next snapshot file (None: len(snapshots), a checkpoint written before
    #: snapshots could be withdrawn)
    snapshot_serial: int | None = None
    #: the state of the scenario's snapshot policy (JSON)
    policy: dict = field(default_factory=dict)
    series_rows: int = 0
    #: rows of each extra table at the last checkpoint
    table_rows: dict = field(default_factory=dict)
    stage_log: list = field(default_factory=list)
    wall_time: float = 0.0
    #: the current stage's damping has been set (a resumed run must not reset it)
    stage_started: bool = False
    done: bool = False


#: policy candidates held in memory at most before they are written
MAX_PENDING = 8


class SnapshotPolicy(Protocol):
    """Snapshots a scenario asks for beyond the fixed schedule (``Built.snapshot_policy``).

    The runner hands it every row of the stage tables (at the start of a stage and at each chunk
    end), writes a snapshot when :meth:`observe` says so, reports it with :meth:`written`, and
    deletes what :meth:`obsolete` returns. ``state`` is a JSON-serialisable dict that the
    runner checkpoints and restores; the policy keeps all it needs there."""

    state: dict

    def observe(self, stage: str, row: dict) -> bool: ...

    def written(self, npz: str, row: dict, removable: bool) -> None: ...

    def end_stage(self, stage: str) -> None: ...

    def obsolete(self) -> list[str]: ...


def snapshot_serial(npz: str) -> int:
    """The number of a snapshot file (``snap_000012.npz`` → 12)."""
    return int(Path(npz).stem.rsplit("_", 1)[1])


def git_hash() -> str:
    """The git revision the extension was built from (short hash, ``-dirty`` when tracked files
    differed from it, or "not built from a git checkout"), compiled in by ``build.rs``."""
    from ._core import build_info

    return build_info()["git_hash"]


class Runner:
    """Drives one :class:`~mesosph._core.Simulation` through the stages of a case."""

    def __init__(self, case: Case, out: Path, *, resume: bool = False, force: bool = False,
                 threads: int | None = None, progress: bool | None = None):
        self.out = Path(out)
        ck = self.out / "checkpoint" / "latest.json"
        if resume:
            if not ck.exists():
                raise CaseError(f"{self.out}: nothing to resume (no checkpoint/latest.json)")
            import tomllib

            case = parse_case(tomllib.loads((self.out / "case.resolved.toml").read_text()))
        elif (self.out / "meta.json").exists() and not force:
            raise CaseError(f"{self.out}: a run folder already exists; use --resume to continue it or --force to overwrite")
        self._lock = RunLock.acquire(self.out)
        self.case = case
        self.threads = threads or case.run.threads
        self.progress = case.run.progress if progress is None else progress
        self.built = build(case)
        for d in ("series", "vtu", "snapshots", "checkpoint"):
            (self.out / d).mkdir(parents=True, exist_ok=True)
        if resume:
            info = json.loads(ck.read_text())
            self.state = RunnerState(**info["state"])
            data = (self.out / "checkpoint" / info["file"]).read_bytes()
            self.sim = Simulation.from_checkpoint(data, threads=self.threads)
            self.meta = json.loads((self.out / "meta.json").read_text())
            self.meta["resumed"] = self.meta.get("resumed", 0) + 1
        else:
            for f in (self.out / "failure.json", self.out / "summary.json"):
                f.unlink(missing_ok=True)
            atomic_write_text(self.out / "case.resolved.toml", tomli_w.dumps(case_to_dict(case)))
            b = self.built
            try:
                self.sim = Simulation(json.dumps(b.world), b.x, b.volume, b.stress, b.velocity, threads=self.threads)
            except ValueError as e:
                raise CaseError(str(e)) from None
            self.state = RunnerState()
            self.meta = {
                "mesosph_version": __version__,
                "git_hash": git_hash(),
                "python": platform.python_version(),
                "machine": platform.machine(),
                "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                "threads": self.sim.threads,
                "n_particles": self.sim.n_particles,
            }
            for f in (self.out / "series" / "main.csv",):
                f.unlink(missing_ok=True)
        atomic_write_json(self.out / "meta.json", self.meta)
        self.walls = list(self.sim.wall_forces().keys())
        self.structures = list(self.sim.structure_names())
        extra = list(self.built.measure(self.sim).keys()) if self.built.measure else []
        cols = ["time", "step", "dt", "stage", "kinetic_energy", "potential_energy", "ke_ratio", "contact_work"]
        cols += [f"{w}_{c}" for w in self.walls + self.structures for c in ("fx", "fy", "fz")]
        # moment of the soil's force on each structure about its reference point (N·m)
        cols += [f"{w}_{c}" for w in self.structures for c in ("mx", "my", "mz")] + extra
        self.series = Series(self.out / "series" / "main.csv", cols)
        self.tables = []
        for name, tcols, fn in self.built.tables:
            if not resume:
                (self.out / name).unlink(missing_ok=True)
            self.tables.append((name, Series(self.out / name, tcols), fn))
        if resume:
            self.series.truncate(self.state.series_rows)
            for name, ser, _ in self.tables:
                ser.truncate(self.state.table_rows.get(name, 0))
        if self.state.snapshot_serial is None:
            self.state.snapshot_serial = len(self.state.snapshots)
        #: policy candidates not yet written (npz name -> what the snapshot holds)
        self._pending: dict[str, dict] = {}
        self.policy: SnapshotPolicy | None = self.built.snapshot_policy
        if resume and not self.state.policy:
            self.policy = None  # a checkpoint written before snapshot policies: continue as it started
        if self.policy is not None:
            if resume:
                self.policy.state = self.state.policy
            else:
                self.state.policy = self.policy.state

    # ------------------------------------------------------------------ pieces
    def _row(self, stage: str) -> dict:
        s = self.sim
        ek, ep = s.energies()
        row = {"time": s.time, "step": s.steps, "dt": s.dt, "stage": stage, "kinetic_energy": ek,
               "potential_energy": ep, "ke_ratio": ek / ep if ep > 0 else float("nan"), "contact_work": s.contact_work()}
        for w, f in s.wall_forces().items():
            row[f"{w}_fx"], row[f"{w}_fy"], row[f"{w}_fz"] = f
        for name in self.structures:
            # force of the soil on the FE structure (sum of its contact node forces), like a wall
            row[f"{name}_fx"], row[f"{name}_fy"], row[f"{name}_fz"] = s.structure_force(name)[1]
            row[f"{name}_mx"], row[f"{name}_my"], row[f"{name}_mz"] = s.structure_moment(name)[0]
        if self.built.measure:
            row.update(self.built.measure(s))
        return row

    def _tables(self, stage: str, row: dict) -> None:
        for _, ser, fn in self.tables:
            r = fn(self.sim, stage, row)
            if r is not None:
                ser.append(r)

    def snapshot(self, defer: bool = False) -> str:
        """Take a snapshot (npz, and VTU unless switched off); returns the npz name. With
        ``defer`` it is held in memory until :meth:`flush_snapshots` (a policy's candidate)."""
        s = self.sim
        k = self.state.snapshot_serial
        self.state.snapshot_serial = k + 1
        names = s.field_names()
        fields = {n: s.field(n) for n in names}
        rec = {"k": k, "time": s.time, "fields": fields,
               "extra": self.built.snapshot_extra(s) if self.built.snapshot_extra else {},
               "fe": {name: (s.structure_mesh(name), s.structure_face_pressure(name), s.structure_contact_faces(name))
                      for name in self.structures} if self.case.output.vtu else {}}
        vtu, npz = f"snap_{k:06d}.vtu", f"snap_{k:06d}.npz"
        self.state.snapshots.append((s.time, vtu, npz))
        if defer:
            self._pending[npz] = rec
            if len(self._pending) > MAX_PENDING:
                self.flush_snapshots()
        else:
            self._write_snapshot(rec)
            if self.case.output.vtu:
                self._write_pvds()
        return npz

    def _write_snapshot(self, rec: dict) -> None:
        k, fields = rec["k"], rec["fields"]
        if self.case.output.vtu:
            write_vtu(self.out / "vtu" / f"snap_{k:06d}.vtu", fields)
            # FE structures: vtu/<name>_XXXXXX.vtu + <name>.pvd (hexahedra + contact quads)
            for name, ((pts, hexes, disp, sig), (_, area, fn), faces) in rec["fe"].items():
                write_fe_vtu(self.out / "vtu" / f"{name}_{k:06d}.vtu", pts, hexes, disp, sig, faces, fn, area)
        x = fields["position"]
        u = fields["displacement"]
        import io as _io

        buf = _io.BytesIO()
        np.savez_compressed(buf, x=x, x0=x - u, u=u, sigma=fields["stress"], eps_pl=fields["plastic_strain"][:, 0],
                            time=rec["time"], **{n: a for n, a in fields.items() if n not in ("position", "displacement", "stress")},
                            **rec["extra"])
        atomic_write_bytes(self.out / "snapshots" / f"snap_{k:06d}.npz", buf.getvalue())

    def flush_snapshots(self) -> None:
        """Write the snapshots held in memory."""
        if not self._pending:
            return
        for rec in self._pending.values():
            self._write_snapshot(rec)
        self._pending.clear()
        if self.case.output.vtu:
            self._write_pvds()

    def _write_pvds(self) -> None:
        snaps = [e for e in self.state.snapshots if e[2] not in self._pending]
        write_pvd(self.out / "run.pvd", [(t, f"vtu/{v}") for t, v, _ in snaps])
        for name in self.structures:
            write_pvd(self.out / f"{name}.pvd", [(t, f"vtu/{name}_{snapshot_serial(n):06d}.vtu") for t, _, n in snaps])

    def _withdraw(self, names: list[str]) -> None:
        """Delete snapshots the policy no longer needs (npz, VTU, FE structure VTU)."""
        drop = set(names)
        held = {n for n in drop if self._pending.pop(n, None) is not None}
        # a held candidate's files are removed too: it may have been written before a kill and retraced
        for t, vtu, npz in [e for e in self.state.snapshots if e[2] in drop]:
            (self.out / "snapshots" / npz).unlink(missing_ok=True)
            (self.out / "vtu" / vtu).unlink(missing_ok=True)
            for name in self.structures:
                (self.out / "vtu" / f"{name}_{snapshot_serial(npz):06d}.vtu").unlink(missing_ok=True)
        self.state.snapshots = [e for e in self.state.snapshots if e[2] not in drop]
        if self.case.output.vtu and drop - held:
            self._write_pvds()

    def _after_row(self, stage: str, row: dict, scheduled: bool) -> None:
        """A snapshot when the schedule or the policy asks for one; then the policy's withdrawals."""
        wanted = self.policy is not None and self.policy.observe(stage, row)
        if scheduled or wanted:
            npz = self.snapshot(defer=wanted and not scheduled)
            if wanted:
                self.policy.written(npz, row, removable=not scheduled)
        if wanted:
            # a candidate becomes obsolete only as the door moves on: asked at each new one
            drop = self.policy.obsolete()
            if drop:
                self._withdraw(drop)

    def checkpoint(self) -> None:
        self.flush_snapshots()
        ck = self.out / "checkpoint"
        name = f"ckpt_{self.state.chunks:09d}.bin"
        atomic_write_bytes(ck / name, self.sim.checkpoint())
        self.state.series_rows = self.series.rows()
        self.state.table_rows = {name: ser.rows() for name, ser, _ in self.tables}
        old = ck / "latest.json"
        prev = json.loads(old.read_text())["file"] if old.exists() else None
        atomic_write_json(old, {"file": name, "state": asdict(self.state)})
        if prev and prev != name:
            (ck / prev).unlink(missing_ok=True)

    def _fail(self, e: Exception) -> RunFailed:
        s = self.sim
        self.flush_snapshots()
        ids = list(getattr(e, "particles", []))
        x = s.field("position")
        v = s.field("velocity")
        report = {
            "reason": getattr(e, "reason", str(e)),
            "step": getattr(e, "step", s.steps),
            "time": getattr(e, "time", s.time),
            "count": getattr(e, "count", len(ids)),
            "particles": [{"id": int(i), "position": x[i].tolist(), "velocity": v[i].tolist()} for i in ids],
            "last_checkpoint": (self.out / "checkpoint" / "latest.json").exists(),
        }
        atomic_write_json(self.out / "failure.json", report)
        return RunFailed(f"{e}\nreport: {self.out / 'failure.json'}; last good checkpoint kept in {self.out / 'checkpoint'}")

    # ------------------------------------------------------------------ main loop
    def run(self, max_chunks: int | None = None) -> dict | None:
        """Run to the end (returns the summary), or stop after ``max_chunks`` chunks of this
        call as if killed (returns None; continue with ``resume``)."""
        st = self.state
        chunks_here = 0
        stages = self.built.stages
        chunk = self.case.run.chunk_steps
        every = self.case.output.snapshot_every
        t_start = time.perf_counter()
        total = sum(s.duration for s in stages)
        bar = _Progress(self.progress, total, f"{self.case.run.name}")
        try:
            if not st.snapshots:
                self.snapshot()
                st.next_snapshot = self.sim.time + every if every > 0 else math.inf
                self.checkpoint()
            while st.stage_index < len(stages):
                stage = stages[st.stage_index]
                self.sim.set_cfl(self.case.sph.cfl if stage.cfl is None else stage.cfl)
                if not st.stage_started:
                    self.sim.set_damping(json.dumps(stage.damping.to_rust()))
                    if self.built.on_stage_start:
                        self.built.on_stage_start(self.sim, stage.name)
                    st.stage_started = True
                    row0 = self._row(stage.name)
                    self._tables(stage.name, row0)
                    self._after_row(stage.name, row0, scheduled=False)
                t_end = st.stage_t0 + stage.duration
                reason = "duration"
                while self.sim.time < t_end - 1e-12:
                    dt = max(self.sim.dt, 1e-30)
                    n = max(1, min(chunk, math.ceil((t_end - self.sim.time) / dt)))
                    if self.built.before_chunk:
                        self.built.before_chunk(self.sim, stage.name, self.sim.time - st.stage_t0)
                    try:
                        self.sim.advance(n)
                    except InstabilityError as e:
                        raise self._fail(e) from None
                    st.chunks += 1
                    chunks_here += 1
                    row = self._row(stage.name)
                    self.series.append(row)
                    self._tables(stage.name, row)
                    bar.update(sum(s.duration for s in stages[: st.stage_index]) + self.sim.time - st.stage_t0, stage.name)
                    scheduled = self.sim.time >= st.next_snapshot
                    if scheduled:
                        st.next_snapshot += every
                    self._after_row(stage.name, row, scheduled)
                    met = _criteria_met(stage.until, row, self.sim.time - st.stage_t0)
                    if met:
                        reason = met
                        break
                    if st.chunks % self.case.output.checkpoint_every_chunks == 0:
                        st.wall_time += time.perf_counter() - t_start
                        t_start = time.perf_counter()
                        self.checkpoint()
                    if max_chunks is not None and chunks_here >= max_chunks:
                        return None
                st.stage_log.append({"name": stage.name, "t_start": st.stage_t0, "t_end": self.sim.time, "ended_by": reason})
                if self.policy is not None:
                    self.policy.end_stage(stage.name)
                    drop = self.policy.obsolete()
                    if drop:
                        self._withdraw(drop)
                if stage.reset_after:
                    self.sim.reset_displacement()
                    self.sim.zero_velocities()
                st.stage_index += 1
                st.stage_t0 = self.sim.time
                st.stage_started = False
            if not st.done:
                self.snapshot()
                st.done = True
            st.wall_time += time.perf_counter() - t_start
            t_start = time.perf_counter()
            self.checkpoint()
        finally:
            self.flush_snapshots()
            bar.close()
            self._lock.release()
        return self.summarize()

    def summarize(self) -> dict:
        s = self.sim
        summary = {
            "n_particles": s.n_particles,
            "n_steps": s.steps,
            "time": s.time,
            "wall_time_s": self.state.wall_time,
            "particle_steps_per_s": s.n_particles * s.steps / max(self.state.wall_time, 1e-9),
            "threads": s.threads,
            "stages": self.state.stage_log,
            "timers_s": dict(s.timers()),
            "max_penetration_m": s.max_penetration,
        }
        if self.built.finalize:
            summary.update(self.built.finalize(s, self.out))
        summary.update(quasi_static_summary(self.out, self.state.stage_log, self.built.quasi_static_from))
        summary.update({"geometry": self.built.geometry})
        atomic_write_json(self.out / "summary.json", summary)
        self.meta["finished"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        self.meta["wall_time_s"] = self.state.wall_time
        atomic_write_json(self.out / "meta.json", self.meta)
        return summary


def quasi_static_summary(out: Path, stage_log: list, judge_from: dict | None) -> dict:
    """The quasi-static index of every loading stage (``post/quasistatic.py``) from the run's
    series; with ``quasi_static`` False the run is flagged like a run with load transients."""
    from .outputs import read_series
    from .post.quasistatic import run_index

    ser = read_series(out / "series" / "main.csv")
    if "contact_work" not in ser or len(ser.get("time", [])) < 2:
        return {}
    return run_index(ser, stage_log, judge_from)


def _criteria_met(u, row: dict, t_stage: float) -> str | None:
    """The reason a stage ends now, or None: every given criterion must hold after min_time."""
    if t_stage < u.min_time or (u.ke_ratio is None and u.measure is None):
        return None
    reasons = []
    if u.ke_ratio is not None:
        if not row["ke_ratio"] < u.ke_ratio:
            return None
        reasons.append(f"ke_ratio < {u.ke_ratio:g}")
    if u.measure is not None:
        if u.measure not in row:
            raise CaseError(f"until.measure: '{u.measure}' is not measured by this scenario; known: {sorted(row)}")
        if not abs(row[u.measure] - u.target) <= u.tolerance * abs(u.target):
            return None
        reasons.append(f"{u.measure} within {100 * u.tolerance:g} % of {u.target:g}")
    return " and ".join(reasons)


class _Progress:
    """A rich progress bar over simulated time with ETA (silent when disabled)."""

    def __init__(self, enabled: bool, total: float, name: str):
        self.p = None
        if not enabled:
            return
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

        self.p = Progress(TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
                          TextColumn("t={task.completed:.4g}/{task.total:.4g} s"), TimeElapsedColumn(),
                          TextColumn("ETA"), TimeRemainingColumn())
        self.p.start()
        self.name = name
        self.task = self.p.add_task(name, total=total)

    def update(self, done: float, stage: str) -> None:
        if self.p:
            self.p.update(self.task, completed=done, description=f"{self.name} [{stage}]")

    def close(self) -> None:
        if self.p:
            self.p.stop()


def run_case(case: Case, out: str | os.PathLike, **kw) -> dict:
    """Run a validated case into the run folder ``out``; returns the summary (``summary.json``).

    Keywords: ``threads`` (default: all cores; results do not depend on it), ``force=True`` to
    overwrite an existing run folder, ``progress`` (the live progress bar).
    """
    return Runner(case, Path(out), **kw).run()


def resume(out: str | os.PathLike, **kw) -> dict:
    """Continue a killed run in ``out`` from its last checkpoint; returns the summary.

    The resumed run writes the same bytes as an uninterrupted one. Keywords: ``threads``,
    ``progress``.
    """
    return Runner(None, Path(out), resume=True, **kw).run()  # type: ignore[arg-type]
