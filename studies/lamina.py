"""Rigid lamina oscillating in a quiescent viscous fluid (thesis Ch. 4.1-4.3).

A thin plate of width B, z(t) = A sin(omega t) (Eq. 4.1), in a closed square box of fluid, laminar
viscosity, no gravity. beta = rho omega B^2 / (2 pi mu) (Eq. 4.2), KC = 2 pi A / B (Eq. 4.3).
The force on the plate is measured two ways: the engine's body force (pressure and viscous
pair forces of the fluid on the plate particles) and the thesis's -m a of the first fluid layer
(Sec. 4.3.3). Derived per case: the Fourier coefficients of Eq. 4.7 over cycles 3-4, the
hydrodynamic function Theta (Eq. 4.9) and Delta = Theta - Gamma (Sader 1998).

Units: B = 0.1 m, f = 1 Hz, rho = 1000 kg/m^3; nu = f B^2 / beta follows from beta.

Cases (parameter ``case``): ``grid`` (default; the quick and paper presets sweep Table 4.1's
(beta, KC) pairs), ``domain-small-kc`` and ``domain-large-kc`` (Fig. 4.7: beta = 1952 at
KC = pi/25 and 3 pi/5, swept over the box size ``domain_widths``; the case's beta, KC and
resolution win over the preset's).

Sound speed: the fluid is incompressible in the thesis, so c_s must satisfy both the usual
Mach rule (``sound_speed_coefficient`` x twice the plate speed) and acoustic compactness of the
closed box: its lowest acoustic mode, c_s / (2 L), at least ``acoustic_ratio`` times the forcing
frequency. The Mach rule alone puts that mode near f at small KC (c_s = 1.3 m/s in a 0.5 m box
at KC = pi/5): the box resonates; Im Theta at beta 244, KC pi/5 was -1.37 against -0.19 (mode at
5 f) and -0.22 (10 f), Sader's linear value being -0.16.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from sphlab import flow_fields, geometry
from sphlab.compare import Metric, comparison_dataset
from sphlab.errors import SceneError
from sphlab.provenance import run_parameters
from sphlab.scene import (Body, Domain, Fluid, LaminarViscosity, LayerForce, Oscillation, Output, Physics,
                          PointProbes, Scene, SoundSpeed, Wall)

WIDTH, FREQUENCY, RHO = 0.1, 1.0, 1000.0
PI = math.pi
# Table 4.1 of the thesis.
TABLE_4_1 = {244.0: [PI / 5, 2 * PI / 5, 3 * PI / 5, 4 * PI / 5, PI, 6 * PI / 5, 7 * PI / 5],
             488.0: [PI / 5, 2 * PI / 5, 3 * PI / 5, 4 * PI / 5, PI, 6 * PI / 5],
             976.0: [PI / 10, PI / 5, 2 * PI / 5, 3 * PI / 5, 4 * PI / 5, PI, 6 * PI / 5],
             1952.0: [PI / 25, PI / 10, PI / 5, 2 * PI / 5, 3 * PI / 5, 4 * PI / 5]}
TABLE_4_1_KC = sorted({kc for kcs in TABLE_4_1.values() for kc in kcs})

PRESETS: dict[str, dict[str, Any]] = {
    # A coarse plate (B/dx = 16) in a 3B box for two and a half periods: seconds, for the tests.
    "smoke": {"beta": 244.0, "KC": 2 * PI / 5, "width_resolution": 16, "domain_widths": 3.0, "cycles": 2.5,
              "fit_cycles": [2, 2], "field_window_T": [1.5, 2.0]},
    # Relaxed: N_f/A >= 1 (the paper asks 10) and at least B/dx = 20, so B/dx = 20 for KC >= pi/10 and
    # 50 at pi/25; a 5B box for every KC (the paper uses 5B-20B); box mode >= 5 f (paper: 10 f).
    "quick": {"beta": 244.0, "KC": 3 * PI / 5, "width_resolution": None, "amplitude_resolution": 1.0,
              "domain_widths": 5.0, "cycles": 4.0, "fit_cycles": [3, 4]},
    "paper": {"beta": 976.0, "KC": PI / 10, "width_resolution": None, "amplitude_resolution": 10.0,
              "domain_widths": "auto", "cycles": 4.0, "fit_cycles": [3, 4], "acoustic_ratio": 10.0,
              "too_large_for_this_machine": "N_f/A >= 10 needs B/dx = 10 * 2 pi / KC (200 at KC = pi/10, "
                                            "500 at KC = pi/25) in 5B-20B boxes with the box mode at 10 f: "
                                            "1.7e10-4.2e12 particle-steps per case (1.6e5 particles and 1.1e5 steps "
                                            "at beta 244, KC 7 pi/5; 6.3e6 and 6.7e5 at beta 1952, KC pi/25)"},
}
DEFAULTS = {"case": "grid", "thickness_layers": 3, "sound_speed_coefficient": 10.0, "acoustic_ratio": 5.0,
            "delta": 0.1, "courant": 0.2, "min_width_resolution": 20, "amplitude_resolution": 1.0,
            "width_resolution": None,
            # Flow fields on a grid round the plate (Figs. 4.2-4.6): half-width and spacing in B,
            # sampled every T/8; the derived data keep the half period field_window_T.
            "field_half_width_B": 1.5, "field_spacing_B": 0.05, "field_window_T": [2.5, 3.0]}
# Fig. 4.7: the force at beta = 1952 over growing boxes, at reduced resolution (A/dx = 0.6 and 3).
CASES: dict[str, dict[str, Any]] = {
    "grid": {},
    "domain-small-kc": {"beta": 1952.0, "KC": PI / 25, "width_resolution": 30, "field_half_width_B": 0.0},
    "domain-large-kc": {"beta": 1952.0, "KC": 3 * PI / 5, "width_resolution": 10, "field_half_width_B": 0.0},
}
DOMAIN_SWEEPS = {"domain-small-kc": ["3x2", "3x3", "4x4", "5x5"],
                 "domain-large-kc": ["5x5", "10x10", "15x15", "20x20"]}
# The quick and paper presets sweep the same grid (in_sweep keeps Table 4.1's pairs of it).
GRID_AXES = {"beta": sorted(TABLE_4_1), "KC": TABLE_4_1_KC}
SWEEPS = {"quick": GRID_AXES, "paper": GRID_AXES}
# Arrays carried from each case into the merged sweep (the same coordinates in every case).
SWEEP_FIELDS = ["A", "B", "force_history", "field_speed", "field_vorticity", "field_pressure", "field_plate_z"]
REFERENCES = ["sader_1998_gamma", "thesis_eq_4_11", "thesis_table_4_2"]
REGRESSION_SKIP = ["field_*"]


def sweep_axes(preset: str, params: dict[str, Any]) -> dict[str, list] | None:
    """The grid case sweeps Table 4.1's (beta, KC); the domain cases sweep the box size."""
    case = params.get("case", "grid")
    if case in DOMAIN_SWEEPS:
        return {"domain_widths": DOMAIN_SWEEPS[case]}
    return SWEEPS.get(preset)


def in_sweep(preset: str, case: dict[str, Any]) -> bool:
    """Only Table 4.1's (beta, KC) pairs of the beta x KC product are run."""
    if "beta" not in case or "KC" not in case:
        return True
    kcs = TABLE_4_1.get(float(case["beta"]))
    return kcs is None or any(math.isclose(float(case["KC"]), kc, rel_tol=1e-9) for kc in kcs)


def case_parameters(params: dict[str, Any]) -> dict[str, Any]:
    """Defaults, then the parameters, then the case's fixed values."""
    p = {**DEFAULTS, **params}
    if p["case"] not in CASES:
        raise SceneError(f"case: unknown case {p['case']!r}; choose one of {sorted(CASES)}")
    return {**p, **CASES[p["case"]]}


def width_resolution(p: dict[str, Any]) -> int:
    """B/dx: ``width_resolution`` if given, else the resolution rule N_f/A >= amplitude_resolution
    (Sec. 4.3.3), i.e. B/dx >= amplitude_resolution * 2 pi / KC, and at least min_width_resolution."""
    if p.get("width_resolution") is not None:
        res = p["width_resolution"]
        if not (isinstance(res, int) and not isinstance(res, bool) and res >= 8):
            raise SceneError(f"width_resolution: plate width / dx, an integer >= 8, got {res!r}")
        return res
    rule = float(p["amplitude_resolution"]) * 2 * PI / float(p["KC"])
    return max(int(p["min_width_resolution"]), int(math.ceil(rule - 1e-9)))


def domain_size(p: dict[str, Any]) -> tuple[float, float]:
    """Box width and height in plate widths B: ``domain_widths`` is a number (square), "WxH", or
    "auto": the paper's choice anchored at Fig. 4.7's two boxes, 5B up to KC = pi/10 and 20B from
    KC = 3 pi/5, 10B between (the thesis gives no rule in between)."""
    spec = p["domain_widths"]
    if spec == "auto":
        kc = float(p["KC"])
        side = 5.0 if kc <= PI / 10 + 1e-12 else 20.0 if kc >= 3 * PI / 5 - 1e-12 else 10.0
        return side, side
    try:
        if isinstance(spec, str):
            w, h = (float(v) for v in spec.lower().split("x"))
        else:
            w = h = float(spec)
    except (TypeError, ValueError):
        raise SceneError(f"domain_widths: a number or 'WxH' in plate widths, got {spec!r}") from None
    if not (w >= 1.5 and h >= 1.5 and math.isfinite(w * h)):
        raise SceneError(f"domain_widths: the box must be at least 1.5 B each way, got {spec!r}")
    return w, h


def box_mode_ratio(c_s: float, box: tuple[float, float]) -> float:
    """The box's lowest acoustic mode, c_s / (2 L) with L its longer side, over the forcing frequency."""
    return c_s / (2 * max(box) * WIDTH * FREQUENCY)


def sound_speed(p: dict[str, Any], k: dict[str, float], box: tuple[float, float]) -> float:
    """max(Mach rule, acoustic compactness of the box: box_mode_ratio >= acoustic_ratio), see the
    module docstring."""
    mach = float(p["sound_speed_coefficient"]) * 2 * k["speed"]  # the edge flow is about twice the plate speed
    acoustic = float(p["acoustic_ratio"]) * 2 * max(box) * WIDTH * FREQUENCY
    return max(mach, acoustic)


def field_grid(p: dict[str, Any]) -> flow_fields.Grid2D:
    """The flow-field grid round the plate, in metres (x along B, z the motion)."""
    half = float(p["field_half_width_B"]) * WIDTH
    return flow_fields.Grid2D.covering((-half, -half), (half, half), float(p["field_spacing_B"]) * WIDTH)


def kinematics(params: dict[str, Any]) -> dict[str, float]:
    """Amplitude, angular frequency, kinematic viscosity and plate speed of a case."""
    beta, kc = float(params["beta"]), float(params["KC"])
    omega = 2 * PI * FREQUENCY
    return {"amplitude": kc * WIDTH / (2 * PI), "omega": omega, "nu": FREQUENCY * WIDTH**2 / beta,
            "speed": kc * WIDTH / (2 * PI) * omega}


def build(params: dict[str, Any]) -> Scene:
    p = case_parameters(params)
    k = kinematics(p)
    resolution = width_resolution(p)
    dx = WIDTH / resolution
    box = domain_size(p)
    half_w, half_h = 0.5 * box[0] * WIDTH, 0.5 * box[1] * WIDTH
    if k["amplitude"] + 0.5 * p["thickness_layers"] * dx + 3 * dx > half_h:
        raise SceneError(f"domain_widths: the plate's stroke (A = {k['amplitude']:.3g} m) reaches the box "
                         f"walls at z = +-{half_h:.3g} m; use a taller box or a smaller KC")
    c_s = sound_speed(p, k, box)
    h = 1.5 * dx
    layers = geometry.wall_layers(dx, h)
    plate = geometry.plate((0.0, 0.0), WIDTH, p["thickness_layers"] * dx, dx)
    fluid = geometry.remove_near(geometry.box((-half_w, -half_h), (half_w, half_h), dx), plate, 0.5 * dx)
    walls = geometry.tank_walls((-half_w, -half_h), (half_w, half_h), dx, layers, open_top=False)
    pad = (layers + 1) * dx
    period = 1.0 / FREQUENCY
    sample = period / 100
    probes: list[Any] = [LayerForce("layer", "plate", interval=sample)]
    if float(p["field_half_width_B"]) > 0:
        probes.append(PointProbes("field", field_grid(p).points(), interval=period / 8))
    return Scene(
        name="lamina", particle_spacing=dx, smoothing_length_factor=1.5,
        domain=Domain((-half_w - pad, -half_h - pad), (half_w + pad, half_h + pad)),
        # The Mach-rule coefficient on an effective reference velocity c_s / coefficient (>= 2 U).
        physics=Physics(sound_speed=SoundSpeed(c_s / float(p["sound_speed_coefficient"]), float(p["sound_speed_coefficient"])),
                        gravity=(0.0, 0.0),
                        viscosity=LaminarViscosity(k["nu"]), density_diffusion=p["delta"], courant=p["courant"]),
        end_time=float(p["cycles"]) * period,
        fluids=[Fluid(fluid)], walls=[Wall(walls, name="box")],
        bodies=[Body("plate", plate, motion=Oscillation((0.0, k["amplitude"]), k["omega"]), reference_point=(0.0, 0.0))],
        probes=probes,
        output=Output(diagnostics_interval=sample, snapshot_times=[]),
        parameters={**p, **k, "particle_spacing": dx, "width_resolution": resolution,
                    "amplitude_over_dx": k["amplitude"] / dx, "sound_speed": c_s,
                    "box_mode_over_frequency": box_mode_ratio(c_s, box)},
    )


def analyse(raw: xr.Dataset) -> xr.Dataset:
    from sphlab import oscillation, sader

    p = run_parameters(raw)
    kc, beta = float(p["KC"]), float(p["beta"])
    body_t = raw["body_time"].values
    body_f = raw["body_force"].sel(body="plate", xyz="z").values
    layer_t = raw["layer_time"].values
    layer_f = raw["layer_force"].sel(xyz="z").values
    cycles = tuple(p["fit_cycles"])
    fits = {name: oscillation.fourier_fit(t, f, FREQUENCY, RHO, WIDTH, kc, cycles=cycles)
            for name, (t, f) in {"body": (body_t, body_f), "layer": (layer_t, layer_f)}.items()}
    gamma = sader.sader_gamma(beta)
    ds = xr.Dataset(coords={"force_method": ["body", "layer"], "harmonic": np.arange(6)})
    ds["A"] = (("force_method", "harmonic"), np.stack([fits[m]["A"] for m in ("body", "layer")]),
               {"units": "1", "long_name": "cosine coefficients of Eq. 4.7"})
    ds["B"] = (("force_method", "harmonic"), np.stack([np.r_[np.nan, fits[m]["B"][1:]] for m in ("body", "layer")]),
               {"units": "1", "long_name": "sine coefficients of Eq. 4.7 (B0 undefined)"})
    ds["fit_residual"] = ("force_method", [fits[m]["residual_rms"] for m in ("body", "layer")],
                          {"units": "1", "long_name": "relative RMS residual of the Fourier fit"})
    theta = {m: oscillation.hydrodynamic_function(fits[m]["A"][1], fits[m]["B"][1], kc) for m in fits}
    ds["theta_real"] = ("force_method", [theta[m].real for m in ("body", "layer")],
                        {"units": "1", "long_name": "Re Theta, added mass (Eq. 4.9)"})
    ds["theta_imag"] = ("force_method", [theta[m].imag for m in ("body", "layer")],
                        {"units": "1", "long_name": "Im Theta, damping (< 0, Eq. 4.9)"})
    ds["gamma_real"] = ((), gamma.real, {"units": "1", "long_name": "Re Gamma(beta), Sader (1998)"})
    ds["gamma_imag"] = ((), gamma.imag, {"units": "1", "long_name": "Im Gamma(beta), Sader (1998)"})
    # The 0-d copies of the body-force values feed sweeps and regression checks.
    ds["theta_real_body"] = ((), theta["body"].real, {"units": "1", "long_name": "Re Theta from the body force"})
    ds["theta_imag_body"] = ((), theta["body"].imag, {"units": "1", "long_name": "Im Theta from the body force"})
    ds["delta_imag_body"] = ((), theta["body"].imag - gamma.imag,
                             {"units": "1", "long_name": "Im Delta = Im (Theta - Gamma), body force"})
    ds["theta_real_layer"] = ((), theta["layer"].real, {"units": "1", "long_name": "Re Theta from the layer force"})
    t0, t1 = fits["body"]["window"]
    window = (body_t >= t0) & (body_t < t1)
    layer_on_body = np.interp(body_t[window], layer_t, layer_f)
    ds["method_difference"] = ((), float(np.sqrt(np.mean((layer_on_body - body_f[window]) ** 2))
                                        / np.sqrt(np.mean(body_f[window] ** 2))),
                               {"units": "1", "long_name": "RMS(layer - body force) / RMS(body force) over the fit window"})
    ds["beta"] = ((), beta, {"units": "1", "long_name": "frequency parameter (Eq. 4.2)"})
    ds["KC"] = ((), kc, {"units": "1", "long_name": "Keulegan-Carpenter number (Eq. 4.3)"})
    t_all = xr.DataArray(body_t, dims="body_time")
    ds["body_force_z"] = (("body_time",), body_f, {"units": "N m-1", "long_name": "body force on the plate, z"})
    ds = ds.assign_coords(body_time=t_all)
    ds["layer_force_z"] = (("layer_time",), layer_f, {"units": "N m-1", "long_name": "first-layer force, z"})
    ds = ds.assign_coords(layer_time=layer_t)
    ds = ds.merge(_force_history(body_t, body_f, float(p["cycles"])))
    if "field_velocity" in raw:
        ds = ds.merge(_fields(raw, p))
    ds["width_resolution"] = ((), int(p["width_resolution"]), {"units": "1", "long_name": "plate width / dx"})
    ds["amplitude_over_dx"] = ((), float(p["amplitude_over_dx"]),
                               {"units": "1", "long_name": "N_f / A: particles per amplitude (Sec. 4.3.3)"})
    ds.attrs.update(raw.attrs)
    return ds


def _force_history(t: np.ndarray, force: np.ndarray, cycles: float) -> xr.Dataset:
    """The body force on a fixed t/T grid (100 per period) so that cases can be overlaid (Fig. 4.7)."""
    phase = np.arange(int(round(100 * cycles)) + 1) / 100.0
    values = np.interp(phase / FREQUENCY, t, force, left=np.nan, right=np.nan)
    return xr.Dataset({"force_history": (("cycle_time",), values,
                                         {"units": "N m-1", "long_name": "body force on the plate, z"})},
                      coords={"cycle_time": ("cycle_time", phase, {"units": "1", "long_name": "t / T"})})


def _fields(raw: xr.Dataset, p: dict[str, Any]) -> xr.Dataset:
    """|u| / U_REF, vorticity B / U_REF and pressure / (rho U_REF^2) round the plate over the half
    period ``field_window_T`` (Figs. 4.2-4.6; U_REF = 2 pi f A, the thesis's scale), masked where
    no fluid covers the grid point (inside the plate)."""
    grid = field_grid(p)
    k = kinematics(p)
    u_ref = k["speed"]
    t_T = raw["field_time"].values * FREQUENCY
    t0, t1 = (float(v) for v in p["field_window_T"])
    wanted = np.arange(round(8 * t0), round(8 * t1) + 1) / 8.0
    pick = [int(np.argmin(np.abs(t_T - w))) for w in wanted if np.min(np.abs(t_T - w)) < 1.0 / 16]
    times = t_T[pick]
    wet = raw["field_kernel_sum"].values[pick]
    vel = grid.reshape(flow_fields.masked_velocity(raw["field_velocity"].values[pick], wet)) / u_ref
    pressure = grid.reshape(np.where(wet >= 0.5, raw["field_pressure"].values[pick], np.nan)) / (RHO * u_ref**2)
    vort = flow_fields.vorticity(vel[..., 0], vel[..., 1], grid.x / WIDTH, grid.y / WIDTH)
    dims = ("field_time", "field_z", "field_x")
    out = xr.Dataset(coords={
        "field_time": ("field_time", np.round(times * 8) / 8, {"units": "1", "long_name": "t / T (nearest sample)"}),
        "field_z": ("field_z", grid.y / WIDTH, {"units": "1", "long_name": "z / B (plate centre at rest: 0)"}),
        "field_x": ("field_x", grid.x / WIDTH, {"units": "1", "long_name": "x / B"})})
    out["field_speed"] = (dims, np.hypot(vel[..., 0], vel[..., 1]), {"units": "1", "long_name": "|u| / U_REF"})
    out["field_vorticity"] = (dims, vort, {"units": "1",
                                           "long_name": "vorticity (dw/dx - du/dz) B / U_REF, out of the x-z plane"})
    out["field_pressure"] = (dims, pressure, {"units": "1", "long_name": "pressure / (rho U_REF^2)"})
    out["field_plate_z"] = (("field_time",), np.sin(2 * PI * times),
                            {"units": "1", "long_name": "plate position z / A at the sample"})
    out["field_sample_offset_T"] = ((), float(np.max(np.abs(times - out["field_time"].values), initial=0.0)),
                                    {"units": "1", "long_name": "largest |sample time - nominal t/T|"})
    return out


def compare(derived: xr.Dataset, reference: dict[str, xr.Dataset]) -> xr.Dataset:
    from sphlab import sader

    beta, kc = float(derived["beta"]), float(derived["KC"])
    gamma = sader.sader_gamma(beta)
    eq411 = sader.eq_4_11_theta(beta, kc)
    re_theta, im_theta = float(derived["theta_real_body"]), float(derived["theta_imag_body"])
    metrics = [
        Metric("re_theta_vs_re_gamma", re_theta, gamma.real, tolerance=0.10 * abs(gamma.real),
               uncertainty=float(derived["fit_residual"].sel(force_method="body").values) * abs(re_theta),
               source="Sader (1998), J. Appl. Phys. 84, 64, doi:10.1063/1.368002 (computed by sphlab.sader)",
               description="added mass against the zero-amplitude limit (goal at the smallest KC: 10 %)"),
        Metric("im_theta_vs_eq_4_11", im_theta, eq411.imag, tolerance=0.15 * abs(eq411.imag),
               uncertainty=float(derived["fit_residual"].sel(force_method="body").values) * abs(im_theta),
               source="thesis Eq. 4.11 (SPH fit, R^2 = 0.9822)",
               description="damping against the thesis's fitted hydrodynamic function"),
    ]
    return comparison_dataset(metrics, attrs={"beta": beta, "KC": kc})


def figures(derived: xr.Dataset, comparison: xr.Dataset, outdir: Path) -> list[Path]:
    from sphlab.plotting import plt, save

    p = run_parameters(derived)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(derived["body_time"] * FREQUENCY, derived["body_force_z"], "-k", label="body force")
    ax.plot(derived["layer_time"] * FREQUENCY, derived["layer_force_z"], "--r", label="first-layer -m a")
    t = derived["body_time"].values
    scale = float(np.nanmax(np.abs(derived["body_force_z"].values)))
    ax.plot(t * FREQUENCY, scale * np.sin(2 * PI * FREQUENCY * t), ":b", label="z(t), scaled")
    ax.set_xlabel("t / T")
    ax.set_ylabel("F (N/m)")
    ax.set_title(f"beta = {p['beta']:g}, KC = {p['KC']:.3f}")
    ax.legend(fontsize=8)
    paths = save(fig, outdir, "force_history")
    if "field_speed" in derived and derived.sizes.get("field_time", 0):
        from sphlab.studies import _lamina_figures as figs

        beta, kc = float(p["beta"]), float(p["KC"])
        paths += figs.field_panels(derived, beta, kc, Path(outdir), "fields")
        paths += figs.pressure_panels(derived, beta, kc, Path(outdir), "pressure")
    return paths


# --------------------------------------------------------------------------------------------
# Sweeps: the (beta, KC) grid (fit of Eq. 4.10 against Eq. 4.11, Table 4.2) or a box-size sweep
# (Fig. 4.7). The merged dataset's axes say which.


def _is_domain_sweep(ds: xr.Dataset) -> bool:
    return "domain_widths" in ds.dims


def _is_grid_sweep(ds: xr.Dataset) -> bool:
    return {"beta", "KC"} <= set(ds.dims)


def analyse_sweep(merged: xr.Dataset) -> xr.Dataset:
    """Grid: fit Im Delta = a beta^b (KC/2pi)^c (Eq. 4.10) over the finished cases and evaluate it at
    Table 4.2's points. Domain sweep: each box's force against the largest box's."""
    if _is_domain_sweep(merged):
        return _analyse_domain_sweep(merged)
    if not _is_grid_sweep(merged):  # any other axes (e.g. a sound-speed study): the per-case results
        keep = ["theta_real_body", "theta_imag_body", "gamma_real", "gamma_imag", "fit_residual", "wall_time_s"]
        return merged[[v for v in keep + ["status"] if v in merged]].assign_attrs(merged.attrs)
    from sphlab import sader

    done = merged["status"] == "done"
    beta, kc = xr.broadcast(merged["beta"], merged["KC"])
    ok = done.values & np.isfinite(merged["delta_imag_body"].values)
    keep = ["theta_real_body", "theta_imag_body", "delta_imag_body", "gamma_real", "gamma_imag", "method_difference",
            "fit_residual", "width_resolution", "amplitude_over_dx", "wall_time_s"]
    ds = merged[[v for v in keep + SWEEP_FIELDS if v in merged]].copy()
    ds["status"] = merged["status"]
    ds.attrs.update(merged.attrs)
    if ok.sum() >= 4:
        fit = sader.fit_damping_correction(beta.values[ok], kc.values[ok], merged["delta_imag_body"].values[ok])
        for name in ("a", "b", "c"):
            lo, hi = fit["ci"][name]
            ds[f"fit_{name}"] = ((), fit[name], {"units": "1", "long_name": f"{name} of Eq. 4.10 (fit)",
                                                 "ci95_low": lo, "ci95_high": hi})
        ds["fit_r2"] = ((), fit["r2"], {"units": "1", "long_name": "coefficient of determination of the fit"})
        betas = np.array(sorted(TABLE_4_1))
        limit = sader.aureli_validity_limit(betas)
        ds = ds.assign_coords(table_beta=("table_beta", betas, {"units": "1", "long_name": "beta of Table 4.2"}))
        ds["table_kc"] = (("table_beta",), limit, {"units": "1", "long_name": "KC = 11.42 beta^-0.625 (Table 4.2)"})
        ds["table_this_fit"] = (("table_beta",), -sader.damping_power_law(betas, limit, fit["a"], fit["b"], fit["c"]),
                                {"units": "1", "long_name": "-Im Delta from this project's fit of Eq. 4.10"})
    ds["fit_cases"] = ((), int(ok.sum()), {"units": "1", "long_name": "cases in the fit"})
    return ds


def _analyse_domain_sweep(merged: xr.Dataset) -> xr.Dataset:
    """Theta and the RMS force over the fit window against the largest box's, per box; the
    attributes name the largest and the next-largest box (the pair compare_sweep judges)."""
    ds = merged[[v for v in ("force_history", "theta_real_body", "theta_imag_body", "width_resolution",
                             "amplitude_over_dx", "wall_time_s") if v in merged]].copy()
    ds["status"] = merged["status"]
    ds.attrs.update(merged.attrs)
    boxes = [str(v) for v in merged["domain_widths"].values]
    by_area = sorted(boxes, key=lambda b: np.prod(domain_size({"domain_widths": b})))
    largest = by_area[-1]
    first, last = PRESETS.get(str(merged.attrs.get("preset")), {}).get("fit_cycles", [3, 4])
    t = merged["cycle_time"].values
    window = (t >= first - 1) & (t < last)
    ref = merged["force_history"].sel(domain_widths=largest).values[window]
    diff = [float(np.sqrt(np.nanmean((merged["force_history"].sel(domain_widths=b).values[window] - ref) ** 2))
                  / np.sqrt(np.nanmean(ref ** 2))) for b in boxes]
    ds["force_difference_to_largest"] = (("domain_widths",), diff,
                                         {"units": "1", "long_name": f"RMS(F - F[{largest}]) / RMS(F[{largest}]) "
                                                                     f"over cycles {first}-{last} (noise included)"})
    if "theta_real_body" in merged:  # the first harmonic: what Eq. 4.9 keeps of the force
        theta = merged["theta_real_body"] + 1j * merged["theta_imag_body"]
        ref_theta = theta.sel(domain_widths=largest)
        ds["theta_change_to_largest"] = (("domain_widths",), np.abs((theta - ref_theta) / ref_theta).values,
                                         {"units": "1", "long_name": f"|Theta - Theta[{largest}]| / |Theta[{largest}]|"})
    ds.attrs["largest_domain"] = largest
    ds.attrs["next_domain"] = by_area[-2] if len(by_area) > 1 else largest
    return ds


def compare_sweep(derived: xr.Dataset, reference: dict[str, xr.Dataset]) -> xr.Dataset:
    """Grid: a, b, c against Eq. 4.11 (goal: each within 15 %, R^2 >= 0.95), Re Theta against Re
    Gamma at the smallest KC of each beta (goal: 10 %) and Table 4.2's Eq. 4.11 column against
    this fit. Domain sweep: the next-to-largest box against the largest, Theta (5 %) and the RMS
    force (10 %)."""
    if _is_domain_sweep(derived):
        second = derived.attrs["next_domain"]
        source = "thesis Sec. 4.3.3 (Fig. 4.7: the box is chosen where the force stops changing)"
        pair = f"between the {second} and {derived.attrs['largest_domain']} boxes"
        metrics = [Metric("theta_change_next_box", float(derived["theta_change_to_largest"].sel(domain_widths=second)),
                          0.0, tolerance=0.05, uncertainty=0.0, source=source,
                          description=f"relative change of Theta (first harmonic) {pair}")]
        return comparison_dataset(metrics + [Metric(
            "force_change_next_box", float(derived["force_difference_to_largest"].sel(domain_widths=second)), 0.0,
            tolerance=0.10, uncertainty=0.0, source=source,
            description=f"RMS force difference {pair}, WCSPH pressure noise included")])
    if not _is_grid_sweep(derived):
        return comparison_dataset([])  # each case's own comparison is in the merged sweep
    eq = reference["thesis_eq_4_11"]
    metrics = []
    source = "thesis Eq. 4.11 (Sec. 4.3.4)"
    if "fit_a" in derived:
        for name in ("a", "b", "c"):
            ref = float(eq[name].values[0])
            v = derived[f"fit_{name}"]
            metrics.append(Metric(f"fit_{name}", float(v), ref, tolerance=0.15 * abs(ref),
                                  uncertainty=0.5 * (v.attrs["ci95_high"] - v.attrs["ci95_low"]), source=source,
                                  description=f"coefficient {name} of Im Delta = a beta^b (KC/2pi)^c"))
        metrics.append(Metric("fit_r2", float(derived["fit_r2"]), float(eq["R2"].values[0]),
                              tolerance=float(eq["R2"].values[0]) - 0.95, uncertainty=0.0, source=source,
                              description="R^2 of the fit (goal >= 0.95)"))
        table = reference["thesis_table_4_2"]
        for beta, kc, ours in zip(derived["table_beta"].values, derived["table_kc"].values,
                                  derived["table_this_fit"].values):
            match = np.flatnonzero(np.isclose(table["beta"].values, beta))
            if match.size:
                ref = float(table["im_delta_eq_4_11"].values[match[0]])
                metrics.append(Metric(f"table_4_2_beta{beta:g}", float(ours), ref, tolerance=0.15 * abs(ref),
                                      uncertainty=0.0, source="thesis Table 4.2 (Eq. 4.11 column)",
                                      description=f"-Im Delta at KC = 11.42 beta^-0.625 = {kc:.4f}"))
    for beta in derived["beta"].values:
        row = derived.sel(beta=beta)
        ok = row["status"].values == "done"
        if not ok.any():
            continue
        kc = row["KC"].values[ok].min()
        case = row.sel(KC=kc)
        gamma = float(case["gamma_real"])
        metrics.append(Metric(f"re_theta_beta{beta:g}_smallest_kc", float(case["theta_real_body"]), gamma,
                              tolerance=0.10 * abs(gamma), uncertainty=0.0,
                              source="Sader (1998), doi:10.1063/1.368002 (sphlab.sader)",
                              description=f"added mass at KC = {kc:.3f} against Re Gamma"))
    return comparison_dataset(metrics)


def figures_sweep(derived: xr.Dataset, comparison: xr.Dataset, outdir: Path) -> list[Path]:
    """Grid: Figs. 4.2-4.6 (fields at beta = 976), 4.8-4.12 and Table 4.2; domain sweep: Fig. 4.7."""
    from sphlab.studies import _lamina_figures as figs

    if _is_domain_sweep(derived):
        return figs.domain_force_histories(derived, Path(outdir))
    if not _is_grid_sweep(derived):
        return figs.theta_along_axis(derived, Path(outdir))
    return figs.grid_figures(derived, comparison, Path(outdir))
