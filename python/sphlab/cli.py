"""Command line: ``sphlab study NAME --preset P --out DIR``, ``sphlab figures``, ``sphlab list``."""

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
    args = parser.parse_args(argv)

    from sphlab import study

    if args.command == "list":
        for name, presets in study.available().items():
            print(f"{name}: {', '.join(presets)}")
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
