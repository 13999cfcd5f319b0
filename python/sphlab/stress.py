"""Stability suite (``make stress``): Courant sweeps, long runs, tensile instability, high Reynolds
number and violent impact, parameter extremes.

Each case is a function ``case_*(size, ...) -> dict`` returning one flat record: ``case``,
``parameters``, ``outcome``, ``cause``, ``steps``, ``wall_s`` and the case's measured quantities.
``outcome`` is "stable" (reached its end), "stopped" (the blow-up detector raised
:class:`~sphlab.errors.BlowUpError`; ``cause`` is its diagnostic) or "garbage" (non-finite or absurd
diagnostics were accepted: |rho/rho0 - 1| > 0.3 or a kinetic energy above 100 times the case's
energy scale; the detector must make that impossible). ``size`` "tiny" runs in seconds (the tests),
"full" is what ``make stress`` runs. Every run uses one thread (a few hundred to a few thousand
particles). ``python -m sphlab.stress --out DIR [--size tiny|full] [--only NAME ...]`` writes
``DIR/stress.nc`` (one variable per field over ``case``) and ``DIR/summary.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np
import xarray as xr
from scipy.spatial import cKDTree

from sphlab import geometry
from sphlab.engine import build_simulation
from sphlab.errors import BlowUpError
from sphlab.io import write_dataset
from sphlab.scene import (ArtificialViscosity, Domain, Fluid, LaminarViscosity, Output, Physics, Scene, Shifting,
                          SoundSpeed, Wall)
from sphlab.studies import dambreak

G, RHO0 = 9.81, 1000.0
XI = (0.1, 0.2, 0.3, 0.4, 0.6, 0.8, 1.0)  # Courant numbers searched, in this order
ABSURD_DENSITY, ABSURD_ENERGY = 0.3, 100.0
Record = dict[str, Any]
Sim = Any  # sphlab._engine.Simulation2D
SIZES: dict[str, dict[str, Any]] = {
    "tiny": {"dam_res": 8, "dam_T": 3.0, "tg_nx": 16, "tg_end": 0.3, "long_steps": 2_000, "tension_nx": 16,
             "tension_end": 1.0, "high_re": (1000.0,), "high_re_nx": 20, "high_re_end": 0.5, "impact_res": 8,
             "impact_U": (5.0,), "impact_end": 0.15, "extreme_res": 8, "extreme_T": 2.0,
             "extremes": ((0.0, 0.2), (5.0, 40.0), (1.0, 2.0))},
    "full": {"dam_res": 15, "dam_T": 4.0, "tg_nx": 32, "tg_end": 1.0, "long_steps": 100_000, "tension_nx": 30,
             "tension_end": 2.0, "high_re": (1000.0, 10000.0), "high_re_nx": 40, "high_re_end": 2.0,
             "impact_res": 15, "impact_U": (5.0, 10.0), "impact_end": 0.3, "extreme_res": 12, "extreme_T": 4.0,
             "extremes": ((0.0, 0.1, 0.2), (5.0, 10.0, 20.0, 40.0), (1.0, 1.5, 2.0))},
}


def viscosity(model: str, nu: float) -> ArtificialViscosity | LaminarViscosity | None:
    """"artificial" (alpha 0.01), "laminar" (kinematic viscosity ``nu``) or "none"."""
    return {"artificial": ArtificialViscosity(0.01), "laminar": LaminarViscosity(nu), "none": None}[model]


def dam_scene(resolution: int, end_T: float, **params: Any) -> Scene:
    """The dam-break study's scene (a = 0.146 m) without its probes."""
    scene = dambreak.build({"column_width": 0.146, "resolution": resolution, "end_T": end_T, "snapshots_T": [],
                            **params})
    scene.probes = []
    return scene


def taylor_green(nx: int, end: float, reynolds: float, model: str = "laminar",
                 shifting: Shifting | None = Shifting(10.0), **physics: Any) -> Scene:
    """Taylor-Green vortex, periodic unit box, U = 1, no background pressure (so p < 0 in half the box)."""
    dx = 1.0 / nx
    pts = geometry.box((0, 0), (1, 1), dx)
    x, z = pts[:, 0], pts[:, 1]
    u = np.column_stack([-np.cos(2 * np.pi * x) * np.sin(2 * np.pi * z), np.sin(2 * np.pi * x) * np.cos(2 * np.pi * z)])
    p = -RHO0 / 4 * (np.cos(4 * np.pi * x) + np.cos(4 * np.pi * z))
    return Scene(name="taylor_green", particle_spacing=dx, domain=Domain((0, 0), (1, 1), (True, True)),
                 physics=Physics(sound_speed=SoundSpeed(1.0, 10.0), gravity=(0.0, 0.0),
                                 viscosity=viscosity(model, 1.0 / reynolds), density_diffusion=0.1, shifting=shifting,
                                 **physics),
                 end_time=end, fluids=[Fluid(pts, velocity=u, pressure=p)])


def tank(dx: float, depth: float, width: float, tilt: float, model: str) -> Scene:
    """Closed tank (height 2 depth) holding water whose surface is tilted by +-``tilt`` at the side
    walls (0: still water), initialised with the hydrostatic pressure below that surface."""
    layers = geometry.wall_layers(dx, 1.5 * dx)
    pts = geometry.box((0, 0), (width, depth + tilt), dx)
    pts = pts[pts[:, 1] < depth + tilt * (2 * pts[:, 0] / width - 1)]
    surface = depth + tilt * (2 * pts[:, 0] / width - 1)
    pad = (layers + 1) * dx
    return Scene(name="tank", particle_spacing=dx, domain=Domain((-pad, -pad), (width + pad, 2 * depth + pad)),
                 physics=Physics(sound_speed=SoundSpeed(math.sqrt(G * depth), 10.0), viscosity=viscosity(model, 1e-6)),
                 end_time=1.0, fluids=[Fluid(pts, pressure=RHO0 * G * (surface - pts[:, 1]))],
                 walls=[Wall(geometry.tank_walls((0, 0), (width, 2 * depth), dx, layers, open_top=False))])


@dataclasses.dataclass
class Run:
    """What :func:`drive` saw: outcome, the detector's cause, and the samples taken."""

    outcome: str
    cause: str
    steps: int
    wall_s: float
    time: float
    samples: list[dict[str, float]]
    diagnostics: dict[str, np.ndarray]


def drive(scene: Scene, checkpoints: int = 20, measure: Callable[[Sim], dict[str, float]] | None = None,
          min_steps: int | None = None, energy_scale: float = math.inf) -> Run:
    """Run ``scene`` to its end time (or for at least ``min_steps`` steps) in ``checkpoints`` chunks,
    calling ``measure(sim)`` at the start and after each chunk; classify the outcome."""
    handle = build_simulation(scene, threads=1)
    sim = handle.simulation
    samples = [measure(sim)] if measure else []
    chunks: list[dict[str, np.ndarray]] = []
    outcome, cause, start = "stable", "", time.perf_counter()
    p = scene.physics
    chunk = p.courant * scene.smoothing_length / p.sound_speed_value * (min_steps or 0) / checkpoints
    try:
        k = 0
        while sim.step < min_steps if min_steps else k < checkpoints:
            k += 1
            sim.advance(sim.time + chunk if min_steps else scene.end_time * k / checkpoints)
            chunks.append(sim.take_diagnostics())
            if measure:
                samples.append(measure(sim))
    except BlowUpError as err:
        outcome, cause = "stopped", err.cause
        chunks.append(sim.take_diagnostics())
    diag = {key: np.concatenate([c[key] for c in chunks]) for key in chunks[0]}
    keys = ("kinetic_energy", "total_mass", "momentum", "max_density_deviation")
    finite = all(np.isfinite(diag[k]).all() for k in keys)
    if not finite or np.any(diag["max_density_deviation"] > ABSURD_DENSITY) or np.any(
            diag["kinetic_energy"] > ABSURD_ENERGY * energy_scale):
        outcome = "garbage"
    return Run(outcome, cause, int(sim.step), time.perf_counter() - start, float(sim.time), samples, diag)


def record(case: str, parameters: str, run: Run, **measured: Any) -> Record:
    """The flat record of one case."""
    return {"case": case, "parameters": parameters, "outcome": run.outcome, "cause": run.cause, "steps": run.steps,
            "wall_s": run.wall_s, "max_density_deviation": float(np.max(run.diagnostics["max_density_deviation"])),
            **measured}


def _fluid(sim: Sim) -> tuple[dict[str, np.ndarray], np.ndarray]:
    f = sim.fields()
    return f, f["kind"] == 0


def case_courant(size: str, flow: str, integrator: str, model: str) -> Record:
    """Search XI upwards for ``flow`` ("dambreak" or "taylor_green"); report the largest stable xi
    and the detector's cause at the first unstable one (none if all of XI are stable)."""
    s = SIZES[size]
    outcomes, steps, wall, first = [], 0, 0.0, None
    largest, cause, dev = math.nan, "", 0.0
    for xi in XI:
        if flow == "dambreak":
            scene = dam_scene(s["dam_res"], s["dam_T"], courant=xi, integrator=integrator)
            scene.physics = dataclasses.replace(scene.physics, viscosity=viscosity(model, 1e-6))
            scale = RHO0 * G * 0.146 ** 2 * 2 * 0.146 * 3  # M g H: M = rho a 2a, H = 3a
        else:
            scene = taylor_green(s["tg_nx"], s["tg_end"], 100.0, model, courant=xi, integrator=integrator)
            scale = 0.25 * RHO0
        run = drive(scene, checkpoints=5, energy_scale=scale)
        outcomes.append(f"{xi:g}:{run.outcome}")
        steps, wall = steps + run.steps, wall + run.wall_s
        dev = max(dev, float(run.diagnostics["max_density_deviation"].max()))
        if run.outcome != "stable":
            first, cause = run, run.cause
            break
        largest = xi
    last = first or run
    return {"case": f"courant_{flow}_{integrator}_{model}", "parameters": f"{flow} {integrator} viscosity={model}",
            "outcome": "garbage" if any(o.endswith("garbage") for o in outcomes) else last.outcome, "cause": cause,
            "steps": steps, "wall_s": wall, "max_density_deviation": dev, "xi_max_stable": largest,
            "xi_first_unstable": XI[len(outcomes) - 1] if first else math.nan,
            "stop_time": first.time if first else math.nan, "runs": " ".join(outcomes)}


def elastic_energy(rho: np.ndarray, m: np.ndarray, c: float, gamma: float = 7.0) -> float:
    """sum m e(rho) with e = int p/rho^2 drho for the Tait EOS (Eq. 2.28, no background pressure)."""
    x = rho / RHO0
    return float(np.sum(m * c * c / gamma * ((x ** (gamma - 1) - 1) / (gamma - 1) + 1 / x - 1)))


def case_long_run(size: str, kind: str) -> Record:
    """"sloshing" (inviscid, surface tilted by 0.02 m) or "hydrostatic" (alpha 0.01) in a closed
    0.2 x 0.2 m tank, 0.1 m deep, dx = 0.01 m (about 200 fluid particles), for ``long_steps`` steps.
    Energy = kinetic + m g z (datum: the floor) + Tait elastic energy of the fluid (the dynamic wall
    particles' compression is not counted); density noise = RMS of rho minus its least-squares fit by a
    quadratic in (x, z), / rho0."""
    s = SIZES[size]
    scene = tank(0.01, 0.1, 0.2, 0.02 if kind == "sloshing" else 0.0, "none" if kind == "sloshing" else "artificial")
    scene.output = Output(diagnostics_interval=0.05)
    c = scene.physics.sound_speed_value

    def measure(sim: Sim) -> dict[str, float]:
        f, fl = _fluid(sim)
        m, v, x, z, rho = f["mass"][fl], f["velocity"][fl], f["position"][fl, 0], f["position"][fl, 1], f["density"][fl]
        a = np.column_stack([np.ones_like(x), x, z, x * x, x * z, z * z])
        resid = rho - a @ np.linalg.lstsq(a, rho, rcond=None)[0]
        ke = 0.5 * float(np.sum(m * (v * v).sum(axis=1)))
        return {"energy": ke + G * float(np.sum(m * z)) + elastic_energy(rho, m, c), "kinetic": ke,
                "noise": float(np.sqrt(np.mean(resid ** 2))) / RHO0}

    mass0 = RHO0 * 0.01 ** 2 * len(scene.fluids[0].points)
    run = drive(scene, checkpoints=40, measure=measure, min_steps=s["long_steps"], energy_scale=mass0 * G * 0.2)
    e, ke, noise = (np.array([x[k] for x in run.samples]) for k in ("energy", "kinetic", "noise"))
    d, later = run.diagnostics, noise[1:] if len(noise) > 1 else noise
    return record(f"long_{kind}", f"{kind} tank, {len(scene.fluids[0].points)} fluid particles", run,
                  sim_time=run.time, mass_drift=float(np.ptp(d["total_mass"]) / d["total_mass"][0]),
                  fluid_count_change=int(np.ptp(d["fluid_count"])),
                  momentum_max=float(np.max(np.linalg.norm(d["momentum"], axis=1))) / (mass0 * math.sqrt(G * 0.1)),
                  energy_drift_end=(e[-1] - e[0]) / e[0], energy_drift_max=float(np.max(np.abs(e - e[0]))) / e[0],
                  kinetic_end_over_max=ke[-1] / max(ke.max(), 1e-300), noise_first=later[0], noise_end=later[-1],
                  noise_max=later.max(), density_deviation_min=float(d["max_density_deviation"].min()))


def clumping(sim: Sim, dx: float) -> dict[str, float]:
    """Nearest-neighbour distance / dx (periodic unit box): its minimum, the fraction of particles
    closer than 0.5 dx to another, and the minimum pressure / (rho U^2)."""
    f, fl = _fluid(sim)
    x = np.mod(f["position"][fl], 1.0)
    x[x >= 1.0] = 0.0
    nn = cKDTree(x, boxsize=1.0).query(x, k=2)[0][:, 1] / dx
    return {"min_pair": float(nn.min()), "close": float(np.mean(nn < 0.5)), "p_min": float(f["pressure"][fl].min())}


def case_tension(size: str, shifting: bool) -> Record:
    """Taylor-Green at Re = 1000 without background pressure (tension in half the box), without or with
    Shifting(2.0, anticlump=0.2); the clumping indicator is worst-over-time."""
    s = SIZES[size]
    scene = taylor_green(s["tension_nx"], s["tension_end"], 1000.0, shifting=Shifting() if shifting else None)
    run = drive(scene, checkpoints=10, measure=lambda sim: clumping(sim, scene.particle_spacing), energy_scale=250.0)
    later = run.samples[1:] or run.samples
    return record(f"tension_{'shifting' if shifting else 'plain'}",
                  f"Taylor-Green Re=1000 nx={s['tension_nx']} p_b=0 shifting={'(2.0, 0.2)' if shifting else 'none'}",
                  run, min_pair_dx=min(x["min_pair"] for x in later), min_pair_dx_end=later[-1]["min_pair"],
                  close_fraction_max=max(x["close"] for x in later), close_fraction_end=later[-1]["close"],
                  p_min_rhoU2=min(x["p_min"] for x in run.samples) / RHO0)


def case_high_re(size: str, reynolds: float) -> Record:
    """Taylor-Green at high Re with the default Shifting(); max speed vs exp(-8 pi^2 t / Re) and the
    pressure extremes. Periodic box: there is no wall to cross."""
    s = SIZES[size]
    scene = taylor_green(s["high_re_nx"], s["high_re_end"], reynolds, shifting=Shifting())

    def measure(sim: Sim) -> dict[str, float]:
        f, fl = _fluid(sim)
        return {"u": float(np.linalg.norm(f["velocity"][fl], axis=1).max()), "p_max": float(f["pressure"][fl].max()),
                "p_min": float(f["pressure"][fl].min())}

    run = drive(scene, checkpoints=10, measure=measure, energy_scale=250.0)
    exact = math.exp(-8 * math.pi ** 2 * run.time / reynolds)
    return record(f"high_re_{reynolds:g}", f"Taylor-Green Re={reynolds:g} nx={s['high_re_nx']}", run,
                  decay_error=run.samples[-1]["u"] / exact - 1, p_max_rhoU2=max(x["p_max"] for x in run.samples) / RHO0,
                  p_min_rhoU2=min(x["p_min"] for x in run.samples) / RHO0, walls_crossed=0)


def case_impact(size: str, velocity: float) -> Record:
    """Dam break whose column starts moving at ``velocity`` towards the right wall (c_s = 10 (U + sqrt(2 g 2a))).
    walls_crossed: most fluid particles found outside the tank interior [0, 4a] x [0, 3a] at any of 100
    checkpoints (beyond_wall_layer: past the first wall-particle layer, dx/2 further); pressure peaks at
    the checkpoints over fluid and over wall particles, / (rho c U) (water hammer: 1)."""
    s, a = SIZES[size], 0.146
    scene = dam_scene(s["impact_res"], 1.0)
    scene.end_time = s["impact_end"]
    scene.fluids[0].velocity = (velocity, 0.0)
    scene.physics = dataclasses.replace(scene.physics, sound_speed=SoundSpeed(velocity + math.sqrt(4 * G * a), 10.0))
    dx, hi = scene.particle_spacing, np.array([4 * a, 3 * a])

    def measure(sim: Sim) -> dict[str, float]:
        f, fl = _fluid(sim)
        x = f["position"][fl]
        return {"out": float(np.sum(np.any((x < 0) | (x > hi), axis=1))),
                "beyond": float(np.sum(np.any((x < -dx / 2) | (x > hi + dx / 2), axis=1))),
                "p_fluid": float(f["pressure"][fl].max()), "p_wall": float(f["pressure"][~fl].max())}

    run = drive(scene, checkpoints=100, measure=measure, energy_scale=RHO0 * 2 * a * a * (velocity ** 2 + G * 3 * a))
    ref = RHO0 * scene.physics.sound_speed_value * velocity
    return record(f"impact_U{velocity:g}", f"dam break a=0.146 m res={s['impact_res']} U0={velocity:g} m/s", run,
                  walls_crossed=int(max(x["out"] for x in run.samples)),
                  beyond_wall_layer=int(max(x["beyond"] for x in run.samples)),
                  p_peak_fluid_rhocU=max(x["p_fluid"] for x in run.samples) / ref,
                  p_peak_wall_rhocU=max(x["p_wall"] for x in run.samples) / ref)


def case_extreme(size: str, delta: float, coefficient: float, h_factor: float) -> Record:
    """Dam break with delta-SPH coefficient ``delta``, c_s = ``coefficient`` sqrt(2 g a), h/dx = ``h_factor``."""
    s = SIZES[size]
    scene = dam_scene(s["extreme_res"], s["extreme_T"], delta=delta, sound_speed_coefficient=coefficient,
                      smoothing_length_factor=h_factor)
    scene.physics = dataclasses.replace(scene.physics, allow_high_mach=True)
    run = drive(scene, checkpoints=5, energy_scale=RHO0 * G * 0.146 ** 2 * 2 * 0.146 * 3)
    return record(f"extreme_d{delta:g}_c{coefficient:g}_h{h_factor:g}",
                  f"dam break res={s['extreme_res']} delta={delta:g} c/U={coefficient:g} h/dx={h_factor:g}", run)


def cases(size: str) -> list[tuple[str, Callable[[], Record]]]:
    """Every case at ``size`` as (name, thunk)."""
    s = SIZES[size]
    out: list[tuple[str, Callable[[], Record]]] = [
        (f"courant_{f}_{i}_{m}", lambda f=f, i=i, m=m: case_courant(size, f, i, m))
        for f in ("dambreak", "taylor_green") for i in ("symplectic", "verlet") for m in ("artificial", "laminar", "none")]
    out += [(f"long_{k}", lambda k=k: case_long_run(size, k)) for k in ("sloshing", "hydrostatic")]
    out += [(f"tension_{n}", lambda b=b: case_tension(size, b)) for n, b in (("plain", False), ("shifting", True))]
    out += [(f"high_re_{re:g}", lambda re=re: case_high_re(size, re)) for re in s["high_re"]]
    out += [(f"impact_U{u:g}", lambda u=u: case_impact(size, u)) for u in s["impact_U"]]
    out += [(f"extreme_d{d:g}_c{c:g}_h{h:g}", lambda d=d, c=c, h=h: case_extreme(size, d, c, h))
            for d in s["extremes"][0] for c in s["extremes"][1] for h in s["extremes"][2]]
    return out


def run_cases(size: str = "tiny", only: list[str] | None = None, echo: bool = False) -> list[Record]:
    """Run the cases whose name starts with one of ``only`` (all if None)."""
    records = []
    for name, thunk in cases(size):
        if only is None or any(name.startswith(o) for o in only):
            records.append(thunk())
            if echo:
                r = records[-1]
                print(f"{name}: {r['outcome']} ({r['steps']} steps, {r['wall_s']:.1f} s)", flush=True)
    return records


def to_dataset(records: list[Record]) -> xr.Dataset:
    """One variable per field over ``case``; missing numbers are NaN, missing strings ""."""
    keys = list(dict.fromkeys(k for r in records for k in r if k != "case"))
    ds = xr.Dataset(coords={"case": [r["case"] for r in records]})
    for k in keys:
        vals = [r.get(k) for r in records]
        if all(v is None or isinstance(v, (int, float, np.number)) for v in vals):
            ds[k] = ("case", np.array([np.nan if v is None else float(v) for v in vals]))
        else:
            ds[k] = ("case", np.array(["" if v is None else str(v) for v in vals], dtype=object))
    return ds


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.3g}"
    return str(v)


def summary(records: list[Record], size: str) -> str:
    """A Markdown table, one row per case."""
    fixed = ("case", "parameters", "outcome", "cause", "steps", "wall_s")
    lines = [f"# Stress suite ({size})", "", "| case | parameters | outcome | cause | steps | wall (s) | measured |",
             "|---|---|---|---|---|---|---|"]
    for r in records:
        cause = r["cause"].split(":")[0].replace("|", "\\|")
        measured = ", ".join(f"{k}={_fmt(v)}" for k, v in r.items() if k not in fixed).replace("|", "\\|")
        lines.append(f"| {r['case']} | {r['parameters']} | {r['outcome']} | {cause} | {r['steps']} | "
                     f"{r['wall_s']:.1f} | {measured} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sphlab.stress", description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--size", choices=sorted(SIZES), default="full")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="case name prefixes (e.g. courant long_sloshing)")
    args = ap.parse_args(argv)
    start = time.perf_counter()
    records = run_cases(args.size, args.only, echo=True)
    if not records:
        ap.error(f"no case matches {args.only}; names: {', '.join(n for n, _ in cases(args.size))}")
    ds = to_dataset(records)
    ds.attrs.update(size=args.size, wall_time_s=time.perf_counter() - start)
    write_dataset(ds, args.out / "stress.nc")
    text = summary(records, args.size)
    (args.out / "summary.md").write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
