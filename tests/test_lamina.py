"""Oscillating lamina (thesis Ch. 4): the smoke case end to end, and the grid fit of Eq. 4.10 on
synthetic sweep data.

Measured on the smoke preset (beta = 244, KC = 2 pi/5, B/dx = 16, a 3B box, 2.5 periods):
Im Theta = -0.75 against -0.85 from Eq. 4.11; Re Theta = 1.92 against Re Gamma = 1.18 (the 3B box
confines the flow and raises the added mass; the quick and paper presets use 5B).
"""

import numpy as np
import pytest
import xarray as xr

from sphlab import sader, study
from sphlab.studies import lamina


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    return study.run_study("lamina", "smoke", tmp_path_factory.mktemp("lamina"), progress=False)


def test_smoke_damping_against_eq_4_11(smoke):
    comp = smoke["comparison"]
    ours = float(comp["ours"].sel(metric="im_theta_vs_eq_4_11"))
    ref = float(comp["reference"].sel(metric="im_theta_vs_eq_4_11"))
    assert ours < 0  # damping opposes the motion
    assert abs(ours / ref - 1) < 0.25, (ours, ref)


def test_smoke_added_mass_is_positive_and_both_forces_reported(smoke):
    d = smoke["derived"]
    assert 1.0 < float(d["theta_real_body"]) < 2.5
    assert {"body_force_z", "layer_force_z", "method_difference"} <= set(d.data_vars)
    assert np.isfinite(d["layer_force_z"]).all() and float(d["method_difference"]) > 0


def test_plate_follows_eq_4_1(smoke):
    raw = smoke["raw"]
    z = raw["body_position"].sel(body="plate", xyz="z").values
    t = raw["body_time"].values
    p = lamina.kinematics(lamina.PRESETS["smoke"])
    np.testing.assert_allclose(z, p["amplitude"] * np.sin(p["omega"] * t), atol=1e-12)


def test_grid_fit_recovers_eq_4_11_from_synthetic_cases():
    betas = np.array([244.0, 488.0, 976.0])
    kcs = np.array([np.pi / 5, 3 * np.pi / 5, np.pi])
    b, k = np.meshgrid(betas, kcs, indexing="ij")
    delta = sader.damping_power_law(b, k, -0.821, 0.305, 1.150)
    gamma = np.real(sader.sader_gamma(b))
    merged = xr.Dataset(
        {"theta_real_body": (("beta", "KC"), gamma), "theta_imag_body": (("beta", "KC"), delta),
         "delta_imag_body": (("beta", "KC"), delta), "gamma_real": (("beta", "KC"), gamma),
         "method_difference": (("beta", "KC"), np.zeros_like(b)),
         "status": (("beta", "KC"), np.full(b.shape, "done", dtype=object))},
        coords={"beta": betas, "KC": kcs})
    derived = lamina.analyse_sweep(merged)
    assert float(derived["fit_a"]) == pytest.approx(-0.821, rel=1e-6)
    assert float(derived["fit_c"]) == pytest.approx(1.150, rel=1e-6)
    comp = lamina.compare_sweep(derived, study.load_references(lamina, "lamina"))
    assert bool(comp["passed"].sel(metric="fit_b")) and bool(comp["passed"].sel(metric="fit_r2"))
