"""Channel flow past a cylinder (thesis Sec. 6.2.2): the spectral Strouhal estimate on known
signals, and the study's smoke preset end to end (too coarse and short to shed vortices: the
physics goals are judged on the quick and paper presets, see the README)."""

from __future__ import annotations

import numpy as np
import pytest

from sphlab import analysis, reference, study


@pytest.mark.parametrize("f0", [0.17, 0.2137, 1.3])
def test_dominant_frequency_recovers_a_sinusoid_between_bins(f0):
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0.0, 60.0, 3000))  # uneven sampling, as the engine's steps are
    y = 0.3 * np.sin(2 * np.pi * f0 * t + 0.4) + 0.05 * np.sin(2 * np.pi * 3.1 * f0 * t) + 0.01 * rng.normal(size=t.size)
    out = analysis.dominant_frequency(t, y)
    assert out["resolution"] == pytest.approx(1 / 60.0, rel=0.01)
    # The peak interpolation beats the bin width by far, and the stated uncertainty covers the error.
    assert abs(out["frequency"] - f0) < 0.1 * out["resolution"]
    assert abs(out["frequency"] - f0) <= out["uncertainty"] + 1e-12
    assert out["frequency_zero_crossings"] == pytest.approx(f0, rel=0.02)
    assert out["periods"] == pytest.approx(60 * f0, rel=0.01)


def test_dominant_frequency_needs_samples():
    with pytest.raises(ValueError, match="16 samples"):
        analysis.dominant_frequency(np.arange(5.0), np.arange(5.0))


def test_cylinder_reference_data_is_table_6_1():
    calhoun = reference.load("cylinder", "strouhal_calhoun_2002")
    np.testing.assert_allclose(calhoun["Re"].values, [100, 200])
    np.testing.assert_allclose(calhoun["st"].values, [0.175, 0.202])
    rec = reference.load("cylinder", "thesis_recirculation")
    np.testing.assert_allclose(rec["recirculation_length_over_D"].values, [0.92, 2.25])


def test_cylinder_smoke_study_runs_with_open_boundaries(tmp_path):
    res = study.run_study("cylinder", "smoke", tmp_path, progress=False)
    d, raw = res["derived"], res["raw"]
    # The channel carries the inflow through: mass out matches mass in within a few percent
    # once the impulsive start has passed.
    t = raw["time"].values
    late = t >= 0.5 * t[-1]
    q_in = np.polyfit(t[late], raw["open_mass_in"].sel(open_boundary="inlet").values[late], 1)[0]
    q_out = np.polyfit(t[late], raw["open_mass_out"].sel(open_boundary="outlet").values[late], 1)[0]
    assert q_out == pytest.approx(q_in, rel=0.05)
    assert q_in == pytest.approx(1000.0 * 1.0 * 0.5, rel=0.02)  # rho U H, H = 5 D
    # Drag is positive and of order one; the steady-regime measures are defined.
    assert 0.5 < float(d["cd_mean"]) < 10.0
    assert np.isfinite(float(d["strouhal"])) and float(d["strouhal_uncertainty"]) > 0
    assert float(d["blockage"]) == pytest.approx(0.2)
    assert set(res["comparison"]["metric"].values) >= {"strouhal_vs_calhoun_2002"}
    assert (tmp_path / "cylinder" / "force_coefficients.png").is_file()


def test_unknown_resolution_is_refused():
    from sphlab.errors import SceneError

    mod = study.load("cylinder")
    with pytest.raises(SceneError, match="resolution"):
        mod.build({**mod.PRESETS["smoke"], "resolution": 2.5})


def test_recirculation_length_and_separation_angle_on_known_profiles():
    x = np.linspace(0.55, 6.0, 200)
    u = np.tanh(x - 1.5)  # reversed up to x/D = 1.5: a bubble 1.0 D long behind the rear (x/D = 0.5)
    assert analysis.recirculation_length(x, u) == pytest.approx(1.0, abs=1e-3)
    assert analysis.recirculation_length(x, np.abs(u) + 0.1) == 0.0  # attached
    theta = np.radians(np.arange(0.0, 181.0, 2.0))
    u_theta = -np.sin(theta - np.radians(41.0)) * np.sin(theta)  # > 0 up to 41 degrees, < 0 beyond
    assert analysis.separation_angle(theta, u_theta) == pytest.approx(41.0, abs=0.2)
    assert analysis.separation_angle(theta, -np.sin(theta)) == 0.0  # no reversed flow
