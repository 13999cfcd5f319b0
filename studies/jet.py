"""Liquid jet impinging on a plate (thesis Sec. 6.2.1 in 2-D, Sec. 6.3.1 in 3-D): the test case
of the open boundaries. A jet of width d enters through an inlet a distance H above the plate,
spreads along it and leaves through outlets at the plate's ends.

Cases (parameter ``case``, CLI ``--case``): ``plane`` (2-D, U = 20/30/40 m/s as a sweep in the
quick and paper presets), ``square-flat`` and ``square-45`` (3-D square jet on a flat plate and on
a plate inclined at 45 degrees about the x axis, U = 20 m/s).

Derived (2-D): Cp = 2P/(rho U^2) along the plate time-averaged over a steady window chosen from
the plate-force signal (reported), measured two ways: Shepard probes one particle spacing above
the plate surface (the one compared) and the pressure of the top layer of wall particles; the
plate force against the jet momentum flux rho U^2 d; the mass balance of inlet and outlets;
gridded Cp and |u|/U fields. Reference: the free-streamline solution
(:func:`sphlab.analysis.free_streamline_jet_cp`).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from sphlab import analysis, geometry
from sphlab.compare import Metric, comparison_dataset
from sphlab.errors import SceneError
from sphlab.open_boundaries import channel_spacing
from sphlab.provenance import run_parameters
from sphlab.scene import (ArtificialViscosity, Body, Domain, Fluid, Inlet, Outlet, Output, Physics, PointProbes,
                          Scene, Shifting, SoundSpeed)

CASES = ("plane", "square-flat", "square-45")
PRESETS: dict[str, dict[str, Any]] = {
    # (3-D smoke: 6 d/U, once the film has reached the outlets; at 5 d/U none had outflow yet.)
    "smoke": {"case": "plane", "resolution": 10, "resolution_3d": 5, "speed": 20.0, "end_T": 12.0,
              "end_T_3d": 6.0},
    "quick": {"case": "plane", "resolution": 20, "resolution_3d": 10, "speed": 20.0, "end_T": 20.0,
              "end_T_3d": 12.0},
    # Thesis: dx = d/60 in 2-D (~32 000 particles), d/30 in 3-D (~350 000 particles).
    "paper": {"case": "plane", "resolution": 60, "resolution_3d": 30, "speed": 20.0, "end_T": 30.0,
              "end_T_3d": 20.0},
}
# The 2-D case runs the three speeds of Sec. 6.2.1 as one sweep (see sweep_axes).
SWEEPS = {"quick": {"speed": [20.0, 30.0, 40.0]}, "paper": {"speed": [20.0, 30.0, 40.0]}}
# Profiles and fields carried from each case into the merged sweep (they share coordinates).
SWEEP_FIELDS = ["cp_probe", "cp_wall", "cp_theory", "cp_field", "speed_field", "speed_snapshots"]
DEFAULTS = {"jet_width": 0.03, "nozzle_distance": 0.12, "plate_half_length_d": 4.0, "plate_half_length_3d_d": 3.0,
            "alpha": 0.01, "delta": 0.1, "sound_speed_coefficient": 10.0, "courant": 0.2,
            "shifting": True, "wall_density_diffusion": True, "outlet_mode": "extrapolate", "prefill": True,
            "gravity": False}
# Runtime against error (make bench-accuracy): the four resolutions, U = 20 m/s.
ACCURACY = {"axis": "resolution", "values": [20, 30, 40, 60], "preset": "quick", "spacing": "spacing_over_d",
            "quantities": ["cp_peak", "force_ratio"], "error_metric": "cp_rms_probe"}
REFERENCES = ["free_streamline_cp"]
RHO = 1000.0
WINDOW = 2.5  # |x/d| over which the Cp error is measured
# The plate force is measured on |x/d| <= FORCE_SPAN_D and compared with the theory's force on
# that span (99.95 % of rho U^2 d at 3), away from the outlets' kernel reach. Until the walls at
# an outlet took their density from diffusion alone (README, "Walls at an outlet") the last d
# before each outlet carried an artificial overpressure, +15 % of rho U^2 d at d/20; the whole
# plate is reported as force_ratio_full_plate (1.016-1.026 from d/20 to d/60).
FORCE_SPAN_D = 3.0
# Goals of the open-boundary issue for the paper preset; the quick preset is judged against the same.
TOLERANCE = {"cp_rms_probe": 0.03, "cp_rms_wall": 0.05, "cp_peak": 0.05, "force_ratio": 0.02,
             "mass_balance": 0.01, "collapse_rms": 0.02, "flux_split_down": 0.05}


def sweep_axes(preset: str, params: dict[str, Any]) -> dict[str, list] | None:
    """Only the 2-D case sweeps the speeds; the 3-D cases run U = 20 m/s alone."""
    return SWEEPS.get(preset) if params.get("case", "plane") == "plane" else None


def _physics(p: dict[str, Any], U: float, dim: int) -> Physics:
    # The free-streamline reference has no gravity (U/sqrt(g d) = 37-74 here); with it on, the jet
    # gains sqrt(1 + 2 g H / U^2) in speed and the film's weight lands on the plate (README).
    gravity = None if p["gravity"] else (0.0,) * dim
    return Physics(sound_speed=SoundSpeed(U, p["sound_speed_coefficient"]), gravity=gravity,
                   viscosity=ArtificialViscosity(p["alpha"]),
                   density_diffusion=p["delta"], courant=p["courant"],
                   shifting=Shifting() if p["shifting"] else None,
                   wall_density_diffusion=bool(p["wall_density_diffusion"]))


def build(params: dict[str, Any]) -> Scene:
    p = {**DEFAULTS, **params}
    if p["case"] not in CASES:
        raise SceneError(f"case: unknown case {p['case']!r}; choose one of {CASES}")
    res = p["resolution"] if p["case"] == "plane" else p["resolution_3d"]
    d, H, U = float(p["jet_width"]), float(p["nozzle_distance"]), float(p["speed"])
    dx, h, layers, breadth = channel_spacing(d, res, 4, "the jet width d")
    if U <= 0:
        raise SceneError(f"speed: the jet speed must be positive, got {U}")
    ts = d / U
    end_T = p["end_T"] if p["case"] == "plane" else p["end_T_3d"]
    snapshots = [k * ts for k in range(int(end_T) + 1)]
    common = dict(particle_spacing=dx, physics=_physics(p, U, 2 if p["case"] == "plane" else 3), end_time=end_T * ts,
                  output=Output(diagnostics_interval=0.1 * ts, snapshot_times=snapshots),
                  parameters={**p, "particle_spacing": dx, "spacing_over_d": dx / d})
    if p["case"] == "plane":
        return _plane(p, d, H, U, dx, layers, breadth, ts, common)
    return _square(p, d, H, U, dx, layers, breadth, ts, common)


def _plane(p, d, H, U, dx, layers, breadth, ts, common) -> Scene:
    L = p["plate_half_length_d"] * d
    plate = geometry.box((-L - breadth, -layers * dx), (L + breadth, 0.0), dx)
    # Two bodies: the central part carries the compared force, the ends lie within the outlets'
    # reach (see FORCE_SPAN_D).
    centre = np.abs(plate[:, 0]) <= FORCE_SPAN_D * d
    fluids = [Fluid(geometry.box((-d / 2, d), (d / 2, H), dx), velocity=(0.0, -U))] if p["prefill"] else []
    x = np.arange(-3 * d, 3 * d + 1e-12, dx / 2)
    return Scene(
        name="jet", domain=Domain((-L - breadth, -(layers + 1) * dx), (L + breadth, H + breadth + dx)),
        fluids=fluids, bodies=[Body("plate", plate[centre]), Body("plate_ends", plate[~centre])],
        open_boundaries=[Inlet("nozzle", "+z", H, (-d / 2,), (d / 2,), velocity=U),
                         Outlet("left", "-x", -L, (0.0,), (H,), mode=p["outlet_mode"]),
                         Outlet("right", "+x", L, (0.0,), (H,), mode=p["outlet_mode"])],
        probes=[PointProbes("plate", np.column_stack([x, np.full_like(x, dx)]), interval=0.1 * ts)],
        **common)


def _square(p, d, H, U, dx, layers, breadth, ts, common) -> Scene:
    P = p["plate_half_length_3d_d"] * d
    inclined = p["case"] == "square-45"
    angle = math.radians(45.0) if inclined else 0.0
    s_hat = np.array([0.0, math.cos(angle), math.sin(angle)])  # up the slope
    n_hat = np.array([0.0, -math.sin(angle), math.cos(angle)])  # plate normal, into the fluid
    local = geometry.box((-P - breadth, -P - breadth, -layers * dx), (P + breadth, P + breadth, 0.0), dx)
    plate = local[:, :1] * [1.0, 0.0, 0.0] + local[:, 1:2] * s_hat + local[:, 2:3] * n_hat
    Y = P * math.cos(angle)
    reach = (P + breadth) * math.cos(angle) + (layers + 1) * dx * math.sin(angle) + dx  # wall layers lean outwards
    ylo, yhi = -reach, reach
    zlo = -(P + breadth) * math.sin(angle) - (layers + 1) * dx
    lower, upper = (-P - breadth, ylo, zlo), (P + breadth, yhi, H + breadth + dx)
    fluids = ([Fluid(geometry.box((-d / 2, -d / 2, d), (d / 2, d / 2, H), dx), velocity=(0.0, 0.0, -U))]
              if p["prefill"] else [])
    mode = p["outlet_mode"]
    zr = (zlo, upper[2])
    outlets = [Outlet("minus_y", "-y", -Y, (-P, zr[0]), (P, zr[1]), mode=mode),
               Outlet("plus_y", "+y", Y, (-P, zr[0]), (P, zr[1]), mode=mode)]
    for face, x0 in (("-x", -P), ("+x", P)):
        tag = "minus_x" if face == "-x" else "plus_x"
        # Split at y = 0 so that the flux leaving sideways is assigned to its side of the slope.
        outlets += [Outlet(f"{tag}_down", face, x0, (ylo, zr[0]), (0.0, zr[1]), mode=mode),
                    Outlet(f"{tag}_up", face, x0, (0.0, zr[0]), (yhi, zr[1]), mode=mode)]
    g = np.arange(-2.5 * d, 2.5 * d + 1e-12, dx)
    gx, gs = np.meshgrid(g, g, indexing="xy")
    probe = gx.ravel()[:, None] * [1.0, 0.0, 0.0] + gs.ravel()[:, None] * s_hat + dx * n_hat
    scene = Scene(
        name="jet_3d", domain=Domain(lower, upper), fluids=fluids, bodies=[Body("plate", plate)],
        open_boundaries=[Inlet("nozzle", "+z", H, (-d / 2, -d / 2), (d / 2, d / 2), velocity=U)] + outlets,
        probes=[PointProbes("plate", probe, interval=0.2 * ts)], **common)
    scene.parameters.update(plate_angle_deg=math.degrees(angle), probe_grid_points=len(g))
    return scene


# ---------------------------------------------------------------------------------------------
# Analysis



def _steady(raw: xr.Dataset, p: dict[str, Any], normal: np.ndarray, share: float = 1.0,
            bodies: tuple[str, ...] = ("plate",)) -> tuple[np.ndarray, np.ndarray, float, float, bool]:
    """Force of ``bodies`` / (share rho U^2 A cos) against T = t U/d, and the steady window:
    from the first 1-T block after which both this force and the fluid mass stay settled."""
    d, U = float(p["jet_width"]), float(p["speed"])
    dim = raw.sizes["xyz"]
    area = d if dim == 2 else d * d
    ts = d / U
    f = sum(raw["body_force"].sel(body=b).values for b in bodies) @ normal  # the fluid pushes the plate against n
    ratio = -f / (share * RHO * U * U * area * abs(normal[-1]))
    T = raw["body_time"].values / ts
    start, end, steady = analysis.steady_window(T, ratio, block=1.0, rel_tol=0.02)
    # The film fills up after the force has settled: the window also needs a settled fluid mass.
    start_m, _, steady_m = analysis.steady_window(raw["time"].values / ts, raw["total_mass"].values, block=1.0,
                                                  rel_tol=0.01)
    return T, ratio, max(start, start_m), end, steady and steady_m


def _snapshots_in(raw: xr.Dataset, ts: float, start: float) -> list[int]:
    T = raw["snapshot_time"].values / ts
    return [k for k in range(len(T)) if T[k] >= start - 1e-9]


def analyse(raw: xr.Dataset) -> xr.Dataset:
    p = run_parameters(raw)
    if p["case"] == "plane":
        return _analyse_plane(raw, p)
    from sphlab.studies._jet_3d import analyse_square

    return analyse_square(raw, p)


def _analyse_plane(raw: xr.Dataset, p: dict[str, Any]) -> xr.Dataset:
    d, U, dx = float(p["jet_width"]), float(p["speed"]), float(p["particle_spacing"])
    ts, q = d / U, 0.5 * RHO * U * U
    share = theory_force_share(FORCE_SPAN_D)
    T_force, force, start, end, steady = _steady(raw, p, np.array([0.0, 1.0]), share)
    _, force_full, _, _, _ = _steady(raw, p, np.array([0.0, 1.0]), 1.0, ("plate", "plate_ends"))
    x = raw["plate_position"].values[:, 0] / d
    Tp = raw["plate_time"].values / ts
    w = Tp >= start
    cp_probe = np.nanmean(raw["plate_pressure"].values[w], axis=0) / q
    wet = np.nanmean(raw["plate_kernel_sum"].values[w], axis=0)
    cp_probe = np.where(wet >= 0.3, cp_probe, np.nan)
    # Wall pressure: the top layer of plate particles, interpolated onto the probe abscissae.
    snaps = _snapshots_in(raw, ts, start)
    wall = []
    for k in snaps:
        kind, pos, pr = raw["kind"].values[k], raw["position"].values[k], raw["pressure"].values[k]
        top = (kind == 1) & (np.abs(pos[:, 1] + 0.5 * dx) < 0.25 * dx)
        o = np.argsort(pos[top, 0])
        wall.append(np.interp(x * d, pos[top, 0][o], pr[top][o] / q))
    cp_wall = np.mean(wall, axis=0) if wall else np.full_like(x, np.nan)
    theory = analysis.free_streamline_jet_cp(x)
    ds = xr.Dataset(coords={"x_over_d": ("x_over_d", x, {"units": "1", "long_name": "position along the plate x/d"})})
    attrs = lambda ln: {"units": "1", "long_name": ln}  # noqa: E731
    ds["cp_probe"] = ("x_over_d", cp_probe, attrs("Cp = 2P/(rho U^2) from probes one dx above the plate, steady mean"))
    ds["cp_wall"] = ("x_over_d", cp_wall, attrs("Cp from the top layer of plate particles, steady mean"))
    ds["cp_theory"] = ("x_over_d", theory, attrs("free-streamline Cp (Taylor 1966)"))
    ds["cp_rms_probe"] = ((), analysis.cp_rms_error(x, cp_probe, WINDOW), attrs(f"RMS(Cp - theory), |x/d| <= {WINDOW}, probes"))
    ds["cp_rms_wall"] = ((), analysis.cp_rms_error(x, cp_wall, WINDOW), attrs(f"RMS(Cp - theory), |x/d| <= {WINDOW}, wall"))
    ds["cp_peak"] = ((), float(np.nanmax(cp_probe)), attrs("peak Cp (probes)"))
    sel = (T_force >= start) & (T_force <= end)
    ds["force_ratio"] = ((), float(np.mean(force[sel])),
                         attrs(f"plate force on |x/d| <= {FORCE_SPAN_D:g} / the theory's, steady mean"))
    ds["force_ratio_full_plate"] = ((), float(np.mean(force_full[sel])),
                                    attrs("whole-plate force / rho U^2 d, steady mean (includes the outlet regions)"))
    ds["steady_start_T"] = ((), start, attrs("start of the steady window, T = t U/d"))
    ds["steady_end_T"] = ((), end, attrs("end of the steady window, T = t U/d"))
    ds["steady_found"] = ((), int(steady), attrs("1 if every 1-T block of the window is within 2 % (force) and "
                                                 "1 % (fluid mass) of its mean"))
    ds["mass_balance"] = ((), _mass_balance(raw, ts, start), attrs("outflow / inflow mass rate over the window"))
    ds["spacing_over_d"] = ((), dx / d, attrs("particle spacing / d"))
    ds = ds.assign_coords(force_T=("force_T", T_force[::max(1, len(T_force) // 2000)], attrs("T = t U/d")))
    ds["force_history"] = ("force_T", force[::max(1, len(T_force) // 2000)], attrs("plate force / (rho U^2 d)"))
    ds = xr.merge([ds, _fields_plane(raw, p, snaps)])
    ds.attrs.update(raw.attrs)
    return ds


def theory_force_share(span_d: float) -> float:
    """Fraction of the free-streamline plate force rho U^2 d acting on |x/d| <= span_d."""
    from scipy.integrate import quad

    return quad(lambda x: float(analysis.free_streamline_jet_cp(x)), -span_d, span_d, limit=200)[0] / 2.0


def boundary_rates(raw: xr.Dataset, ts: float, start: float) -> dict[str, float]:
    """Steady mass rate (kg/s) through each open boundary after T = start: the slope of its
    cumulative inflow (the nozzle) or outflow (the outlets)."""
    t = raw["time"].values / ts
    w = t >= start
    out = {}
    for name in raw["open_boundary"].values:
        var = "open_mass_in" if name == "nozzle" else "open_mass_out"
        out[str(name)] = float(np.polyfit(t[w], raw[var].sel(open_boundary=name).values[w], 1)[0])
    return out


def _mass_balance(raw: xr.Dataset, ts: float, start: float) -> float:
    rates = boundary_rates(raw, ts, start)
    inflow = rates.pop("nozzle")
    return float(sum(rates.values()) / inflow)


def _fields_plane(raw: xr.Dataset, p: dict[str, Any], snaps: list[int]) -> xr.Dataset:
    """Cp and |u|/U of the fluid binned on a grid of 2 dx: steady mean and time snapshots."""
    d, U, dx, H = float(p["jet_width"]), float(p["speed"]), float(p["particle_spacing"]), float(p["nozzle_distance"])
    L = float(p["plate_half_length_d"]) * d
    lower, upper, cell = np.array([-L, 0.0]), np.array([L, H]), 2 * dx
    q = 0.5 * RHO * U * U

    def grid(k: int, what: str) -> tuple[list[np.ndarray], np.ndarray]:
        fluid = raw["kind"].values[k] == 0
        pos = raw["position"].values[k][fluid]
        val = (raw["pressure"].values[k][fluid] / q if what == "cp"
               else np.linalg.norm(raw["velocity"].values[k][fluid], axis=1) / U)
        return analysis.bin_to_grid(pos, val, lower, upper, cell)

    centres, empty = grid(0, "cp")
    with warnings.catch_warnings():  # cells the fluid never reached stay NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        cp = np.nanmean([grid(k, "cp")[1] for k in snaps], axis=0) if snaps else np.full_like(empty, np.nan)
        sp = np.nanmean([grid(k, "speed")[1] for k in snaps], axis=0) if snaps else np.full_like(empty, np.nan)
    T_all = raw["snapshot_time"].values * U / d
    picks = sorted({int(np.argmin(np.abs(T_all - T))) for T in (0, 2, 4, 6, 10, T_all[-1])})
    snap = np.stack([grid(k, "speed")[1] for k in picks])
    ds = xr.Dataset(coords={"field_x": ("field_x", centres[0] / d, {"units": "1", "long_name": "x/d"}),
                            "field_z": ("field_z", centres[1] / d, {"units": "1", "long_name": "z/d above the plate"}),
                            "snapshot_T": ("snapshot_T", T_all[picks], {"units": "1", "long_name": "T = t U/d"})})
    ds["cp_field"] = (("field_x", "field_z"), cp, {"units": "1", "long_name": "Cp of the fluid, steady mean"})
    ds["speed_field"] = (("field_x", "field_z"), sp, {"units": "1", "long_name": "|u|/U of the fluid, steady mean"})
    ds["speed_snapshots"] = (("snapshot_T", "field_x", "field_z"), snap, {"units": "1", "long_name": "|u|/U"})
    return ds


# ---------------------------------------------------------------------------------------------
# Comparison


def compare(derived: xr.Dataset, reference: dict[str, xr.Dataset]) -> xr.Dataset:
    p = run_parameters(derived)
    if p["case"] != "plane":
        from sphlab.studies._jet_3d import compare_square

        return compare_square(derived, p)
    src = reference["free_streamline_cp"].attrs.get("citation", "free-streamline theory")
    res = float(derived["spacing_over_d"])
    unc = lambda k: float(k) * res  # noqa: E731 - discretisation scale of each measure
    v = lambda name: float(derived[name].values)  # noqa: E731
    metrics = [
        Metric("cp_rms_probe", v("cp_rms_probe"), 0.0, TOLERANCE["cp_rms_probe"], unc(0.5), src,
               description=f"RMS of Cp(probes) - theory over |x/d| <= {WINDOW}"),
        Metric("cp_rms_wall", v("cp_rms_wall"), 0.0, TOLERANCE["cp_rms_wall"], unc(0.5), src,
               description=f"RMS of Cp(wall particles) - theory over |x/d| <= {WINDOW}"),
        Metric("cp_peak", v("cp_peak"), 1.0, TOLERANCE["cp_peak"], unc(0.5), src, description="stagnation Cp (probes)"),
        Metric("force_ratio", v("force_ratio"), 1.0, TOLERANCE["force_ratio"], 0.005, "momentum balance: F = rho U^2 d",
               description="plate force / jet momentum flux"),
        Metric("mass_balance", v("mass_balance"), 1.0, TOLERANCE["mass_balance"], 0.002, "mass conservation",
               description="outlet / inlet mass rate in the steady window"),
    ]
    return comparison_dataset(metrics)


def analyse_sweep(merged: xr.Dataset) -> xr.Dataset:
    """The three speeds side by side, and how well their Cp curves collapse onto one."""
    ds = merged.copy()
    if "cp_probe" in merged and int((merged["status"] == "done").sum()) >= 2:
        x = merged["x_over_d"].values
        inside = np.abs(x) <= WINDOW
        cp = merged["cp_probe"].values[:, inside]
        spread = cp - np.nanmean(cp, axis=0)
        ds["collapse_rms"] = ((), float(np.sqrt(np.nanmean(spread ** 2))),
                              {"units": "1", "long_name": f"RMS deviation of each speed's Cp from their mean, |x/d| <= {WINDOW}"})
    return ds


def compare_sweep(derived: xr.Dataset, reference: dict[str, xr.Dataset]) -> xr.Dataset:
    src = reference["free_streamline_cp"].attrs.get("citation", "free-streamline theory")
    metrics = []
    for U in derived["speed"].values:
        case = derived.sel(speed=U)
        if str(case["status"].values) != "done":
            continue
        sources = {"force_ratio": "momentum balance: F = rho U^2 d", "mass_balance": "mass conservation"}
        for name, ref in (("cp_rms_probe", 0.0), ("cp_peak", 1.0), ("force_ratio", 1.0), ("mass_balance", 1.0)):
            metrics.append(Metric(f"{name}_U{U:g}", float(case[name].values), ref, TOLERANCE[name],
                                  0.5 * float(case["spacing_over_d"].values), sources.get(name, src),
                                  description=f"{name} at U = {U:g} m/s"))
    if "collapse_rms" in derived:
        metrics.append(Metric("collapse_rms", float(derived["collapse_rms"].values), 0.0, TOLERANCE["collapse_rms"],
                              0.01, "Cp scales with rho U^2 (inviscid, Mach fixed)",
                              description="spread of the Cp curves of the three speeds"))
    return comparison_dataset(metrics)


def figures(derived: xr.Dataset, comparison: xr.Dataset, outdir: Path) -> list[Path]:
    from sphlab.studies._jet_figures import draw_case

    return draw_case(derived, Path(outdir))


def figures_sweep(derived: xr.Dataset, comparison: xr.Dataset, outdir: Path) -> list[Path]:
    from sphlab.studies._jet_figures import draw_sweep

    return draw_sweep(derived, Path(outdir))
