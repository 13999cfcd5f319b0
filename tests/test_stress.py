"""The stability suite (sphlab.stress) at its tiny size: every case runs once (about 10 s)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphlab import stress
from sphlab.io import read_dataset


@pytest.fixture(scope="module")
def records() -> dict[str, dict]:
    return {r["case"]: r for r in stress.run_cases("tiny")}


def test_every_case_ran_and_none_is_garbage(records):
    assert [name for name, _ in stress.cases("tiny")] == list(records)
    for name, r in records.items():
        assert r["outcome"] in ("stable", "stopped"), (name, r)
        assert (r["outcome"] == "stopped") == bool(r["cause"]), (name, r["cause"])
        assert r["max_density_deviation"] <= 0.3, name


def test_courant_sweep(records):
    sweep = {k: r for k, r in records.items() if k.startswith("courant_")}
    assert len(sweep) == 12
    for name, r in sweep.items():
        assert r["xi_max_stable"] >= 0.2 and "0.2:stable" in r["runs"], name
        if math.isnan(r["xi_first_unstable"]):  # stable up to xi = 1: then it must have stayed physical
            assert r["outcome"] == "stable" and r["xi_max_stable"] == 1.0 and r["max_density_deviation"] < 0.3, name
        else:  # the detector stopped it, with its diagnostic
            assert r["xi_first_unstable"] > r["xi_max_stable"] >= 0.2, name
            assert r["outcome"] == "stopped", name
            assert any(s in r["cause"] for s in ("density deviation", "non-finite", "left the domain", "dt_min")), \
                (name, r["cause"])
            assert 0.0 < r["stop_time"], name
    # Measured at tiny size: Verlet is stopped at xi 0.8-1.0, symplectic stays stable up to 1.0.
    assert any(r["outcome"] == "stopped" for k, r in sweep.items() if "verlet" in k)


@pytest.mark.parametrize("kind", ["sloshing", "hydrostatic"])
def test_long_runs_conserve_mass_and_stay_bounded(records, kind):
    r = records[f"long_{kind}"]
    assert r["outcome"] == "stable" and r["steps"] >= stress.SIZES["tiny"]["long_steps"]
    assert r["mass_drift"] == 0.0 and r["fluid_count_change"] == 0  # closed tank: exactly conserved
    assert abs(r["energy_drift_max"]) < 0.02  # measured 0.65 % (sloshing), 0.48 % (still) in 2000 steps
    assert r["momentum_max"] < 0.2
    assert r["noise_end"] < 5e-3 and r["max_density_deviation"] < 0.05


def test_tension_clumping_is_better_with_shifting(records):
    plain, shifted = records["tension_plain"], records["tension_shifting"]
    assert plain["p_min_rhoU2"] < -0.4  # the case is under tension
    # Measured: min pair distance 0.049 dx without, 0.58 dx with; close fraction 0.19 vs 0.
    assert shifted["min_pair_dx"] > plain["min_pair_dx"] + 0.2
    assert shifted["close_fraction_max"] < plain["close_fraction_max"]


def test_high_reynolds_taylor_green(records):
    r = records["high_re_1000"]
    assert r["outcome"] == "stable" and r["walls_crossed"] == 0
    assert np.isfinite([r["decay_error"], r["p_max_rhoU2"], r["p_min_rhoU2"]]).all()


def test_impact_no_particle_crosses_a_wall(records):
    r = records["impact_U5"]
    assert r["outcome"] == "stable"
    assert r["walls_crossed"] == 0 and r["beyond_wall_layer"] == 0
    assert 0.1 < r["p_peak_fluid_rhocU"] < 10 and r["p_peak_wall_rhocU"] > 0


def test_parameter_extremes_all_ran(records):
    extremes = [r for k, r in records.items() if k.startswith("extreme_")]
    assert len(extremes) == 8
    assert all(r["outcome"] in ("stable", "stopped") for r in extremes)


def test_outputs_and_cli(records, tmp_path, capsys):
    ds = stress.to_dataset(list(records.values()))
    assert ds.sizes["case"] == len(records) and np.isnan(ds["walls_crossed"].sel(case="long_sloshing"))
    text = stress.summary(list(records.values()), "tiny")
    assert text.count("\n| ") == len(records) + 1  # header and one row per case
    assert stress.main(["--out", str(tmp_path), "--size", "tiny", "--only", "extreme_d0.2_c5_h1"]) == 0
    back = read_dataset(tmp_path / "stress.nc")
    assert list(back["case"].values) == ["extreme_d0.2_c5_h1"] and str(back["outcome"].values[0]) == "stable"
    assert "| extreme_d0.2_c5_h1 |" in (tmp_path / "summary.md").read_text()
    assert "Stress suite" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        stress.main(["--out", str(tmp_path), "--size", "tiny", "--only", "no_such_case"])
