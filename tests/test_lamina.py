"""Oscillating lamina (thesis Ch. 4): the smoke case end to end (force, flow fields), the scene
rules (resolution, box, sound speed, Table 4.1 grid), and the grid fit of Eq. 4.10, Table 4.2 and
the box-size analysis on synthetic sweep data.

Measured on the smoke preset (beta = 244, KC = 2 pi/5, B/dx = 16, a 3B box, 2.5 periods, 34 s):
Im Theta = -0.485, between Sader's linear -0.156 and Eq. 4.11's -0.846; Re Theta = 1.80 against
Re Gamma = 1.18 (the 3B box confines the flow and the plate is 0.19 B thick at this resolution).
Before the box's acoustic mode was kept above 5 f (sound speed from the Mach rule alone) the
quick preset's Im Theta at beta 244, KC pi/5 was -1.38 (now -0.19; -0.22 with the mode at 10 f).
"""

import numpy as np
import pytest
import xarray as xr

from sphlab import sader, study
from sphlab.errors import SceneError
from sphlab.studies import lamina


@pytest.fixture(scope="module")
def smoke(study_smoke):
    return study_smoke("lamina")[1]


def test_smoke_damping_between_linear_limit_and_twice_eq_4_11(smoke):
    """Finite amplitude adds damping to Sader's linear value (Delta < 0, Eqs. 4.6 and 4.10); a box
    resonating acoustically gave several times Eq. 4.11's damping."""
    comp, d = smoke["comparison"], smoke["derived"]
    ours = float(comp["ours"].sel(metric="im_theta_vs_eq_4_11"))
    ref = float(comp["reference"].sel(metric="im_theta_vs_eq_4_11"))
    assert 2 * ref < ours < float(d["gamma_imag"]) < 0, (ours, ref)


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


def test_smoke_flow_fields_follow_the_plate(smoke):
    """The field grid over the half period: the plate's own points are masked, the fluid next to
    it moves at about the plate speed, the far field is nearly still, and at the lowest point
    (t/T = 1.75, acceleration +A w^2) the pressure above the plate exceeds that below (added mass)."""
    d = smoke["derived"]
    assert list(d["field_time"].values) == [1.5, 1.625, 1.75, 1.875, 2.0]
    speed = d["field_speed"].sel(field_time=1.5)  # z = 0, moving down at U_REF
    assert np.isnan(speed.sel(field_x=0.0, field_z=0.0, method="nearest"))
    near = float(speed.sel(field_x=0.0, field_z=0.15, method="nearest"))
    far = float(speed.sel(field_x=1.2, field_z=1.2, method="nearest"))  # 0.3 B from the 3B box corner
    assert 0.5 < near < 1.5 and far < 0.2, (near, far)
    low = d["field_pressure"].sel(field_time=1.75)
    z_plate = -lamina.PRESETS["smoke"]["KC"] / (2 * np.pi)
    above = float(low.sel(field_x=0.0, field_z=z_plate + 0.2, method="nearest"))
    below = float(low.sel(field_x=0.0, field_z=z_plate - 0.2, method="nearest"))
    # Differences only: the closed WCSPH box carries a positive mean pressure. The added-mass jump
    # scales as rho (A w^2) B, i.e. B / A = 2 pi / KC = 5 in units of rho U_REF^2.
    assert above - below > 1.0, (above, below)
    assert np.isfinite(d["force_history"].sel(cycle_time=slice(0.01, 2.49))).all()  # body samples every T/100 in (0, end)


def test_resolution_rule_of_sec_4_3_3():
    quick = {**lamina.DEFAULTS, **lamina.PRESETS["quick"]}
    assert lamina.width_resolution({**quick, "KC": np.pi / 25}) == 50  # N_f/A >= 1
    assert lamina.width_resolution({**quick, "KC": np.pi / 10}) == 20  # the floor
    paper = {**lamina.DEFAULTS, **lamina.PRESETS["paper"]}
    assert lamina.width_resolution({**paper, "KC": np.pi / 10}) == 200  # N_f/A >= 10
    assert lamina.width_resolution({**quick, "width_resolution": 32}) == 32
    with pytest.raises(SceneError, match="width_resolution"):
        lamina.width_resolution({**quick, "width_resolution": 4})


def test_box_and_its_errors():
    assert lamina.domain_size({"domain_widths": 5.0}) == (5.0, 5.0)
    assert lamina.domain_size({"domain_widths": "3x2"}) == (3.0, 2.0)
    auto = {"domain_widths": "auto"}
    assert [lamina.domain_size({**auto, "KC": kc})[0] for kc in (np.pi / 25, np.pi / 5, 3 * np.pi / 5, np.pi)] == [
        5.0, 10.0, 20.0, 20.0]  # Fig. 4.7's 5B and 20B anchors
    with pytest.raises(SceneError, match="domain_widths"):
        lamina.domain_size({"domain_widths": "3 by 2"})
    with pytest.raises(SceneError, match="stroke"):  # A = 0.7 B in a box 1.5 B tall
        lamina.build({**lamina.PRESETS["smoke"], "KC": 7 * np.pi / 5, "domain_widths": "3x1.5"})


def test_sound_speed_keeps_the_box_mode_above_the_forcing():
    """c_s from the Mach rule unless the box's lowest acoustic mode c_s / (2 L) would fall below
    acoustic_ratio x f; the scene records the ratio it got."""
    p = {**lamina.DEFAULTS, **lamina.PRESETS["smoke"]}
    k = lamina.kinematics(p)
    small_kc = lamina.sound_speed({**p, "KC": np.pi / 5}, lamina.kinematics({**p, "KC": np.pi / 5}), (5.0, 5.0))
    assert small_kc == pytest.approx(5.0 * 2 * 0.5 * 1.0)  # acoustic: 5 x 2 L f with L = 0.5 m
    mach = lamina.sound_speed({**p, "acoustic_ratio": 0.1}, k, (5.0, 5.0))
    assert mach == pytest.approx(10 * 2 * k["speed"])
    scene = lamina.build(p)
    assert scene.parameters["box_mode_over_frequency"] >= p["acoustic_ratio"] - 1e-12
    assert scene.physics.sound_speed.value == pytest.approx(scene.parameters["sound_speed"])


def test_quick_grid_is_table_4_1():
    axes = study.sweep_axes(lamina, "quick")
    cases = [dict(beta=b, KC=k) for b in axes["beta"] for k in axes["KC"]]
    run = [c for c in cases if lamina.in_sweep("quick", c)]
    assert len(cases) == 4 * 9 and len(run) == 26  # Table 4.1: 7 + 6 + 7 + 6 pairs of 9 KC values
    assert {"beta": 244.0, "KC": 7 * np.pi / 5} in run and {"beta": 1952.0, "KC": np.pi} not in run
    assert study.sweep_axes(lamina, "quick", {"case": "domain-large-kc"}) == {
        "domain_widths": ["5x5", "10x10", "15x15", "20x20"]}


def _synthetic_grid(a=-0.821, b=0.305, c=1.150) -> xr.Dataset:
    betas = np.array(sorted(lamina.TABLE_4_1))
    kcs = np.array([np.pi / 5, 3 * np.pi / 5, np.pi])
    bb, kk = np.meshgrid(betas, kcs, indexing="ij")
    delta = sader.damping_power_law(bb, kk, a, b, c)
    gamma = np.asarray(sader.sader_gamma(bb))
    return xr.Dataset(
        {"theta_real_body": (("beta", "KC"), gamma.real), "theta_imag_body": (("beta", "KC"), gamma.imag + delta),
         "delta_imag_body": (("beta", "KC"), delta), "gamma_real": (("beta", "KC"), gamma.real),
         "method_difference": (("beta", "KC"), np.zeros_like(bb)),
         "status": (("beta", "KC"), np.full(bb.shape, "done", dtype=object))},
        coords={"beta": betas, "KC": kcs})


def test_table_4_2_eq_4_11_column_is_reproduced_and_our_column_written(tmp_path):
    """With Eq. 4.11's coefficients the project's column equals the thesis's Eq. 4.11 column to its
    four printed digits; the table lands as markdown and CSV with the figures."""
    derived = lamina.analyse_sweep(_synthetic_grid())
    thesis = study.load_references(lamina, "lamina")["thesis_table_4_2"]
    # The thesis evaluated Eq. 4.11 at its printed, 4-digit KC: that reproduces its column ...
    at_printed_kc = -sader.damping_power_law(thesis["beta"].values, thesis["KC"].values, -0.821, 0.305, 1.150)
    np.testing.assert_allclose(at_printed_kc, thesis["im_delta_eq_4_11"].values, atol=1e-4)  # one unit of the 4th digit
    # ... and the unrounded KC = 11.42 beta^-0.625 moves it by at most 0.1 %.
    np.testing.assert_allclose(derived["table_this_fit"].values, thesis["im_delta_eq_4_11"].values, rtol=2e-3)
    comp = lamina.compare_sweep(derived, study.load_references(lamina, "lamina"))
    assert all(bool(comp["passed"].sel(metric=f"table_4_2_beta{b:g}")) for b in lamina.TABLE_4_1)
    paths = lamina.figures_sweep(derived, comp, tmp_path)
    names = {p.name for p in paths}
    assert {"table4_2.md", "table4_2.csv", "delta_vs_kc.png", "damping_surface.png", "fit_correlation.png"} <= names
    assert "| 244 | 0.3677 | 0.1859 | 0.1679 | 0.1679 | 10.7 % |" in (tmp_path / "table4_2.md").read_text()


def test_domain_sweep_measures_the_force_change_against_the_largest_box():
    t = np.arange(401) / 100.0
    amplitude = np.array([1.2, 1.05, 1.0])
    force = amplitude[:, None] * np.sin(2 * np.pi * t)[None, :]
    merged = xr.Dataset({"force_history": (("domain_widths", "cycle_time"), force),
                         "theta_real_body": (("domain_widths",), 1.1 * amplitude),
                         "theta_imag_body": (("domain_widths",), -0.1 * amplitude),
                         "status": (("domain_widths",), np.array(["done"] * 3, dtype=object))},
                        coords={"domain_widths": ["5x5", "10x10", "20x20"], "cycle_time": t},
                        attrs={"preset": "quick"})
    derived = lamina.analyse_sweep(merged)
    np.testing.assert_allclose(derived["force_difference_to_largest"].values, [0.2, 0.05, 0.0], atol=1e-9)
    np.testing.assert_allclose(derived["theta_change_to_largest"].values, [0.2, 0.05, 0.0], atol=1e-9)
    comp = lamina.compare_sweep(derived, {})
    assert float(comp["ours"].sel(metric="force_change_next_box")) == pytest.approx(0.05)
    assert float(comp["ours"].sel(metric="theta_change_next_box")) == pytest.approx(0.05)
