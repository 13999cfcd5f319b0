"""End-to-end dam break on the smoke preset: the whole chain (build, run, analyse, compare,
figures, files) and the surge front against Koshizuka & Oka (1996).

Measured on the smoke preset (a/dx = 20): mean |Z - Z_exp| = 0.087 against the experiment,
impact on the right wall at T = 2.98. The tolerance of 0.15 is the honest bound at this
resolution; the quick preset (a/dx = 50) is the one measured against the 0.1 goal (README).
"""

import numpy as np
import pytest

from sphlab import io, study
from sphlab.cli import main


@pytest.fixture
def smoke(dambreak_smoke):
    return dambreak_smoke  # one shared smoke run (conftest); the redraw test restores what it deletes


def test_outputs_are_written(smoke):
    out, _ = smoke
    d = out / "dambreak"
    for name in ("raw.nc", "derived.nc", "comparison.nc", "front_position.png", "front_position.pdf",
                 "snapshots_velocity.png", "snapshots_pressure.png", "wall_pressure.png"):
        assert (d / name).is_file(), name
    derived = io.read_dataset(d / "derived.nc")
    assert any("front" in v for v in derived.data_vars)
    assert derived["front_position"].attrs["units"] == "1"
    raw = io.read_dataset(d / "raw.nc")
    for key in ("git_commit", "engine_version", "threads", "wall_time_s", "parameters_json"):
        assert key in raw.attrs


def test_front_against_koshizuka_oka(smoke):
    _, r = smoke
    comp = r["comparison"]
    mad = float(comp["ours"].sel(metric="front_mad_vs_koshizuka_oka_1996_experiment"))
    assert mad < 0.15, mad
    assert set(comp.data_vars) >= {"ours", "reference", "uncertainty", "abs_error", "rel_error", "tolerance",
                                   "passed", "source"}


def test_front_physics(smoke):
    _, r = smoke
    d = r["derived"]
    z = d["front_position"].values
    T = d["T"].values
    assert z[0] == pytest.approx(1.0, abs=0.05)  # the column toe at x = a
    before = T < float(d["impact_time"])
    # Never faster than Ritter's dry-bed bound dZ/dT = 2, and the front advances.
    assert np.all(z[before] <= 1.0 + 2.0 * T[before] + 0.05)
    assert z[before][-1] > 3.5
    assert 2.4 < float(d["impact_time"]) < 3.4


def test_mass_conserved_and_no_blow_up(smoke):
    _, r = smoke
    raw = r["raw"]
    assert np.all(raw["total_mass"].values == raw["total_mass"].values[0])
    assert np.isfinite(raw["kinetic_energy"].values).all()
    assert float(raw["max_density_deviation"].max()) < 0.1


def test_cli_list_and_redraw(smoke, capsys):
    out, _ = smoke
    assert main(["list"]) == 0
    assert "dambreak: smoke, quick, paper" in capsys.readouterr().out
    (out / "dambreak" / "front_position.png").unlink()
    assert main(["figures", "dambreak", "--from", str(out)]) == 0
    assert (out / "dambreak" / "front_position.png").is_file()


def test_paper_preset_refuses_without_force():
    with pytest.raises(RuntimeError, match="too large"):
        study.parameters(study.load("dambreak"), "paper")
