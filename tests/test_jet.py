"""The jet-impingement study (thesis Sec. 6.2.1, 6.3.1) on its smoke preset, and the analysis
helpers it relies on. The smoke resolution (d/10 in 2-D, d/5 in 3-D) is far below the thesis';
the bounds here are what that resolution must reach, the goals are in the study's compare."""

from __future__ import annotations

import numpy as np
import pytest

from sphlab import analysis, study


@pytest.fixture(scope="module")
def plane(study_smoke):
    return study_smoke("jet")


def test_plane_jet_pressure_follows_free_streamline_theory(plane):
    _, res = plane
    d = res["derived"]
    assert float(d["cp_peak"]) == pytest.approx(1.0, abs=0.15)  # stagnation pressure rho U^2 / 2
    assert float(d["cp_rms_probe"]) < 0.08
    # Away from the jet the pressure falls to the film's (Cp(2d) = 0.035 in theory).
    x = d["x_over_d"].values
    assert np.nanmax(np.abs(d["cp_probe"].values[np.abs(np.abs(x) - 2.0) < 0.05])) < 0.15


def test_plane_jet_momentum_and_mass_balance(plane):
    _, res = plane
    d = res["derived"]
    assert bool(d["steady_found"])
    assert float(d["steady_start_T"]) < float(d["steady_end_T"])
    assert float(d["mass_balance"]) == pytest.approx(1.0, abs=0.06)
    assert float(d["force_ratio"]) == pytest.approx(1.0, abs=0.15)


def test_plane_jet_outputs(plane):
    out, res = plane
    comp = res["comparison"]
    assert {"cp_rms_probe", "cp_rms_wall", "cp_peak", "force_ratio", "mass_balance"} <= set(comp["metric"].values)
    for name in ("fig6_8_cp_plate.png", "fig6_5_cp_field.png", "fig6_4_speed_snapshots.png", "raw.nc", "derived.nc"):
        assert (out / "jet" / name).is_file(), name
    d = res["derived"]
    assert d["cp_field"].dims == ("field_x", "field_z")
    for var in ("cp_probe", "cp_wall", "cp_field", "speed_snapshots"):
        assert d[var].attrs["long_name"] and d[var].attrs["units"] == "1"


def test_sweep_axes_depend_on_the_case():
    mod = study.load("jet")
    assert study.sweep_axes(mod, "quick") == {"speed": [20.0, 30.0, 40.0]}
    assert study.sweep_axes(mod, "quick", {"case": "square-flat"}) is None
    assert study.sweep_axes(mod, "smoke") is None


def test_unknown_case_is_refused():
    from sphlab.errors import SceneError

    mod = study.load("jet")
    with pytest.raises(SceneError, match="case"):
        mod.build({**mod.PRESETS["smoke"], "case": "round"})


@pytest.mark.parametrize("case", ["square-flat", "square-45"])
def test_square_jet_runs_and_reports(case, tmp_path):
    res = study.run_study("jet", "smoke", tmp_path, overrides={"case": case}, progress=False)
    d = res["derived"]
    assert d["cp_map"].dims == ("map_s", "map_x")
    assert 0.0 <= float(d["flux_split_down"]) <= 1.0
    if case == "square-flat":
        # The flat plate is symmetric: the two halves take the same share, and the film has a thickness.
        assert float(d["flux_split_down"]) == pytest.approx(0.5, abs=0.1)
        assert float(d["cp_peak"]) == pytest.approx(1.0, abs=0.2)
        assert np.nanmax(d["film_thickness"].values) > 0
        assert (tmp_path / "jet" / "fig6_23_film_thickness.png").is_file()
    else:
        assert "cp_plane" in d
        assert (tmp_path / "jet" / "fig6_25_cp_yz.png").is_file()


def test_theory_force_share():
    from sphlab.studies.jet import theory_force_share

    assert theory_force_share(50.0) == pytest.approx(1.0, abs=1e-9)
    assert 0.99 < theory_force_share(3.0) < 1.0
    assert theory_force_share(0.953) < theory_force_share(1.5)


def test_steady_window_finds_the_settled_tail():
    t = np.linspace(0, 20, 2001)
    signal = 1.0 - np.exp(-t / 1.5) + 0.003 * np.sin(7 * t)
    start, end, steady = analysis.steady_window(t, signal, block=1.0, rel_tol=0.02)
    assert steady and end == pytest.approx(20.0)
    # 1 - exp(-t/1.5) is within 2 % of 1 after t = 1.5 ln 50 = 5.9; blocks are 1 long.
    assert 5.0 <= start <= 8.0
    _, _, steady = analysis.steady_window(t, t, block=1.0)  # a ramp never settles
    assert not steady


def test_bin_to_grid_means_per_cell():
    pts = np.array([[0.1, 0.1], [0.2, 0.3], [0.9, 0.9], [5.0, 5.0]])
    centres, grid = analysis.bin_to_grid(pts, np.array([1.0, 3.0, 5.0, 100.0]), [0, 0], [1, 1], 0.5)
    np.testing.assert_allclose(centres[0], [0.25, 0.75])
    assert grid[0, 0] == 2.0 and grid[1, 1] == 5.0 and np.isnan(grid[0, 1])  # the outside point is ignored


def test_extrapolating_outlets_survive_splashes():
    """Splash droplets reach the outlets first: extrapolating from a mirror point with almost no
    fluid used to give NaN (kernel sum below 1e-12); such particles now keep their state."""
    from sphlab.run import run

    mod = study.load("jet")
    params = study.parameters(mod, "smoke", {"outlet_mode": "extrapolate", "end_T": 6.0})
    scene = mod.build(params)
    scene.output.snapshot_times = []
    ds = run(scene, progress=False)  # would raise BlowUpError on a NaN
    assert float(ds.open_mass_out.sel(open_boundary=["left", "right"]).values[-1].sum()) > 0
    assert np.isfinite(ds.kinetic_energy.values).all()


def test_jet_without_gravity_is_one_problem_in_units_of_d_and_u():
    """No gravity, c_s = 10 U and times in d/U: doubling U is a change of units only, so the
    plate force over rho U^2 d must follow the same history (exact up to round-off: the
    factor 2 is a power of two)."""
    from sphlab.run import run

    mod = study.load("jet")
    forces = []
    for U in (20.0, 40.0):
        scene = mod.build(study.parameters(mod, "smoke", {"speed": U, "end_T": 3.0}))
        scene.output.snapshot_times = []
        ds = run(scene, progress=False)
        f = ds["body_force"].sel(body="plate").values[:, 1] / (1000.0 * U * U * 0.03)
        forces.append((ds["body_time"].values * U / 0.03, f))
    (T20, f20), (T40, f40) = forces
    np.testing.assert_allclose(T20, T40, rtol=1e-9)
    assert np.max(np.abs(f20)) > 0.5  # the jet has hit the plate within T = 3
    np.testing.assert_allclose(f20, f40, atol=1e-9)
