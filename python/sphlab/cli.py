"""Command line: ``sphlab study NAME --preset P --out DIR``, ``sphlab figures``, ``sphlab list``,
``sphlab regress NAME [--update --why "..."]``, ``sphlab report --from DIR --out DIR``."""

from __future__ import annotations

import argparse
import json
import sys


def _overrides(pairs: list[str]) -> dict:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep:
            raise SystemExit(f"--set expects KEY=VALUE, got {pair!r}")
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out


def _axes(pairs: list[str]) -> dict[str, list]:
    """--axis name=v1,v2,... -> {name: [v1, v2, ...]} with JSON-parsed values."""
    axes = {}
    for pair in pairs:
        key, sep, values = pair.partition("=")
        if not sep or not values:
            raise SystemExit(f"--axis expects NAME=V1,V2,..., got {pair!r}")
        axes[key] = [_overrides([f"v={v}"])["v"] for v in values.split(",")]
    return axes


def _print_comparison(comp, out: str, name: str) -> None:
    from sphlab.compare import format_table

    print(format_table(comp))
    if comp.attrs.get("result_kind") == "sweep":
        print(f"\nwall time {comp.attrs['wall_time_s']:.1f} s for {comp.attrs['cases']} cases")
    else:
        print(f"\nwall time {comp.attrs['wall_time_s']:.1f} s, {comp.attrs['particle_count']} particles, "
              f"{comp.attrs['steps']} steps, {comp.attrs['particle_steps_per_s']:.3g} particle-steps/s")
    print(f"results in {out}/{name}/")


def _cmd_study(args) -> int:
    from sphlab import study

    overrides = _overrides(args.set)
    if args.case is not None:
        overrides["case"] = args.case
    axes = study.sweep_axes(study.load(args.name), args.preset, overrides)
    if args.scheduler and not axes:
        print(f"sphlab study: {args.name!r} preset {args.preset!r} defines no sweep; --scheduler runs sweeps "
              "(use 'sphlab sweep NAME --axis KEY=V1,V2 --scheduler ADDRESS')", file=sys.stderr)
        return 2
    results = study.run_study(args.name, args.preset, args.out, threads=args.threads,
                              overrides=overrides, progress=not args.no_progress, force=args.force,
                              scheduler=args.scheduler, checkpoint_every=args.checkpoint_every,
                              adapt_threads=not args.fixed_threads)
    _print_comparison(results["comparison"], args.out, args.name)
    return 0


def _cmd_resume(args) -> int:
    from pathlib import Path

    from sphlab import study
    from sphlab.checkpoint import CheckpointError

    try:
        results = study.resume(args.directory, progress=not args.no_progress)
    except (FileNotFoundError, CheckpointError) as err:
        print(f"sphlab resume: {err}", file=sys.stderr)
        return 2
    directory = Path(args.directory)
    _print_comparison(results["comparison"], str(directory.parent), directory.name)
    return 0


def _run_sweep(name: str, preset: str, axes: dict, overrides: dict, args) -> int:
    from sphlab.sweep import Sweep, run_sweep

    ds = run_sweep(Sweep(name, preset, axes, overrides), out=args.out, scheduler=args.scheduler,
                   workers=getattr(args, "workers", None), threads_per_case=args.threads,
                   progress=not args.no_progress, force=args.force, adapt_threads=not args.fixed_threads)
    print(f"{ds.attrs['cases_done']} cases done, {ds.attrs['cases_failed']} failed; "
          f"merged results in {args.out}/{name}/sweep.nc")
    return 1 if ds.attrs["cases_failed"] else 0


def _cmd_sweep(args) -> int:
    try:
        overrides = _overrides(args.set)
        if getattr(args, "case", None) is not None:
            overrides["case"] = args.case
        return _run_sweep(args.name, args.preset, _axes(args.axis), overrides, args)
    except ConnectionError as err:
        print(f"sphlab sweep: {err}", file=sys.stderr)
        return 2


def _cmd_list(args) -> int:
    from sphlab import study

    for name, presets in study.available().items():
        print(f"{name}: {', '.join(presets)}")
    return 0


def _cmd_figures(args) -> int:
    from sphlab import study
    from sphlab.io import ResultFileError

    try:
        paths = study.redraw(args.name, args.source)
    except (FileNotFoundError, ResultFileError) as err:
        print(f"sphlab figures: {err}", file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0


def _cmd_regress(args) -> int:
    from sphlab import regress

    try:
        if not args.update:
            regress.load(args.name, args.dir)  # fail fast: unknown study or nothing stored
        results = regress.run_smoke(args.name)
    except (KeyError, FileNotFoundError, ValueError) as err:
        print(f"sphlab regress: {err.args[0] if err.args else err}", file=sys.stderr)
        return 2
    if args.update:
        if regress.path(args.name, args.dir).is_file():
            print(regress.format_diff(regress.check(args.name, results, args.dir)))
        print(f"updated {regress.update(args.name, args.why, results, args.dir)}")
        return 0
    mismatches = regress.check(args.name, results, args.dir)
    print(regress.format_diff(mismatches) if mismatches else f"{args.name}: regression values within tolerance")
    return 1 if mismatches else 0


def _cmd_report(args) -> int:
    from sphlab.report import write_report

    try:
        paths = write_report(args.source, args.out)
    except FileNotFoundError as err:
        print(f"sphlab report: {err}", file=sys.stderr)
        return 2
    print("\n".join(str(p) for p in paths))
    return 0


def _run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("name")
    p.add_argument("--preset", default="quick")
    p.add_argument("--out", default="results")
    p.add_argument("--threads", type=int, default=None, help="engine threads (per case in a sweep)")
    p.add_argument("--fixed-threads", action="store_true",
                   help="keep the thread count fixed (by default a run uses fewer threads while other "
                        "processes share its cores; results are the same bitwise)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a preset parameter (JSON value)")
    p.add_argument("--case", default=None, help="shorthand for --set case=CASE (studies with several cases, e.g. jet)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="an existing dask scheduler")
    p.add_argument("--checkpoint-every", type=float, default=None, metavar="T",
                   help="write OUT/NAME/checkpoint.nc every T simulated seconds (resume with 'sphlab resume')")
    p.add_argument("--force", action="store_true", help="run a preset marked too large for this machine")
    p.add_argument("--no-progress", action="store_true")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="sphlab", description="SPH validation workbench")
    sub = parser.add_subparsers(dest="command", required=True)
    _run_options(sub.add_parser("study", help="run a study: build, run, analyse, compare, figures"))
    p_res = sub.add_parser("resume", help="continue a study from DIR/checkpoint.nc (see study --checkpoint-every)")
    p_res.add_argument("directory", help="the study's result folder, e.g. results/dambreak")
    p_res.add_argument("--no-progress", action="store_true")
    p_sweep = sub.add_parser("sweep", help="run a study over parameter axes on dask (cached per case)")
    _run_options(p_sweep)
    p_sweep.add_argument("--axis", action="append", default=[], required=True, metavar="KEY=V1,V2,...")
    p_sweep.add_argument("--workers", type=int, default=None, help="local-cluster workers")
    p_fig = sub.add_parser("figures", help="redraw a study's figures from saved results")
    p_fig.add_argument("name")
    p_fig.add_argument("--from", dest="source", default="results")
    sub.add_parser("list", help="list studies and presets")
    p_reg = sub.add_parser("regress", help="check a study's smoke-preset values against regression/NAME.json")
    p_reg.add_argument("name")
    p_reg.add_argument("--update", action="store_true", help="store this run's values as the expected ones")
    p_reg.add_argument("--why", default=None, help="reason for --update, recorded in the file's history")
    p_reg.add_argument("--dir", default=None, help="stored-values folder (default: regression/ of the checkout)")
    p_rep = sub.add_parser("report", help="write report.md and report.html from saved results")
    p_rep.add_argument("--from", dest="source", default="results")
    p_rep.add_argument("--out", default="results")
    args = parser.parse_args(argv)
    if args.command == "regress" and args.update and not (args.why or "").strip():
        p_reg.error("--update needs --why \"reason\"")
    handlers = {"study": _cmd_study, "resume": _cmd_resume, "sweep": _cmd_sweep, "list": _cmd_list, "figures": _cmd_figures,
                "regress": _cmd_regress, "report": _cmd_report}
    return handlers[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
