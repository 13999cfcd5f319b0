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


def test_cylinder_smoke_study_runs_with_open_boundaries(study_smoke):
    out, res = study_smoke("cylinder")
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
    assert set(res["comparison"]["metric"].values) >= {"strouhal_vs_calhoun_2002", "cd_mean_vs_calhoun_2002",
                                                        "strouhal_relative_error_vs_calhoun_2002"}
    for name in ("force_coefficients", "fields", "streamlines"):
        assert (out / "cylinder" / f"{name}.png").is_file()
    # The gridded field: dry inside the cylinder, the free stream near U at the inlet side, a
    # slow wake behind the cylinder, and shear layers of opposite sign (clockwise above the
    # axis, omega < 0; counter-clockwise below) in the time mean.
    x, y = d["field_x"].values, d["field_y"].values
    X, Y = np.meshgrid(x, y)
    mean = d["field_mean_velocity"].values
    assert np.isnan(mean[X ** 2 + Y ** 2 < 0.4 ** 2]).all()
    upstream = mean[(X < -1.2) & (np.abs(Y) < 1.0), 0]
    assert np.nanmean(upstream) == pytest.approx(1.0, abs=0.25)
    wake = mean[(X > 0.7) & (X < 1.5) & (np.abs(Y) < 0.2), 0]
    assert np.nanmean(wake) < 0.5 * np.nanmean(upstream)
    w = d["field_mean_vorticity"].values
    layer = (X > 0.3) & (X < 2.0)
    assert np.nanmean(w[layer & (Y > 0.2) & (Y < 0.8)]) < -0.5
    assert np.nanmean(w[layer & (Y < -0.2) & (Y > -0.8)]) > 0.5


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


def _fake_sweep(strouhal, shedding):
    import xarray as xr

    Re = [20.0, 100.0, 200.0]
    return xr.Dataset({"status": ("Re", ["done", "done", "failed"]), "strouhal": ("Re", strouhal),
                       "strouhal_uncertainty": ("Re", [0.01, 0.002, np.nan]), "shedding": ("Re", shedding),
                       "spacing_over_D": ("Re", [0.1, 0.1, np.nan]), "blockage": ("Re", [0.125, 0.125, np.nan])},
                      coords={"Re": Re})


def test_table_6_1_gets_this_projects_row():
    from sphlab.studies import _cylinder_figures as figs

    tables = {f"strouhal_{k}": reference.load("cylinder", f"strouhal_{k}") for k in study.load("cylinder").STROUHAL_SOURCES}
    header, rows = figs.strouhal_table(_fake_sweep([0.3, 0.1955, np.nan], [0, 1, np.nan]), tables)
    assert header == ["source", "Re = 100", "Re = 200", "Re = 500"]
    by_source = {r[0]: r[1:] for r in rows}
    assert by_source["Calhoun (2002)"] == ["0.175", "0.202", "-"]
    assert by_source["Vacondio et al. (2013)"] == ["0.175", "-", "-"]
    assert by_source["Cao and Tamura (2009)"] == ["-", "0.187", "0.210"]
    assert by_source["Present SPH (thesis)"] == ["0.174", "0.205", "0.235"]
    ours = rows[-1]
    assert ours[0] == "sphlab (D/dx = 10, blockage 0.125)"
    assert ours[1:] == ["0.1955 +- 0.0020", "-", "-"]  # Re 200 failed, Re 500 not run


def test_sweep_comparison_names_every_metric_with_its_reynolds_number():
    mod = study.load("cylinder")
    ds = _fake_sweep([0.3, 0.18, np.nan], [0, 1, np.nan])
    for name, vals in {"cd_mean": [2.3, 1.4, np.nan], "cl_amplitude": [0.0, 0.3, np.nan],
                       "recirculation_length": [0.9, 0.0, np.nan], "separation_angle_deg": [40.0, 0.0, np.nan]}.items():
        ds[name] = ("Re", vals)
    comp = mod.compare_sweep(ds, study.load_references(mod, "cylinder"))
    names = set(comp["metric"].values)
    assert {"strouhal_vs_calhoun_2002_Re100", "cd_mean_vs_calhoun_2002_Re100", "cl_amplitude_vs_calhoun_2002_Re100",
            "recirculation_length_Re20", "separation_angle_deg_Re20", "cd_mean_vs_calhoun_2002_Re20"} <= names
    assert not any(n.endswith("_Re200") for n in names)  # the failed case is left out
    err = comp.sel(metric="strouhal_relative_error_vs_calhoun_2002_Re100")
    assert float(err["ours"]) == pytest.approx(0.005 / 0.175)


def test_shedding_needs_a_lift_oscillation_in_the_shedding_band():
    mod = study.load("cylinder")
    assert mod.is_shedding(0.35, 0.1955)  # Re 100, quick preset
    assert not mod.is_shedding(0.059, 1.56)  # particle noise of a steady run: St far above the band
    assert not mod.is_shedding(0.01, 0.2)  # a faint oscillation
    swept = mod.analyse_sweep(_fake_sweep([1.56, 0.1955, np.nan], [1, 1, np.nan]).assign(
        cl_amplitude=("Re", [0.059, 0.35, np.nan])))
    np.testing.assert_array_equal(swept["shedding"].values, [0.0, 1.0, np.nan])
