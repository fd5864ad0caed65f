"""The global stage of a calibration: ``scipy.optimize.differential_evolution`` over the bounds,
every generation one batch of candidates.

Both fits use it: the GRC fit (every candidate a trapdoor run on the sweep machinery) and, with
``fit.global_search = true``, the element-test fit (every candidate the Rust element tests of its
curves on the thread pool), whose least squares then starts from the best candidate found. A
local optimiser started far from the answer can stop in a local minimum of the misfit
(docs/calibration.md has a measured one); a population over the whole box does not depend on
the start.

* The initial population is a Latin hypercube over the bounds (internal coordinates, so log10 for
  stiffnesses) with the start as its first member; ``updating="deferred"`` makes every generation
  one batch, handed to ``evaluate`` through DE's ``workers`` map.
* Seeded (``rng``): the same calibration proposes the same candidates, so a cached GRC fit
  resumes where it stopped.

References: Storn, R. & Price, K. (1997), Differential evolution – a simple and efficient
heuristic for global optimization over continuous spaces, J. Global Optim. 11, 341–359.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from .spec import Param


def initial_population(params: list[Param], size: int, seed: int) -> np.ndarray:
    """A Latin hypercube over the bounds (internal coordinates), the start as its first member."""
    from scipy.stats import qmc

    lo, hi = np.array([p.internal_bounds for p in params]).T
    pop = lo + qmc.LatinHypercube(d=len(params), rng=np.random.default_rng(seed)).random(size) * (hi - lo)
    pop[0] = np.clip([p.to_internal(p.start) for p in params], lo, hi)
    return pop


def evolve(params: list[Param], evaluate: Callable[[list[np.ndarray]], Sequence[float]], population: int,
           generations: int, seed: int) -> str:
    """Run differential evolution: the initial population and ``generations`` generations of
    ``population`` candidates, each batch given to ``evaluate`` (a list of internal parameter
    vectors → their misfits). Returns the optimiser's message; the caller keeps the best."""
    from scipy.optimize import differential_evolution

    init = initial_population(params, population, seed)
    if generations == 0:
        evaluate(list(init))
        return "budget of one population: the best of the initial population"

    def batch_map(_func, candidates):
        return evaluate([np.asarray(c, float) for c in candidates])

    res = differential_evolution(lambda u: math.nan, [p.internal_bounds for p in params], init=init,
                                 maxiter=generations, updating="deferred", workers=batch_map, polish=False,
                                 rng=seed, tol=0.0, atol=0.0)
    return str(res.message)
