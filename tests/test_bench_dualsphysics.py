"""The matched DualSPHysics case of ``python -m sphlab.bench --case dualsphysics``
(:mod:`sphlab.bench_dualsphysics`): its scene (particle count, physics settings), the code path of
a coarse quick run, quiet and beside an intermittent load, not its timings."""

from __future__ import annotations

import json
import math
import os
import statistics
import time

import pytest

from sphlab import bench, bench_dualsphysics, bench_load
from sphlab.scene import ArtificialViscosity


@pytest.fixture(scope="module")
def scene():
    return bench_dualsphysics.dualsphysics_scene()


def test_particle_count_matches_dualsphysics(scene):
    fluid = sum(len(f.points) for f in scene.fluids)
    total = fluid + sum(len(w.points) for w in scene.walls)
    assert fluid == 80_000  # 1 m x 2 m at dp = 0.005 m
    assert abs(total / 82_001 - 1.0) < 0.03, total


def test_physics_settings(scene):
    p = scene.physics
    assert scene.particle_spacing == 0.005
    assert scene.smoothing_length_factor == 1.414
    assert math.isclose(scene.smoothing_length, 1.414 * 0.005)
    assert p.kernel == "wendland" and p.integrator == "verlet"
    assert isinstance(p.viscosity, ArtificialViscosity) and p.viscosity.alpha == 0.02
    assert p.density_diffusion == 0.1 and p.courant == 0.2
    assert math.isclose(p.sound_speed_value, 20.0 * math.sqrt(9.81 * 2.0))
    assert scene.end_time == 0.03
    assert not scene.probes  # nothing beyond the solver is timed
    # The acoustic step limit sets the step count: ~0.03 s / (CFL h / c_s), DualSPHysics took 1 885.
    steps = scene.end_time / (p.courant * scene.smoothing_length / p.sound_speed_value)
    assert abs(steps / 1885 - 1.0) < 0.02, steps


def test_walls_cover_the_support(scene):
    """Two wall rows: the third would lie 3 dp from the first fluid row, beyond 2h = 2.83 dp."""
    assert bench_dualsphysics.DUALSPHYSICS_WALL_LAYERS * scene.particle_spacing < 2 * scene.smoothing_length
    assert (bench_dualsphysics.DUALSPHYSICS_WALL_LAYERS + 1) * scene.particle_spacing > 2 * scene.smoothing_length


def test_quick_run_writes_report(tmp_path):
    assert bench.main(["--case", "dualsphysics", "--quick", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "bench" / "dualsphysics.json").read_text())
    recs = doc["records"]
    assert [r["threads"] for r in recs] == [1, 2]
    for r in recs:
        assert r["steps"] > 10 and r["particle_steps_per_s"] > 0
        assert math.isclose(r["simulated_time"], 0.005)
        assert 18 < r["mean_neighbours"] < 23  # about 21 within 2h = 2.83 dp (self included)
        assert math.isfinite(r["ratio_to_dualsphysics"])
    assert recs[0]["steps"] == recs[1]["steps"]  # the thread count does not change the run
    # two 1-thread copies at once: the host's ceiling for the 2-thread speed-up (at most 2 copies' worth, with
    # slack for timer noise on a tiny run), and the speed-up measured against it
    one, two = recs
    assert math.isnan(one["speedup_ceiling"]) and math.isnan(one["efficiency_vs_ceiling"])
    assert 0 < two["speedup_ceiling"] <= 2.5 and two["copies_wall_time"] > 0
    assert math.isclose(two["efficiency_vs_ceiling"], two["speedup"] / two["speedup_ceiling"])
    assert math.isclose(two["speedup_ceiling"], 2 * one["wall_time"] / two["copies_wall_time"])
    assert math.isclose(two["efficiency_vs_ceiling_median"], statistics.median(two["efficiency_vs_ceiling_per_repeat"]))
    assert math.isnan(one["efficiency_vs_ceiling_median"])
    assert "CaseDambreakVal2D" in (tmp_path / "bench" / "dualsphysics.md").read_text()


def cpu_seconds_of(pid: int) -> float:
    """User + system CPU time of process ``pid`` so far (/proc/PID/stat)."""
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def test_intermittent_burner_takes_its_duty_share_of_a_core():
    """The burner of --intermittent-load 20,60 burns about a quarter of one core, and is gone after."""
    with bench_load.busy_core((20.0, 60.0)) as proc:
        cpu0, t0 = cpu_seconds_of(proc.pid), time.perf_counter()
        time.sleep(1.6)
        share = (cpu_seconds_of(proc.pid) - cpu0) / (time.perf_counter() - t0)
    assert 0.1 < share < 0.45, share  # 0.25 of a core, with room for a busy host and the clock tick
    assert proc.poll() is not None


def test_intermittent_load_option(tmp_path):
    for bad in ("5", "a,b", "0,5", "5,-1", "inf,5", "5,nan"):
        with pytest.raises(SystemExit):
            bench.main(["--case", "dualsphysics", "--quick", "--intermittent-load", bad, "--out", str(tmp_path)])
    with pytest.raises(SystemExit):  # the engine cases have no loaded variant
        bench.main(["--quick", "--intermittent-load", "5,5", "--out", str(tmp_path)])
    assert bench_load.parse_duty("5,5") == (5.0, 5.0)
    with pytest.raises(ValueError, match="BURN_MS,SLEEP_MS"):
        bench_load.parse_duty("5;5")
    with pytest.raises(ValueError, match="finite"):
        bench_load.parse_duty("inf,5")


def test_a_burner_that_dies_at_once_is_an_error(monkeypatch):
    """A run labelled as loaded must have had its load."""
    monkeypatch.setattr(bench_load, "DUTY_BURN", "raise SystemExit(3)")
    with pytest.raises(RuntimeError, match="exited at once"):
        with bench_load.busy_core((5.0, 5.0)):
            pass


def test_quick_run_beside_an_intermittent_load(tmp_path):
    assert bench.main(["--case", "dualsphysics", "--quick", "--intermittent-load", "2,8", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "bench" / "dualsphysics_intermittent.json").read_text())
    assert doc["intermittent_load_ms"] == [2.0, 8.0]
    assert json.loads(doc["attrs"]["parameters_json"])["intermittent_load_ms"] == [2.0, 8.0]
    one, two = doc["records"]
    assert math.isclose(two["efficiency_vs_ceiling"], two["speedup"] / two["speedup_ceiling"])
    assert "2 ms of every 10 ms" in (tmp_path / "bench" / "dualsphysics_intermittent.md").read_text()
    assert not (tmp_path / "bench" / "dualsphysics.json").exists()  # the quiet run's report is left alone
