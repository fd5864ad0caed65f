"""Shared set-up of the post-processing tests: import path and synthetic run folders.

``mesosph.post`` is taken from this checkout even when another checkout of ``mesosph`` is the one
installed (editable installs of several worktrees), so the tests always check the code next to them;
and it is importable when the Rust extension is not built (it needs only numpy and matplotlib).
"""

from __future__ import annotations

import sys
import types
from pathlib import Path

import pytest

PYTHON_DIR = Path(__file__).resolve().parents[1]


def _use_local_post() -> None:
    local = str(PYTHON_DIR / "mesosph")
    try:
        import mesosph
    except ImportError:
        # the package (or its Rust extension) is not built: mesosph.post needs neither, so
        # stand in a bare package for it
        mesosph = types.ModuleType("mesosph")
        mesosph.__path__ = [local]
        sys.modules["mesosph"] = mesosph
    if local not in list(mesosph.__path__):
        mesosph.__path__.insert(0, local)


_use_local_post()

from mesosph.post.options import PostOptions  # noqa: E402
from mesosph.post.synthetic import SyntheticCase, write_synthetic_run  # noqa: E402

FAST = PostOptions(figure_dpi=40)


@pytest.fixture(scope="session")
def equal_run(tmp_path_factory) -> Path:
    """Synthetic H/B = 4 run with an equal-settlement plane (the default SyntheticCase)."""
    return write_synthetic_run(tmp_path_factory.mktemp("equal"), SyntheticCase())


@pytest.fixture(scope="session")
def pattern_runs(tmp_path_factory) -> dict[str, tuple[Path, SyntheticCase]]:
    """One synthetic run per deformation pattern (few snapshots)."""
    out = {}
    for pattern, hb in (("trapezoid", 1.0), ("triangle", 2.0), ("equal", 4.0)):
        case = SyntheticCase(pattern=pattern, H_over_B=hb, snapshot_Deltas=(0.0, 0.03, 0.2))
        out[pattern] = (write_synthetic_run(tmp_path_factory.mktemp(pattern), case), case)
    return out
