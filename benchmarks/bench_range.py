"""The feasible range, mapped: push force and slope sweeps, each point optimized and validated, beside statics.

For every push force (the push-250 scenario with its force changed) and every
slope (the climb-0.5 scenario with its slope changed) this runs what
``gaitzmp run`` runs: the optimization from the generic initial guess (with
the load continuation when the direct solve does not converge), the result
files, and MuJoCo's validation when it converged.  One row per point: status,
iterations, solve seconds, strategy, validation verdict (or the failed
checks), and for failures the diagnosis.  Beside it, the static limits
(``pipeline.analysis.statics``): the largest push and the steepest up- and downhill
slopes for which a standing posture within the joint ranges keeps the static
ZMP on a flat foot with the planning margins.

Run: ``python benchmarks/bench_range.py`` (about 6 minutes on 2 cores), or
``--forces 0 250 500 --slopes 0.3`` for a part of it, ``--no-validate`` to
skip MuJoCo, ``--free-ends`` to solve every point with the paper's free start
and end states instead of the scenarios' steady ones (docs/limits.md#heavy-push),
``--body human15`` on the body with toes.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from pipeline.analysis.statics import load_limit, reach_load_limit, slope_limit
from pipeline.app.run import write_run
from pipeline.model.zmp import AppliedLoad
from pipeline.predict.steps import options_for
from pipeline.predict.strategy import predict
from pipeline.scenario.reader import load_scenario


def run_point(scenario, validate: bool, workdir: Path, perturbation: tuple[float, int] | None = None) -> dict:
    """Optimize (and validate) one scenario, from its generic guess perturbed by ``perturbation`` (relative size,
    seed; ``predict``) if given, into ``workdir / name`` (``name + "-perturbed"`` then); the figures of its row."""
    t0 = time.perf_counter()
    pred = predict(scenario, perturbation=perturbation)
    solve_s = time.perf_counter() - t0
    out = workdir / (scenario.name + ("-perturbed" if perturbation else ""))
    summary = write_run(pred, out)
    row = {"status": summary["status"], "iterations": summary["iterations"], "solve_s": solve_s,
           "strategy": summary["strategy"]["name"], "validation": "-", "diagnosis": summary["diagnosis"],
           "cost": float(pred.result.cost)}
    if validate and summary["converged"]:
        from validate.compare import validate_plan
        from validate.plan import load_plan

        validation = validate_plan(load_plan(out))
        row["validation"] = "pass" if validation.passed else "FAIL " + ",".join(validation.failed())
    return row


def print_row(label: str, row: dict) -> None:
    print(f"{label:>10} {row['status']:>15} {row['iterations']:>6d} {row['solve_s']:>8.1f}  {row['strategy']:<32} "
          f"{row['validation']}", flush=True)
    for cause in row["diagnosis"]:
        print(f"{'':>10}   diagnosis: {cause}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--forces", type=float, nargs="*", default=list(np.arange(0.0, 801.0, 50.0)),
                        help="push forces [N] (push-250 with its force changed)")
    parser.add_argument("--slopes", type=float, nargs="*", default=[round(s, 1) for s in np.arange(-0.5, 0.61, 0.1)],
                        help="slopes [rad] (climb-0.5 with its slope changed)")
    parser.add_argument("--no-validate", action="store_true", help="optimize only")
    parser.add_argument("--free-ends", action="store_true", help="free start and end states (the paper's)")
    parser.add_argument("--body", help="the body model of both scenarios [theirs, human13]")
    args = parser.parse_args()
    ends = ("free", "free") if args.free_ends else None

    push = load_scenario("push-250", body=args.body)
    climb = load_scenario("climb-0.5", body=args.body)
    if ends is not None:
        push, climb = (replace(sc, boundary_states=ends) for sc in (push, climb))
    print(f"end states: push {'/'.join(push.boundary_states)}, climb {'/'.join(climb.boundary_states)}")
    factor, balance = load_limit(push, options_for(push))
    limit_n = factor * abs(push.loads[0].force[0])
    up, _ = slope_limit(climb, options_for(climb), +1.0)
    down, _ = slope_limit(climb, options_for(climb), -1.0)
    print(f"static limits: push {limit_n:.0f} N (90 %: {0.9 * limit_n:.0f} N); slopes {down:+.3f} .. {up:+.3f} rad")
    print(f"  at the push limit: {balance.as_dict()}")
    reach, at_reach = reach_load_limit(push, options_for(push))
    print(f"standing moves the ZMP over the whole foot up to a push of {reach * abs(push.loads[0].force[0]):.0f} N; "
          f"beyond, the gait must decelerate at every toe-off (see pipeline.analysis.statics)")
    good = {"push": [], "up": [], "down": []}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        print(f"\n{'push N':>10} {'status':>15} {'iter':>6} {'solve s':>8}  {'strategy':<32} validation")
        for force in args.forces:
            sc = replace(push, name=f"push-{force:g}", loads=(AppliedLoad("shoulder", (-force, 0.0)),))
            row = run_point(sc, not args.no_validate, work)
            print_row(f"{force:g}", row)
            if row["status"] == "converged" and row["validation"] in ("pass", "-"):
                good["push"].append(force)
        print(f"\n{'slope rad':>10} {'status':>15} {'iter':>6} {'solve s':>8}  {'strategy':<32} validation")
        for slope in args.slopes:
            # a scenario name has no '+' (pipeline.schema.check_name: result.json's name is read back by validate)
            sc = replace(climb, name=f"slope-{'up' if slope >= 0 else 'down'}-{abs(slope):.2f}", slope=slope)
            row = run_point(sc, not args.no_validate, work)
            print_row(f"{slope:+.2f}", row)
            if row["status"] == "converged" and row["validation"] in ("pass", "-"):
                good["up" if slope >= 0 else "down"].append(slope)
    print()
    verdict = "converges" + ("" if args.no_validate else " and validates")
    if args.forces:
        best = f"{max(good['push']):g} N" if good["push"] else "none"
        print(f"largest push that {verdict}: {best} of a static limit of {limit_n:.0f} N")
    if args.slopes:
        parts = []
        for side, ran, best, static in (("up", [s for s in args.slopes if s >= 0], max, up),
                                        ("down", [s for s in args.slopes if s < 0], min, down)):
            if ran:                                       # a side with no slope run is not reported
                found = f"{best(good[side]):+.2f} rad" if good[side] else "none"
                parts.append(f"{side} {found} (static {static:+.3f})")
        print("steepest slopes that converge" + ("" if args.no_validate else " and validate") + ": "
              + ", ".join(parts))


if __name__ == "__main__":
    main()
