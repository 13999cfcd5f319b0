"""Planing-hull study (thesis Ch. 3): the scene matches the set-up it states, and the smoke preset
(dx = L/8, far too coarse for the wake angle: the goals are judged on the quick and paper
presets, see the README) gives the physics that holds at any resolution: hydrostatics ahead of
the hull, a high-pressure region under the hull and low pressure behind it, resistance > 0.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sphlab import study
from sphlab.errors import SceneError

hull = study.load("hull")
G = 9.81


def test_scene_follows_the_thesis_set_up():
    params = study.parameters(hull, "smoke", {"Fr_h": 3.0})
    scene = hull.build(params)
    p = scene.parameters
    L = p["length"]
    assert L == pytest.approx(16 * 0.3048)
    assert p["depth"] == pytest.approx(0.62 * L)
    assert p["speed"] == pytest.approx(3.0 * math.sqrt(G * 0.62 * L))
    assert p["Fr_L"] == pytest.approx(3.0 * math.sqrt(0.62))
    assert scene.symmetry_plane == "-y" and scene.domain.lower[1] == 0.0
    body = scene.bodies[0]
    assert body.motion.velocity == pytest.approx((p["speed"], 0.0, 0.0))
    pts = body.points
    assert pts[:, 1].min() > 0  # the half hull, mirrored by the symmetry plane
    assert pts[:, 2].min() == pytest.approx(-0.05 * L, abs=scene.particle_spacing)  # sinkage 0.05 L
    reductions = json.loads(p["reductions_json"])
    assert reductions["half_domain_by_symmetry"] and reductions["thesis_tank_L"] == [28.0, 12.0]
    assert scene.end_time == pytest.approx(p["travel_L"] * L / p["speed"])
    # The fluid fills the tank up to z = 0 with nothing inside the hull.
    fluid = scene.fluids[0].points
    assert fluid[:, 2].max() < 0 and fluid[:, 1].min() > 0


def test_bad_parameters_are_refused():
    with pytest.raises(SceneError, match="viscosity_model"):
        hull.build(study.parameters(hull, "smoke", {"viscosity_model": "k-epsilon"}))
    with pytest.raises(SceneError, match="travel_L"):
        hull.build(study.parameters(hull, "smoke", {"travel_L": 10.0}))
    with pytest.raises(SceneError, match="Fr_h"):
        hull.build(study.parameters(hull, "smoke", {"Fr_h": -1.0}))


@pytest.fixture(scope="module")
def smoke(study_smoke):
    return study_smoke("hull")[1]  # without figures (conftest.SMOKE_FIGURES)


def test_smoke_bottom_pressure_has_the_planing_signature(smoke):
    d = smoke["derived"]
    p = json.loads(d.attrs["parameters_json"])
    # Measured hydrostatics at the probe depth within 3 % of rho g (h_w - dx) (dynamic-boundary
    # floor, dx = L/8: measured 2.2 %).
    assert float(d["hydrostatic_pressure"]) == pytest.approx(float(d["hydrostatic_pressure_theory"]), rel=0.03)
    # Planing signature (Sec. 3.5.1): the maximum near the hull, the minimum behind it.
    assert float(d["theta_max"]) > 0 > float(d["theta_min"])
    assert abs(float(d["x_max"])) < 1.0
    assert float(d["x_min"]) < float(d["x_max"])
    assert float(d["drag"]) > 0
    assert np.isfinite(d["theta"].values).mean() > 0.95
    assert d["theta"].dims == ("y_L", "x_L") and d["eta"].dims == ("ye_L", "xe_L")
    assert d.attrs["reductions_json"] and p["viscosity_model"] == "artificial"


def test_smoke_comparison_reports_eq_3_1_and_the_havelock_bound(smoke):
    c = smoke["comparison"]
    assert set(c["metric"].values) == {"beta_vs_eq3_1", "beta_vs_divergent_waves"}
    assert float(c["reference"].sel(metric="beta_vs_divergent_waves")) == pytest.approx(math.asin(0.5))


def _merged(beta_of_fr, models=("artificial", "sps"), frs=(1.0, 2.0, 3.0, 4.0), failed=()):
    """A sweep result as sphlab.sweep merges it: per-case scalars over (viscosity_model, Fr_h)."""
    import xarray as xr

    beta = np.array([[beta_of_fr(fr) for fr in frs] for _ in models])
    status = np.array([["failed" if (m, fr) in failed else "done" for fr in frs] for m in models])
    beta[status == "failed"] = np.nan
    return xr.Dataset({"beta": (("viscosity_model", "Fr_h"), beta),
                       "beta_se": (("viscosity_model", "Fr_h"), np.full(beta.shape, 0.01)),
                       "status": (("viscosity_model", "Fr_h"), status)},
                      coords={"viscosity_model": list(models), "Fr_h": list(frs)})


def test_sweep_fits_eq_3_1_and_compares_with_table_3_2():
    from sphlab import reference

    law = lambda fr: 2.3 / (math.sqrt(2 * math.pi) * fr) - 0.07  # noqa: E731 - the thesis' own fit
    derived = hull.analyse_sweep(_merged(law))
    np.testing.assert_allclose(derived["fit_a"].values, 2.3, rtol=1e-9)
    np.testing.assert_allclose(derived["fit_b"].values, -0.07, atol=1e-9)
    np.testing.assert_allclose(derived["fit_r2"].values, 1.0)
    assert float(derived["decrease_1_2"]) == pytest.approx(100 * (law(1) - law(2)) / law(1))
    refs = {name: reference.load("hull", name) for name in hull.REFERENCES}
    comp = hull.compare_sweep(derived, refs)
    names = set(comp["metric"].values)
    assert {"fit_r2_artificial", "fit_r2_sps", "beta_artificial_Fr1", "beta_artificial_Fr4", "decrease_1_2"} <= names
    # Table 3.2 rows inside the swept Fr_h (Fr_L 1, 2, 3 -> Fr_h 1.27, 2.54, 3.81), from our fit:
    # Eq. 3.1 reproduces the SPH column within 5 % there.
    table_rows = [n for n in names if n.startswith("beta_table3_2")]
    assert len(table_rows) == 6
    assert all(bool(comp["passed"].sel(metric=n)) for n in table_rows + ["fit_r2_sps"])


def test_sweep_fit_skips_failed_cases_and_needs_three_points():
    law = lambda fr: 1.0 / fr + 0.01 * math.sin(3 * fr)  # noqa: E731 - not exactly Eq. 3.1
    derived = hull.analyse_sweep(_merged(law, failed={("sps", 1.0), ("sps", 2.0)}))
    assert np.isnan(float(derived["fit_r2"].sel(viscosity_model="sps")))  # two points left: no fit
    assert np.isfinite(float(derived["fit_r2"].sel(viscosity_model="artificial")))
