"""Figures of the jet study (thesis Figs. 6.4-6.8 in 2-D, 6.21-6.25 in 3-D). Drawing only:
every number comes from the derived dataset."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from sphlab.plotting import plt
from sphlab.plotting import save


def _field(ax, ds: xr.Dataset, var: str, x: str, z: str, label: str, vmin=None, vmax=None, cmap="viridis"):
    da = ds[var]
    mesh = ax.pcolormesh(ds[x].values, ds[z].values, da.transpose(z, x).values, shading="nearest",
                         vmin=vmin, vmax=vmax, cmap=cmap)
    ax.set_aspect("equal")
    plt.colorbar(mesh, ax=ax, label=label, shrink=0.8)
    return mesh


def _cp_profile(ax, x, cp, label, style="o", **kw):
    ax.plot(x, cp, style, ms=3, mfc="none", label=label, **kw)


def draw_case(ds: xr.Dataset, outdir: Path) -> list[Path]:
    """One case: Cp along the plate with the theory, the Cp and speed fields, snapshots."""
    if "cp_map" in ds:
        return _draw_square(ds, outdir)
    paths = []
    fig, ax = plt.subplots(figsize=(6, 4))
    x = ds["x_over_d"].values
    ax.plot(x, ds["cp_theory"], "-k", label="free-streamline theory (Taylor 1966)")
    _cp_profile(ax, x, ds["cp_probe"], "sphlab, probes 1 dx above the plate")
    _cp_profile(ax, x, ds["cp_wall"], "sphlab, top layer of plate particles", style="x")
    ax.set_xlabel("x / d")
    ax.set_ylabel(r"$C_p = 2P/\rho U^2$")
    ax.set_xlim(-3, 3)
    ax.legend(fontsize=8)
    ax.set_title(f"steady mean over T = {float(ds['steady_start_T']):.1f}-{float(ds['steady_end_T']):.1f}")
    paths += save(fig, outdir, "fig6_8_cp_plate")
    paths += _fields(ds, outdir)
    return paths


def _fields(ds: xr.Dataset, outdir: Path) -> list[Path]:
    fig, ax = plt.subplots(figsize=(7, 3.5))
    _field(ax, ds, "cp_field", "field_x", "field_z", r"$C_p$", vmin=0.0, vmax=1.0, cmap="jet")
    ax.set_xlabel("x / d")
    ax.set_ylabel("z / d")
    return save(fig, outdir, "fig6_5_cp_field") + _speed_snapshots(ds, outdir, "T = t U/d")


def _speed_snapshots(ds: xr.Dataset, outdir: Path, label: str) -> list[Path]:
    """Fig. 6.4: |u|/U at the stored snapshot times, two panels per row."""
    snaps = ds["speed_snapshots"]
    n = snaps.sizes["snapshot_T"]
    fig, axes = plt.subplots(int(np.ceil(n / 2)), 2, figsize=(9, 2.2 * np.ceil(n / 2)), squeeze=False)
    for k, ax in enumerate(axes.ravel()):
        if k >= n:
            ax.axis("off")
            continue
        _field(ax, ds.isel(snapshot_T=k), "speed_snapshots", "field_x", "field_z", r"$|u|/U$", 0.0, 1.2, "jet")
        ax.set_title(f"{label} = {float(snaps['snapshot_T'][k]):.1f}", fontsize=9)
    return save(fig, outdir, "fig6_4_speed_snapshots")


def draw_sweep(ds: xr.Dataset, outdir: Path) -> list[Path]:
    """All speeds: Cp along the plate (Fig. 6.8 with the collapse), Cp fields (Figs. 6.5-6.7),
    the velocity snapshots of the slowest jet (Fig. 6.4)."""
    paths = []
    done = [U for U in ds["speed"].values if str(ds["status"].sel(speed=U).values) == "done"]
    if not done:
        return paths
    fig, ax = plt.subplots(figsize=(6, 4))
    x = ds["x_over_d"].values
    ax.plot(x, ds["cp_theory"].sel(speed=done[0]), "-k", label="free-streamline theory (Taylor 1966)")
    for U, style in zip(done, ("o", "s", "^", "d")):
        _cp_profile(ax, x, ds["cp_probe"].sel(speed=U), f"U = {U:g} m/s", style=style)
    ax.set_xlabel("x / d")
    ax.set_ylabel(r"$C_p = 2P/\rho U^2$")
    ax.set_xlim(-3, 3)
    ax.legend(fontsize=8)
    paths += save(fig, outdir, "fig6_8_cp_plate")
    for k, U in enumerate(done):
        fig, ax = plt.subplots(figsize=(7, 3.5))
        _field(ax, ds.sel(speed=U), "cp_field", "field_x", "field_z", r"$C_p$", 0.0, 1.0, "jet")
        ax.set_title(f"U = {U:g} m/s")
        ax.set_xlabel("x / d")
        ax.set_ylabel("z / d")
        paths += save(fig, outdir, f"fig6_{5 + k}_cp_field_U{U:g}")
    paths += _speed_snapshots(ds.sel(speed=done[0]), outdir, f"U = {done[0]:g} m/s, T")
    return paths


def _draw_square(ds: xr.Dataset, outdir: Path) -> list[Path]:
    paths = []
    case = ds.attrs.get("case", "")
    fig, ax = plt.subplots(figsize=(5, 4.2))
    _field(ax, ds, "cp_map", "map_x", "map_s", r"$C_p$", 0.0, 1.0, "jet")
    ax.set_xlabel("x / d")
    ax.set_ylabel("s / d (along the plate)")
    ax.set_title(f"{case}: Cp on the plate")
    paths += save(fig, outdir, "fig6_21_cp_plate")
    fig, ax = plt.subplots(figsize=(7, 4))
    _field(ax, ds, "speed_plane", "plane_h", "plane_z", r"$|u|/U$", 0.0, 1.2, "jet")
    ax.set_xlabel(f"{ds['plane_h'].attrs.get('long_name', '')}")
    ax.set_ylabel("z / d")
    paths += save(fig, outdir, "fig6_22_speed_plane" if case == "square-flat" else "fig6_24_speed_yz")
    if "cp_plane" in ds:
        fig, ax = plt.subplots(figsize=(7, 4))
        _field(ax, ds, "cp_plane", "plane_h", "plane_z", r"$C_p$", 0.0, 1.0, "jet")
        ax.set_xlabel(f"{ds['plane_h'].attrs.get('long_name', '')}")
        ax.set_ylabel("z / d")
        paths += save(fig, outdir, "fig6_25_cp_yz")
    if "film_thickness" in ds:
        fig, ax = plt.subplots(figsize=(6, 3.5))
        ax.plot(ds["film_x"], ds["film_thickness"], "o-", ms=3, label="sphlab, square jet")
        ax.set_xlabel("x / d")
        ax.set_ylabel("film thickness / d")
        ax.legend(fontsize=8)
        paths += save(fig, outdir, "fig6_23_film_thickness")
    return paths
