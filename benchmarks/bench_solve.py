"""Benchmark of one prediction per built-in: solve time and iterations against a baseline, in one process.

For each scenario, runs ``predict`` ``--repeats`` times with the defaults and
as many times with a baseline, alternating (so that the machine's drift falls
on both alike).  ``--baseline``:

- ``dense-rows`` (the default): every per-sample constraint row declares all
  13 coordinates of its four control points, where the rows of a foot
  point, a target and a task state declare only the coordinates they depend
  on (``Term.depends``, ``Layout.column_mask``; the trunk clearance too):
  the same values, about 30 %
  more Jacobian entries for IPOPT to copy and factorize;
- ``monotone``: IPOPT's default ``adaptive_mu_monotone_init_factor`` (0.8)
  instead of ``ipopt_backend.MONOTONE_MU_FACTOR``;
- ``--against DIR``: another checkout of gaitzmp (``git worktree add DIR REV``),
  both run in processes of their own, this checkout's and that one's
  ``pipeline`` on the path in turn: the same defaults before and after a
  change;
- ``--body MODEL``: the defaults on that body model (``human15``) against the scenario as written, on
  its own body (``human13``): what a body costs in solve time;
- ``pushoff``: the template's swinging foot leaving the ground with its heel
  up 0.35 rad (``PUSHOFF_BEFORE``) instead of ``template_feet.PUSHOFF_FOOT_ANGLE``
  (the posture term's reference is the template, so the costs differ too).

Prints per scenario the median wall time of each, iterations, time per
iteration, the cost and the ratios baseline / now of the wall time and of the
time per iteration (the iterations may differ: another rounding path).
``--profile`` then prints where one evaluation of the walk's problem goes
(``bench_core.median_time``: the median of 7 means of 30 calls of each part,
BLAS at one thread as ``predict`` runs it): the shared evaluation (B-spline
basis, kinematics, ZMP), the joint torques, the cost with its gradient, the
constraint values with their Jacobian values, the Gauss-Newton Hessian; and
building the problem.

Run: ``python benchmarks/bench_solve.py`` (about 3 minutes), or
``--scenarios walk push-250 --repeats 5``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from contextlib import contextmanager, nullcontext
from functools import partial
from pathlib import Path

import numpy as np
from bench_core import alternating, median_time, timed_prediction  # this folder's helpers (on the path as a script)
from threadpoolctl import threadpool_limits

from pipeline.formulation.layout import ACTIVE, Layout
from pipeline.predict.steps import build_problem
from pipeline.scenario.reader import builtin_names, load_scenario
from pipeline.solve import ipopt as ipopt_backend
from pipeline.template import feet as template_feet

#: IPOPT's own value of the option the ``monotone`` baseline changes.
IPOPT_DEFAULT_FACTOR = 0.8


@contextmanager
def _dense_rows():
    """Every row keeps all 13 coordinates of its control points (in ``structure`` and ``chain`` alike)."""
    keep = Layout.column_mask
    Layout.column_mask = lambda self, depends: np.ones((len(depends), ACTIVE * self.n_coord + self.time_width), bool)
    try:
        yield
    finally:
        Layout.column_mask = keep


@contextmanager
def _monotone():
    keep = ipopt_backend.MONOTONE_MU_FACTOR
    ipopt_backend.MONOTONE_MU_FACTOR = IPOPT_DEFAULT_FACTOR
    try:
        yield
    finally:
        ipopt_backend.MONOTONE_MU_FACTOR = keep


#: A shallower push-off for the template (``template_feet.PUSHOFF_FOOT_ANGLE`` is 0.5 rad): heel up 0.35 rad.
PUSHOFF_BEFORE = -0.35


@contextmanager
def _pushoff():
    keep = template_feet.PUSHOFF_FOOT_ANGLE
    template_feet.PUSHOFF_FOOT_ANGLE = PUSHOFF_BEFORE
    try:
        yield
    finally:
        template_feet.PUSHOFF_FOOT_ANGLE = keep


BASELINES = {"dense-rows": _dense_rows, "monotone": _monotone, "pushoff": _pushoff}


#: A prediction timed in a process of its own, with the ``pipeline`` of the checkout ``sys.argv[1]`` (whose
#: layout may be older: its ``predict`` and ``load_scenario`` are looked for where either layout keeps them).
IN_CHECKOUT = """
import json, sys, time
sys.path.insert(0, sys.argv[1])
try:
    from pipeline.predict.strategy import predict
    from pipeline.scenario.reader import load_scenario
except ImportError:
    from pipeline.predict import predict
    from pipeline.scenario import load_scenario
scenario = load_scenario(sys.argv[2])
begin = time.perf_counter()
pred = predict(scenario)
print(json.dumps([time.perf_counter() - begin, pred.result.iterations, float(pred.result.cost),
                  pred.result.status.value]))
"""
#: This checkout.
ROOT = Path(__file__).resolve().parents[1]


def _run_in(checkout: Path, name: str) -> tuple[float, int, float, str]:
    out = subprocess.run([sys.executable, "-c", IN_CHECKOUT, str(checkout), name], capture_output=True, text=True,
                         check=True, cwd=checkout)
    wall, it, cost, status = json.loads(out.stdout.strip().splitlines()[-1])
    return wall, it, cost, status


def _run(scenario, baseline=None) -> tuple[float, int, float, str]:
    with baseline() if baseline else nullcontext():
        return timed_prediction(scenario)


def profile(name: str = "walk") -> None:
    """Where one evaluation of a design vector goes (see the module docstring)."""
    from pipeline.formulation.evaluation import Evaluation
    from pipeline.model.torques import plan_torques

    scenario = load_scenario(name)
    t0 = time.perf_counter()
    problem, x0, _ = build_problem(scenario)
    build_s = time.perf_counter() - t0
    x = x0 * (1.0 + 1e-3 * np.random.default_rng(0).standard_normal(x0.shape))

    def cost():
        problem.evaluate(x).cost_cache = None
        problem.cost(x)

    def constraints():
        problem.evaluate(x).constraint_cache = None
        problem.constraint_values(x)

    def whole():
        problem._cache = None
        problem.cost(x)
        problem.constraint_values(x)
        problem.cost_hessian(x)

    with threadpool_limits(limits=1):
        ev = problem.evaluate(x)
        parts = {"evaluation (basis, kinematics, ZMP)": lambda: Evaluation(problem, x),
                 "joint torques with derivatives": lambda: plan_torques(problem, ev, derivatives=True),
                 "cost and gradient (torques cached)": cost,
                 "constraint values and Jacobians": constraints,
                 "Gauss-Newton Hessian": lambda: problem.cost_hessian(x),
                 "all of it, one new design vector": whole}
        print(f"\none evaluation of {name} ({len(problem.samples.weight)} samples, {problem.layout.n} variables); "
              f"building the problem took {build_s:.2f} s")
        for label, fn in parts.items():
            print(f"  {label:40s} {1e3 * median_time(fn, repeats=30):7.2f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="*", default=builtin_names())
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline", choices=sorted(BASELINES), default="dense-rows")
    parser.add_argument("--against", type=Path, metavar="DIR",
                        help="another checkout: both in processes of their own, instead of --baseline")
    parser.add_argument("--body", help="run 'now' on this body model, 'base' on the scenario's own (docstring)")
    parser.add_argument("--profile", action="store_true", help="also profile one evaluation of the walk")
    args = parser.parse_args()
    base = (f"the checkout {args.against}" if args.against
            else "the scenario's own body" if args.body else f"the baseline {args.baseline!r}")
    if args.body:
        print(f"now: on {args.body}")
    print(f"defaults against {base}; median of {args.repeats} alternating runs each")
    print(f"{'scenario':12s} {'now s':>6s} {'it':>4s} {'s/it':>6s} {'cost':>8s}   {'base s':>6s} {'it':>4s} "
          f"{'s/it':>6s} {'cost':>8s}   {'base/now':>8s} {'per it':>7s}")
    for name in args.scenarios:
        scenario = load_scenario(name)
        if args.body:
            runs = alternating({"now": partial(_run, load_scenario(name, body=args.body)),
                                "base": partial(_run, scenario)}, args.repeats)
        elif args.against:
            runs = alternating({"now": partial(_run_in, ROOT, name), "base": partial(_run_in, args.against, name)},
                               args.repeats)
        else:
            runs = alternating({"now": partial(_run, scenario),
                                "base": partial(_run, scenario, BASELINES[args.baseline])}, args.repeats)
        cols = []
        for label in ("now", "base"):
            wall = statistics.median(r[0] for r in runs[label])
            it, cost, status = runs[label][-1][1:]
            cols.append((wall, it, cost, status))
        (w1, i1, c1, s1), (w0, i0, c0, s0) = cols
        flag = "" if s1 == s0 == "converged" else f"  ({s1} / {s0})"
        per1, per0 = w1 / max(i1, 1), w0 / max(i0, 1)
        print(f"{name:12s} {w1:6.2f} {i1:4d} {per1:6.3f} {c1:8.5f}   {w0:6.2f} {i0:4d} "
              f"{per0:6.3f} {c0:8.5f}   {w0 / w1:7.2f}x {per0 / per1:6.2f}x{flag}", flush=True)
    if args.profile:
        profile()


if __name__ == "__main__":
    main()
