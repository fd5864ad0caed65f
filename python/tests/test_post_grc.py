"""Ground reaction curve numbers and Terzaghi's solution against known values."""

import math

import numpy as np
import pytest

from post_fixtures import SyntheticCase

from mesosph.post.grc import grc_metrics, k0_jaky, terzaghi_rho
from mesosph.post.rundir import read_grc
from mesosph.post.synthetic import synthetic_rho


@pytest.mark.parametrize("hb, expected", [(1, 0.59), (2, 0.39), (3, 0.28), (4, 0.21)])
def test_terzaghi_k1_phi30(hb, expected):
    assert round(terzaghi_rho(hb, 30.0, 1.0), 2) == expected


def test_terzaghi_closed_form_and_limits():
    a = 2 * 0.5 * math.tan(math.radians(30.0)) * 2.0
    assert terzaghi_rho(2.0, 30.0, 0.5) == pytest.approx((1 - math.exp(-a)) / a, rel=1e-12)
    assert terzaghi_rho(1e-6, 30.0) == pytest.approx(1.0, abs=1e-6)  # shallow: no arching
    assert k0_jaky(30.0) == pytest.approx(0.5, abs=1e-12)
    np.testing.assert_allclose(terzaghi_rho(np.array([1.0, 4.0])), [terzaghi_rho(1.0), terzaghi_rho(4.0)])


def test_metrics_of_analytic_curve():
    case = SyntheticCase()  # ρm = 0.2 at Δm = 0.03, then λ = 1.5 up to Δf = 0.2
    d = np.linspace(0.0, 0.2, 401)
    m = grc_metrics(d, synthetic_rho(d, case))
    assert m.rho0 == pytest.approx(1.0)
    assert m.rho_min == pytest.approx(0.2, abs=1e-12)
    assert m.Delta_at_min == pytest.approx(0.03, abs=1e-12)
    assert m.rho_final == pytest.approx(0.455, abs=1e-12)
    assert m.Delta_final == pytest.approx(0.2)
    assert m.lambda_rec == pytest.approx(1.5, rel=1e-9)


def test_metrics_ignore_stage_one_and_nan_rows():
    # stage I rows (Δ = 0, settling transients with a spurious dip) then the loading stage
    d = np.array([0.0, 0.0, 0.0, 0.01, 0.02, np.nan, 0.04])
    r = np.array([0.1, 0.8, 1.02, 0.5, 0.3, 0.0, 0.4])
    m = grc_metrics(d, r)
    assert (m.rho0, m.rho_min, m.Delta_at_min) == (1.02, 0.3, 0.02)
    assert m.lambda_rec == pytest.approx((0.4 - 0.3) / 0.02)


def test_metrics_no_recovery_gives_nan_lambda():
    d = np.linspace(0, 0.1, 11)
    assert math.isnan(grc_metrics(d, 1.0 - d).lambda_rec)


def test_read_grc_derives_rho_from_door_force(tmp_path):
    from mesosph.post.rundir import Geometry

    g = Geometry(B=0.15, H=0.3, gamma=15_000.0, box_length=0.7, box_width=0.3)
    p = tmp_path / "grc.csv"
    force = 0.5 * g.overburden * g.door_area
    p.write_text(f"time,delta_mm,door_force_N,wall\n0,0,{force},1\n1,15,{force / 2},2\n")
    cols = read_grc(p, g)
    np.testing.assert_allclose(cols["rho"], [0.5, 0.25])
    np.testing.assert_allclose(cols["Delta"], [0.0, 0.1])
    assert "wall" in cols


def test_measured_curve_percent_or_fraction(tmp_path):
    from mesosph.post.report import read_measured

    p = tmp_path / "exp.csv"
    p.write_text("Delta,rho\n0,1\n5,0.3\n20,0.4\n")
    m = read_measured(p)
    np.testing.assert_allclose(m["Delta"], [0.0, 0.05, 0.2])
    p.write_text("Delta,rho\n0,1\n0.05,0.3\n")
    np.testing.assert_allclose(read_measured(p)["Delta"], [0.0, 0.05])
