"""How the solve scales with the number of stages: walks of 2 to 128 steps at one pace (docs/benchmarks.md#scale).

Each walk is the built-in ``walk`` with its stepping pattern lengthened: ``LDS,
LSS, RDS, RSS, ...`` ending in ``LDS`` (``1 + 2 * steps`` stages), 0.65 s and
0.5 m per step (the total time and the left toe's end target scale with the
steps), everything else the built-in's (steady ends, the default weights).
Each is optimized from its generic initial guess with ``pipeline.predict.strategy``.
Every run is a process of its own, so that its peak memory (the
resident set's high-water mark, ``ru_maxrss``) is its own.  One row per
length: stages, steps, iterations, solve s (median of ``--repeats`` runs), s
per iteration, peak memory [MB], status; then the exponents of a
least-squares fit ``value ~ stages^k`` (log-log) of the time per iteration,
of the solve time and of the peak memory, from 9 stages up (the smallest
walks are dominated by fixed costs).

Run: ``python benchmarks/bench_scale.py`` (about 8 minutes), or
``--steps 2 4 8 --repeats 3``; ``--body human15`` on the body with toes.
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np

from pipeline.predict.strategy import predict
from pipeline.scenario.data import BoundaryCondition
from pipeline.scenario.reader import load_scenario

STEP_TIME_S, STEP_LENGTH_M = 0.65, 0.5


def walk_of(steps: int, body: str | None = None):
    """The built-in walk with ``steps`` steps (``1 + 2 * steps`` pattern stages; ``1 + 3 * steps`` stages when
    the feet roll, on a body with toes) at 0.65 s and 0.5 m per step, on ``body`` (None: the walk's)."""
    base = load_scenario("walk", body=body)
    pattern = ["LDS"]
    for i in range(steps):
        pattern += ["LSS", "RDS"] if i % 2 == 0 else ["RSS", "LDS"]
    boundary = tuple(BoundaryCondition(**{**bc.__dict__, "x": STEP_LENGTH_M * steps}) if bc.at == "end" else bc
                     for bc in base.boundary)
    return replace(base, name=f"walk-{steps}", pattern=tuple(pattern), total_time=STEP_TIME_S * steps,
                   boundary=boundary)


def fit_exponent(stages, values) -> float:
    """``k`` of a least-squares fit ``log value = k log stages + c``."""
    return float(np.polyfit(np.log(stages), np.log(values), 1)[0])


def one_run(steps: int, body: str | None = None) -> dict:
    """Optimize the walk of ``steps`` steps in this process: iterations, solve time [s], status, peak memory [MB]."""
    scenario = walk_of(steps, body)
    t0 = time.perf_counter()
    pred = predict(scenario)
    return {"iterations": pred.result.iterations, "solve_s": time.perf_counter() - t0,
            "status": pred.result.status.value, "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, nargs="*", default=[2, 4, 8, 16, 32, 64, 128])
    parser.add_argument("--repeats", type=int, default=3, help="runs per length (the median is printed)")
    parser.add_argument("--max-repeat-s", type=float, default=60.0,
                        help="run a length only once when its first solve took longer than this [s]")
    parser.add_argument("--body", help="the body model of the walks [the walk's, human13]")
    parser.add_argument("--one", type=int, help=argparse.SUPPRESS)      # a child process: one run, as JSON
    args = parser.parse_args()
    if args.one is not None:
        print(json.dumps(one_run(args.one, args.body)))
        return
    body = ["--body", args.body] if args.body else []
    print(f"{'stages':>6} {'steps':>5} {'iterations':>10} {'solve s':>8} {'s/iteration':>11} {'peak MB':>8}  status")
    rows = []
    for steps in args.steps:
        runs = []
        for _ in range(args.repeats):
            out = subprocess.run([sys.executable, __file__, "--one", str(steps), *body], capture_output=True,
                                 text=True, check=True)
            runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
            if runs[0]["solve_s"] > args.max_repeat_s:
                break
        solve = statistics.median(r["solve_s"] for r in runs)
        peak = max(r["peak_mb"] for r in runs)
        iterations, status = runs[-1]["iterations"], runs[-1]["status"]
        stages = len(walk_of(steps, args.body).stages)
        rows.append((stages, solve, solve / max(iterations, 1), peak))
        print(f"{stages:>6} {steps:>5} {iterations:>10} {solve:>8.2f} {solve / max(iterations, 1):>11.4f} "
              f"{peak:>8.0f}  {status}{'' if len(runs) > 1 else '  (1 run)'}", flush=True)
    big = [r for r in rows if r[0] >= 9]
    if len(big) >= 2:
        st = [r[0] for r in big]
        print(f"exponent of s/iteration vs stages ({st[0]}-{st[-1]}): {fit_exponent(st, [r[2] for r in big]):.2f}")
        print(f"exponent of solve s vs stages ({st[0]}-{st[-1]}):     {fit_exponent(st, [r[1] for r in big]):.2f}")
        print(f"exponent of peak MB vs stages ({st[0]}-{st[-1]}):     {fit_exponent(st, [r[3] for r in big]):.2f}")


if __name__ == "__main__":
    main()
