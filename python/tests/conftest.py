import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
os.environ.setdefault("RAYON_NUM_THREADS", "2")


@pytest.fixture
def root() -> Path:
    return ROOT


def shared_dir() -> Path:
    """../shared beside the repository (CI lays it there)."""
    for p in (ROOT.parent / "shared", ROOT.parent.parent / "shared", Path("/work/shared")):
        if p.exists():
            return p
    raise FileNotFoundError("../shared not found beside the repository")
