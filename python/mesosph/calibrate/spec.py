"""CALIB.toml: the starting material, the free parameters, the data; validated before any work.

::

    [material]                     # the starting point: any material type
    type = "h3d"
    kn = 3.0e4
    ...
    [fit]
    free = ["kn", "kt", "phi_g_deg", "critical_state.n_b"]   # numeric keys of [material]
    bounds = { kn = [1.0e3, 1.0e6], kt = [1.0e2, 1.0e6], phi_g_deg = [5.0, 45.0], "critical_state.n_b" = [0, 10] }

    [[data]]                       # element-test curves (columns eps_axial, q_over_p, eps_vol)
    file = "triaxial_100kPa.csv"
    test = { type = "triaxial", p0 = 1.0e5 }

    [[property]]                   # and/or measured properties of a triaxial test (properties.py)
    test = { type = "triaxial", p0 = 5.0e3 }
    peak_friction_deg = 44.0
    end_friction_deg = 32.0

    [target]                       # and/or a measured ground reaction curve (columns Delta, rho)
    grc = "measured.csv"
    max_runs = 40
    [case]                         # the trapdoor case each GRC evaluation runs ([material] is set)
    ...

Every problem is reported with its key path (``fit.free[1]: 'kn2' is not a numeric parameter of
an h3d material (did you mean 'kn'?)``, ``fit.bounds.alpha0_deg: 40 is outside the model's valid
range (material.alpha0_deg: 40 is outside 45–90)``, ``data[0].file: ... column 'eps_vol'
missing``) before anything runs.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, Field, ValidationError

from .properties import Property, PropertySpec, resolve_property
from ..elementtest import rows_every
from ..config import CaseError, H3d, DruckerPrager, Elastic, Positive, Strict, _range, _types_in, did_you_mean, format_errors

#: parameters fitted in log space unless ``fit.log`` says otherwise (stiffness-like, many decades)
LOG_KEYS = frozenset({"kn", "kt", "young", "p_ref"})
#: the columns of a measured element-test curve (as ``mesosph element-test`` writes them)
CURVE_COLUMNS = ("eps_axial", "q_over_p", "eps_vol")
#: the columns of a measured ground reaction curve (as ``grc.csv`` has them)
GRC_COLUMNS = ("Delta", "rho")
_MODELS: dict[str, type[BaseModel]] = {"h3d": H3d, "drucker_prager": DruckerPrager, "elastic": Elastic}


class CalibrationError(CaseError):
    """A calibration that cannot start; the message names every offending key path."""


Bounds = tuple[float, float]


class Weights(Strict):
    """Relative weights of the two measured quantities (after each is scaled by its range)."""

    q_over_p: Annotated[float, _range(0.0, None)] = 1.0
    eps_vol: Annotated[float, _range(0.0, None)] = 1.0


class FitSpec(Strict):
    #: key paths into [material] (``kn``, ``critical_state.n_b``)
    free: Annotated[list[str], Field(min_length=1)]
    #: [lower, upper] of every free key, inside the model's valid range
    bounds: dict[str, Bounds] = {}
    #: keys fitted in log space (default: the stiffness-like ones among ``free``: kn, kt, young)
    log: list[str] | None = None
    weights: Weights = Weights()
    #: axial-strain window of the data used in the misfit (default: all of it)
    strain_range: Bounds | None = None
    #: robust loss of scipy.optimize.least_squares
    loss: Literal["linear", "soft_l1", "huber", "cauchy", "arctan"] = "linear"
    #: budget of parameter sets evaluated by least squares (each = every curve once); the global
    #: stage's population × (generations + 1) come on top
    max_evaluations: Annotated[int, Field(ge=1, le=100000)] = 200
    #: data points per curve in the misfit (the data are resampled: 2/3 evenly, 1/3 log-spaced in strain)
    points: Annotated[int, Field(ge=3, le=10000)] = 60
    #: forward-difference step of the Jacobian, as a fraction of each parameter's bound width
    #: (in log10 for log parameters)
    diff_step: Annotated[float, _range(0.0, 0.5, lo_open=True)] = 2.0e-3
    #: stopping tolerances of least_squares (relative change of the cost and of x)
    ftol: Annotated[float, _range(0.0, 1.0, lo_open=True)] = 1.0e-6
    xtol: Annotated[float, _range(0.0, 1.0, lo_open=True)] = 1.0e-6
    #: |correlation| above which two parameters are reported as not separately identifiable
    correlation_warning: Annotated[float, _range(0.0, 1.0, lo_open=True)] = 0.95
    #: a global stage before least squares: differential evolution over the bounds (the
    #: least squares then starts from its best candidate, not from [material])
    global_search: bool = False
    #: candidates per generation of the global stage (default 8 × the free parameters)
    population: Annotated[int, Field(ge=4, le=10000)] | None = None
    #: generations of the global stage after its initial population
    generations: Annotated[int, Field(ge=0, le=10000)] = 15
    #: seed of the global stage's population and mutations
    seed: int = 0
    #: after the fit, run its tests again at strain_step / ``strain_step_refinement`` and warn where a
    #: property's scaled residual moves by more than ``strain_step_change`` (in tolerances) or a
    #: curve's by more than ``strain_step_curve_change`` (RMS in the data's ranges)
    check_strain_step: bool = True
    strain_step_refinement: Annotated[float, _range(1.0, 100.0, lo_open=True)] = 5.0
    strain_step_change: Annotated[float, _range(0.0, None, lo_open=True)] = 0.5
    strain_step_curve_change: Annotated[float, _range(0.0, None, lo_open=True)] = 0.05

    def global_population(self, n_free: int) -> int:
        """Candidates per generation of the global stage."""
        return self.population or 8 * n_free


class DataTest(Strict):
    """The element test that reproduces one measured curve (defaults as ``mesosph element-test``;
    ``max_axial_strain`` defaults to the last strain of the data)."""

    type: Literal["triaxial", "oedometer"] = "triaxial"
    p0: Positive = 1.0e5
    max_axial_strain: Annotated[float, _range(0.0, 0.5, lo_open=True)] | None = None
    strain_step: Annotated[float, _range(0.0, 1e-3, lo_open=True)] = 2.0e-5
    iso_strain_step: Positive | None = None


class DataSpec(Strict):
    file: str
    test: DataTest = DataTest()
    weight: Annotated[float, _range(0.0, None, lo_open=True)] = 1.0
    #: where the file's εv counts from: the virgin state (as ``mesosph element-test`` writes it)
    #: or the start of shearing (a laboratory triaxial test; the model's isotropic compression
    #: to p0 is then taken off its curve)
    eps_vol_from: Literal["virgin", "shear"] = "virgin"
    #: legend label (default: the file name)
    label: str | None = None
    #: key paths into [material] set for this curve only — what differs between the samples of
    #: one sand, e.g. ``{ "critical_state.void_ratio" = 0.60 }`` for a denser sample; not a
    #: free key
    material: dict[str, float] = {}


class TargetSpec(Strict):
    """``[target]``: a measured ground reaction curve and the batch optimiser's settings."""

    grc: str
    #: free keys and bounds of the GRC fit (default: those of [fit])
    free: Annotated[list[str], Field(min_length=1)] | None = None
    bounds: dict[str, Bounds] | None = None
    log: list[str] | None = None
    #: budget: trapdoor runs evaluated in all (cached runs included)
    max_runs: Annotated[int, Field(ge=2, le=100000)] = 40
    #: candidates per generation (scipy differential_evolution's population; default 5 × free)
    population: Annotated[int, Field(ge=4, le=1000)] | None = None
    seed: int = 0
    #: Δ window of the target used in the misfit (default: all of it)
    delta_range: Bounds | None = None
    #: a fitted.toml (relative to this file) whose [material] is the GRC fit's start
    start: str | None = None
    threads_per_run: Annotated[int, Field(ge=1, le=1024)] = 1


class CalibrationFile(Strict):
    material: dict[str, Any]
    fit: FitSpec | None = None
    data: list[DataSpec] = []
    property: list[PropertySpec] = []
    target: TargetSpec | None = None
    case: dict[str, Any] | None = None


# --------------------------------------------------------------------------- resolved form
@dataclass(frozen=True)
class Param:
    """One free parameter: key path into [material], bounds, and whether it is fitted in log10."""

    key: str
    lo: float
    hi: float
    log: bool
    start: float

    def to_internal(self, v: float) -> float:
        return float(np.log10(v)) if self.log else float(v)

    def to_value(self, u: float) -> float:
        # 15 significant digits: the start comes back as written (10**log10(6e6) is 6.000000000000003e6)
        return float(f"{10.0 ** u:.15g}") if self.log else float(u)

    @property
    def internal_bounds(self) -> tuple[float, float]:
        return self.to_internal(self.lo), self.to_internal(self.hi)


@dataclass
class Curve:
    """One measured curve, resampled, with the element test that models it."""

    label: str
    file: Path
    test: dict
    eps_axial: np.ndarray
    q_over_p: np.ndarray
    eps_vol: np.ndarray
    weight: float = 1.0
    #: εv of the data counted from the start of shearing (not from the virgin state)
    from_shear: bool = False
    #: every row of the file (for the figure)
    raw: dict = field(default_factory=dict)
    #: key paths of [material] set for this curve only (``[[data]] material``)
    overrides: dict = field(default_factory=dict)

    def material(self, material: dict) -> dict:
        """The material of this curve's sample: ``material`` with the curve's overrides."""
        return with_values(material, self.overrides) if self.overrides else material


@dataclass
class GrcTarget:
    file: Path
    Delta: np.ndarray
    rho: np.ndarray
    spec: TargetSpec
    params: list[Param]
    case: dict
    start_material: dict


@dataclass
class Calibration:
    """A validated calibration: what :func:`mesosph.calibrate` runs."""

    source: Path | None
    material: dict
    fit: FitSpec | None
    params: list[Param]
    curves: list[Curve]
    grc: GrcTarget | None
    #: ``[[property]]`` tables: measures of triaxial tests fitted with the curves
    properties: list[Property] = field(default_factory=list)

    @property
    def samples(self) -> list:
        """What the element-test fit matches: the curves, then the properties."""
        return [*self.curves, *self.properties]


# --------------------------------------------------------------------------- checks
def get_path(d: dict, key: str):
    cur: Any = d
    for part in key.split("."):
        cur = cur[part]
    return cur


def set_path(d: dict, key: str, value) -> None:
    parts = key.split(".")
    cur = d
    for part in parts[:-1]:
        cur = cur.setdefault(part, {})
    cur[parts[-1]] = value


def with_values(material: dict, values: dict[str, float]) -> dict:
    """A copy of ``material`` with the key paths of ``values`` set."""
    m = copy.deepcopy(material)
    for k, v in values.items():
        set_path(m, k, float(v))
    return m


def numeric_keys(model: type[BaseModel], prefix: str = "") -> list[str]:
    """Key paths of the float parameters of a material model (nested tables included; not the
    numerical settings such as ``iso_strain_step``)."""
    out = []
    for name, f in model.model_fields.items():
        if isinstance(f.json_schema_extra, dict) and f.json_schema_extra.get("numerical"):
            continue
        types = _types_in(f.annotation)
        sub = [t for t in types if isinstance(t, type) and issubclass(t, BaseModel)]
        if sub:
            out += numeric_keys(sub[0], f"{prefix}{name}.")
        elif float in types and bool not in types:
            out.append(prefix + name)
    return out


def check_material(material: dict, where: str = "material") -> None:
    """Validate a [material] table like a case does; raises :class:`CalibrationError`."""
    from ..elementtest import parse_element_case

    try:
        parse_element_case({"material": material})
    except CaseError as e:
        lines = [where + ln[len("material"):] if ln.startswith("material") else ln for ln in str(e).splitlines()]
        raise CalibrationError("\n".join(lines)) from None


def _model_error(material: dict, key: str, value: float) -> str | None:
    try:
        check_material(with_values(material, {key: value}))
    except CalibrationError as e:
        return str(e).splitlines()[0]
    return None


def resolve_params(material: dict, free: list[str], bounds: dict, log: list[str] | None, where: str) -> tuple[list[Param], list[str]]:
    """The free parameters of ``material`` with their bounds; a list of errors with key paths."""
    errors: list[str] = []
    mtype = material.get("type")
    model = _MODELS.get(mtype)
    if model is None:
        return [], [f"material.type: unknown material type {mtype!r}; allowed: {', '.join(_MODELS)}"]
    keys = numeric_keys(model)
    for i, k in enumerate(free):
        if k not in keys:
            errors.append(f"{where}.free[{i}]: '{k}' is not a numeric parameter of a {mtype} material{did_you_mean(k, keys)}; "
                          f"fittable: {', '.join(keys)}")
        elif free.index(k) != i:
            errors.append(f"{where}.free[{i}]: '{k}' is listed twice")
    for k in bounds:
        if k not in free:
            errors.append(f"{where}.bounds.{k}: not a free parameter ({where}.free = {free})")
    log_keys = set(LOG_KEYS & set(free)) if log is None else set(log)
    for k in sorted(log_keys - set(free)):
        errors.append(f"{where}.log: '{k}' is not a free parameter")
    if errors:
        return [], errors
    params = []
    for k in free:
        if k not in bounds:
            errors.append(f"{where}.bounds.{k}: required for a free parameter ([lower, upper])")
            continue
        parent = k.rsplit(".", 1)[0] if "." in k else None
        if parent is not None and not isinstance(material.get(parent), dict):
            errors.append(f"material.{k}: no value — the material has no [material.{parent}] table, which "
                          f"fitting '{k}' needs")
            continue
        lo, hi = map(float, bounds[k])
        if not lo < hi:
            errors.append(f"{where}.bounds.{k}: lower bound {lo:g} must be below the upper bound {hi:g}")
            continue
        bad = [msg for v in (lo, hi) if (msg := _model_error(material, k, v))]
        if bad:
            errors += [f"{where}.bounds.{k}: {b.split(': ', 1)[-1]} — outside the model's valid range ({b})" for b in bad]
            continue
        try:
            start = float(get_path(material, k))
        except (KeyError, TypeError):
            try:  # a default of the model: read it off the resolved material
                from ..elementtest import parse_element_case

                start = float(get_path(parse_element_case({"material": material}).material.model_dump(), k))
            except (KeyError, TypeError):
                errors.append(f"material.{k}: no value (the [material.{k.split('.')[0]}] table is missing)")
                continue
        is_log = k in log_keys
        if is_log and lo <= 0.0:
            errors.append(f"{where}.bounds.{k}: {lo:g} must be > 0 for a parameter fitted in log space")
            continue
        if not lo <= start <= hi:
            errors.append(f"material.{k}: the start {start:g} is outside {where}.bounds.{k} [{lo:g}, {hi:g}]")
            continue
        params.append(Param(k, lo, hi, is_log, start))
    return params, errors


def read_columns(path: Path, columns: tuple[str, ...], where: str) -> dict[str, np.ndarray]:
    """Read a numeric CSV with a header; the named columns must be there and finite."""
    import csv

    if not path.is_file():
        raise CalibrationError(f"{where}: no such file {path}")
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
    if len(rows) < 4:
        raise CalibrationError(f"{where}: {path} needs a header and at least 3 rows")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in columns if c not in header]
    if missing:
        raise CalibrationError(f"{where}: {path}: column{'s' * (len(missing) > 1)} {', '.join(repr(m) for m in missing)} "
                               f"missing (have {', '.join(header)}; need {', '.join(columns)})")
    out = {}
    for c in header:
        j = header.index(c)
        vals = []
        for i, r in enumerate(rows[1:], start=2):
            try:
                vals.append(float(r[j]))
            except (ValueError, IndexError):
                if c in columns:
                    raise CalibrationError(f"{where}: {path} line {i}: '{c}' is not a number") from None
                vals.append(np.nan)
        out[c] = np.asarray(vals, float)
    for c in columns:
        if not np.all(np.isfinite(out[c])):
            raise CalibrationError(f"{where}: {path}: column '{c}' has non-finite values")
    return out


def check_monotonic(x: np.ndarray, path: Path, column: str, where: str) -> None:
    bad = np.flatnonzero(np.diff(x) <= 0.0)
    if bad.size:
        i = int(bad[0])
        raise CalibrationError(f"{where}: {path}: '{column}' must increase strictly; it goes from {x[i]:g} (line {i + 2}) "
                               f"to {x[i + 1]:g} (line {i + 3})")


def strain_grid(ea: np.ndarray, n: int) -> np.ndarray:
    """The strains of the misfit: two thirds evenly spaced, one third log-spaced (the small-strain
    stiffness gets points too), within the data; all the data when it has fewer rows."""
    if ea.size <= n:
        return ea.copy()
    lo, hi = float(ea[0]), float(ea[-1])
    g = np.concatenate([np.linspace(lo, hi, n - n // 3), np.geomspace(lo, hi, n // 3 + 2)[1:-1]])
    return np.unique(g)


def _curve(d: DataSpec, i: int, here: Path, fit: FitSpec) -> Curve:
    where = f"data[{i}].file"
    path = Path(d.file) if Path(d.file).is_absolute() else here / d.file
    cols = read_columns(path, CURVE_COLUMNS, where)
    ea = cols["eps_axial"]
    check_monotonic(ea, path, "eps_axial", where)
    lo, hi = fit.strain_range or (float(ea[0]), float(ea[-1]))
    keep = (ea >= lo) & (ea <= hi) & (ea > 0.0)
    if keep.sum() < 3:
        raise CalibrationError(f"fit.strain_range: fewer than 3 points of {path} in [{lo:g}, {hi:g}] (εa > 0)")
    grid = strain_grid(ea[keep], fit.points)
    emax = d.test.max_axial_strain if d.test.max_axial_strain is not None else float(ea[keep][-1])
    if emax < grid[-1] - 1e-12:
        raise CalibrationError(f"data[{i}].test.max_axial_strain: {emax:g} is below the last strain of the data used ({grid[-1]:g})")
    test = d.test.model_dump(exclude_none=True) | {"max_axial_strain": min(0.5, emax)}
    test["output_every"] = rows_every(test)
    return Curve(d.label or path.stem, path, test, grid, np.interp(grid, ea, cols["q_over_p"]),
                 np.interp(grid, ea, cols["eps_vol"]), d.weight, d.eps_vol_from == "shear", raw=cols,
                 overrides=dict(d.material))


def check_overrides(material: dict, overrides: dict[str, float], at: str, free: list[str]) -> list[str]:
    """Errors of one sample's ``material`` overrides (``at``: its table, e.g. ``data[0]``): a key
    that is not a numeric parameter of the material, a free key, a value outside the model's
    valid range."""
    model = _MODELS.get(material.get("type"))
    keys = numeric_keys(model) if model is not None else []
    errors = []
    for k, v in overrides.items():
        where = f"{at}.material.{k}"
        if k not in keys:
            errors.append(f"{where}: not a numeric parameter of a {material.get('type')} material{did_you_mean(k, keys)}")
        elif k in free:
            errors.append(f"{where}: '{k}' is a free parameter (fit.free); a curve cannot set it")
        elif "." in k and not isinstance(material.get(k.rsplit('.', 1)[0]), dict):
            errors.append(f"{where}: the material has no [material.{k.rsplit('.', 1)[0]}] table")
        elif (msg := _model_error(material, k, v)) is not None:
            errors.append(f"{where}: {v:g} — {msg.split(': ', 1)[-1]}")
    return errors


def _validate(model: type[BaseModel], data: dict, root: type[BaseModel]):
    try:
        return model.model_validate(data)
    except ValidationError as e:
        raise CalibrationError(format_errors(e, root)) from None


def parse_calibration(data: dict, here: str | Path = ".", source: Path | None = None) -> Calibration:
    """Validate a calibration table (``here`` resolves relative data paths); raises
    :class:`CalibrationError` listing every problem."""
    here = Path(here)
    spec = _validate(CalibrationFile, data, CalibrationFile)
    check_material(spec.material)
    errors: list[str] = []
    if not spec.data and not spec.property and spec.target is None:
        errors.append("<calibration>: give measured element-test curves ([[data]]), properties of triaxial tests "
                      "([[property]]) and/or a measured GRC ([target])")
    if (spec.data or spec.property) and spec.fit is None:
        errors.append(f"fit: required with [[{'data' if spec.data else 'property'}]] (free parameters and their bounds)")
    params: list[Param] = []
    if spec.fit is not None:
        params, errs = resolve_params(spec.material, spec.fit.free, spec.fit.bounds, spec.fit.log, "fit")
        errors += errs
    curves = []
    if spec.data and spec.fit is not None:
        for i, d in enumerate(spec.data):
            errors += check_overrides(spec.material, d.material, f"data[{i}]", spec.fit.free)
            try:
                curves.append(_curve(d, i, here, spec.fit))
            except CalibrationError as e:
                errors.append(str(e))
    properties = []
    if spec.property and spec.fit is not None:
        for i, ps in enumerate(spec.property):
            errors += check_overrides(spec.material, ps.material, f"property[{i}]", spec.fit.free)
            prop, errs = resolve_property(ps, i, spec.material)
            errors += errs
            if prop is not None:
                properties.append(prop)
    grc = None
    if spec.target is not None:
        try:
            grc = _grc_target(spec, here)
        except CalibrationError as e:
            errors.append(str(e))
    if errors:
        raise CalibrationError("\n".join(errors))
    return Calibration(source, spec.material, spec.fit, params, curves, grc, properties)


def _grc_target(spec: CalibrationFile, here: Path) -> GrcTarget:
    from ..config import parse_case

    t = spec.target
    free = t.free or (spec.fit.free if spec.fit else None)
    if not free:
        raise CalibrationError("target.free: required (or [fit] free) — the parameters the GRC fit varies")
    bounds = t.bounds if t.bounds is not None else (spec.fit.bounds if spec.fit else {})
    log = t.log if t.log is not None else (spec.fit.log if spec.fit and t.free is None else None)
    start = spec.material
    if t.start:
        p = Path(t.start) if Path(t.start).is_absolute() else here / t.start
        from ..config import read_toml

        start = read_toml(p, "fitted material", CalibrationError).get("material")
        if not isinstance(start, dict):
            raise CalibrationError(f"target.start: {p} has no [material] table")
        check_material(start, "target.start")
    params, errs = resolve_params(start, free, bounds, log, "target")
    if errs:
        raise CalibrationError("\n".join(errs))
    if spec.case is None:
        raise CalibrationError("case: required with [target] (the trapdoor case each evaluation runs)")
    case = copy.deepcopy(spec.case)
    if "material" in case:
        raise CalibrationError("case.material: leave it out; the case runs the [material] of the calibration")
    case["material"] = start
    try:
        parsed = parse_case(case)
    except CaseError as e:
        raise CalibrationError("case: " + str(e).replace("\n", "\n  ")) from None
    if parsed.scenario.type != "trapdoor":
        raise CalibrationError(f"case.scenario.type: {parsed.scenario.type!r}; a GRC fit needs a trapdoor case")
    path = Path(t.grc) if Path(t.grc).is_absolute() else here / t.grc
    cols = read_columns(path, GRC_COLUMNS, "target.grc")
    check_monotonic(cols["Delta"], path, "Delta", "target.grc")
    d, r = cols["Delta"], cols["rho"]
    if t.delta_range is not None:
        keep = (d >= t.delta_range[0]) & (d <= t.delta_range[1])
        if keep.sum() < 3:
            raise CalibrationError(f"target.delta_range: fewer than 3 points of {path} in {list(t.delta_range)}")
        d, r = d[keep], r[keep]
    stroke = parsed.scenario.stroke_over_b
    if d[-1] > stroke + 1e-9:
        raise CalibrationError(f"target.grc: {path} reaches Δ = {d[-1]:g}, beyond the case's stroke "
                               f"(case.scenario.stroke_over_b = {stroke:g}); set target.delta_range")
    return GrcTarget(path, d, r, t, params, case, start)


def load_calibration(path: str | Path) -> Calibration:
    """Read and validate a CALIB.toml (data paths relative to it); raises :class:`CalibrationError`."""
    from ..config import read_toml

    p = Path(path)
    return parse_calibration(read_toml(p, "calibration", CalibrationError), p.parent, p)
