"""Analysis and comparison of the 3-D square jet (thesis Sec. 6.3.1): Cp on the plate, the
velocity (and for the inclined plate, pressure) on a centre plane, the film thickness along the
XZ centre plane and the split of the mass flux between the two sides of the slope."""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import xarray as xr

from sphlab import analysis
from sphlab.compare import Metric, comparison_dataset

RHO = 1000.0
TOLERANCE_3D = {"force_ratio": 0.05, "mass_balance": 0.01, "flux_split_down": 0.05, "cp_peak": 0.1}


def _frame(p: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, float]:
    angle = math.radians(float(p.get("plate_angle_deg", 0.0)))
    s_hat = np.array([0.0, math.cos(angle), math.sin(angle)])
    n_hat = np.array([0.0, -math.sin(angle), math.cos(angle)])
    return s_hat, n_hat, angle


def analyse_square(raw: xr.Dataset, p: dict[str, Any]) -> xr.Dataset:
    with warnings.catch_warnings():  # grid cells and probes the fluid never reached stay NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        return _analyse_square(raw, p)


def _analyse_square(raw: xr.Dataset, p: dict[str, Any]) -> xr.Dataset:
    from sphlab.studies.jet import _snapshots_in, _steady, boundary_rates

    d, U, dx = float(p["jet_width"]), float(p["speed"]), float(p["particle_spacing"])
    ts, q = d / U, 0.5 * RHO * U * U
    s_hat, n_hat, angle = _frame(p)
    T_force, force, start, end, steady = _steady(raw, p, n_hat)
    attrs = lambda ln: {"units": "1", "long_name": ln}  # noqa: E731
    ng = int(p["probe_grid_points"])
    Tp = raw["plate_time"].values / ts
    w = Tp >= start
    cp = np.nanmean(raw["plate_pressure"].values[w], axis=0) / q
    wet = np.nanmean(raw["plate_kernel_sum"].values[w], axis=0)
    cp = np.where(wet >= 0.3, cp, np.nan).reshape(ng, ng)  # [s, x]
    g = (np.arange(ng) - (ng - 1) / 2) * dx / d
    ds = xr.Dataset(coords={"map_x": ("map_x", g, attrs("x/d on the plate")),
                            "map_s": ("map_s", g, attrs("s/d along the plate (up the slope)"))})
    ds["cp_map"] = (("map_s", "map_x"), cp, attrs("Cp = 2P/(rho U^2) one dx above the plate, steady mean"))
    ds["cp_peak"] = ((), float(np.nanmax(cp)), attrs("peak Cp on the plate"))
    sel = (T_force >= start) & (T_force <= end)
    ds["force_ratio"] = ((), float(np.mean(force[sel])),
                         attrs("normal plate force / normal jet momentum flux rho U^2 d^2 cos(angle)"))
    ds["steady_start_T"] = ((), start, attrs("start of the steady window, T = t U/d"))
    ds["steady_end_T"] = ((), end, attrs("end of the steady window, T = t U/d"))
    ds["steady_found"] = ((), int(steady), attrs("1 if every 1-T block of the window is within 2 % (force) and "
                                                 "1 % (fluid mass) of its mean"))
    rates = boundary_rates(raw, ts, start)
    inflow = rates.pop("nozzle")
    down = sum(v for k, v in rates.items() if k == "minus_y" or k.endswith("_down"))
    up = sum(v for k, v in rates.items() if k == "plus_y" or k.endswith("_up"))
    ds["mass_balance"] = ((), float((down + up) / inflow), attrs("outflow / inflow mass rate over the window"))
    # NaN while no film has reached the outlets yet (a run shorter than the jet's fall and spread).
    split = down / (down + up) if down + up > 0 else math.nan
    ds["flux_split_down"] = ((), float(split), attrs("share of the outflow on the y < 0 (down-slope) side"))
    ds["spacing_over_d"] = ((), dx / d, attrs("particle spacing / d"))

    snaps = _snapshots_in(raw, ts, start)
    inclined = angle > 0
    # Centre plane: XZ (y = 0) for the flat plate, YZ (x = 0) for the inclined one.
    across, along = (0, 1) if inclined else (1, 0)
    P = float(p["plate_half_length_3d_d"]) * d
    H = float(p["nozzle_distance"])
    zlo = -P * math.sin(angle)
    lo, hi, cell = np.array([-P, zlo]), np.array([P, H]), 2 * dx
    speed, cpp = [], []
    for k in snaps:
        fluid = raw["kind"].values[k] == 0
        pos = raw["position"].values[k][fluid]
        near = np.abs(pos[:, across]) < dx
        pts = pos[near][:, [along, 2]]
        centres, sp = analysis.bin_to_grid(pts, np.linalg.norm(raw["velocity"].values[k][fluid][near], axis=1) / U,
                                           lo, hi, cell)
        speed.append(sp)
        cpp.append(analysis.bin_to_grid(pts, raw["pressure"].values[k][fluid][near] / q, lo, hi, cell)[1])
    name = "y/d (x = 0 plane)" if inclined else "x/d (y = 0 plane)"
    ds = ds.assign_coords(plane_h=("plane_h", centres[0] / d, attrs(name)),
                          plane_z=("plane_z", centres[1] / d, attrs("z/d")))
    ds["speed_plane"] = (("plane_h", "plane_z"), np.nanmean(speed, axis=0), attrs("|u|/U on the centre plane, steady mean"))
    if inclined:
        ds["cp_plane"] = (("plane_h", "plane_z"), np.nanmean(cpp, axis=0), attrs("Cp on the YZ centre plane, steady mean"))
    else:
        xs = np.arange(0.0, P, dx)
        thick = []
        for k in snaps:
            fluid = raw["kind"].values[k] == 0
            pos = raw["position"].values[k][fluid]
            c = pos[np.abs(pos[:, 1]) < dx]
            top = np.full(len(xs), np.nan)
            b = np.floor(c[:, 0] / dx).astype(int)
            ok = (b >= 0) & (b < len(xs))
            for i in np.unique(b[ok]):
                top[i] = c[ok][b[ok] == i, 2].max() + 0.5 * dx
            thick.append(top)
        ds = ds.assign_coords(film_x=("film_x", (xs + 0.5 * dx) / d, attrs("x/d along the XZ centre plane")))
        ds["film_thickness"] = ("film_x", np.nanmean(thick, axis=0) / d,
                                attrs("film thickness / d on the XZ centre plane, steady mean"))
    ds.attrs.update(raw.attrs)
    ds.attrs["case"] = p["case"]
    return ds


def compare_square(derived: xr.Dataset, p: dict[str, Any]) -> xr.Dataset:
    _, _, angle = _frame(p)
    theta = math.pi / 2 - angle  # angle between the jet and the plate
    share = analysis.oblique_jet_flux_split(theta)
    down_theory = max(share)  # the larger share goes down the slope, where the jet's tangential component points
    res = float(derived["spacing_over_d"])
    v = lambda name: float(derived[name].values)  # noqa: E731
    metrics = [
        Metric("force_ratio", v("force_ratio"), 1.0, TOLERANCE_3D["force_ratio"], 0.01,
               "momentum balance normal to the plate", description="normal plate force / normal momentum flux"),
        Metric("mass_balance", v("mass_balance"), 1.0, TOLERANCE_3D["mass_balance"], 0.002, "mass conservation",
               description="outlet / inlet mass rate in the steady window"),
        Metric("flux_split_down", v("flux_split_down"), down_theory, TOLERANCE_3D["flux_split_down"], 0.02,
               "2-D oblique free-streamline jet, (1 + cos theta)/2 (approximate: the jet is square)",
               description="share of the mass flux leaving down the slope (y < 0)"),
        Metric("cp_peak", v("cp_peak"), 1.0, TOLERANCE_3D["cp_peak"], 0.5 * res, "stagnation: P = rho U^2/2",
               description="peak Cp on the plate (normal impact only)" if angle == 0 else
               "peak Cp on the plate; below 1 for an oblique jet"),
    ]
    if angle > 0:
        metrics = [m for m in metrics if m.name != "cp_peak"]
    return comparison_dataset(metrics)
