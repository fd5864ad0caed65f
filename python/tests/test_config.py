"""Bad input is rejected before any work starts, with the key path and the allowed range."""

import subprocess
import sys

import pytest

from mesosph.config import CaseError, parse_case

BASE = {
    "sph": {"dx": 0.025},
    "material": {"type": "elastic", "density": 1600.0, "young": 20e6, "poisson": 0.3},
    "scenario": {"type": "column", "width": 0.1, "height": 1.0},
}


def with_(path: str, value):
    import copy

    d = copy.deepcopy(BASE)
    keys = path.split(".")
    cur = d
    for k in keys[:-1]:
        cur = cur.setdefault(k, {})
    if value is DELETE:
        del cur[keys[-1]]
    else:
        cur[keys[-1]] = value
    return d


DELETE = object()

# (modification, expected fragment of the message)
MALFORMED = [
    (with_("sph.dxx", 0.01), "sph.dxx: unknown key (did you mean 'dx'?)"),
    (with_("sph.dx", -0.01), "sph.dx: -0.01 must be > 0"),
    (with_("sph.dx", "small"), "sph.dx: Input should be a valid number"),
    (with_("sph.h_over_dx", 2.5), "sph.h_over_dx: 2.5 is outside 1–2"),
    (with_("sph.cfl", 0.0), "sph.cfl: 0 is outside (0, 1]"),
    (with_("sph.kernel", "gaussian"), "sph.kernel: Input should be 'cubic_spline' or 'wendland_c2'"),
    (with_("sph.artificial_viscosity.alpha", -1.0), "sph.artificial_viscosity.alpha: -1 must be ≥ 0"),
    (with_("sph.artificial_stress.epsilon", 2.0), "sph.artificial_stress.epsilon: 2 is outside 0–1"),
    (with_("material.type", "granite"), "material: unknown type 'granite'"),
    (with_("material.type", DELETE), "material: missing 'type'"),
    (with_("material.young", -5.0), "material.young: -5 must be > 0"),
    (with_("material.poisson", 0.5), "material.poisson: 0.5 is outside (-1, 0.5)"),
    (with_("material.youngs", 1e6), "material.youngs: unknown key (did you mean 'young'?)"),
    ({**BASE, "material": {"type": "drucker_prager", "phi_deg": 95.0}}, "material.phi_deg: 95 is outside [0, 90)"),
    ({**BASE, "material": {"type": "drucker_prager", "phi_deg": 20.0, "psi_deg": 30.0}}, "material.psi_deg: 30 exceeds material.phi_deg = 20"),
    ({**BASE, "material": {"type": "drucker_prager", "cohesion": -1.0}}, "material.cohesion: -1 must be ≥ 0"),
    (with_("scenario.type", "dam"), "scenario: unknown type 'dam'"),
    (with_("scenario.height", 0.05), "scenario.height: 0.05 m holds fewer than 4 particles"),
    (with_("scenario.width", 0.01), "scenario.width: 0.01 m is smaller than sph.dx"),
    (with_("contact.k1", 0.0), "contact.k1: 0 must be > 0"),
    (with_("contact.offset_over_dx", 1.5), "contact.offset_over_dx: 1.5 is outside 0–1"),
    (with_("run.chunk_steps", 0), "run.chunk_steps: Input should be greater than or equal to 1"),
    ({**BASE, "stages": [{"name": "a", "duration": 1.0}, {"name": "a", "duration": 1.0}]}, "stages: stage names must be unique"),
    ({**BASE, "stages": [{"name": "a", "duration": -1.0}]}, "stages[0].duration: -1 must be > 0"),
    ({**BASE, "stages": [{"name": "a", "duration": 1.0, "damping": {"type": "magic"}}]}, "stages[0].damping.type: Input should be"),
    ({**BASE, "scenario": {"type": "collapse", "layers": 2}}, "scenario.layers: Input should be greater than or equal to 4"),
    (with_("gravity", [0.0, -9.81]), "gravity"),
    ({**BASE, "scenario": {"type": "trapdoor", "grc_filter_window": -0.01}}, "scenario.grc_filter_window: -0.01 is outside 0–0.1"),
    ({**BASE, "scenario": {"type": "trapdoor", "grc_filter_window": 0.5}}, "scenario.grc_filter_window: 0.5 is outside 0–0.1"),
    (with_("unknown_section", {}), "unknown_section: unknown key"),
    (with_("realisation.jitter_over_dx", 0.2), "realisation.jitter_over_dx: 0.2 is outside 0–0.05"),
    (with_("realisation.seed", -1), "realisation.seed: Input should be greater than or equal to 0"),
    (with_("realisation.jiter_over_dx", 0.01), "realisation.jiter_over_dx: unknown key (did you mean 'jitter_over_dx'?)"),
]


@pytest.mark.parametrize("data,expected", MALFORMED, ids=[m[1][:40] for m in MALFORMED])
def test_malformed_case_is_rejected_with_key_path(data, expected):
    with pytest.raises(CaseError) as e:
        parse_case(data)
    assert expected in str(e.value), str(e.value)


def test_at_least_twenty_malformed_cases():
    assert len(MALFORMED) >= 20


def test_defaults_are_filled_in_one_place():
    c = parse_case(BASE)
    assert c.sph.h_over_dx == 1.2 and c.sph.cfl == 0.2 and c.contact.k1 == 0.1
    assert c.sph.artificial_viscosity.alpha == 0.1
    t = parse_case({**BASE, "scenario": {"type": "trapdoor"}})
    assert t.scenario.grc_filter_window == 0.01  # the GRC filter window, in B


def test_cli_rejects_bad_case_without_traceback(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('[material]\ntype = "elastic"\nyoung = -1.0\n[scenario]\ntype = "column"\n')
    r = subprocess.run([sys.executable, "-m", "mesosph.cli", "validate", str(f)], capture_output=True, text=True)
    assert r.returncode == 2
    assert "material.young: -1 must be > 0" in r.stderr
    assert "Traceback" not in r.stderr


def test_cli_validate_prints_resolved_case(tmp_path, root):
    r = subprocess.run([sys.executable, "-m", "mesosph.cli", "validate", str(root / "examples" / "column.toml")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "h_over_dx = 1.2" in r.stdout and 'type = "elastic"' in r.stdout


def test_realisation_moves_every_particle_within_the_jitter_and_is_reproducible():
    import numpy as np

    from mesosph.scenarios import build

    base = parse_case(BASE)
    x0 = build(base).x
    assert np.array_equal(build(parse_case({**BASE, "realisation": {"jitter_over_dx": 0.0, "seed": 7}})).x, x0)
    j = {"jitter_over_dx": 0.01, "seed": 3}
    x1 = build(parse_case({**BASE, "realisation": j})).x
    d = (x1 - x0) / base.sph.dx
    # uniform on [−0.01, 0.01] per coordinate: bounded, its mean near 0 and its rms 0.01/√3
    assert np.abs(d).max() <= 0.01 and np.abs(d).max() > 0.0099
    assert abs(d.mean()) < 0.01 * 4 / np.sqrt(d.size)
    assert np.sqrt((d**2).mean()) == pytest.approx(0.01 / np.sqrt(3), rel=0.05)
    assert np.array_equal(build(parse_case({**BASE, "realisation": j})).x, x1)
    assert not np.array_equal(build(parse_case({**BASE, "realisation": {**j, "seed": 4}})).x, x1)
