"""Particle and probe generators."""

import numpy as np
import pytest

from sphlab import geometry


def test_box_is_a_lattice_filling_the_box():
    pts = geometry.box((0, 0), (1.0, 0.5), 0.1)
    assert pts.shape == (50, 2)
    assert pts.min(axis=0) == pytest.approx([0.05, 0.05]) and pts.max(axis=0) == pytest.approx([0.95, 0.45])


def test_tank_walls_cover_the_kernel_support():
    dx, h = 0.01, 0.015
    layers = geometry.wall_layers(dx, h)
    assert layers * dx >= 2 * h
    walls = geometry.tank_walls((0, 0), (0.2, 0.1), dx, layers, open_top=True)
    assert walls[:, 1].min() == pytest.approx(-(layers - 0.5) * dx)
    assert walls[:, 1].max() < 0.1  # open top
    assert not np.any((walls[:, 0] > 0) & (walls[:, 0] < 0.2) & (walls[:, 1] > 0))  # nothing inside


def test_line_and_plane_probe_points():
    line = geometry.line((0, 0), (1, 2), 5)
    np.testing.assert_allclose(line[2], [0.5, 1.0])
    plane = geometry.plane((0, 0, 0), (1, 0, 0), (0, 0, 2), (3, 2))
    assert plane.shape == (6, 3)
    np.testing.assert_allclose(plane[-1], [1, 0, 2])


def test_ring_and_remove_near():
    ring = geometry.ring((0, 0), 0.1, 0.01, layers=3)
    r = np.linalg.norm(ring, axis=1)
    assert r.max() == pytest.approx(0.095) and r.min() == pytest.approx(0.075)
    fluid = geometry.box((-0.2, -0.2), (0.2, 0.2), 0.01)
    carved = geometry.remove_inside_circle(fluid, (0, 0), 0.1)
    assert np.linalg.norm(carved, axis=1).min() >= 0.1
    assert len(geometry.remove_near(fluid, ring, 0.005)) < len(fluid)
