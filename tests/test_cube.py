"""Channel flow past a cube (thesis Sec. 6.3.2) on the smoke preset: the 3-D channel carries the
inflow, the cube feels a drag, the vorticity on the centre planes has the signs of the shear
layers it must have (which checks each plane's orientation), and the phase times partition the
run. Too coarse and short for the wake physics: those are judged on the quick preset (README)."""

from __future__ import annotations

import numpy as np
import pytest

from sphlab import study
from sphlab.errors import SceneError


@pytest.fixture(scope="module")
def smoke(study_smoke):
    return study_smoke("cube")[1]


def test_cube_channel_carries_the_inflow(smoke):
    raw = smoke["raw"]
    t = raw["time"].values
    late = t >= 0.5 * t[-1]
    q_in = np.polyfit(t[late], raw["open_mass_in"].sel(open_boundary="inlet").values[late], 1)[0]
    area = 0.2 ** 2 / float(smoke["derived"]["blockage"])  # the channel cross-section (L = 0.2 m)
    # rho U A within 5 % at L/dx = 3 after 1 s (the impulsive start's density transient is still there).
    assert q_in == pytest.approx(1000.0 * 1.0 * area, rel=0.05)
    assert 0.5 < float(smoke["derived"]["cd_mean"]) < 20.0


def test_centre_plane_vorticity_has_the_shear_layer_signs(smoke):
    d = smoke["derived"]
    # XY centre plane: u grows with |y| off the cube's sides, omega_z < 0 above (y > 0), > 0 below.
    w = d["mean_vorticity_xy"].sel(xy_offset=0.0).values
    X, Y = np.meshgrid(d["xy_x"].values, d["xy_y"].values)
    band = (X > 0.6) & (X < 2.0)
    assert np.nanmean(w[band & (Y > 0.3) & (Y < 1.0)]) < 0 < np.nanmean(w[band & (Y < -0.3) & (Y > -1.0)])
    # XZ centre plane: omega_y = du/dz - dw/dx > 0 above the cube (z > 0), < 0 below.
    w = d["mean_vorticity_xz"].sel(xz_offset=0.0).values
    X, Z = np.meshgrid(d["xz_x"].values, d["xz_z"].values)
    assert np.nanmean(w[band & (Z > 0.3) & (Z < 1.0)]) > 0 > np.nanmean(w[band & (Z < -0.3) & (Z > -1.0)])
    # Points inside the cube are dry on the centre planes.
    inside = (np.abs(X) < 0.4) & (np.abs(Z) < 0.4)
    assert np.isnan(w[inside]).all()


def test_phase_split_and_outputs(smoke, tmp_path):
    d = smoke["derived"]
    phases = [float(d[f"time_{p}_s"]) for p in ("interaction", "sort", "integration", "open_boundaries", "probes")]
    assert sum(phases) <= 1.01 * float(smoke["raw"].attrs["wall_time_s"])
    assert phases[0] == max(phases)
    assert {"lift_band_amplitude", "lift_mean", "interaction_share"} <= set(smoke["comparison"]["metric"].values)
    # Figures and Table 6.2 are drawn from the saved results alone.
    from sphlab.studies import _cube_figures as figs
    from sphlab import reference

    paths = figs.planes(d, 30.0, tmp_path) + figs.phase_table(d.expand_dims(Re=[30.0]),
                                                               reference.load("cube", "runtime_table_6_2"), tmp_path)
    paths += figs.lift_spectra(d.expand_dims(Re=[30.0]), tmp_path)
    assert {p.name for p in paths} >= {"vorticity_xy.png", "vorticity_xz.png", "vorticity_yz.png", "table6_2_phases.md",
                                       "lift_spectra.png"}
    # The spectrum's peak is the St the study reports, within the spectral resolution 1 / window
    # (both from the stronger lift over the same window).
    spec = d["lift_spectrum"].sel(lift_component="z" if float(d["clz_amplitude"]) > float(d["cly_amplitude"]) else "y")
    assert float(d["st"][int(np.nanargmax(spec.values[1:])) + 1]) == pytest.approx(float(d["strouhal"]),
                                                                                     abs=float(d["strouhal_resolution"]))
    text = (tmp_path / "table6_2_phases.md").read_text()
    assert "290 h computing forces" in text and "| computation of forces" in text


def test_bad_resolution_is_refused():
    mod = study.load("cube")
    with pytest.raises(SceneError, match="resolution"):
        mod.build({**mod.PRESETS["smoke"], "resolution": 1})


def test_wake_periodicity_reads_the_shedding_band_only():
    import xarray as xr

    mod = study.load("cube")
    st = np.linspace(0.0, 1.0, 201)
    noise = np.full((2, st.size), 0.01)
    periodic = noise.copy()
    periodic[0, np.argmin(np.abs(st - 0.145))] = 0.05
    noisy = noise.copy()
    noisy[1, np.argmin(np.abs(st - 2.0 / 3.0))] = 0.2  # a strong peak above the band: particle noise
    spec = xr.DataArray(np.stack([periodic, noisy]), dims=("Re", "lift_component", "st"),
                        coords={"Re": [300.0, 30.0], "lift_component": ["y", "z"], "st": st})
    out = mod.wake_periodicity(spec)
    np.testing.assert_allclose(out["lift_band_amplitude"].values, [0.05, 0.01])
    np.testing.assert_allclose(out["band_strouhal"].values[0], 0.145)
    np.testing.assert_array_equal(out["unsteady"].values, [1.0, 0.0])
