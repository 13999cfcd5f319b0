"""The thread governor of adapt_threads runs (engine/include/sphlab/core/thread_governor.hpp): its
decisions from given run-queue waits, exactly, and an adaptive run's results against a fixed one."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from sphlab import _engine
from sphlab.engine import build_simulation
from sphlab.scenes import hydrostatic_tank

WINDOW = 0.05


def settings(**kw) -> _engine.ThreadGovernorSettings:
    s = _engine.ThreadGovernorSettings()
    for k, v in {"window": WINDOW, "contended_fraction": 0.2, "first_probe": 0.5, "longest_probe": 2.0, **kw}.items():
        setattr(s, k, v)
    return s


def governor(max_threads: int = 2) -> _engine.ThreadGovernor:
    g = _engine.ThreadGovernor(max_threads, settings())
    g.observe(0.0, [0.0] * max_threads)  # the first observation only starts a window
    return g


def test_an_uncontended_team_keeps_its_threads():
    g = governor()
    for k in range(1, 50):
        assert g.observe(k * WINDOW, [0.001 * k, 0.0]) == 2  # 2 % of each window in a run queue
    assert (g.reductions, g.probes) == (0, 0)


def test_a_thread_waiting_for_its_core_cuts_the_team_and_probes_back_with_backoff():
    g = governor()
    t, waits = 0.0, [0.0, 0.0]

    def window(contended: bool) -> int:
        nonlocal t
        t += WINDOW
        if contended:
            waits[1] += 0.5 * WINDOW  # half the window in the run queue: another process on its core
        before = g.threads
        after = g.observe(t, waits[:before])
        if after != before:
            g.start_window(t, waits[:after])  # what the engine does after changing the count
        return after

    def clean_windows_until_the_probe() -> float:
        start = t
        while window(False) == 1:
            pass
        return t - start

    assert window(True) == 2  # one contended window may be a burst
    assert window(False) == 2 and window(True) == 2  # not in a row
    assert window(True) == 1 and g.reductions == 1  # two in a row: a process that stays
    assert clean_windows_until_the_probe() == pytest.approx(0.5, abs=WINDOW + 1e-9) and g.probes == 1
    assert window(True) == 2 and window(True) == 1 and g.reductions == 2  # the probe met the contention again
    assert clean_windows_until_the_probe() == pytest.approx(1.0, abs=WINDOW + 1e-9)  # twice as long
    for _ in range(40):
        assert window(False) == 2  # the probe window was clean: the full team stays
    assert window(True) == 2 and window(True) == 1
    assert clean_windows_until_the_probe() == pytest.approx(0.5, abs=WINDOW + 1e-9)  # the backoff starts again


def test_the_probe_interval_stops_doubling_at_the_longest():
    g = governor()
    t = 0.0
    for expected_wait in (0.5, 1.0, 2.0, 2.0):  # longest_probe = 2 s
        for expected in (2, 1):  # thread 1 waited through two windows in a row
            t += WINDOW
            assert g.observe(t, [0.0, t]) == expected
        g.start_window(t, [0.0])
        cut_at = t
        while g.threads == 1:
            t += WINDOW
            g.observe(t, [0.0])
        assert t - cut_at == pytest.approx(expected_wait, abs=WINDOW + 1e-9)
        g.start_window(t, [0.0, t])


def test_one_thread_per_contended_core():
    g = governor(4)
    assert g.observe(WINDOW, [0.0, 0.03, 0.0, 0.04]) == 4
    assert g.observe(2 * WINDOW, [0.0, 0.06, 0.0, 0.08]) == 2
    assert g.observe(3 * WINDOW, [0.0, 0.09]) == 2  # the sizes differ (no start_window after the cut): rebase only
    assert g.reductions == 1


def test_unreported_or_mismatched_windows_decide_nothing_and_long_ones_do():
    g = governor()
    assert g.observe(30 * WINDOW, [0.0, 0.0]) == 2  # a window of 30 nominal lengths (slow steps) is one window
    assert g.observe(60 * WINDOW, [0.0, 1.0]) == 2  # contended: the first of two
    assert g.observe(60 * WINDOW + WINDOW, [0.0, -1.0]) == 2  # a thread's wait unreported: no decision
    assert g.observe(60 * WINDOW + 2 * WINDOW, [0.0, 1.0]) == 2  # nor compared with an unreported one
    assert g.observe(60 * WINDOW + 3 * WINDOW, [0.0]) == 2  # the team's size does not match the last window's
    assert g.observe(60 * WINDOW + 4 * WINDOW, [0.0, 1.0]) == 2
    assert g.reductions == 0  # the contended window before the gaps does not count towards a cut
    assert g.observe(60 * WINDOW + 5 * WINDOW, [0.0, 1.05]) == 2
    assert g.observe(60 * WINDOW + 6 * WINDOW, [0.0, 1.10]) == 1  # two comparable contended windows


def test_a_new_window_forgets_the_streak():
    g = governor()
    assert g.observe(WINDOW, [0.0, 0.05]) == 2
    g.start_window(WINDOW, [0.0, 0.05])  # the caller was away
    assert g.observe(2 * WINDOW, [0.0, 0.10]) == 2  # one in a row again
    assert g.observe(3 * WINDOW, [0.0, 0.15]) == 1


def test_governor_arguments_are_checked():
    with pytest.raises(ValueError, match="max_threads"):
        _engine.ThreadGovernor(0)
    with pytest.raises(ValueError, match="longest_probe"):
        _engine.ThreadGovernor(2, settings(first_probe=1.0, longest_probe=0.5))
    with pytest.raises(ValueError, match="window"):
        _engine.ThreadGovernor(2, settings(window=0.0))
    with pytest.raises(ValueError, match="confirm_windows"):
        _engine.ThreadGovernor(2, settings(confirm_windows=0))


def test_the_kernel_reports_this_threads_run_queue_wait():
    if not _engine.kernel_reports_run_queue_waits():
        pytest.skip("no run-queue times on this kernel: adapt_threads keeps the count fixed")
    assert 0.0 <= _engine.thread_run_queue_wait() < 1e6


def test_a_run_whose_count_changes_every_few_steps_matches_a_fixed_one_bitwise():
    """With every window counted as contended (contended_fraction <= 0) and short windows, the
    team is cut and tried again many times in the run; it ends in the fixed run's state."""
    if not _engine.kernel_reports_run_queue_waits():
        pytest.skip("no run-queue times on this kernel: adapt_threads keeps the count fixed")
    scene = hydrostatic_tank(dx=0.02, end_time=0.05, sound_coefficient=20.0)
    fixed = build_simulation(scene, 2, adapt_threads=False).simulation
    forced = build_simulation(scene, 2, governor_settings=settings(
        window=1e-5, contended_fraction=0.0, first_probe=1e-4, longest_probe=1e-4, confirm_windows=1)).simulation
    for sim in (fixed, forced):
        sim.advance(0.05)
    counts = forced.thread_counts()
    assert counts["reductions"] >= 3 and counts["probes"] >= 3, counts
    assert 0 < counts["reduced_thread_steps"] < forced.step
    for name in ("position", "velocity", "density", "pressure"):
        assert np.array_equal(fixed.fields()[name], forced.fields()[name]), name


def test_advance_leaves_the_callers_thread_count_alone():
    from sphlab import _engine as e

    if not e.kernel_reports_run_queue_waits():
        pytest.skip("no run-queue times on this kernel")
    scene = hydrostatic_tank(dx=0.04, end_time=0.01, sound_coefficient=20.0)
    sim = build_simulation(scene, 2, governor_settings=settings(window=1e-5, contended_fraction=0.0,
                                                                confirm_windows=1, first_probe=10.0,
                                                                longest_probe=10.0)).simulation
    before = e.omp_max_threads()
    sim.advance(0.01)
    assert sim.thread_counts()["threads"] == 1  # cut, and no probe within the run
    assert e.omp_max_threads() == before


def test_an_adaptive_run_matches_a_fixed_one_bitwise():
    """The thread count never changes a result (tests/test_determinism.py), so a run that may
    change it mid-run ends in the fixed run's state; one thread has nothing to adapt."""
    scene = hydrostatic_tank(dx=0.02, end_time=0.05, sound_coefficient=20.0)
    fixed = build_simulation(scene, 2, adapt_threads=False).simulation
    adaptive = build_simulation(scene, 2).simulation  # adaptive by default
    for sim in (fixed, adaptive):
        sim.advance(0.05)
    counts = adaptive.thread_counts()
    assert counts["adaptive"] == _engine.kernel_reports_run_queue_waits()
    assert counts["max_threads"] == 2 and counts["threads"] in (1, 2)
    assert 0 <= counts["reduced_thread_steps"] <= adaptive.step
    assert fixed.thread_counts()["adaptive"] is False
    for name in ("position", "velocity", "density"):
        assert np.array_equal(fixed.fields()[name], adaptive.fields()[name]), name
    assert build_simulation(scene, 1).simulation.thread_counts()["adaptive"] is False


def test_runs_adapt_by_default_and_record_it(tmp_path):
    """run() governs its threads unless told not to (the CLI's --fixed-threads); the Dataset says
    which, and how often the count was cut."""
    from sphlab import cli
    from sphlab.run import run

    scene = hydrostatic_tank(dx=0.04, end_time=0.01, sound_coefficient=20.0)
    reported = _engine.kernel_reports_run_queue_waits()
    governed = run(scene, threads=2, progress=False)
    fixed = run(scene, threads=2, progress=False, adapt_threads=False)
    assert governed.attrs["adapt_threads"] == int(reported) and fixed.attrs["adapt_threads"] == 0
    assert fixed.attrs["thread_reductions"] == fixed.attrs["reduced_thread_steps"] == 0
    assert 0 <= governed.attrs["reduced_thread_steps"] <= governed.attrs["steps"]
    for name, var in fixed.data_vars.items():
        assert np.array_equal(governed[name].values, var.values, equal_nan=True), name
    parser = argparse.ArgumentParser()
    cli._run_options(parser)
    assert parser.parse_args(["dambreak", "--fixed-threads"]).fixed_threads is True
    assert parser.parse_args(["dambreak"]).fixed_threads is False
