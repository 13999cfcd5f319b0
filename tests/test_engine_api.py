"""The Python boundary: zero-copy views tied to their owner, coarse advance() without the GIL,
bitwise reproducibility for a fixed thread count, and clear errors."""

import dataclasses
import os
import threading
import time

import numpy as np
import pytest
from conftest import hydrostatic_tank

from sphlab.engine import build_simulation
from sphlab.errors import SceneError


def test_views_alias_engine_memory():
    sim = build_simulation(hydrostatic_tank(end_time=0.01), threads=1).simulation
    f = sim.fields()
    assert not f["density"].flags["OWNDATA"]
    f["density"][:] = 1010.0          # write through numpy ...
    sim.refresh_pressure()            # ... the engine sees it
    g = sim.fields()
    assert np.shares_memory(f["density"], g["density"])
    expected = 1000.0 * (9.81 * 0.5) * 100 / 7 * (1.01**7 - 1)  # B ((rho/rho0)^7 - 1), c = 10 sqrt(gH)
    np.testing.assert_allclose(g["pressure"], expected, rtol=1e-12)


def test_views_keep_the_simulation_alive():
    f = build_simulation(hydrostatic_tank(end_time=0.01), threads=1).simulation.fields()
    # The simulation object has no other reference now; the views must still be valid memory.
    assert np.isfinite(f["position"]).all() and f["position"].shape[1] == 2


def test_advance_releases_the_gil():
    sim = build_simulation(hydrostatic_tank(end_time=1.0), threads=1).simulation
    worker = threading.Thread(target=sim.advance, args=(0.3,))
    count = 0
    worker.start()
    start = time.perf_counter()
    while worker.is_alive() and time.perf_counter() - start < 5:
        count += 1
    worker.join()
    assert sim.time == pytest.approx(0.3)
    assert count > 10_000  # the main thread kept running Python meanwhile


def test_same_threads_bitwise_identical():
    a = build_simulation(hydrostatic_tank(end_time=0.05), threads=2).simulation
    b = build_simulation(hydrostatic_tank(end_time=0.05), threads=2).simulation
    a.advance(0.05)
    b.advance(0.05)
    fa, fb = a.fields(), b.fields()
    assert np.array_equal(fa["particle_id"], fb["particle_id"])
    assert np.array_equal(fa["position"], fb["position"]) and np.array_equal(fa["density"], fb["density"])


def test_unsupported_physics_combination_is_a_scene_error():
    from dataclasses import replace

    scene = hydrostatic_tank(end_time=0.01)
    scene.physics = replace(scene.physics, kernel="cubic_spline", viscosity=None)
    with pytest.raises(SceneError, match="unsupported physics combination"):
        build_simulation(scene)


@pytest.mark.parametrize("integrator", ["symplectic", "verlet"])
def test_phase_timings_are_disjoint_parts_of_the_run(integrator):
    """The phases partition the step: the symplectic corrector's own sort and interaction pass
    count once, in their phases, so the phases never add up to more than the elapsed time."""
    from sphlab.scenes import open_channel

    scene = open_channel(end_time=0.05)
    scene = dataclasses.replace(scene, physics=dataclasses.replace(scene.physics, integrator=integrator))
    sim = build_simulation(scene, threads=1).simulation
    before = sim.timings()  # the set-up's first sort and interaction pass are already in
    start = time.perf_counter()
    sim.advance(scene.end_time)
    elapsed = time.perf_counter() - start
    t = {k: v - before[k] for k, v in sim.timings().items()}
    assert set(t) == {"sort", "interaction", "integration", "probes", "open_boundaries"}
    assert all(v >= 0.0 for v in t.values())
    assert sum(t.values()) <= elapsed * 1.001 + 1e-4
    assert t["interaction"] > t["integration"]  # pair loops dominate a step, as in Table 6.2


def test_default_threads_follow_omp_num_threads(monkeypatch):
    from sphlab.engine import default_threads
    from sphlab.errors import SceneError

    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    assert default_threads() == 3
    monkeypatch.setenv("OMP_NUM_THREADS", "2,1")  # nested levels: the outer one
    assert default_threads() == 2
    monkeypatch.delenv("OMP_NUM_THREADS")
    assert default_threads() == len(os.sched_getaffinity(0))
    for bad in ("0", "many"):
        monkeypatch.setenv("OMP_NUM_THREADS", bad)
        with pytest.raises(SceneError, match="OMP_NUM_THREADS"):
            default_threads()


def test_storage_holds_only_what_the_scene_needs():
    # Verlet keeps its previous step (also the step's start state), the symplectic scheme none;
    # no body moves here, so neither keeps reference positions.
    fields = {}
    for integrator in ("verlet", "symplectic"):
        scene = hydrostatic_tank(end_time=0.01)
        scene = dataclasses.replace(scene, physics=dataclasses.replace(scene.physics, integrator=integrator))
        fields[integrator] = build_simulation(scene, threads=1).simulation.fields()
        assert "reference_position" not in fields[integrator]
    assert {"velocity_previous", "density_previous"} <= set(fields["verlet"])
    assert not {"velocity_previous", "density_previous"} & set(fields["symplectic"])


def test_advance_may_run_past_its_target_up_to_stop_at():
    """advance(t, stop_at=T): the last step is not cut short to land on t, only on T; so the
    chunks run() advances in (its progress points) change no step: it takes exactly the steps of
    one advance to the end time, landing on the snapshot times and the end."""
    from sphlab.run import run

    scene = hydrostatic_tank(dx=0.02, end_time=0.05)
    one = build_simulation(scene, 1).simulation
    one.advance(scene.end_time)
    sim = build_simulation(scene, 1).simulation
    sim.advance(0.2 * one.last_dt, stop_at=scene.end_time)
    assert sim.step == 1 and sim.time > 0.2 * one.last_dt  # one full step, past the target
    while sim.time < scene.end_time:
        sim.advance(sim.time + 1e-6, stop_at=scene.end_time)
    assert sim.time == pytest.approx(scene.end_time, rel=1e-12) and sim.step == one.step
    chunked = run(scene, threads=1, progress=False)
    assert chunked.attrs["steps"] == one.step
    assert float(chunked.time.values[-1]) == pytest.approx(scene.end_time, rel=1e-12)
    with pytest.raises(ValueError, match="stop_at"):
        sim.advance(sim.time + 1.0, stop_at=sim.time + 0.5)


def test_time_step_force_limit_is_that_of_the_largest_fluid_acceleration():
    """The interaction pass records the largest fluid |a| as it writes the accelerations (the time
    step takes no pass of its own): with Verlet, one pass per step, the last step's force limit
    is Eq. 2.38 of the fluid accelerations the engine holds after it."""
    scene = hydrostatic_tank(end_time=0.05, integrator="verlet")
    sim = build_simulation(scene, threads=2).simulation
    sim.advance(0.02)
    f = sim.fields()
    fluid = f["kind"] == 0
    a_max = np.sqrt((f["acceleration"][fluid] ** 2).sum(axis=1)).max()
    h = scene.smoothing_length
    assert sim.time_step_limit()["dt_force"] == pytest.approx(np.sqrt(h / a_max), rel=1e-12)
