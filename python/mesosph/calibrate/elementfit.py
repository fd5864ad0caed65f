"""The element-test fit: ``scipy.optimize.least_squares`` on q/p and εv of every measured curve.

* The model curves are the Rust element tests (``mesosph._core.element_test``, which releases the
  GIL), run on a thread pool: the curves of one parameter set, and the whole forward-difference
  Jacobian (every perturbed set × every curve), are one parallel batch.
* Free parameters live in an internal space: log10 for stiffness-like ones (kn, kt, young), the
  value otherwise; the bounds are the optimiser's (method ``trf``).
* Residuals: (model − data) / s for q/p and for εv, where s is the range of that quantity over all
  curves (so the two count alike), times the quantity's weight and the curve's, over √n points
  (so every curve counts alike, whatever its length); for a ``[[property]]``, weight × (measure −
  target) / tolerance per measure (``properties.py``).
* At the solution, the Jacobian gives standard errors and the correlation matrix (linearised:
  cov = s² (JᵀJ)⁻¹ with s² the residual variance); a pair with |corr| above the threshold, a
  singular JᵀJ, a parameter the data do not move, or one on its bound is reported as a warning.
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from ..config import CaseError
from .spec import Calibration, Curve, Param, with_values

#: residual of every point of a curve whose element test failed (in scaled units)
FAILED_RESIDUAL = 10.0


def default_threads() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def model_curve(material: dict, test: dict) -> dict[str, np.ndarray] | None:
    """The model's element-test curve (``element_test``'s columns, εv from the virgin state, and
    eps_vol_shear from the start of shearing), or None if the test fails."""
    from ..elementtest import element_test

    try:
        c = element_test({"material": material, "test": test})
    except (CaseError, ValueError):
        return None
    c["eps_vol_shear"] = c["eps_vol"] - float(c["iso_eps_vol"])
    return c


def eps_vol(c, model: dict) -> np.ndarray:
    """The model's εv counted as the data of ``c`` count it (a property's: from the virgin state)."""
    return model["eps_vol_shear" if getattr(c, "from_shear", False) else "eps_vol"]


@dataclass
class Scales:
    q_over_p: float
    eps_vol: float

    @classmethod
    def of(cls, curves: list[Curve]) -> Scales:
        if not curves:  # properties only
            return cls(1.0, 1.0)

        def rng(name):
            v = np.concatenate([getattr(c, name) for c in curves])
            return max(float(np.ptp(v)), float(np.max(np.abs(v))) * 1e-3, 1e-12)

        return cls(rng("q_over_p"), rng("eps_vol"))


class Problem:
    """The misfit of a set of parameters against the curves, evaluated in parallel."""

    def __init__(self, cal: Calibration, threads: int | None = None, progress=None):
        self.cal, self.params, self.curves = cal, cal.params, cal.curves
        #: the curves, then the properties: one element test each per parameter set
        self.samples = cal.samples
        self.fit = cal.fit
        self.scales = Scales.of(self.curves)
        self.threads = threads or default_threads()
        self.pool = ThreadPoolExecutor(max_workers=self.threads)
        self.evaluations = 0
        self.best = (math.inf, None)
        self.last: tuple[np.ndarray, np.ndarray] | None = None
        #: ½ r·r of the first parameter set evaluated (the start)
        self.start_cost: float | None = None
        self.progress = progress
        w = self.fit.weights
        self.wq, self.wv = w.q_over_p, w.eps_vol

    def close(self) -> None:
        self.pool.shutdown(wait=True)

    # ---- parameters
    def values(self, u: np.ndarray) -> dict[str, float]:
        return {p.key: p.to_value(x) for p, x in zip(self.params, u)}

    def material(self, u: np.ndarray) -> dict:
        return with_values(self.cal.material, self.values(u))

    def start(self) -> np.ndarray:
        return np.array([p.to_internal(p.start) for p in self.params])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        b = np.array([p.internal_bounds for p in self.params])
        return b[:, 0], b[:, 1]

    # ---- model
    def residual(self, sample, model: dict | None) -> np.ndarray:
        """The residuals of one curve or property against the model's test."""
        return self.curve_residual(sample, model) if isinstance(sample, Curve) else sample.residual(model)

    def all_residuals(self, models: list[dict | None]) -> np.ndarray:
        return np.concatenate([self.residual(c, m) for c, m in zip(self.samples, models)])

    def curve_residual(self, c: Curve, model: dict | None) -> np.ndarray:
        n = len(c.eps_axial)
        if model is None:
            return np.full(2 * n, FAILED_RESIDUAL / math.sqrt(n))
        f = c.weight / math.sqrt(n)
        q = np.interp(c.eps_axial, model["eps_axial"], model["q_over_p"])
        v = np.interp(c.eps_axial, model["eps_axial"], eps_vol(c, model))
        return np.concatenate([f * self.wq * (q - c.q_over_p) / self.scales.q_over_p,
                               f * self.wv * (v - c.eps_vol) / self.scales.eps_vol])

    def costs(self, us: list[np.ndarray]) -> list[float]:
        """r·r of several parameter sets, one parallel batch (the global stage's evaluations)."""
        return [float(r @ r) for r in self._batch(us)]

    def _batch(self, us: list[np.ndarray]) -> list[np.ndarray]:
        """Residual vectors of several parameter sets: every (set, curve) test on the pool."""
        jobs = [[self.pool.submit(model_curve, c.material(m), c.test) for c in self.samples]
                for m in map(self.material, us)]
        out = []
        for u, row in zip(us, jobs):
            r = self.all_residuals([f.result() for f in row])
            self.evaluations += 1
            cost = float(r @ r)
            if self.start_cost is None:
                self.start_cost = 0.5 * cost
            if cost < self.best[0]:
                self.best = (cost, np.array(u))
            if self.progress is not None:
                self.progress(self.evaluations, cost, self.best[0])
            out.append(r)
        return out

    def residuals(self, u: np.ndarray) -> np.ndarray:
        u = np.array(u, float)
        r = self._batch([u])[0]
        self.last = (u, r)
        return r

    def jacobian(self, u: np.ndarray) -> np.ndarray:
        """Forward differences, one parallel batch (a step towards the inside at an upper bound)."""
        u = np.asarray(u, float)
        lo, hi = self.bounds()
        h = self.fit.diff_step * (hi - lo)
        h = np.where(u + h > hi, -h, h)
        pts = []
        for j in range(len(u)):
            x = u.copy()
            x[j] += h[j]
            pts.append(x)
        # least_squares asks for J where it has just evaluated the residuals: reuse them
        base = self.last[1] if self.last is not None and np.array_equal(self.last[0], u) else None
        r = self._batch(pts if base is not None else [u] + pts)
        if base is None:
            base, r = r[0], r[1:]
        return np.stack([(r[j] - base) / h[j] for j in range(len(u))], axis=1)

    def model_curves(self, u: np.ndarray, refine: float = 1.0) -> list[dict | None]:
        """Every sample's test of parameter set ``u`` (strain steps divided by ``refine``)."""
        m = self.material(u)
        test = (lambda c: c.test) if refine == 1.0 else (lambda c: refined(c.test, refine))
        return list(self.pool.map(lambda c: model_curve(c.material(m), test(c)), self.samples))


@dataclass
class FitResult:
    """What the element-test fit found (every number of ``fit.json``)."""

    params: list[Param]
    start: dict[str, float]
    fitted: dict[str, float]
    material: dict
    cost: float
    start_cost: float
    rms: float
    std_error: dict[str, float]
    correlation: list[list[float]]
    curves: list[dict]
    warnings: list[str]
    evaluations: int
    wall_time_s: float
    status: int
    message: str
    threads: int
    #: what the global stage did (None without ``fit.global_search``)
    search: dict | None = None
    #: the fitted model's tests again at a finer strain step (None with ``fit.check_strain_step = false``)
    strain_step_check: dict | None = None
    #: per ``[[property]]``: targets, the fitted model's measures, tolerances
    properties: list[dict] = field(default_factory=list)
    models: list[dict | None] = field(default_factory=list, repr=False)

    def as_json(self) -> dict:
        return {
            "parameters": {p.key: {"start": self.start[p.key], "fitted": self.fitted[p.key],
                                   "std_error": self.std_error[p.key],
                                   "rel_std_error": (self.std_error[p.key] / abs(self.fitted[p.key])
                                                     if self.fitted[p.key] else math.inf),
                                   "bounds": [p.lo, p.hi], "log_space": p.log} for p in self.params},
            "correlation": {"keys": [p.key for p in self.params], "matrix": self.correlation},
            "misfit": {"cost": self.cost, "start_cost": self.start_cost, "rms_scaled_residual": self.rms},
            "curves": self.curves,
            "properties": self.properties,
            "warnings": self.warnings,
            "evaluations": self.evaluations,
            "wall_time_s": self.wall_time_s,
            "threads": self.threads,
            "optimiser": {"method": "scipy.optimize.least_squares (trf)", "status": self.status,
                          "message": self.message},
            "global_search": self.search,
            "strain_step_check": self.strain_step_check,
        }


def jacobian_statistics(J: np.ndarray, r: np.ndarray, params: list[Param], u: np.ndarray,
                        threshold: float, poor: float = 0.1) -> tuple[dict[str, float], np.ndarray, list[str]]:
    """Standard errors (in the parameters' own units), correlation matrix and identifiability
    warnings from the Jacobian J (internal coordinates) and residuals r at the solution: a
    singular JᵀJ, a pair with |corr| > ``threshold``, a zero Jacobian column, a standard error
    above ``poor`` of the value, a parameter on its bound."""
    m, n = J.shape
    warnings: list[str] = []
    keys = [p.key for p in params]
    dof = max(1, m - n)
    s2 = float(r @ r) / dof
    _, sv, Vt = np.linalg.svd(J, full_matrices=False)
    rcond = 1e-8
    small = sv <= rcond * (sv[0] if sv.size and sv[0] > 0 else 1.0)
    if small.any():
        for k in np.flatnonzero(small):
            v = Vt[k]
            involved = [keys[i] for i in np.argsort(-np.abs(v)) if abs(v[i]) > 0.2]
            warnings.append(f"JᵀJ is singular (singular value {sv[k]:.2g} of {sv[0]:.2g}): the data given do not "
                            f"determine the combination of {', '.join(involved)}; fix all but one of them")
    inv = np.where(small, 0.0, 1.0 / np.where(small, 1.0, sv) ** 2)
    cov = s2 * (Vt.T * inv) @ Vt
    sd_u = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd_u, sd_u)
    corr[~np.isfinite(corr)] = np.nan
    np.fill_diagonal(corr, 1.0)
    for i in range(n):
        if not np.any(J[:, i]):
            warnings.append(f"{keys[i]}: the data do not depend on it (zero column of the Jacobian); not identified")
        for j in range(i + 1, n):
            if np.isfinite(corr[i, j]) and abs(corr[i, j]) > threshold:
                warnings.append(f"{keys[i]} and {keys[j]}: correlation {corr[i, j]:+.3f} (|corr| > {threshold:g}); "
                                "the data given do not separate them")
    std = {}
    for p, x, s in zip(params, u, sd_u):
        v = p.to_value(x)
        std[p.key] = float(v * math.log(10.0) * s) if p.log else float(s)
        if small.any() and any(p.key in w for w in warnings if w.startswith("JᵀJ")):
            std[p.key] = math.inf
        if np.isfinite(std[p.key]) and v and std[p.key] > poor * abs(v):
            warnings.append(f"{p.key}: standard error {100 * std[p.key] / abs(v):.0f} % of its value; "
                            "poorly identified by the data given")
        lo, hi = p.internal_bounds
        if min(x - lo, hi - x) <= 1e-6 * (hi - lo):
            warnings.append(f"{p.key}: ended on its {'lower' if x - lo < hi - x else 'upper'} bound {p.to_value(lo if x - lo < hi - x else hi):g}; "
                            "widen the bounds or fix it")
    return std, corr, warnings


def curve_report(prob: Problem, models: list[dict | None]) -> list[dict]:
    """Per curve: RMS misfit of q/p and εv (data units) and the scaled residual (``models``: of
    ``prob.samples``; the properties' are left out)."""
    out = []
    for c, m in zip(prob.curves, models):
        rec = {"label": c.label, "file": str(c.file), "test": c.test, "points": len(c.eps_axial), "weight": c.weight}
        if m is None:
            rec["failed"] = True
        else:
            q = np.interp(c.eps_axial, m["eps_axial"], m["q_over_p"])
            v = np.interp(c.eps_axial, m["eps_axial"], eps_vol(c, m))
            r = prob.curve_residual(c, m)
            rec |= {"rms_q_over_p": float(np.sqrt(np.mean((q - c.q_over_p) ** 2))),
                    "rms_eps_vol": float(np.sqrt(np.mean((v - c.eps_vol) ** 2))),
                    "scaled_residual": float(np.sqrt(r @ r))}
        out.append(rec)
    return out


def refined(test: dict, factor: float) -> dict:
    """The same element test with its strain step divided by ``factor`` (as many output rows)."""
    t = dict(test, strain_step=test.get("strain_step", 2.0e-5) / factor)
    if t.get("iso_strain_step"):
        t["iso_strain_step"] /= factor
    if t.get("output_every"):
        t["output_every"] = max(1, round(t["output_every"] * factor))
    return t


def strain_step_check(prob: Problem, u: np.ndarray, models: list[dict | None], limit: float,
                      factor: float = 5.0, curve_limit: float = 0.05) -> tuple[dict, list[str]]:
    """Every test of the fitted parameter set again at its strain step / ``factor``: how far each
    sample's scaled residual moves (a property's in tolerances of its measures, a curve's RMS in its
    quantities' ranges). A sample that moves by more than ``limit`` (a curve: ``curve_limit``) was
    fitted with an element test that is not converged in the strain step (the 3D-H sand's peak can
    jump between two branches as the step changes, docs/calibration.md),
    and a fit made of such tests describes the integration, not the material: a warning names it
    and its largest change. Halving the step is not enough: the branch a step picks is erratic."""
    fines = prob.model_curves(u, refine=factor)
    n_curves = len(prob.curves)
    rows, warnings, cost_fine = [], [], 0.0
    for i, (c, full, fine) in enumerate(zip(prob.samples, models, fines)):
        r0, r1 = prob.residual(c, full), prob.residual(c, fine)
        cost_fine += 0.5 * float(r1 @ r1)
        change = float(np.sqrt(np.sum((r1 - r0) ** 2)))
        where = f"data[{i}]" if i < n_curves else f"property[{i - n_curves}]"
        row = {"sample": where, "label": c.label, "strain_step": c.test.get("strain_step", 2.0e-5),
               "scaled_change": change}
        detail = ""
        if i >= n_curves and full is not None and fine is not None:
            from ..elementtest import triaxial_measures

            a, b = triaxial_measures(full), triaxial_measures(fine)
            row["measures"] = {k: {"step": a[k], "refined": b[k]} for k in c.targets}
            k = max(c.targets, key=lambda k: abs(b[k] - a[k]) / c.tolerance[k] if math.isfinite(b[k] - a[k]) else math.inf)
            detail = f" ({k} {a[k]:.4g} → {b[k]:.4g})"
        rows.append(row)
        if not change <= (limit if i >= n_curves else curve_limit):
            warnings.append(f"{where} ({c.label}): at 1/{factor:g} of the strain step the fitted model moves by "
                            f"{change:.2g} scaled units{detail}; its element test is not converged in the strain "
                            f"step ({row['strain_step']:g}): refine test.strain_step")
    return {"limit": limit, "curve_limit": curve_limit, "refinement": factor, "cost_refined": cost_fine, "samples": rows,
            "converged": not warnings}, warnings


def global_stage(prob: Problem, cal: Calibration) -> tuple[np.ndarray, dict]:
    """Differential evolution over the bounds (``search.evolve``); returns its best candidate
    and what it did (for fit.json)."""
    from .search import evolve

    n0, f = prob.evaluations, cal.fit
    pop = f.global_population(len(prob.params))
    message = evolve(prob.params, prob.costs, pop, f.generations, f.seed)
    cost, u = prob.best
    return np.array(u), {"method": "scipy.optimize.differential_evolution (updating='deferred', batch map)",
                         "population": pop, "generations": f.generations, "seed": f.seed,
                         "evaluations": prob.evaluations - n0, "best_cost": 0.5 * cost,
                         "best": prob.values(u), "message": message}


def fit_element_tests(cal: Calibration, *, threads: int | None = None, progress: bool = True) -> FitResult:
    """Fit the free parameters of ``cal`` to its measured curves (see the module docstring)."""
    from scipy.optimize import least_squares

    from .progress import FitProgress

    t0 = time.perf_counter()
    f = cal.fit
    budget = f.max_evaluations + (f.global_population(len(cal.params)) * (f.generations + 1) if f.global_search else 0)
    search = None
    with FitProgress(progress, budget, "element-test fit") as bar:
        prob = Problem(cal, threads, progress=bar.update)
        try:
            u0 = prob.start()
            lo, hi = prob.bounds()
            if f.global_search:
                u0, search = global_stage(prob, cal)
            # least_squares wants a start strictly inside the bounds
            u0 = np.clip(u0, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
            res = least_squares(prob.residuals, u0, jac=prob.jacobian, bounds=(lo, hi), method="trf",
                                x_scale=hi - lo, loss=cal.fit.loss, ftol=cal.fit.ftol, xtol=cal.fit.xtol,
                                gtol=1e-10, max_nfev=max(2, cal.fit.max_evaluations // (len(u0) + 2)))
            u = res.x
            models = prob.model_curves(u)
            r = prob.all_residuals(models)
            std, corr, warnings = jacobian_statistics(res.jac, r, prob.params, u, cal.fit.correlation_warning)
            evaluations = prob.evaluations
            check = None
            if f.check_strain_step:
                check, more = strain_step_check(prob, u, models, f.strain_step_change, f.strain_step_refinement,
                                                 f.strain_step_curve_change)
                warnings += more
        finally:
            prob.close()
    fitted = prob.values(u)
    return FitResult(params=prob.params, start={p.key: p.start for p in prob.params}, fitted=fitted,
                     material=with_values(cal.material, fitted), cost=float(0.5 * r @ r), start_cost=float(prob.start_cost),
                     rms=float(np.sqrt(r @ r / r.size)), std_error=std, correlation=corr.tolist(),
                     curves=curve_report(prob, models), warnings=warnings, evaluations=evaluations,
                     properties=[p.report(m) for p, m in zip(cal.properties, models[len(cal.curves):])],
                     wall_time_s=time.perf_counter() - t0, status=int(res.status), message=str(res.message),
                     threads=prob.threads, search=search, strain_step_check=check, models=models)
