"""Channel flow past a circular cylinder (thesis Sec. 6.2.2): uniform inflow through an inlet
8D upstream, dynamic-boundary channel walls and cylinder, a true outlet downstream, laminar
viscosity nu = U D / Re and particle shifting.

Derived per Re: Cd(t), Cl(t) from the body force, their means and amplitudes over the periodic
window, the Strouhal number from the lift spectrum (:func:`sphlab.analysis.dominant_frequency`,
with its resolution and uncertainty), and for the steady regime the recirculation length from
the time-averaged centre-line velocity and the separation angle from the tangential velocity one
spacing off the surface. References: thesis Table 6.1 and its recirculation values.

The two short wall segments near the inlet are the thesis' way to raise the background pressure
(Sec. 6.2.2); here the equation of state also carries an explicit ``background_pressure``
(Physics.background_pressure), stated in the output.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from sphlab import analysis, flow_fields, geometry
from sphlab.compare import Metric, comparison_dataset, sweep_metrics
from sphlab.errors import SceneError
from sphlab.open_boundaries import channel_spacing
from sphlab.provenance import run_parameters
from sphlab.scene import (Body, Domain, Fluid, Inlet, LaminarViscosity, Outlet, Output, Physics, PointProbes, Scene,
                          Shifting, SoundSpeed, Wall)

# The smoke run (D/dx = 6, 20 D/U) ends as the wake starts to shed: whether it sheds, and so St,
# the lift and the separation angle, turn on round-off. Measured (2026-12-20): with upstream_D 4
# + 1e-6, 2e-6 and 3e-6 the engine of commit 7df4465 gave shedding 1 / 0 / 0 (St 0.32, 2.89 and
# 2.21 where none), and the stored run's St 0.22 became 2.88 with the half-pair loop's summation
# order. The smoke-preset regression values leave them out (the drag and the fields stay pinned).
# The drag's amplitude moves too: 0.476 / 0.490 / 0.510 sorting every step (upstream_D 4, + 1e-6,
# + 2e-6) and 0.449 / 0.450 / 0.497 sorting when due (commit after a98b57a), so its stored
# tolerance is 15 % (regression/cylinder.json), the mean drag's 5 % (2.47-2.53 in those runs).
REGRESSION_SKIP = ("shedding*", "strouhal*", "cl_*", "separation_angle_deg", "comparison:strouhal*", "comparison:cl_*")

PRESETS: dict[str, dict[str, Any]] = {
    "smoke": {"Re": 100.0, "resolution": 6, "upstream_D": 4.0, "downstream_D": 6.0, "height_D": 5.0, "end_T": 20.0},
    # Blockage D/H = 1/8, D/dx = 10: coarse; stated in the output.
    "quick": {"Re": 100.0, "resolution": 10, "upstream_D": 8.0, "downstream_D": 12.0, "height_D": 8.0,
              "end_T": 150.0},
    # Thesis: 50D x 20D, dx = D/20 (about 400 000 particles).
    "paper": {"Re": 100.0, "resolution": 20, "upstream_D": 8.0, "downstream_D": 42.0, "height_D": 20.0,
              "end_T": 300.0,
              "too_large_for_this_machine": "about 400 000 particles and 2e5 steps per Re, days on 2 cores"},
}
SWEEPS = {"quick": {"Re": [20.0, 50.0, 100.0, 200.0, 500.0]}, "paper": {"Re": [20.0, 50.0, 100.0, 200.0, 500.0]}}
DEFAULTS = {"diameter": 0.1, "speed": 1.0, "sound_speed_coefficient": 10.0, "delta": 0.1, "courant": 0.2,
            "background_pressure_q": 2.0, "inlet_segment_D": 0.5, "periodic_from_T": 0.4,
            # Velocity field on a grid around the cylinder (Figs. 6.10-6.20): spacing and sampling.
            "field_spacing_D": 0.1, "field_interval_T": 1.0}
# Thesis Table 6.1, one dataset per row (source), and the thesis' recirculation values.
STROUHAL_SOURCES = {"thesis_sph": "Present SPH (thesis)", "vacondio_2013": "Vacondio et al. (2013)",
                    "calhoun_2002": "Calhoun (2002)", "liu_1998": "Liu et al. (1998)",
                    "cao_tamura_2009": "Cao and Tamura (2009)"}
REFERENCES = [f"strouhal_{k}" for k in STROUHAL_SOURCES] + ["thesis_recirculation", "forces_calhoun_2002",
                                                              "steady_drag_calhoun_2002"]
RHO = 1000.0
# Cd/Cl: no goal in the issue; 10 % stated here, loose because Calhoun's flow is unconfined.
TOLERANCE = {"strouhal": 0.03, "recirculation_length": 0.05, "separation_angle_deg": 3.0, "forces": 0.10}
# Runtime against error (make bench-accuracy): St at Re = 100 on the quick channel at D/dx = 6, 8, 10.
ACCURACY = {"axis": "resolution", "values": [6, 8, 10], "preset": "quick", "spacing": "spacing_over_D",
            "quantities": ["strouhal", "cd_mean"], "error_metric": "strouhal_relative_error_vs_calhoun_2002"}
# Gridded fields kept in the merged sweep (same grid for every Re).
SWEEP_FIELDS = ["field_velocity", "field_mean_velocity", "field_vorticity", "field_mean_vorticity"]
# A run counts as shedding when its lift oscillates by more than this amplitude at a St in the
# shedding band (analysis.sheds_vortices); steady runs show their time-mean field.
SHEDDING_CL_AMPLITUDE = 0.05


def is_shedding(cl_amplitude: float, strouhal: float) -> bool:
    """Vortex shedding: a lift amplitude above SHEDDING_CL_AMPLITUDE at a St in the shedding band."""
    return analysis.sheds_vortices(cl_amplitude, strouhal, SHEDDING_CL_AMPLITUDE)


_SHEDDING_ATTRS = {"units": "1", "long_name": f"1: vortex shedding (lift amplitude > {SHEDDING_CL_AMPLITUDE} at "
                                              f"St in {analysis.SHEDDING_BAND}), 0: steady"}


def field_grid(p: dict[str, Any]) -> flow_fields.Grid2D:
    """The velocity-field grid, in metres: 1.5 D upstream to 8 D downstream and +-2.5 D across,
    clipped to stay 1 D inside the channel's ends and 0.5 D inside its walls."""
    D = float(p["diameter"])
    x1 = min(8.0, float(p["downstream_D"]) - 1.0)
    y1 = min(2.5, 0.5 * float(p["height_D"]) - 0.5)
    return flow_fields.Grid2D.covering((-1.5 * D, -y1 * D), (x1 * D, y1 * D), float(p["field_spacing_D"]) * D)


def build(params: dict[str, Any]) -> Scene:
    p = {**DEFAULTS, **params}
    D, U = float(p["diameter"]), float(p["speed"])
    dx, h, layers, breadth = channel_spacing(D, p["resolution"], 4, "the diameter D")
    if not float(p["Re"]) > 0:
        raise SceneError(f"Re: must be positive, got {p['Re']!r}")
    x_in, x_out = -p["upstream_D"] * D, p["downstream_D"] * D
    half = 0.5 * p["height_D"] * D
    cylinder = geometry.disk((0.0, 0.0), D / 2, dx)
    fluid = geometry.box((x_in, -half), (x_out, half), dx)
    fluid = geometry.remove_inside_circle(fluid, (0.0, 0.0), D / 2 + 0.5 * dx)
    wall_x = (x_in - breadth, x_out + breadth)
    bottom = geometry.box((wall_x[0], -half - layers * dx), (wall_x[1], -half), dx)
    walls = [bottom, bottom * [1.0, -1.0]]
    seg = p["inlet_segment_D"] * D
    if seg > 0:  # the thesis' short vertical segments near the inlet (raise the background pressure)
        x0 = x_in + 3 * h
        column = geometry.box((x0, -half), (x0 + layers * dx, -half + seg), dx)
        walls += [column, column * [1.0, -1.0]]
        fluid = geometry.remove_near(fluid, np.concatenate(walls[2:]), 0.99 * dx)
    q = 0.5 * RHO * U * U
    ts = D / U
    nu = U * D / float(p["Re"])
    theta = np.radians(np.arange(0.0, 180.1, 2.0))
    ring = np.column_stack([(D / 2 + dx) * np.cos(theta), (D / 2 + dx) * np.sin(theta)])
    centre = np.column_stack([np.arange(D / 2 + dx / 2, 6 * D, dx / 2), np.zeros(len(np.arange(D / 2 + dx / 2, 6 * D, dx / 2)))])
    return Scene(
        name="cylinder", particle_spacing=dx,
        domain=Domain((wall_x[0], -half - (layers + 1) * dx), (wall_x[1], half + (layers + 1) * dx)),
        physics=Physics(sound_speed=SoundSpeed(U, p["sound_speed_coefficient"]), gravity=(0.0, 0.0),
                        viscosity=LaminarViscosity(nu), density_diffusion=p["delta"], shifting=Shifting(),
                        background_pressure=p["background_pressure_q"] * q, courant=p["courant"]),
        end_time=p["end_T"] * ts,
        fluids=[Fluid(fluid, velocity=(U, 0.0))],
        walls=[Wall(np.concatenate(walls), name="channel")],
        bodies=[Body("cylinder", cylinder, reference_point=(0.0, 0.0))],
        open_boundaries=[Inlet("inlet", "-x", x_in, (-half,), (half,), velocity=U, density_mode="extrapolated"),
                         # Outlet pressure = the background pressure: the reference density there.
                         Outlet("outlet", "+x", x_out, (-half,), (half,), mode="extrapolate",
                                pressure=p["background_pressure_q"] * q)],
        probes=[PointProbes("surface", ring, interval=0.1 * ts), PointProbes("centreline", centre, interval=0.1 * ts),
                PointProbes("field", field_grid(p).points(), interval=float(p["field_interval_T"]) * ts)],
        output=Output(diagnostics_interval=0.5 * ts),
        parameters={**p, "particle_spacing": dx, "kinematic_viscosity": nu, "blockage": D / (2 * half),
                    "spacing_over_D": dx / D},
    )



def analyse(raw: xr.Dataset) -> xr.Dataset:
    p = run_parameters(raw)
    D, U = float(p["diameter"]), float(p["speed"])
    q, ts = 0.5 * RHO * U * U, D / U
    T = raw["body_time"].values / ts
    f = raw["body_force"].sel(body="cylinder").values
    cd, cl = f[:, 0] / (q * D), f[:, 1] / (q * D)
    start = float(p["periodic_from_T"]) * T[-1]
    w = T >= start
    attrs = lambda ln, u="1": {"units": u, "long_name": ln}  # noqa: E731
    step = max(1, len(T) // 4000)
    ds = xr.Dataset(coords={"force_T": ("force_T", T[::step], attrs("T = t U/D"))})
    ds["cd"] = ("force_T", cd[::step], attrs("drag coefficient Fx / (rho U^2 D / 2)"))
    ds["cl"] = ("force_T", cl[::step], attrs("lift coefficient Fz / (rho U^2 D / 2)"))
    ds["cd_mean"] = ((), float(cd[w].mean()), attrs("mean Cd over the periodic window"))
    ds["cl_mean"] = ((), float(cl[w].mean()), attrs("mean Cl over the periodic window"))
    # Amplitudes of the equivalent sinusoid (sqrt 2 x RMS): robust to the particle noise that a
    # max - min would pick up.
    ds["cd_amplitude"] = ((), float(math.sqrt(2) * cd[w].std()), attrs("sqrt(2) x RMS of Cd - mean in the window"))
    ds["cl_amplitude"] = ((), float(math.sqrt(2) * cl[w].std()), attrs("sqrt(2) x RMS of Cl - mean in the window"))
    ds["window_start_T"] = ((), start, attrs("start of the analysis window, T = t U/D"))
    spec = analysis.dominant_frequency(T[w], cl[w])
    ds["strouhal"] = ((), spec["frequency"], attrs("St = f D / U of the lift signal (peak-interpolated spectrum)"))
    ds["strouhal_resolution"] = ((), spec["resolution"], attrs("1 / window length in T, the spectral bin"))
    ds["strouhal_uncertainty"] = ((), spec["uncertainty"], attrs("St uncertainty (spectrum vs zero crossings)"))
    ds["shedding_periods"] = ((), spec["periods"], attrs("shedding periods in the window"))
    # Steady regime: centre-line reversal and the separation point (from the time average).
    tp = raw["centreline_time"].values / ts
    wp = tp >= start
    u_c = np.nanmean(raw["centreline_velocity"].values[wp, :, 0], axis=0) / U
    x_c = raw["centreline_position"].values[:, 0] / D
    ds["recirculation_length"] = ((), analysis.recirculation_length(x_c, u_c),
                                  attrs("recirculation length behind the cylinder / D (time-averaged)"))
    ts_ = raw["surface_time"].values / ts
    ws = ts_ >= start
    pos = raw["surface_position"].values
    theta = np.arctan2(pos[:, 1], pos[:, 0])
    vel = np.nanmean(raw["surface_velocity"].values[ws], axis=0)
    u_theta = -vel[:, 0] * np.sin(theta) + vel[:, 1] * np.cos(theta)  # positive: counter-clockwise
    sep_deg = analysis.separation_angle(theta, u_theta)
    ds["separation_angle_deg"] = ((), sep_deg, attrs("separation angle from the rear stagnation point "
                                                     "(time-averaged; 0: no reversed flow)", "degree"))
    ds["shedding"] = ((), int(is_shedding(float(ds["cl_amplitude"]), float(ds["strouhal"]))), _SHEDDING_ATTRS)
    if "field_velocity" in raw:
        ds = ds.merge(_fields(raw, p, start))
    ds["spacing_over_D"] = ((), float(p["spacing_over_D"]), attrs("particle spacing / D"))
    ds["blockage"] = ((), float(p["blockage"]), attrs("blockage D / H of the channel"))
    ds.attrs.update(raw.attrs)
    return ds


def _fields(raw: xr.Dataset, p: dict[str, Any], start_T: float) -> xr.Dataset:
    """Velocity and vorticity on the field grid: the last sample and the time mean over the
    analysis window, u / U and omega D / U, NaN where the fluid does not cover the point."""
    D, U = float(p["diameter"]), float(p["speed"])
    grid = field_grid(p)
    T = raw["field_time"].values * U / D
    last, mean, samples = flow_fields.last_and_mean(grid, T, raw["field_velocity"].values,
                                                    raw["field_kernel_sum"].values, start_T)
    last, mean = last / U, mean / U
    x, y = grid.x / D, grid.y / D
    dims = ("field_y", "field_x", "component")
    out = xr.Dataset(coords={"field_x": ("field_x", x, {"units": "1", "long_name": "x / D (cylinder centre at 0)"}),
                             "field_y": ("field_y", y, {"units": "1", "long_name": "y / D"}),
                             "component": ("component", ["x", "y"], {"long_name": "velocity component"})})
    out["field_velocity"] = (dims, last, {"units": "1", "long_name": "velocity / U at the last sample"})
    out["field_mean_velocity"] = (dims, mean, {"units": "1",
                                               "long_name": "velocity / U, time mean over the analysis window"})
    out["field_vorticity"] = (dims[:2], flow_fields.vorticity(last[..., 0], last[..., 1], x, y),
                              {"units": "1", "long_name": "vorticity omega_z D / U at the last sample"})
    out["field_mean_vorticity"] = (dims[:2], flow_fields.vorticity(mean[..., 0], mean[..., 1], x, y),
                                   {"units": "1", "long_name": "vorticity omega_z D / U of the time-mean field"})
    out["field_sample_T"] = ((), float(T[-1]), {"units": "1", "long_name": "T = t U / D of the last field sample"})
    out["field_mean_samples"] = ((), samples, {"units": "1", "long_name": "field samples in the time mean"})
    return out


def compare(derived: xr.Dataset, reference: dict[str, xr.Dataset]) -> xr.Dataset:
    return comparison_dataset(case_metrics(derived, reference, float(run_parameters(derived)["Re"])))


def case_metrics(derived: xr.Dataset, reference: dict[str, xr.Dataset], Re: float) -> list[Metric]:
    """The metrics of one Re: St (Table 6.1), Cd and Cl (Calhoun 2002), recirculation length and
    separation angle (thesis, steady Re); ``derived`` holds one case's 0-d results."""
    metrics = []
    for key, name in (("calhoun_2002", "Calhoun 2002"), ("thesis_sph", "thesis SPH")):
        ref = _strouhal_at(reference[f"strouhal_{key}"], Re)
        if ref is not None:
            metrics.append(Metric(f"strouhal_vs_{key}", float(derived["strouhal"]), ref, TOLERANCE["strouhal"] * ref,
                                  float(derived["strouhal_uncertainty"]), f"{name}, as quoted in thesis Table 6.1",
                                  description=f"St at Re = {Re:g} (goal: within 3 %)"))
    calhoun = [m for m in metrics if m.name == "strouhal_vs_calhoun_2002"]
    for m in calhoun:  # the error itself, for runtime against error (ACCURACY)
        metrics.append(Metric("strouhal_relative_error_vs_calhoun_2002", abs(m.ours - m.reference) / m.reference,
                              0.0, TOLERANCE["strouhal"], m.uncertainty / m.reference, m.source,
                              description=f"|St - St_Calhoun| / St_Calhoun at Re = {Re:g} (goal: 3 %)"))
    metrics += _force_metrics(derived, reference, Re)
    rec = reference["thesis_recirculation"]
    row = np.where(np.isclose(rec["Re"].values, Re))[0]
    if len(row):
        k = row[0]
        L = float(rec["recirculation_length_over_D"].values[k])
        metrics.append(Metric("recirculation_length", float(derived["recirculation_length"]), L,
                              TOLERANCE["recirculation_length"] * L, float(derived["spacing_over_D"]) / 2,
                              "thesis Sec. 6.2.2", description=f"L/D at Re = {Re:g} (goal: within 5 %)"))
        metrics.append(Metric("separation_angle_deg", float(derived["separation_angle_deg"]),
                              float(rec["separation_angle_deg"].values[k]), TOLERANCE["separation_angle_deg"], 2.0,
                              "thesis Sec. 6.2.2", units="degree",
                              description=f"separation angle at Re = {Re:g} (goal: within 3 degrees)"))
    return metrics


def _force_metrics(derived: xr.Dataset, reference: dict[str, xr.Dataset], Re: float) -> list[Metric]:
    """Mean Cd, and the lift amplitude where the table has one, against Calhoun (2002) at this Re."""
    out = []
    for name in ("forces_calhoun_2002", "steady_drag_calhoun_2002"):
        table = reference[name]
        row = np.where(np.isclose(table["Re"].values, Re))[0]
        for col in [c for c in ("cd_mean", "cl_amplitude") if c in table] if len(row) else []:
            ref = float(table[col].values[row[0]])
            out.append(Metric(f"{col}_vs_calhoun_2002", float(derived[col]), ref, TOLERANCE["forces"] * ref, 0.0,
                              table.attrs.get("citation", name),
                              description=f"{col} at Re = {Re:g} (no goal in the issue; 10 %, Calhoun's flow is "
                                          f"unconfined, ours has blockage {float(derived['blockage']):.3g})"))
    return out


def _strouhal_at(table: xr.Dataset, Re: float) -> float | None:
    row = np.where(np.isclose(table["Re"].values, Re))[0]
    return float(table["st"].values[row[0]]) if len(row) else None


def figures(derived: xr.Dataset, comparison: xr.Dataset, outdir: Path) -> list[Path]:
    from sphlab.studies import _cylinder_figures as figs

    Re = float(run_parameters(derived)["Re"])
    return figs.force_coefficients(derived, Path(outdir)) + figs.case_figures(derived, Re, Path(outdir))


def analyse_sweep(merged: xr.Dataset) -> xr.Dataset:
    """The merged sweep, with the shedding flag recomputed from each case's lift amplitude and St
    (so cases analysed under an older criterion agree with the current one)."""
    out = merged.copy()
    if "cl_amplitude" in out and "strouhal" in out:  # absent when every case failed
        flag = np.vectorize(lambda a, st: float(is_shedding(a, st)) if np.isfinite(a) and np.isfinite(st) else np.nan)
        out["shedding"] = (out["strouhal"].dims, flag(out["cl_amplitude"].values, out["strouhal"].values),
                           _SHEDDING_ATTRS)
    return out


def compare_sweep(derived: xr.Dataset, reference: dict[str, xr.Dataset]) -> xr.Dataset:
    """Every finished Re's metrics, named with a _Re<value> suffix."""
    return comparison_dataset(sweep_metrics(derived, "Re", lambda case, Re: case_metrics(case, reference, Re)))


def figures_sweep(derived: xr.Dataset, comparison: xr.Dataset, outdir: Path) -> list[Path]:
    from sphlab import reference
    from sphlab.studies import _cylinder_figures as figs

    return figs.sweep_figures(derived, {name: reference.load("cylinder", name) for name in REFERENCES}, Path(outdir))
