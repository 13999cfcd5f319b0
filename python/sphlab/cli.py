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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="sphlab", description="SPH validation workbench")
    sub = parser.add_subparsers(dest="command", required=True)
    p_study = sub.add_parser("study", help="run a study: build, run, analyse, compare, figures")
    p_study.add_argument("name")
    p_study.add_argument("--preset", default="quick")
    p_study.add_argument("--out", default="results")
    p_study.add_argument("--threads", type=int, default=None)
    p_study.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                         help="override a preset parameter (JSON value)")
    p_study.add_argument("--force", action="store_true", help="run a preset marked too large for this machine")
    p_study.add_argument("--no-progress", action="store_true")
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

    from sphlab import study

    if args.command == "list":
        for name, presets in study.available().items():
            print(f"{name}: {', '.join(presets)}")
        return 0
    if args.command == "regress":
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
    if args.command == "report":
        from sphlab.report import write_report

        try:
            paths = write_report(args.source, args.out)
        except FileNotFoundError as err:
            print(f"sphlab report: {err}", file=sys.stderr)
            return 2
        print("\n".join(str(p) for p in paths))
        return 0
    if args.command == "figures":
        for path in study.redraw(args.name, args.source):
            print(path)
        return 0
    results = study.run_study(args.name, args.preset, args.out, threads=args.threads,
                              overrides=_overrides(args.set), progress=not args.no_progress, force=args.force)
    from sphlab.compare import format_table

    comp = results["comparison"]
    print(format_table(comp))
    print(f"\nwall time {comp.attrs['wall_time_s']:.1f} s, {comp.attrs['particle_count']} particles, "
          f"{comp.attrs['steps']} steps, {comp.attrs['particle_steps_per_s']:.3g} particle-steps/s")
    print(f"results in {args.out}/{args.name}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
