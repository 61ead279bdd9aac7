"""Peak memory of a solve against the estimate that refuses too large scenarios (``pipeline.predict.capacity``).

Each walk is ``benchmarks/bench_scale.py``'s (the built-in walk lengthened to ``1 + 2 * steps`` stages), optimized
in a process of its own so that its peak resident memory (``ru_maxrss``) is its alone.  One row per length:
stages, samples, measured peak MiB, estimated MiB, their ratio (the estimate should stay above the measure: it
is what decides whether a scenario is refused).

Run: ``python benchmarks/bench_memory.py`` (about 2 minutes), or ``--steps 4 16``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

CHILD = """
import json, resource, sys
sys.path.insert(0, {here!r})
from bench_scale import walk_of
from pipeline.predict.strategy import predict
scenario = walk_of({steps})
prediction = predict(scenario)
print(json.dumps({{"stages": len(scenario.pattern), "samples": len(scenario.pattern) * scenario.samples_per_stage + 1,
                   "status": prediction.result.status,
                   "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}}))
"""


def main() -> None:
    from pathlib import Path

    from pipeline.predict.capacity import estimated_bytes

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, nargs="+", default=[4, 16, 32])
    args = parser.parse_args()
    here = str(Path(__file__).resolve().parent)
    print(f"{'stages':>7} {'samples':>8} {'peak MiB':>9} {'estimate MiB':>13} {'estimate/peak':>14}  status")
    for steps in args.steps:
        out = subprocess.run([sys.executable, "-c", CHILD.format(here=here, steps=steps)], capture_output=True,
                             text=True, check=True).stdout.strip().splitlines()[-1]
        row = json.loads(out)
        estimate = estimated_bytes(row["stages"], row["samples"] // row["stages"]) / 2 ** 20
        print(f"{row['stages']:>7} {row['samples']:>8} {row['peak_mib']:>9.0f} {estimate:>13.0f} "
              f"{estimate / row['peak_mib']:>14.2f}  {row['status']}")


if __name__ == "__main__":
    main()
