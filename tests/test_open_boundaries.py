"""Open boundaries (thesis Sec. 6.1): mass balance, particle bookkeeping, buffer behaviour and
clear errors for bad input. The scenes are coarse channels that run in seconds."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sphlab import geometry
from sphlab.engine import FLUID, INFLOW, OUTFLOW, build_simulation
from sphlab.errors import SceneError
from sphlab.run import run
from sphlab.scene import Inlet, Outlet, Wall
from sphlab.scenes import open_channel


def _rates(ds, after: float) -> tuple[float, float]:
    """Steady mass flow rates (kg/s per m) in through the inlet and out through the outlet."""
    t = ds.time.values
    sel = t >= after
    m_in = ds.open_mass_in.sel(open_boundary="inlet").values[sel]
    m_out = ds.open_mass_out.sel(open_boundary="outlet").values[sel]
    # Slopes of the cumulative masses: particles cross a layer at a time, so a difference of two
    # samples would carry up to a layer's mass of jitter.
    return np.polyfit(t[sel], m_in, 1)[0], np.polyfit(t[sel], m_out, 1)[0]


@pytest.fixture(scope="module")
def stream():
    scene = open_channel(end_time=1.0)
    sim_scene = dataclasses.replace(scene)
    return scene, run(sim_scene, progress=False)


def test_uniform_stream_mass_flux_in_equals_out(stream):
    scene, ds = stream
    rho, u, height = 1000.0, 1.0, 0.2
    q_in, q_out = _rates(ds, 0.5)
    assert q_in == pytest.approx(rho * u * height, rel=0.01)  # the prescribed flux rho U H
    assert q_out == pytest.approx(q_in, rel=0.01)


def test_fluid_mass_is_initial_plus_in_minus_out(stream):
    _, ds = stream
    budget = ds.total_mass.values[0] + ds.open_mass_in.sum("open_boundary") - ds.open_mass_out.sum("open_boundary")
    np.testing.assert_allclose(ds.total_mass.values, budget.values, rtol=1e-12)


def test_every_particle_is_accounted_for(stream):
    _, ds = stream
    n0 = int(ds.particle_count.values[0])
    created = ds.open_created.sum("open_boundary").values
    deleted = ds.open_deleted.sum("open_boundary").values
    np.testing.assert_array_equal(ds.particle_count.values, n0 + created - deleted)
    # Each insertion turns one inflow particle into fluid; each deletion removes one fluid.
    assert int(created[-1]) > 100 and int(deleted[-1]) > 100
    np.testing.assert_array_equal(ds.fluid_count.values, ds.fluid_count.values[0] + created - deleted)


def test_ids_unique_and_views_fresh_after_count_changes():
    scene = open_channel(end_time=0.3)
    handle = build_simulation(scene, threads=2)
    sim = handle.simulation
    ids0 = set(sim.fields()["particle_id"].tolist())
    sim.advance(0.3)
    f = sim.fields()
    counters = sim.open_boundary_counters()
    assert len(f["position"]) == len(f["particle_id"]) == len(f["kind"])
    assert len(set(f["particle_id"].tolist())) == len(f["particle_id"])  # nothing duplicated
    created = sum(c["created"] for c in counters)
    deleted = sum(c["deleted"] for c in counters)
    assert len(f["particle_id"]) == len(ids0) + created - deleted
    # New particles carry new ids, above every initial one.
    new = set(f["particle_id"].tolist()) - ids0
    assert len(new) > 0 and min(new) > max(ids0)
    # Inflow particles stay in the buffer (breadth 4 dx = 0.08 m; at most one step past the
    # threshold), and no fluid is left more than a step beyond the outlet threshold.
    x = f["position"][:, 0]
    assert np.all(x[f["kind"] == INFLOW] > -0.08 - 1e-9) and np.all(x[f["kind"] == INFLOW] < 0.005)
    assert np.all(x[f["kind"] == FLUID] < 0.6 + 0.005)


def test_empty_channel_fills_at_the_inflow_speed():
    scene = open_channel(prefill=False, end_time=0.3)
    ds = run(scene, progress=False)
    # After t the fluid occupies U t H: count it in particles of dx^2.
    expected = 1.0 * ds.time.values * 0.2 / 0.02 ** 2
    assert np.all(np.abs(ds.fluid_count.values - expected) <= 0.2 / 0.02 + 1)  # within one column


def test_walled_channel_with_extrapolated_outlet_and_continuity_inlet():
    # The continuity-density inlet lets the channel's mass settle (-10 %) until t ~ 0.7 s: the
    # rate window runs to 1.5 s so that its tail does not bias the fit.
    scene = open_channel(walls=True, outlet_mode="extrapolate", inlet_density="continuity", end_time=1.5)
    handle_scene = dataclasses.replace(scene)
    ds = run(handle_scene, progress=False)
    q_in, q_out = _rates(ds, 0.5)
    assert q_out == pytest.approx(q_in, rel=0.01)
    # Dynamic-boundary walls meeting the buffers leave a few percent of local compression at the
    # corners; the stream itself stays within 0.3 %.
    assert ds.max_density_deviation.values.max() < 0.1
    sim = build_simulation(scene, threads=2).simulation
    sim.advance(0.2)
    f = sim.fields()
    out = f["kind"] == OUTFLOW
    assert out.sum() > 0  # fluid past the threshold stays in the buffer ...
    # ... moving with the velocity extrapolated from the interior: on average that of the fluid
    # within a kernel support upstream of the threshold (x = 0.6 m).
    x = f["position"][:, 0]
    upstream = (f["kind"] == FLUID) & (x > 0.6 - 0.06)
    assert f["velocity"][out, 0].mean() == pytest.approx(f["velocity"][upstream, 0].mean(), rel=0.05)
    assert np.all(f["velocity"][out, 0] > 0.0)


@pytest.mark.parametrize("mode", ["remove", "extrapolate"])
def test_walls_at_an_outlet_are_not_compressed(mode):
    # A wall particle whose kernel support reaches past the outlet's cut sees fluid arriving and
    # none leaving; by the continuity equation alone it compressed (here +9.6 % within a support
    # of the threshold with true outlets, +21 % with outflow particles the walls did not see,
    # and the rest of the wall +3-4 %). Those walls now take their density from the diffusion
    # towards the fluid (WallCut): 0.1 % and 0.01 %, the rest of the wall 0.4 %.
    length, dx = 0.6, 0.02
    scene = open_channel(walls=True, outlet_mode=mode, end_time=1.0)
    sim = build_simulation(scene, threads=2).simulation
    sim.advance(1.0)
    f = sim.fields()
    x, y, rho = f["position"][:, 0], f["position"][:, 1], f["density"]
    top = (f["kind"] == 1) & (np.abs(y + 0.5 * dx) < 0.25 * dx)  # the bottom wall's layer under the stream
    support = 3 * dx  # 2 h, h = 1.5 dx
    near = top & (x > length - support)
    interior = top & (x > 0.1) & (x < length - support)
    assert near.sum() >= 3
    assert np.abs(rho[near] - 1000.0).max() < 5.0, np.round(rho[near] - 1000.0, 1)
    assert np.abs(rho[interior] - 1000.0).max() < 20.0


def test_three_dimensional_stream_balances_mass():
    scene = open_channel(dx=0.02, length=0.3, height=0.18, dim=3, end_time=0.6)
    ds = run(scene, progress=False)
    q_in, q_out = _rates(ds, 0.2)
    assert q_in == pytest.approx(1000.0 * 0.18 ** 2, rel=0.01)
    assert q_out == pytest.approx(q_in, rel=0.01)


def test_inflow_profile_sets_buffer_velocities_and_flux():
    height = 0.2

    def parabola(points):
        z = points[:, 1]
        return 0.2 + 6.0 * z * (height - z) / height ** 2

    scene = open_channel(end_time=0.5)
    scene.open_boundaries[0] = dataclasses.replace(scene.open_boundaries[0], velocity=parabola)
    scene.fluids = []
    sim = build_simulation(scene, threads=2).simulation
    f = sim.fields()
    inflow = f["kind"] == INFLOW
    np.testing.assert_allclose(f["velocity"][inflow, 0], parabola(f["position"][inflow]))
    sim.advance(0.5)
    m_in = sim.open_boundary_counters()[0]["mass_in"]
    # Mean speed of the profile 0.2 + 1.0 = 1.2 m/s: rho u_mean H t within a column of particles.
    assert m_in == pytest.approx(1000.0 * 1.2 * height * 0.5, abs=1000.0 * 0.02 * height * 1.0 + 1.0)


def test_runs_are_deterministic():
    a = run(open_channel(end_time=0.2), threads=2, progress=False)
    b = run(open_channel(end_time=0.2), threads=2, progress=False)
    np.testing.assert_array_equal(a.total_mass.values, b.total_mass.values)
    np.testing.assert_array_equal(a.momentum.values, b.momentum.values)


def test_snapshots_pad_varying_particle_counts(tmp_path):
    from sphlab.io import export_snapshots_vtk, read_dataset, write_dataset

    scene = open_channel(prefill=False, end_time=0.2)
    scene.output.snapshot_times = [0.1, 0.2]
    ds = run(scene, progress=False)
    kinds = ds.kind.values
    assert (kinds[0] == -1).sum() > 0 and (kinds[1] == -1).sum() == 0  # fewer particles at t = 0.1
    path = tmp_path / "raw.nc"
    write_dataset(ds, path)
    back = read_dataset(path)
    np.testing.assert_array_equal(back.kind.values, kinds)
    files = [f for f in export_snapshots_vtk(back, tmp_path / "vtk") if f.suffix == ".vtk"]
    assert len(files) == 2
    assert files[0].stat().st_size < files[1].stat().st_size  # padding is not written


def test_resume_from_a_checkpoint_is_bitwise_identical(tmp_path, monkeypatch):
    """The particle count, new ids and the inlet/outlet counters survive a checkpoint."""
    import xarray as xr

    from sphlab import checkpoint

    def scene():
        s = open_channel(walls=True, outlet_mode="extrapolate", inlet_density="continuity", end_time=0.3)
        s.output.snapshot_times = [0.3]
        return s

    full = run(scene(), threads=2, progress=False, checkpoint_every=0.1, checkpoint_path=tmp_path / "a.nc")
    path = tmp_path / "b.nc"
    real_save = checkpoint.save

    def save_then_die(*args, **kwargs):  # a crash right after the first checkpoint
        real_save(*args, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(checkpoint, "save", save_then_die)
    with pytest.raises(KeyboardInterrupt):
        run(scene(), threads=2, progress=False, checkpoint_every=0.1, checkpoint_path=path)
    monkeypatch.setattr(checkpoint, "save", real_save)
    saved = checkpoint.load(path)
    assert saved.clock["open_boundaries"]["counters"][0][0] > 0  # particles were created before the save
    resumed = run(scene(), threads=2, progress=False, checkpoint_every=0.1, checkpoint_path=path, resume_from=path)
    keep = [v for v in full.data_vars if not v.startswith("time_")]
    for v in keep:
        np.testing.assert_array_equal(full[v].values, resumed[v].values, err_msg=v)
    assert int(full.particle_count.values[-1]) == int(resumed.particle_count.values[-1])


# --- bad input -------------------------------------------------------------------------------


def _with(scene, k, **changes):
    scene.open_boundaries[k] = dataclasses.replace(scene.open_boundaries[k], **changes)
    return scene


@pytest.mark.parametrize("make, match", [
    (lambda: _with(open_channel(), 0, breadth=0.04), "thinner than the kernel support"),
    (lambda: _with(open_channel(), 1, breadth=0.04), "thinner than the kernel support"),
    (lambda: _with(open_channel(), 0, velocity=-1.0), "must be positive"),
    (lambda: _with(open_channel(), 0, velocity=lambda p: -np.ones(len(p))), "must be positive"),
    (lambda: _with(open_channel(), 0, velocity=lambda p: np.ones(3)), "one speed per point"),
    (lambda: _with(open_channel(), 0, face="+q"), "face"),
    (lambda: _with(open_channel(), 0, breadth=0.07), "whole number of particle spacings"),
    (lambda: _with(open_channel(), 1, position=0.7), "sticks out of the domain"),
    (lambda: _with(open_channel(), 1, position=0.01, face="-x"), "overlaps"),
    (lambda: _with(open_channel(), 0, position=0.1), "inside the buffer"),
    (lambda: _with(open_channel(), 0, density_mode="ghost"), "density_mode"),
    (lambda: _with(open_channel(), 1, mode="absorb"), "mode"),
])
def test_bad_open_boundaries_are_refused(make, match):
    with pytest.raises(SceneError, match=match):
        make().validate()


def test_inlet_overlapping_a_wall_is_refused():
    scene = open_channel()
    scene.walls = [Wall(np.array([[-0.03, 0.1]]))]
    with pytest.raises(SceneError, match="overlaps a wall"):
        scene.validate()


def test_outlet_without_a_fluid_path_is_refused():
    scene = open_channel(walls=True)
    # A solid plug across the whole channel between inlet and outlet.
    plug = geometry.box((0.3, 0.0), (0.38, 0.2), 0.02)
    scene.fluids[0].points = scene.fluids[0].points[scene.fluids[0].points[:, 0] < 0.28]
    scene.walls.append(Wall(plug))
    with pytest.raises(SceneError, match="no fluid path"):
        scene.validate()
    scene.walls[-1] = Wall(plug[plug[:, 1] < 0.1])  # half a plug: the flow can pass over it
    scene.validate()


def test_engine_refuses_a_thin_buffer_directly():
    from sphlab import _engine

    sim = build_simulation(open_channel(), threads=1).simulation
    zone = _engine.OpenBoundaryZone2D()
    zone.name, zone.axis, zone.outward, zone.threshold, zone.breadth = "thin", 0, 1, 0.3, 0.01
    zone.lower, zone.upper = np.array([0.0, 0.0]), np.array([0.0, 0.2])
    with pytest.raises(ValueError, match="breadth"):
        sim.add_open_boundary(zone)


def test_outlet_kinds_are_named_in_snapshots():
    scene = open_channel(end_time=0.1)
    scene.output.snapshot_times = [0.1]
    ds = run(scene, progress=False)
    assert "inflow" in ds.kind.attrs["long_name"] and "outflow" in ds.kind.attrs["long_name"]
    assert isinstance(scene.open_boundaries[0], Inlet) and isinstance(scene.open_boundaries[1], Outlet)


def test_tabulated_inflow_profile():
    from sphlab.scene import TabulatedProfile

    profile = TabulatedProfile(axis=1, positions=[0.0, 0.2], speeds=[0.5, 1.5])
    scene = _with(open_channel(), 0, velocity=profile)
    f = build_simulation(scene, threads=1).simulation.fields()
    inflow = f["kind"] == INFLOW
    np.testing.assert_allclose(f["velocity"][inflow, 0], 0.5 + 5.0 * f["position"][inflow, 1])
    with pytest.raises(SceneError, match="increasing"):
        _with(open_channel(), 0, velocity=TabulatedProfile(1, [0.2, 0.0], [1.0, 1.0])).validate()


def test_outlet_extrapolating_pressure_too_keeps_a_uniform_stream():
    # In the periodic stream the interior pressure is uniform, so extrapolating it is exact.
    scene = _with(open_channel(outlet_mode="extrapolate", end_time=0.5), 1, pressure=None)
    ds = run(scene, progress=False)
    q_in, q_out = _rates(ds, 0.25)
    assert q_out == pytest.approx(q_in, rel=0.01)
    assert ds.max_density_deviation.values.max() < 1e-3
