"""Every example file in examples/ is a valid case (or element-test case, sweep, calibration, or a
calibration's fitted [material] table) and
resolves to a runnable world; the examples that run in seconds are run elsewhere in the suite
(column: test_config.py; sweep_column: test_sweep.py; collapse at coarse Δx: test_runner.py)."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_is_valid_and_builds(path):
    data = tomllib.loads(path.read_text())
    if "base" in data:
        from mesosph.sweep import load_sweep

        sweep = load_sweep(path)
        assert len(sweep.runs) >= 1
        return
    if "fit" in data or "target" in data:
        from mesosph.calibrate import load_calibration

        cal = load_calibration(path)
        assert cal.params or cal.grc
        return
    if "test" in data:
        from mesosph.elementtest import load_element_case

        assert load_element_case(path).material.type
        return
    if set(data) == {"material"}:  # a calibration's fitted.toml: a [material] table to paste into a case
        from mesosph.calibrate.spec import check_material

        check_material(data["material"])
        assert data["material"]["type"]
        return
    from mesosph import load_case
    from mesosph.scenarios import build

    b = build(load_case(path))
    assert len(b.x) > 0 and np.all(b.volume > 0)
    assert sum(s.duration for s in b.stages) > 0
