"""How weak a controller can follow each plan: the smallest factor on ``gaitzmp validate``'s feedback gains
with which every check still passes, per built-in scenario and body model.

Each built-in is optimized on each body (``--body``, default both), then replayed with the feedback gains
(``kp`` and ``kd``) scaled by factors a square root of 2 apart, from 1 down, until a replay fails its checks;
the last factor that passed is printed (a plan that fails at 1 prints ``fails``).  Stopping at the first
failure assumes a weaker controller never does better, which the replays so far bear out but nothing
proves.

Run: ``python benchmarks/bench_gains.py`` (about 10 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from pipeline.app.run import write_run
from pipeline.predict.strategy import predict
from pipeline.scenario.reader import builtin_names, load_scenario
from validate.compare import validate_plan
from validate.plan import load_plan

FACTORS = [2.0 ** (-k / 2) for k in range(12)]          # 1, 0.71, 0.5, ... 0.022


def smallest_factor(directory: Path) -> tuple[float | None, list[str]]:
    """The smallest of ``FACTORS`` (from 1 down) that passes, and what the next one fails (None: 1 fails)."""
    plan = load_plan(directory)
    passed = None
    for factor in FACTORS:
        validation = validate_plan(plan, gain=factor)
        if not validation.passed:
            return passed, validation.failed()
        passed = factor
    return passed, []


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="*", default=builtin_names())
    parser.add_argument("--body", nargs="*", default=["human13", "human15"])
    args = parser.parse_args()
    print(f"{'scenario':<12} {'body':<9} {'status':<10} {'smallest factor':>15}  next fails")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.scenarios:
            for body in args.body:
                prediction = predict(load_scenario(name, body=body))
                if not prediction.result.converged:
                    print(f"{name:<12} {body:<9} {prediction.result.status.value:<10}", flush=True)
                    continue
                out = Path(tmp) / f"{name}-{body}"
                write_run(prediction, out)
                factor, failed = smallest_factor(out)
                shown = "fails" if factor is None else f"{factor:.3f}"
                print(f"{name:<12} {body:<9} {'converged':<10} {shown:>15}  {', '.join(failed)}", flush=True)


if __name__ == "__main__":
    main()
