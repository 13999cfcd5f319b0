"""The planing-hull figures (studies/_hull_figures.py) on synthetic derived datasets with the
layout of hull.analyse / hull.analyse_sweep: a V-shaped trough behind a high-pressure disk."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
import xarray as xr

from sphlab.studies import _hull_figures

X = np.linspace(-2.5, 1.5, 33)
Y = np.arange(0.05, 1.5, 0.1)
STRIDE = 2
FITS = {"artificial": (2.0, -0.05, 0.97), "sps": (2.3, -0.07, 0.99)}  # (a, b, R^2)


def _beta(model: str, fr: float) -> float:
    a, b, _ = FITS[model]
    return a / (math.sqrt(2 * math.pi) * fr) + b


def _case(fr: float, beta: float, amplitude: float = 0.01) -> xr.Dataset:
    """One case: trough along x = -0.6 - |y| / tan(beta), disk around amidships."""
    x, y = np.meshgrid(X, Y)
    trough = -amplitude * np.exp(-(((x - (-0.6 - y / math.tan(beta))) / 0.3) ** 2)) * np.exp(-y / 1.5)
    theta = trough + 0.8 * amplitude * np.exp(-(x ** 2 + y ** 2) / 0.5)
    eta = 0.5 * theta[::STRIDE, ::STRIDE]
    wy = Y[:6]
    return xr.Dataset(
        {"theta": (("y_L", "x_L"), theta), "theta_raw": (("y_L", "x_L"), theta + 1e-4 * np.sin(7 * x)),
         "pressure_ratio": (("y_L", "x_L"), 0.5 * fr ** 2 * theta), "eta": (("ye_L", "xe_L"), eta),
         "theta_centreline": ("x_L", theta[0]), "theta_centreline_raw": ("x_L", theta[0] + 1e-4 * np.sin(7 * X)),
         "wake_points_x_L": ("wake_point", -0.6 - wy / math.tan(beta)), "wake_points_y_L": ("wake_point", wy),
         "beta": beta, "beta_se": 0.02, "wake_fit_x0_L": -0.6, "beta_havelock": math.asin(min(1.0, 1 / fr)),
         "beta_eq3_1": _beta("sps", fr), "theta_max": float(theta[0].max()), "theta_min": float(theta[0].min()),
         "x_max": float(X[theta[0].argmax()]), "x_min": float(X[theta[0].argmin()]), "Fr_h": fr,
         "Fr_L": fr * math.sqrt(0.62), "window_start_L": 3.0, "drag": 1.0, "lift": 2.0},
        coords={"x_L": X, "y_L": Y, "xe_L": X[::STRIDE], "ye_L": Y[::STRIDE]})


def _sweep(models=("artificial", "sps"), frs=(1.0, 2.0, 3.0), failed=(("artificial", 3.0),)) -> xr.Dataset:
    """A sweep as sweep._merge + hull.analyse_sweep make it; failed cases have NaN fields."""
    rows = []
    for model in models:
        cases = []
        for fr in frs:
            case = _case(fr, _beta(model, fr)).drop_vars(["wake_points_x_L", "wake_points_y_L"])
            status = "failed" if (model, fr) in failed else "done"
            if status == "failed":
                case = case.map(lambda v: v * np.nan)
            cases.append(case.assign(status=status).expand_dims(viscosity_model=[model], Fr_h=[fr]))
        rows.append(cases)
    ds = xr.combine_nested(rows, concat_dim=["viscosity_model", "Fr_h"])
    for k, var in enumerate(("fit_a", "fit_b", "fit_r2")):
        ds[var] = ("viscosity_model", [FITS[m][k] for m in models])
    return ds


def _written(paths, outdir, stems):
    names = {p.name for p in paths}
    for stem in stems:
        for suffix in (".png", ".pdf"):
            assert stem + suffix in names, stem + suffix
            assert (outdir / (stem + suffix)).stat().st_size > 0


def test_case_figures(tmp_path):
    paths = _hull_figures.case_figures(_case(2.0, _beta("sps", 2.0)), tmp_path)
    _written(paths, tmp_path, ["theta_map_wake_fit", "fig3_10_centreline_filter", "eta_map"])


def test_case_figures_without_wake_fit(tmp_path):
    ds = _case(2.0, 0.4).drop_vars(["wake_points_x_L", "wake_points_y_L", "wake_fit_x0_L"]).assign(beta=np.nan)
    paths = _hull_figures.case_figures(ds, tmp_path)
    _written(paths, tmp_path, ["theta_map_wake_fit", "fig3_10_centreline_filter", "eta_map"])


def _table(path):
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_sweep_figures_and_table(tmp_path):
    paths = _hull_figures.sweep_figures(_sweep(), tmp_path)
    _written(paths, tmp_path, [
        "fig3_4_bottom_pressure_maps_artificial", "fig3_5_signatures_artificial", "fig3_6_centreline_artificial",
        "fig3_9_bottom_pressure_maps_sps", "fig3_11_signatures_sps", "fig3_12_centreline_sps",
        "fig3_7_eta_maps_sps", "fig3_8_eta_centreline_sps", "fig3_13_theta_eta_cuts_sps", "fig3_16_wake_angle",
        "fig3_10_centreline_filter"])
    assert tmp_path / "table3_2.csv" in paths and tmp_path / "table3_2.md" in paths
    rows = _table(tmp_path / "table3_2.csv")
    assert [float(r["fr_L"]) for r in rows] == [1.0, 2.0, 3.0, 4.0]
    assert float(rows[0]["beta_rans_rad"]) == pytest.approx(0.5695)
    assert float(rows[0]["beta_sph_thesis_rad"]) == pytest.approx(0.6435)
    for r in rows:
        fr_h = float(r["fr_h"])
        assert fr_h == pytest.approx(float(r["fr_L"]) / math.sqrt(0.62), rel=1e-6)
        # sps swept 1..3, artificial 1..2 (its Fr_h = 3 case failed): blank outside the range.
        for model, top in (("sps", 3.0), ("artificial", 2.0)):
            cell = r[f"beta_sphlab_{model}_rad"]
            if fr_h <= top:
                assert float(cell) == pytest.approx(_beta(model, fr_h), rel=1e-8)
            else:
                assert cell == ""
    md = (tmp_path / "table3_2.md").read_text()
    assert "outside the swept Fr_h range" in md and f"{_beta('sps', float(rows[0]['fr_h'])):.4f}" in md


def test_sweep_figures_one_model_some_failed(tmp_path):
    """One model, half the cases failed, no fit: draws what exists, never raises."""
    ds = _sweep(models=("sps",), frs=(1.0, 2.0, 3.0), failed=(("sps", 1.0), ("sps", 3.0)))
    ds["fit_a"][:] = np.nan
    paths = _hull_figures.sweep_figures(ds, tmp_path)
    _written(paths, tmp_path, ["fig3_9_bottom_pressure_maps_sps", "fig3_12_centreline_sps", "fig3_16_wake_angle",
                               "fig3_10_centreline_filter"])  # at the remaining Fr_h = 2
    assert not (tmp_path / "fig3_13_theta_eta_cuts_sps.png").exists()  # its Fr_h = 3 case failed
    assert not any(p.name.startswith("fig3_4") for p in paths)
    rows = _table(tmp_path / "table3_2.csv")
    assert all(r["beta_sphlab_sps_rad"] == "" and r["beta_sphlab_artificial_rad"] == "" for r in rows)


def test_sweep_figures_nothing_done(tmp_path):
    ds = _sweep(models=("artificial",), frs=(2.0,), failed=(("artificial", 2.0),))
    paths = _hull_figures.sweep_figures(ds, tmp_path)
    assert [p.name for p in paths] == ["table3_2.csv", "table3_2.md"]
