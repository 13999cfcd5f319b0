"""Canonical small scenes shared by the tests, benchmarks and stress suite: a still tank and
the Taylor-Green vortex (coarse by default, each runs in seconds)."""

from __future__ import annotations

import math

import numpy as np

from sphlab import geometry
from sphlab.scene import (Domain, Fluid, Inlet, LaminarViscosity, Outlet, Output, Physics, Scene, Shifting, SoundSpeed,
                          Wall)

G = 9.81


def hydrostatic_tank(dx: float = 0.02, depth: float = 0.5, width: float = 0.5, end_time: float = 1.5,
                     sound_coefficient: float = 10.0, **physics) -> Scene:
    """Still water of ``depth`` in an open tank, initialised hydrostatically."""
    h = 1.5 * dx
    layers = geometry.wall_layers(dx, h)
    pad = (layers + 1) * dx
    return Scene(
        name="hydrostatic", particle_spacing=dx,
        domain=Domain((-pad, -pad), (width + pad, depth + 0.2 + pad)),
        physics=Physics(sound_speed=SoundSpeed(math.sqrt(G * depth), sound_coefficient), **physics),
        end_time=end_time,
        fluids=[Fluid(geometry.box((0, 0), (width, depth), dx))],
        walls=[Wall(geometry.tank_walls((0, 0), (width, depth + 0.2), dx, layers))],
        hydrostatic_surface=depth,
        output=Output(diagnostics_interval=0.01),
    )


def taylor_green(nx: int, end_time: float = 0.5, reynolds: float = 100.0, shifting: float = 10.0) -> Scene:
    """Taylor-Green vortex in the periodic unit box, U = 1, laminar viscosity nu = 1/Re."""
    dx = 1.0 / nx
    pts = geometry.box((0, 0), (1, 1), dx)
    x, z = pts[:, 0], pts[:, 1]
    u = np.column_stack([-np.cos(2 * np.pi * x) * np.sin(2 * np.pi * z), np.sin(2 * np.pi * x) * np.cos(2 * np.pi * z)])
    p = -1000.0 / 4 * (np.cos(4 * np.pi * x) + np.cos(4 * np.pi * z))
    return Scene(
        name="taylor_green", particle_spacing=dx, domain=Domain((0, 0), (1, 1), (True, True)),
        physics=Physics(sound_speed=SoundSpeed(1.0, 10.0), gravity=(0.0, 0.0),
                        viscosity=LaminarViscosity(1.0 / reynolds), density_diffusion=0.1,
                        shifting=Shifting(coefficient=shifting)),
        end_time=end_time, fluids=[Fluid(pts, velocity=u, pressure=p)],
        output=Output(diagnostics_interval=0.01, snapshot_times=[end_time]),
    )


def taylor_green_3d(nx: int, end_time: float = 0.5, reynolds: float = 100.0, shifting: float = 10.0) -> Scene:
    """The 3-D Taylor-Green vortex in the periodic unit cube (k = 2 pi, U = 1, nu = 1/Re):
    u = U sin kx cos ky cos kz, v = -U cos kx sin ky cos kz, w = 0, p = rho U^2 / 16 (cos 2kx +
    cos 2ky)(cos 2kz + 2) (Brachet et al. 1983). Every mode has |k|^2 = 3 k^2, so the kinetic
    energy first decays as exp(-6 k^2 nu t), before the nonlinear transfer to smaller scales. The
    physics of :func:`taylor_green`; no walls, so its make-up is the same at every resolution."""
    dx = 1.0 / nx
    pts = geometry.box((0, 0, 0), (1, 1, 1), dx)
    k = 2 * np.pi
    x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
    u = np.column_stack([np.sin(k * x) * np.cos(k * y) * np.cos(k * z), -np.cos(k * x) * np.sin(k * y) * np.cos(k * z),
                         np.zeros(len(pts))])
    p = 1000.0 / 16 * (np.cos(2 * k * x) + np.cos(2 * k * y)) * (np.cos(2 * k * z) + 2)
    return Scene(
        name="taylor_green_3d", particle_spacing=dx, domain=Domain((0, 0, 0), (1, 1, 1), (True, True, True)),
        physics=Physics(sound_speed=SoundSpeed(1.0, 10.0), gravity=(0.0, 0.0, 0.0),
                        viscosity=LaminarViscosity(1.0 / reynolds), density_diffusion=0.1,
                        shifting=Shifting(coefficient=shifting)),
        end_time=end_time, fluids=[Fluid(pts, velocity=u, pressure=p)],
        output=Output(diagnostics_interval=0.01, snapshot_times=[end_time]),
    )


def open_channel(dx: float = 0.02, length: float = 0.6, height: float = 0.2, speed: float = 1.0,
                 end_time: float = 1.0, walls: bool = False, outlet_mode: str = "remove",
                 inlet_density: str = "prescribed", prefill: bool = True, dim: int = 2) -> Scene:
    """Uniform flow at ``speed`` through a channel with an inlet at x = 0 and an outlet at
    x = length, no gravity. Without ``walls`` the cross-stream axes are periodic (an exactly
    uniform stream); with them the channel has dynamic-boundary walls top and bottom (2-D only)."""
    h = 1.5 * dx
    layers = geometry.wall_layers(dx, h)
    breadth = geometry.buffer_breadth(dx, h)
    pad = layers * dx if walls else 0.0
    lower = (-breadth,) + (0.0,) * (dim - 2) + (-pad,)
    upper = (length + breadth,) + (height,) * (dim - 2) + (height + pad,)
    across = ((0.0,) * (dim - 1), (height,) * (dim - 1))
    fluid = geometry.box((0.0,) * dim, (length,) + (height,) * (dim - 1), dx) if prefill else np.zeros((0, dim))
    wall_list = []
    if walls:
        if dim != 2:
            raise ValueError("open_channel: walls are available in 2-D only")
        bottom = geometry.box((-breadth, -pad), (length + breadth, 0.0), dx)
        wall_list = [Wall(np.concatenate([bottom, bottom + [0.0, height + pad]]))]
    g = (0.0,) * dim
    return Scene(
        name="open_channel", particle_spacing=dx,
        domain=Domain(lower, upper, None if walls else (False,) + (True,) * (dim - 1)),
        physics=Physics(sound_speed=SoundSpeed(speed), gravity=g), end_time=end_time,
        fluids=[Fluid(fluid, velocity=(speed,) + (0.0,) * (dim - 1))] if len(fluid) else [],
        walls=wall_list,
        open_boundaries=[Inlet("inlet", "-x", 0.0, *across, velocity=speed, density_mode=inlet_density),
                         Outlet("outlet", "+x", length, *across, mode=outlet_mode)],
        output=Output(diagnostics_interval=end_time / 100),
    )
