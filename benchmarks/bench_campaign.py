"""Scenarios nobody wrote for the tests: random bodies, loads, slopes, patterns and tasks, each optimized and validated.

From a seed this draws ``--count`` scenarios of the kinds a user writes,
each as a YAML file (kept with ``--keep DIR``) read by the same loader as
``gaitzmp``: level walks (9, 5 and 17 stages, right foot first, from and to
rest), pushes and pulls at the shoulder (up to half the body weight, some
on a slope), climbs and descents, a box carried in both hands from rest at
a table to rest at a shelf (with the strength limit), a bag in one hand.
Bodies 55-105 kg and 1.55-1.95 m; steps of 0.40-0.60 m for a 1.75 m body,
scaled by the height; paces 0.55-1.0 m/s (the total time kept within what the
pattern's duration bounds allow).  Every one is optimized
from its generic initial guess and, when it converged, validated in MuJoCo:
one row each (status, iterations, solve s, strategy, validation or the
failed checks; a scenario the loader refuses or a solve that raises is an
``error`` row, and the campaign goes on), then the count of each verdict per
kind.

``--perturb SEED`` solves each scenario again from its guess perturbed by
1e-9 (relative, seeded: another machine's rounding, as test_robustness) and
prints whether the verdict is the same and how far apart the two costs are
(the same motion: within 0.5 %), then the count of verdict changes.
``--only walk-rest,pickup`` draws those kinds alone; ``--standing-ends``
starts and ends the tasks at rest on standing stages (``LST``);
``--no-strength-limit`` carries the boxes without the strength limit (as a
scenario does that does not ask for it); ``--body human15`` draws the same
scenarios on the body with toes.  ``--wide``
draws past those ranges: bodies 40-140 kg and 1.40-2.05 m (BMI 15-40),
walks of 25 and 33 stages too, pushes, pulls, climbs and carries of 17
stages too, ground friction 0.5-1.2, 6-16 samples per stage, pushes to 0.55
body weights (the steady push's frontier is about 0.7, docs/limits.md#heavy-push).

Run: ``python benchmarks/bench_campaign.py --seed 1 --count 24`` (about
4 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import collections
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

from pipeline.scenario.reader import DURATION_DEFAULTS, load_scenario, total_time_range

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_range import run_point  # noqa: E402  (the same optimize-and-validate step as the range map)

KINDS = ("walk", "walk-5", "walk-17", "walk-right-first", "walk-rest", "push", "push-slope", "pull", "climb",
         "pickup", "one-hand")
TYPES = ("LDS", "LSS", "RDS", "RSS")
MIRROR = {"LDS": "RDS", "LSS": "RSS", "RDS": "LDS", "RSS": "LSS"}


def _body(rng: np.random.Generator, wide: bool) -> tuple[float, float]:
    """Mass [kg] and height [m]; ``wide``: 40-140 kg, 1.40-2.05 m with a body-mass index of 15-40."""
    if not wide:
        return round(float(rng.uniform(55.0, 105.0)), 1), round(float(rng.uniform(1.55, 1.95)), 2)
    height = round(float(rng.uniform(1.40, 2.05)), 2)
    lo, hi = max(40.0, 15.0 * height ** 2), min(140.0, 40.0 * height ** 2)
    return round(float(rng.uniform(lo, hi)), 1), height


def draw(rng: np.random.Generator, index: int, kinds=KINDS, standing: bool = False, wide: bool = False,
         strength: bool = True) -> dict:
    """One random scenario document (the YAML schema of ``models/scenarios``) of one of ``kinds``; with
    ``standing``, a task at rest (``walk-rest``, ``pickup``) starts and ends on standing stages (``LST``);
    with ``wide``, the ranges of the module docstring's ``--wide``."""
    kind = str(rng.choice(kinds))
    mass, height = _body(rng, wide)
    stages = {"walk-5": 5, "walk-17": 17}.get(kind, 9)
    if wide and kind == "walk-17":
        stages = int(rng.choice([17, 25, 33]))
    elif wide and kind in ("push", "push-slope", "pull", "climb", "one-hand"):
        stages = int(rng.choice([9, 17]))
    pattern = [TYPES[i % 4] for i in range(stages)]
    if kind == "walk-right-first":
        pattern = [MIRROR[s] for s in pattern]
    steps = (stages - 1) // 2
    stride = round(float(rng.uniform(0.4, 0.6)) * steps * height / 1.75, 2)
    pace = float(rng.uniform(0.55, 1.0)) if kind.startswith("walk") else float(rng.uniform(0.6, 0.85))
    bounds = {"DS": [0.08, 0.4], "SS": [0.3, 0.9]}
    if standing and kind in ("walk-rest", "pickup"):
        pattern = ["LST"] + pattern[1:-1] + ["LST"]                 # ... RSS, LST: the last step lands flat
        bounds["ST"] = list(DURATION_DEFAULTS["ST"])
    shortest, longest = total_time_range(pattern, bounds)
    total = round(float(np.clip(stride / pace, 1.02 * shortest, 0.98 * longest)), 2)
    doc = {"name": f"r{index:02d}-{kind}", "body": {"model": "human13", "mass": mass, "height": height},
           "ground": {"slope": 0.0, "friction": 1.0}, "loads": [],
           "stepping": {"pattern": pattern, "duration_bounds": bounds, "total_time": total},
           "boundary": [{"point": "l_toe", "at": "start", "x": 0.0}, {"point": "l_toe", "at": "end", "x": stride}],
           "samples_per_stage": 10}
    if wide:
        doc["ground"]["friction"] = round(float(rng.uniform(0.5, 1.2)), 2)
        doc["samples_per_stage"] = int(rng.integers(6, 17))
    weight = mass * 9.81
    if kind in ("push", "push-slope"):
        force = round(float(rng.uniform(0.05, (0.55 if wide else 0.5) if kind == "push" else 0.35)) * weight, -1)
        doc["loads"] = [{"point": "shoulder", "force": [-force, 0.0], "moment": 0.0}]
    if kind == "push-slope":
        doc["ground"]["slope"] = round(float(rng.uniform(-0.2, 0.25)), 2)
    if kind == "pull":
        doc["loads"] = [{"point": "shoulder", "force": [round(float(rng.uniform(0.05, 0.3)) * weight, -1), 0.0],
                         "moment": 0.0}]
    if kind == "climb":
        doc["ground"]["slope"] = round(float(rng.choice([-1.0, 1.0]) * rng.uniform(0.1, 0.5)), 2)
    if kind == "walk-rest":
        doc["boundary_states"] = {"start": "rest", "end": "rest"}
    if kind == "one-hand":
        doc["loads"] = [{"name": "bag", "points": ["r_hand"], "mass": round(float(rng.uniform(3.0, 15.0)), 1)}]
    if kind == "pickup":
        box = round(float(rng.uniform(3.0, 22.0)), 1)
        table, shelf = round(float(rng.uniform(0.7, 1.0)), 2), round(float(rng.uniform(0.8, 1.1)), 2)
        doc["loads"] = [{"name": "box", "points": ["r_hand", "l_hand"], "mass": box, "clear_of_trunk": 0.25}]
        doc["boundary"] = ([{"point": h, "at": "start", "x": 0.4, "y": table} for h in ("r_hand", "l_hand")]
                           + [{"point": h, "at": "end", "x": round(stride + 0.4, 2), "y": shelf}
                              for h in ("r_hand", "l_hand")])
        doc["boundary_states"] = {"start": "rest", "end": "rest"}
        if strength:
            doc["formulation"] = {"strength_limit": 1.0}
    return doc


def _verdict(row: dict) -> str:
    """``pass``, ``replay fails``, ``converged (not validated)`` or the solve's status."""
    if row["status"] != "converged":
        return row["status"]
    if row["validation"] == "-":
        return "converged (not validated)"
    return "pass" if row["validation"] == "pass" else "replay fails"


#: ``--perturb``: two converged solves reach the same motion when their costs are within this fraction (as
#: test_robustness asks).
SAME_COST_REL = 5e-3


def _compare(row: dict, scenario, args, work: Path) -> str:
    """Solve the scenario again from the perturbed guess; print and return ``same``, ``other optimum`` or
    ``verdict changed``."""
    try:
        again = run_point(scenario, not args.no_validate, work, perturbation=(1e-9, args.perturb))
    except Exception as exc:
        print(f"{'':<22}   perturbed: error {type(exc).__name__}: {exc}", flush=True)
        return "verdict changed"
    if _verdict(again) != _verdict(row):
        outcome = "verdict changed"
    elif row["status"] == "converged" and abs(again["cost"] - row["cost"]) > SAME_COST_REL * abs(row["cost"]):
        outcome = "other optimum"
    else:
        outcome = "same"
    gap = 100 * (again["cost"] - row["cost"]) / max(abs(row["cost"]), 1e-12)
    print(f"{'':<22}   perturbed: {again['status']:>15} {again['iterations']:>5d} {again['solve_s']:>8.1f}  "
          f"{again['strategy']:<28} {again['validation']}  cost {gap:+.2f} %: {outcome}", flush=True)
    return outcome


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--count", type=int, default=24)
    parser.add_argument("--keep", type=Path, help="keep the scenario files and run directories here")
    parser.add_argument("--no-validate", action="store_true", help="optimize only")
    parser.add_argument("--only", help=f"comma-separated kinds to draw from ({', '.join(KINDS)}) [all]")
    parser.add_argument("--wide", action="store_true",
                        help="bodies, patterns, friction, sampling and pushes past the usual ranges (docstring)")
    parser.add_argument("--standing-ends", action="store_true",
                        help="tasks at rest start and end on standing stages (LST ... RSS, LST)")
    parser.add_argument("--no-strength-limit", action="store_true",
                        help="carry the pickups' boxes without the strength limit (the default of a scenario)")
    parser.add_argument("--body", default="human13", help="the body model of every scenario [human13]")
    parser.add_argument("--perturb", type=int, metavar="SEED",
                        help="solve each again from its guess perturbed by 1e-9 with this seed (docstring)")
    args = parser.parse_args()
    kinds = KINDS if not args.only else tuple(args.only.split(","))
    if not set(kinds) <= set(KINDS):
        parser.error(f"--only: expected kinds among {', '.join(KINDS)}, got {args.only}")
    rng = np.random.default_rng(args.seed)
    verdicts: dict = collections.defaultdict(collections.Counter)
    changes: collections.Counter = collections.Counter()
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        print(f"{'scenario':<22} {'kg':>6} {'m':>5} {'status':>15} {'iter':>5} {'solve s':>8}  {'strategy':<28} "
              f"validation")
        for i in range(args.count):
            doc = draw(rng, i, kinds, args.standing_ends, args.wide, not args.no_strength_limit)
            doc["body"]["model"] = args.body
            path = work / f"{doc['name']}.yaml"
            path.write_text(yaml.safe_dump(doc, sort_keys=False))
            body, kind = doc["body"], doc["name"].split("-", 1)[1]
            try:
                scenario = load_scenario(str(path))
                row = run_point(scenario, not args.no_validate, work)
            except Exception as exc:                # a refused scenario or a failing solve: a row, not the end
                print(f"{doc['name']:<22} {body['mass']:>6.1f} {body['height']:>5.2f} {'error':>15}  "
                      f"{type(exc).__name__}: {exc}", flush=True)
                verdicts[kind]["error"] += 1
                continue
            print(f"{doc['name']:<22} {body['mass']:>6.1f} {body['height']:>5.2f} {row['status']:>15} "
                  f"{row['iterations']:>5d} {row['solve_s']:>8.1f}  {row['strategy']:<28} {row['validation']}",
                  flush=True)
            if row["status"] != "converged":
                for cause in row["diagnosis"]:
                    print(f"{'':<22}   diagnosis: {cause}", flush=True)
            verdicts[kind][_verdict(row)] += 1
            if args.perturb is not None:
                changes[_compare(row, scenario, args, work)] += 1
    print()
    if args.perturb is not None:
        print("perturbed starts: " + ", ".join(f"{v} {k}" for k, v in sorted(changes.items())))
    for kind in sorted(verdicts):
        print(f"{kind:<18} " + ", ".join(f"{v} {k}" for k, v in sorted(verdicts[kind].items())))


if __name__ == "__main__":
    main()
