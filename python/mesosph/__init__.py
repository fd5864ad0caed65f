"""mesosph — multi-scale SPH–FEM simulator for soil–structure interaction.

Public API (a few stable nouns):

* :func:`load_case`, :func:`parse_case`, :class:`Case`, :class:`CaseError` — typed TOML cases
* :func:`run_case`, :func:`resume`, :class:`RunFailed` — run a case into a run folder
* :func:`preset` — built-in cases
* :class:`Simulation` — the Rust world (``mesosph._core``), for custom drivers
"""

__version__ = "0.1.0"

from ._core import InstabilityError, Simulation  # noqa: E402
from .config import Case, CaseError, load_case, parse_case  # noqa: E402
from .presets import preset  # noqa: E402
from .runner import RunFailed, resume, run_case  # noqa: E402

__all__ = ["Case", "CaseError", "InstabilityError", "RunFailed", "Simulation", "load_case", "parse_case",
           "preset", "resume", "run_case", "__version__"]
