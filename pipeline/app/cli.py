"""The ``gaitzmp`` command line: parses arguments and calls the library, nothing more.

Each command imports what it uses inside its function (each such import says ``lazy``): ``gaitzmp --help``
and a command's argument errors then answer in 0.2 s, without loading SciPy's interpolation, IPOPT, MuJoCo,
matplotlib or Dask (1.2 s with them all imported at the top, measured with `time gaitzmp --help`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pipeline.app.examples import EXAMPLES, RAW, command_parser
from pipeline.app.options import check_number, check_output, check_positive, check_range, parse_thresholds
from pipeline.errors import InputError
from pipeline.solve.status import Status

EXIT_OK, EXIT_INPUT, EXIT_FAILED, EXIT_INTERRUPTED = 0, 2, 3, 130


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit code 2."""

    def error(self, message: str):
        self.exit(EXIT_INPUT, f"gaitzmp: error: command line: {message}\n")


def _cmd_model(args: argparse.Namespace) -> int:
    from pipeline.scenario.reader import default_scenario, load_scenario  # lazy
    from validate.mjcf import build_model, model_table, write_mjcf  # lazy

    check_output(args.output, "file")
    if args.scenario:
        if any(v is not None for v in (args.body, args.mass, args.height, args.slope, args.friction)):
            raise InputError("command line", "--body/--mass/--height/--slope/--friction",
                             "give either a scenario (its body and ground) or body/ground options, not both")
        scenario = load_scenario(args.scenario)
    else:
        from pipeline.model.body import HEIGHT_RANGE_M, MASS_RANGE_KG  # lazy
        from pipeline.scenario.reader import MAX_SLOPE_RAD  # lazy
        check_range("--mass", args.mass, MASS_RANGE_KG)
        check_range("--height", args.height, HEIGHT_RANGE_M)
        check_range("--slope", args.slope, (-MAX_SLOPE_RAD, MAX_SLOPE_RAD))
        check_range("--friction", args.friction, (1e-6, 10.0))
        scenario = default_scenario(args.body or "human13", args.mass, args.height,
                                    0.0 if args.slope is None else args.slope,
                                    1.0 if args.friction is None else args.friction)
    body = scenario.body()
    write_mjcf(body, scenario, args.output)
    print(model_table(build_model(body, scenario), body))
    print(f"wrote {args.output}")
    return EXIT_OK


def _cmd_scenarios(args: argparse.Namespace) -> int:
    from pipeline.scenario.data import describe_loads  # lazy
    from pipeline.scenario.reader import builtin_names, example_paths, load_scenario  # lazy

    print(f"{'name':<12} {'loads':<34} {'slope':>6} {'stages':>6} {'total s':>8}")
    for name in builtin_names():
        sc = load_scenario(name)
        loads = describe_loads(sc.loads)
        total = "free" if sc.total_time is None else f"{sc.total_time:g}"
        print(f"{name:<12} {loads:<34} {sc.slope:6.2f} {len(sc.pattern):6d} {total:>8}")
    examples = example_paths()
    if examples:
        print("\nexamples (gaitzmp run PATH):")
    for path in examples:
        print(f"{path}\n    {describe_loads(load_scenario(str(path)).loads)}")
    return EXIT_OK


def _cmd_optimize(args: argparse.Namespace) -> int:
    from pipeline.app import console  # lazy
    from pipeline.app.run import optimize_to  # lazy
    from pipeline.scenario.reader import load_scenario  # lazy

    scenario = load_scenario(args.scenario, body=args.body)
    check_positive("--max-iterations", args.max_iterations)
    out = args.output or default_output(scenario.name, args.body)
    check_output(out, "directory")
    verbose, quiet = args.verbose, args.quiet

    printed = [-1]

    def log(rec):
        # a phase's last iterate and the next phase's start share one number: print it once
        if not quiet and (verbose or rec.iteration % 10 == 0) and rec.iteration != printed[0]:
            printed[0] = rec.iteration
            print(f"  iter {rec.iteration:4d}  cost {rec.cost:+.6e}  max violation {rec.max_violation:9.3e}"
                  f"  {rec.wall_time_s:6.2f} s", flush=True)

    if not quiet:
        print(f"optimizing {scenario.name} ({scenario.source}) with {args.backend or scenario.optimizer['backend']}")
    prediction, summary = optimize_to(scenario, out, backend=args.backend, max_iterations=args.max_iterations,
                                      log=log, gradient_check=args.check_gradients)
    for check in prediction.gradient_checks:
        print(f"  gradient check {check}")
    if not quiet:
        console.print_summary(summary, out)
    if not summary["converged"] and summary["status"] != Status.INTERRUPTED:
        console.print_violation_report(summary, sys.stdout if not quiet else sys.stderr)
    if args.check_gradients and not all(c.passed for c in prediction.gradient_checks):
        print("gaitzmp: error: analytical derivatives disagree with finite differences", file=sys.stderr)
        return EXIT_FAILED
    if summary["status"] == Status.INTERRUPTED:
        return EXIT_INTERRUPTED
    return EXIT_OK if summary["converged"] else EXIT_FAILED


def _cmd_validate(args: argparse.Namespace) -> int:
    from pipeline.app.run import validate_directory  # lazy
    from validate.compare import DEFAULT_THRESHOLDS  # lazy

    thresholds = parse_thresholds(args.threshold or [], DEFAULT_THRESHOLDS)
    gain = getattr(args, "feedback_gain", 1.0)
    check_number("--feedback-gain", gain, 100.0)
    validation, _ = validate_directory(args.directory, thresholds, gain)
    print(f"{'check':<32} {'value':>12} {'threshold':>12}  result")
    for c in validation.checks:
        value = str(c.value) if isinstance(c.value, bool) else f"{c.value:.4g}"
        limit = str(c.threshold) if isinstance(c.threshold, bool) else f"{c.threshold:.4g}"
        verdict = "info" if c.threshold == float("inf") else ("pass" if c.passed else "FAIL")
        print(f"{c.name:<32} {value:>12} {limit:>12}  {verdict}")
    stopped = validation.extra.get("replay_diverged_at_s")
    if stopped is not None:
        print(f"replay stopped at t = {stopped:.3f} s: the simulated body could not follow the plan")
    print(f"replay {validation.extra['replay_wall_time_s']:.2f} s; wrote {Path(args.directory) / 'validation.json'}")
    if not validation.passed:
        print(f"gaitzmp: validation failed: {', '.join(validation.failed())}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    """Optimize, then validate the result directory: one exit code."""
    code = _cmd_optimize(args)
    if code != EXIT_OK:
        return code
    from pipeline.scenario.reader import load_scenario  # lazy

    args.directory = args.output or default_output(load_scenario(args.scenario, body=args.body).name, args.body)
    args.threshold = None
    code = _cmd_validate(args)
    try:
        _cmd_report(args)
    except InputError as exc:                 # plots are optional: say why there are none, keep the exit code
        print(f"gaitzmp: no report: {exc}", file=sys.stderr)
    return code


def _cmd_report(args: argparse.Namespace) -> int:
    from pipeline.app.run import report_directory  # lazy

    written = report_directory(args.directory, getattr(args, "frames", "spread"))
    if not getattr(args, "quiet", False) or args.command == "report":
        print("wrote " + ", ".join(str(p) for p in written))
    return EXIT_OK


def _cmd_render(args: argparse.Namespace) -> int:
    from validate.plan import load_plan  # lazy
    from validate.report.render import MAX_FPS, MAX_PIXELS, render_video  # lazy

    check_output(args.output, "file")
    check_number("--fps", args.fps, MAX_FPS)
    check_number("--width", args.width, MAX_PIXELS)
    check_number("--height", args.height, MAX_PIXELS)
    info = render_video(load_plan(args.directory), args.output, source=args.source, fps=args.fps,
                        width=args.width, height=args.height)
    print(f"wrote {args.output}: {info['frames']} frames, {info['width']}x{info['height']} at {info['fps']:g} fps "
          f"({info['source']})")
    return EXIT_OK


def _cmd_export(args: argparse.Namespace) -> int:
    from pipeline.files.motion import load_motion  # lazy
    from validate.report.export import export  # lazy

    if args.output:
        check_output(args.output, "file")
    path = export(load_motion(args.directory), args.format, args.rate, args.output, args.names)
    print(f"wrote {path}")
    return EXIT_OK


#: The fastest playback ``gaitzmp view --speed`` takes: a 3 s walk in a tenth of a second.
MAX_VIEW_SPEED = 30.0


def _cmd_view(args: argparse.Namespace) -> int:
    from validate.report.render import has_display  # lazy

    check_number("--speed", args.speed, MAX_VIEW_SPEED)
    if not has_display():
        print("gaitzmp: view: no display (DISPLAY and WAYLAND_DISPLAY are unset); use 'gaitzmp render' instead",
              file=sys.stderr)
        return EXIT_INPUT
    from validate.plan import load_plan  # lazy
    from validate.report.render import view  # lazy

    view(load_plan(args.directory), args.speed)
    return EXIT_OK


def _cmd_sweep(args: argparse.Namespace) -> int:
    from collections import Counter

    from pipeline.app import console  # lazy
    from pipeline.app.sweep import SweepOptions, run_sweep  # lazy
    from pipeline.app.sweepfile import load_sweep  # lazy

    check_positive("--max-iterations", args.max_iterations)
    if args.point_timeout is not None and not args.point_timeout > 0:
        raise InputError("command line", "--point-timeout", f"expected seconds > 0, got {args.point_timeout:g}")
    check_positive("--workers", args.workers)
    if args.serial and (args.scheduler or args.scheduler_file or args.workers):
        raise InputError("command line", "--serial", "runs in this process: give no --scheduler, --scheduler-file "
                         "or --workers with it")
    if args.scheduler_file and not Path(args.scheduler_file).is_file():
        raise InputError(args.scheduler_file, "", "no such scheduler file (written by 'dask scheduler "
                         "--scheduler-file FILE')")
    sweep = load_sweep(args.sweep)
    out = Path(args.output or f"runs/{sweep.name}")
    check_output(out, "directory")
    options = SweepOptions(validate=not args.no_validate, report=not args.no_report, warm_start=args.warm_start,
                           backend=args.backend, max_iterations=args.max_iterations,
                           point_timeout_s=args.point_timeout)
    where = ("this process, one point at a time" if args.serial else args.scheduler or args.scheduler_file
             or "a local Dask cluster")
    if not args.quiet:
        print(f"sweep {sweep.name} ({sweep.source}): {_count(len(sweep.points), 'point')} of {Path(sweep.base).stem}, "
              f"{sweep.mode} of {', '.join(sweep.axes)}; on {where}; into {out}", flush=True)
    progress = None if args.quiet else console.SweepProgress(len(sweep.points))
    try:
        outcome = run_sweep(sweep, out, options, scheduler=args.scheduler, scheduler_file=args.scheduler_file,
                            workers=args.workers, serial=args.serial, progress=progress)
    finally:
        if progress is not None:
            progress.close()
    figure = console.sweep_figure(sweep, outcome)
    passed = sum(bool(r.get("passed")) for r in outcome.rows)
    statuses = Counter(r.get("status") for r in outcome.rows)
    print(f"sweep {sweep.name}: {passed} of {len(outcome.rows)} points passed ("
          + ", ".join(f"{n} {s}" for s, n in statuses.items()) + f"); ran {outcome.ran}, skipped "
          f"{outcome.skipped} finished before; {outcome.wall_time_s:.1f} s; wrote {out / 'sweep.csv'}, "
          f"sweep.json{', sweep.png' if figure else ''}")
    for r in outcome.rows:
        if not r.get("passed") and r.get("status") != "not run":
            why = r.get("error") or r.get("validation_failed") or r.get("message", "")
            print(f"  {r['dir']}: {r['status']}{': ' + why if why else ''}", file=sys.stderr)
    if outcome.interrupted:
        print("gaitzmp: sweep interrupted; the finished points are kept: the same command resumes",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK if outcome.all_passed else EXIT_FAILED


def default_output(name: str, body: str | None) -> str:
    """The run directory of a scenario when none is given: ``runs/<name>``, ``runs/<name>-<body>`` with ``--body``
    (so that one scenario on two bodies keeps both)."""
    return f"runs/{name}" if body is None else f"runs/{name}-{Path(body).stem}"


def _count(n: int, noun: str) -> str:
    """``1 point``, ``2 points``."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _optimize_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``optimize`` (and ``run``)."""
    from pipeline.solve.backends import BACKENDS  # lazy

    p.add_argument("scenario", help="built-in scenario name or YAML file")
    p.add_argument("-o", "--output", help="output directory [runs/<name>]")
    p.add_argument("--body", help="body model name or YAML file in place of the scenario's (e.g. human15, the "
                   "body with toes) [scenario's]")
    p.add_argument("--backend", choices=list(BACKENDS), help="optimizer [scenario's]")
    p.add_argument("--max-iterations", type=int, help="iteration limit per continuation phase [scenario's]")
    p.add_argument("--check-gradients", action="store_true",
                   help="check the analytical derivatives against finite differences at the initial guess")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--quiet", action="store_true", help="print nothing but errors (and run's check table)")
    g.add_argument("--verbose", action="store_true", help="print every iteration")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("gaitzmp")
    except PackageNotFoundError:              # run from a source tree that was not installed
        return "unknown (not installed)"


def _run_directory_command(sub, name: str, description: str) -> argparse.ArgumentParser:
    """A command that reads a run directory (its first argument)."""
    p = command_parser(sub, name, description)
    p.add_argument("directory", help="a directory written by 'gaitzmp optimize'")
    return p


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="gaitzmp", description="Predict gait-driven human motion by ZMP-based optimization and "
                     "validate it in MuJoCo.", epilog=EXAMPLES[""], formatter_class=RAW)
    parser.add_argument("--version", action="version", version=f"gaitzmp {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = command_parser(sub, "model", "write the MJCF model of a body (and scenario) and print a table")
    p.add_argument("scenario", nargs="?", help="scenario name or YAML file (default: the body model's defaults)")
    p.add_argument("-o", "--output", default="model.xml", help="MJCF file to write [model.xml]")
    p.add_argument("--body", help="body model name or YAML file, without a scenario [human13]")
    p.add_argument("--mass", type=float, help="body mass in kg [model default]")
    p.add_argument("--height", type=float, help="body height in m [model default]")
    p.add_argument("--slope", type=float, help="ground slope in rad [0]")
    p.add_argument("--friction", type=float, help="ground friction coefficient [1]")
    p.set_defaults(run=_cmd_model)

    p = command_parser(sub, "scenarios", "list the built-in scenarios")
    p.set_defaults(run=_cmd_scenarios)

    p = command_parser(sub, "optimize", "optimize the motion of a scenario and write the result files")
    _optimize_arguments(p)
    p.set_defaults(run=_cmd_optimize)

    p = _run_directory_command(sub, "validate", "replay an optimize output directory in MuJoCo and check it")
    p.add_argument("--threshold", action="append", metavar="NAME=VALUE", help="override a check's threshold")
    p.add_argument("--feedback-gain", type=float, default=1.0, metavar="F",
                   help="scale the replay controller's feedback gains (0.5: half as stiff) [1]")
    p.set_defaults(run=_cmd_validate)

    p = _run_directory_command(sub, "report", "draw frames.png, zmp.png, joints.png, torques.png, realism.png and "
                       "report.html (one self-contained page)")
    p.add_argument("--frames", choices=("spread", "overlay"), default="spread",
                   help="frames.png: figures spread along the ground (default) or overlaid at their true places")
    p.set_defaults(run=_cmd_report)

    p = _run_directory_command(sub, "render", "render the planned or replayed motion to a video (.mp4 or .gif)")
    p.add_argument("-o", "--output", required=True, help="video file, .mp4 or .gif")
    p.add_argument("--source", choices=["plan", "replay"], default="plan",
                   help="the optimized spline, or the MuJoCo replay of 'gaitzmp validate' [plan]")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second [30]")
    p.add_argument("--width", type=int, default=640, help="pixels [640]")
    p.add_argument("--height", type=int, default=360, help="pixels [360]")
    p.set_defaults(run=_cmd_render)

    p = _run_directory_command(sub, "export", "export the motion as an OpenSim .mot or a resampled CSV")
    p.add_argument("--format", choices=["mot", "csv"], required=True, help="file format")
    p.add_argument("--rate", type=float, default=100.0, help="samples per second [100]")
    p.add_argument("--names", choices=["gaitzmp", "opensim"], default="gaitzmp",
                   help="column names: gaitzmp's coordinates, or OpenSim's gait models' names, signs and gravity "
                        "frame (hip_flexion_r, knee_angle_r, pelvis_tilt, ...; .mot only) [gaitzmp]")
    p.add_argument("-o", "--output", help="file to write [DIR/motion.mot (motion_opensim.mot with --names "
                   "opensim) or DIR/motion_<rate>hz.csv]")
    p.set_defaults(run=_cmd_export)

    p = _run_directory_command(sub, "view", "play the motion in MuJoCo's viewer (needs a screen)")
    p.add_argument("--speed", type=float, default=1.0, help="playback speed [1]")
    p.set_defaults(run=_cmd_view)

    p = command_parser(sub, "run", "optimize a scenario, validate it in MuJoCo, draw the report")
    _optimize_arguments(p)
    p.set_defaults(run=_cmd_run)

    from pipeline.solve.backends import BACKENDS  # lazy

    p = command_parser(sub, "sweep", "run every point of a sweep file (optimize, validate, draw) on Dask")
    p.add_argument("sweep", help="sweep YAML file (base scenario and axes)")
    p.add_argument("-o", "--output", help="output directory [runs/<sweep name>]")
    p.add_argument("--no-validate", action="store_true", help="optimize only, no MuJoCo replay")
    p.add_argument("--no-report", action="store_true", help="no figures per point (sweep.png is drawn)")
    p.add_argument("--warm-start", choices=["none", "neighbour"], default="none",
                   help="start a point from its nearest converged neighbour's solution [none: the generic guess]")
    p.add_argument("--backend", choices=list(BACKENDS), help="optimizer [each scenario's]")
    p.add_argument("--max-iterations", type=int, help="iteration limit per continuation phase [scenario's]")
    p.add_argument("--point-timeout", type=float, metavar="S",
                   help="stop a point's optimization after S seconds (status timeout) [none]")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://HOST:8786")
    g.add_argument("--scheduler-file", metavar="FILE", help="an existing Dask scheduler's file")
    p.add_argument("--workers", type=int, help="worker processes of the local cluster [one per core]")
    p.add_argument("--serial", action="store_true", help="no Dask: the points one after the other in this process")
    p.add_argument("--quiet", action="store_true", help="no progress: the summary and the failures only")
    p.set_defaults(run=_cmd_sweep)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    if "mujoco" not in sys.modules:           # MuJoCo reads MUJOCO_GL once, when first imported
        from validate.gl import choose_backend  # lazy

        choose_backend()
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except InputError as exc:
        print(f"gaitzmp: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except ArithmeticError as exc:            # NaN/Inf at the initial guess (NonFiniteError): nothing to solve
        print(f"gaitzmp: error: {args.command}: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:                 # outside a solve (which keeps its best point itself)
        print("gaitzmp: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
