"""The ``gaitzmp`` command line: parses arguments and calls the library, nothing more."""

from __future__ import annotations

import argparse
import sys

from pipeline.errors import InputError

EXIT_OK, EXIT_INPUT = 0, 2


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit code 2."""

    def error(self, message: str):
        self.exit(EXIT_INPUT, f"gaitzmp: error: command line: {message}\n")


def _cmd_model(args: argparse.Namespace) -> int:
    from pipeline.scenario import default_scenario, load_scenario
    from validate.mjcf import build_model, model_table, write_mjcf

    if args.scenario:
        scenario = load_scenario(args.scenario)
        if any(v is not None for v in (args.mass, args.height, args.slope, args.friction)):
            raise InputError("command line", "--mass/--height/--slope/--friction",
                             "give either a scenario or body/ground options, not both")
    else:
        from pipeline.body import HEIGHT_RANGE_M, MASS_RANGE_KG
        from pipeline.scenario import MAX_SLOPE_RAD
        _check_range("--mass", args.mass, MASS_RANGE_KG)
        _check_range("--height", args.height, HEIGHT_RANGE_M)
        _check_range("--slope", args.slope, (-MAX_SLOPE_RAD, MAX_SLOPE_RAD))
        _check_range("--friction", args.friction, (1e-6, 10.0))
        scenario = default_scenario(args.body, args.mass, args.height,
                                    0.0 if args.slope is None else args.slope,
                                    1.0 if args.friction is None else args.friction)
    body = scenario.body()
    write_mjcf(body, scenario, args.output)
    print(model_table(build_model(body, scenario), body))
    print(f"wrote {args.output}")
    return EXIT_OK


def _check_range(option: str, value, bounds) -> None:
    if value is not None and not bounds[0] <= value <= bounds[1]:
        raise InputError("command line", option, f"expected a value in [{bounds[0]:g}, {bounds[1]:g}], got {value:g}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="gaitzmp", description="Predict gait-driven human motion by ZMP-based "
                     "optimization and validate it in MuJoCo.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("model", help="write the MJCF model of a body (and scenario) and print a table")
    p.add_argument("scenario", nargs="?", help="scenario name or YAML file (default: the body model's defaults)")
    p.add_argument("-o", "--output", default="model.xml", help="MJCF file to write [model.xml]")
    p.add_argument("--body", default="human13", help="body model name or YAML file [human13]")
    p.add_argument("--mass", type=float, help="body mass in kg [model default]")
    p.add_argument("--height", type=float, help="body height in m [model default]")
    p.add_argument("--slope", type=float, help="ground slope in rad [0]")
    p.add_argument("--friction", type=float, help="ground friction coefficient [1]")
    p.set_defaults(run=_cmd_model)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except InputError as exc:
        print(f"gaitzmp: error: {exc}", file=sys.stderr)
        return EXIT_INPUT


if __name__ == "__main__":
    sys.exit(main())
