"""Reading a trapdoor run folder (the solver's output contract).

A run folder holds ``summary.json`` (numbers and geometry), ``grc.csv`` (the ground reaction
curve), ``snapshots/snap_*.npz`` (particle states) and optionally ``case.resolved.toml`` /
``case.json``, ``meta.json`` and ``series/*.csv``. Every missing piece raises
:class:`RunFolderError` naming the file and what was expected.
"""

from __future__ import annotations

import csv
import json
import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

GEOMETRY_KEYS = ("B", "H", "gamma", "box_length", "box_width")
SNAPSHOT_KEYS = ("x", "x0", "u", "sigma", "eps_pl", "time", "delta_mm", "Delta")
FACE_KEYS = ("face_centers", "face_area", "face_force_n", "face_group")
MESO_KEYS = ("meso_particles", "meso_phi", "meso_sn", "meso_st")

FACE_DOOR, FACE_LEFT_BASE, FACE_RIGHT_BASE, FACE_WALL = 0, 1, 2, 3


class RunFolderError(ValueError):
    """A run folder lacks a file or an array the analysis needs."""


@dataclass(frozen=True)
class Geometry:
    """Trapdoor geometry in SI units (m, N/m³); z up, base top at ``z_base``."""

    B: float
    H: float
    gamma: float
    box_length: float
    box_width: float
    z_base: float = 0.0

    @property
    def x_door(self) -> float:
        """x of the door centre (profile I–I)."""
        return 0.5 * self.box_length

    @property
    def y_mid(self) -> float:
        """y of the mid-plane."""
        return 0.5 * self.box_width

    @property
    def door_area(self) -> float:
        return self.B * self.box_width

    @property
    def overburden(self) -> float:
        """γH, the theoretical pressure on the door without arching (Pa)."""
        return self.gamma * self.H


@dataclass(frozen=True)
class Faces:
    """Contact faces of the bottom (door and bases) and walls."""

    centers: np.ndarray
    area: np.ndarray
    force_n: np.ndarray
    group: np.ndarray

    @property
    def pressure(self) -> np.ndarray:
        """Normal contact pressure of every face (Pa, compression positive)."""
        return self.force_n / self.area


@dataclass(frozen=True)
class Meso:
    """θ–ψ averaged meso-stresses σ̃n^I(φ), σ̃t^I(φ) of a few tracked particles."""

    particles: np.ndarray
    phi: np.ndarray
    sn: np.ndarray
    st: np.ndarray


@dataclass(frozen=True)
class Snapshot:
    """One output state; arrays as in the contract (SI, Voigt 11,22,33,23,13,12, tension +)."""

    x: np.ndarray
    x0: np.ndarray
    u: np.ndarray
    sigma: np.ndarray
    eps_pl: np.ndarray
    time: float
    delta_mm: float
    Delta: float
    faces: Faces | None = None
    meso: Meso | None = None
    path: Path | None = None
    ids: np.ndarray | None = None
    """Optional particle ids (array ``id``); without it a particle's id is its row."""

    def rows(self, particle_ids) -> np.ndarray:
        """Row indices of the given particle ids."""
        pid = np.asarray(particle_ids, dtype=np.int64).reshape(-1)
        if self.ids is None:
            return pid
        order = np.argsort(self.ids)
        pos = np.searchsorted(self.ids, pid, sorter=order)
        pos = np.clip(pos, 0, self.ids.size - 1)
        rows = order[pos]
        if np.any(self.ids[rows] != pid):
            raise KeyError(f"particle ids {pid[self.ids[rows] != pid].tolist()} not in {self.path}")
        return rows

    def id_of(self, rows) -> np.ndarray:
        """Particle ids of the given rows."""
        r = np.asarray(rows, dtype=np.int64).reshape(-1)
        return r if self.ids is None else self.ids[r].astype(np.int64)

    @property
    def n_particles(self) -> int:
        return self.x.shape[0]

    @property
    def delta_z(self) -> float:
        """Door displacement δz (m, downward positive)."""
        return self.delta_mm * 1.0e-3

    @property
    def settlement(self) -> np.ndarray:
        """Vertical settlement Uz = −u_z of every particle (m, downward positive)."""
        return -self.u[:, 2]

    @property
    def sigma_z(self) -> np.ndarray:
        """Vertical stress, compression positive (Pa)."""
        return -self.sigma[:, 2]


@dataclass
class Run:
    """A loaded run folder. Snapshots are read on demand and kept in a small per-run LRU cache."""

    path: Path
    summary: dict
    geometry: Geometry
    grc: dict[str, np.ndarray]
    snapshot_paths: list[Path]
    case: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    cache_size: int = 8
    """Snapshots kept in memory (least recently used dropped first)."""
    rebase: bool = True
    """Measure u from the start of stage II even if the solver's u starts at t = 0."""
    _ref: tuple | None = field(default=None, repr=False)
    _cache: dict = field(default_factory=dict, repr=False)
    _deltas: np.ndarray | None = field(default=None, repr=False)

    def snapshot(self, i: int) -> Snapshot:
        """The i-th snapshot (in file-name order; negative indices allowed)."""
        if not self.snapshot_paths:
            raise RunFolderError(f"{self.path}: no snapshots/snap_*.npz files")
        i = range(len(self.snapshot_paths))[i]
        if i in self._cache:
            self._cache[i] = self._cache.pop(i)  # most recently used last
        else:
            self._cache[i] = self._rebased(i, load_snapshot(self.snapshot_paths[i], self.geometry.B, self.grc))
            while len(self._cache) > self.cache_size:
                self._cache.pop(next(iter(self._cache)))
        return self._cache[i]

    def reference_index(self) -> int | None:
        """The start of stage II: the last snapshot with Δ ≤ 0 (None if every snapshot has Δ > 0)."""
        rest = np.flatnonzero(self.snapshot_Deltas <= 0.0)
        return int(rest[-1]) if rest.size else None

    def _rebased(self, i: int, snap: Snapshot) -> Snapshot:
        """Displacements measured from the start of stage II even if the solver counted them from
        t = 0 (a no-op when the reference snapshot has u = 0, as the contract asks)."""
        if not self.rebase:
            return snap
        if self._ref is None:
            k = self.reference_index()
            ref = None if k is None else load_snapshot(self.snapshot_paths[k], self.geometry.B, self.grc)
            self._ref = (k, ref) if ref is not None and np.any(ref.u != 0.0) else (k, None)
        k, ref = self._ref
        if ref is None or i < k:
            return snap
        if snap.ids is not None and ref.ids is not None:
            rows = ref.rows(snap.ids)
        elif ref.n_particles == snap.n_particles:
            rows = np.arange(snap.n_particles)
        else:
            return snap
        return replace(snap, u=snap.u - ref.u[rows], x0=ref.x[rows])

    @property
    def snapshot_Deltas(self) -> np.ndarray:
        """Δ of every snapshot, read without loading the particle arrays."""
        if self._deltas is None:
            vals = []
            for p in self.snapshot_paths:
                with np.load(p) as z:
                    vals.append(door_state(z, p, self.geometry.B, self.grc)[1])
            self._deltas = np.asarray(vals, dtype=float)
        return self._deltas

    def index_at_Delta(self, Delta: float, among: list[int] | None = None) -> int:
        """Index of the snapshot (optionally among ``among``) whose Δ is closest to ``Delta``."""
        d = self.snapshot_Deltas
        if d.size == 0:
            raise RunFolderError(f"{self.path}: no snapshots/snap_*.npz files")
        if among is None:
            return int(np.argmin(np.abs(d - Delta)))
        if not among:
            raise RunFolderError(f"{self.path}: no snapshot among the requested ones")
        return int(among[int(np.argmin(np.abs(d[among] - Delta)))])

    def indices_with(self, key: str) -> list[int]:
        """Indices of the snapshots that contain array ``key`` (e.g. ``meso_sn``)."""
        out = []
        for i, p in enumerate(self.snapshot_paths):
            with np.load(p) as z:
                if key in z.files:
                    out.append(i)
        return out

    def snapshot_at_Delta(self, Delta: float) -> Snapshot:
        return self.snapshot(self.index_at_Delta(Delta))


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise RunFolderError(f"{path}: invalid JSON ({e})") from e


def read_csv_columns(path: Path) -> dict[str, np.ndarray]:
    """Read a numeric CSV with a header into name → float array (non-numbers become NaN)."""
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise RunFolderError(f"{path}: empty CSV file")
    header = [h.strip() for h in rows[0]]
    cols: dict[str, list[float]] = {h: [] for h in header}
    for r in rows[1:]:
        for h, v in zip(header, r):
            try:
                cols[h].append(float(v))
            except ValueError:
                cols[h].append(math.nan)
    return {h: np.asarray(v, dtype=float) for h, v in cols.items()}


def read_grc(path: Path, geometry: Geometry | None = None) -> dict[str, np.ndarray]:
    """Read ``grc.csv``; derive ``Delta`` from ``delta_mm`` and ``rho`` from ``door_force_N`` if absent."""
    path = Path(path)
    if not path.is_file():
        raise RunFolderError(f"{path}: missing ground reaction curve grc.csv")
    cols = read_csv_columns(path)
    if "Delta" not in cols and "delta_mm" in cols and geometry is not None:
        cols["Delta"] = cols["delta_mm"] * 1.0e-3 / geometry.B
    if "rho" not in cols and "door_force_N" in cols and geometry is not None:
        cols["rho"] = cols["door_force_N"] / (geometry.door_area * geometry.overburden)
    for key in ("Delta", "rho"):
        if key not in cols:
            raise RunFolderError(
                f"{path}: column '{key}' missing (have {sorted(cols)}); "
                "need Delta (or delta_mm) and rho (or door_force_N)"
            )
    return cols


def _geometry(summary: dict, case: dict, where: Path) -> Geometry:
    missing = [k for k in GEOMETRY_KEYS if k not in summary]
    if missing:
        raise RunFolderError(f"{where}: summary.json lacks geometry keys {missing} (SI units)")
    return Geometry(
        **{k: float(summary[k]) for k in GEOMETRY_KEYS},
        z_base=float(summary.get("z_base", 0.0)),
    )


def _case(run_dir: Path) -> dict:
    toml_path, json_path = run_dir / "case.resolved.toml", run_dir / "case.json"
    if toml_path.is_file():
        with open(toml_path, "rb") as f:
            return tomllib.load(f)
    if json_path.is_file():
        return _read_json(json_path)
    return {}


def _grc_path(run_dir: Path) -> Path:
    """``grc.csv``, else the first ``series/*.csv`` whose header has the GRC columns."""
    path = run_dir / "grc.csv"
    if path.is_file():
        return path
    for cand in sorted((run_dir / "series").glob("*.csv")):
        with open(cand, newline="") as f:
            header = {h.strip() for h in next(csv.reader(f), [])}
        if ({"Delta", "delta_mm"} & header) and ({"rho", "door_force_N"} & header):
            return cand
    return path  # read_grc names the missing file


def load_run(run_dir: str | Path) -> Run:
    """Load a run folder's summary, geometry, GRC and snapshot list."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunFolderError(f"{run_dir}: not a directory")
    summary_path = run_dir / "summary.json"
    if not summary_path.is_file():
        raise RunFolderError(f"{run_dir}: missing summary.json")
    summary = _read_json(summary_path)
    case = _case(run_dir)
    geometry = _geometry(summary, case, summary_path)
    meta_path = run_dir / "meta.json"
    meta = _read_json(meta_path) if meta_path.is_file() else {}
    grc = read_grc(_grc_path(run_dir), geometry)
    snaps = sorted((run_dir / "snapshots").glob("snap_*.npz"))
    return Run(run_dir, summary, geometry, grc, snaps, case, meta)


def _scalar(z, key: str) -> float:
    return float(np.asarray(z[key]).reshape(-1)[0])


def door_state(z, path: Path, B: float | None = None, grc: dict | None = None) -> tuple[float, float]:
    """(delta_mm, Delta) of a snapshot: from its scalars, one from the other with B, or, if both
    are missing, interpolated in time from grc.csv."""
    has_mm, has_D = "delta_mm" in z, "Delta" in z
    if has_mm and has_D:
        return _scalar(z, "delta_mm"), _scalar(z, "Delta")
    if B is not None and has_mm:
        mm = _scalar(z, "delta_mm")
        return mm, mm * 1e-3 / B
    if B is not None and has_D:
        D = _scalar(z, "Delta")
        return D * B * 1e3, D
    if B is not None and grc is not None and "time" in z and "time" in grc and "Delta" in grc:
        t, D = np.asarray(grc["time"]), np.asarray(grc["Delta"])
        ok = np.isfinite(t) & np.isfinite(D)
        if ok.any():
            Di = float(np.interp(_scalar(z, "time"), t[ok], D[ok]))
            return Di * B * 1e3, Di
    raise RunFolderError(f"{path}: missing scalars 'delta_mm' and 'Delta' (and no grc.csv time to recover them)")


def load_snapshot(path: str | Path, B: float | None = None, grc: dict | None = None) -> Snapshot:
    """Read one ``snap_*.npz``; checks the required arrays and their shapes.

    Tolerated: ``x0`` missing (taken as x − u); ``delta_mm`` or ``Delta`` missing (see
    :func:`door_state`, which needs the door width ``B`` and for the last resort ``grc``).
    """
    path = Path(path)
    if not path.is_file():
        raise RunFolderError(f"{path}: snapshot file not found")
    with np.load(path, allow_pickle=False) as z:
        required = [k for k in SNAPSHOT_KEYS if k not in ("x0", "delta_mm", "Delta")]
        missing = [k for k in required if k not in z]
        if missing:
            raise RunFolderError(f"{path}: missing arrays {missing} (have {sorted(z.files)})")
        x, u = np.asarray(z["x"], float), np.asarray(z["u"], float)
        x0 = np.asarray(z["x0"], float) if "x0" in z else x - u
        sigma, eps_pl = np.asarray(z["sigma"], float), np.asarray(z["eps_pl"], float).reshape(-1)
        n = x.shape[0]
        for name, arr, shape in (("x", x, (n, 3)), ("x0", x0, (n, 3)), ("u", u, (n, 3)),
                                 ("sigma", sigma, (n, 6)), ("eps_pl", eps_pl, (n,))):
            if arr.shape != shape:
                raise RunFolderError(f"{path}: array '{name}' has shape {arr.shape}, expected {shape}")
        delta_mm, Delta = door_state(z, path, B, grc)
        faces = None
        if all(k in z for k in FACE_KEYS):
            faces = Faces(np.asarray(z["face_centers"], float), np.asarray(z["face_area"], float),
                          np.asarray(z["face_force_n"], float), np.asarray(z["face_group"], int))
        meso = None
        if all(k in z for k in MESO_KEYS):
            meso = Meso(np.asarray(z["meso_particles"], int), np.asarray(z["meso_phi"], float),
                        np.atleast_2d(np.asarray(z["meso_sn"], float)),
                        np.atleast_2d(np.asarray(z["meso_st"], float)))
        ids = np.asarray(z["id"], np.int64).reshape(-1) if "id" in z else None
        if ids is not None and ids.shape != (n,):
            raise RunFolderError(f"{path}: array 'id' has shape {ids.shape}, expected {(n,)}")
        return Snapshot(x, x0, u, sigma, eps_pl, _scalar(z, "time"), delta_mm, Delta, faces, meso, path, ids)
