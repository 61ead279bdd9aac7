"""Convergence that does not hinge on rounding, with every seed: the check of ``tests/predict/test_robustness.py``
(``test_a_perturbed_start_converges_to_the_same_motion``) for any body and number of seeds.

Each scenario is optimized from its generic guess, then again from the guess perturbed by relative noise of
1e-9 with each of ``--seeds`` seeds (another CPU's or BLAS kernel's rounding): a perturbed solve passes when
it converges to the same motion as the unperturbed one, its cost within 0.5 % and every stage duration
within 10 ms, as the test asks.  One row per solve, then the count that passed.

Run: ``python benchmarks/bench_rounding.py --body human15`` (walk, push-500 and climb-0.5, 5 seeds each:
about 4 minutes on 2 cores).
"""

from __future__ import annotations

import argparse

import numpy as np

from pipeline.predict.strategy import predict
from pipeline.scenario.reader import load_scenario

#: What "the same motion" allows, as the test: the relative cost and each stage duration [s].
COST_REL, DURATION_S = 5e-3, 0.01


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="*", default=["walk", "push-500", "climb-0.5"])
    parser.add_argument("--body", help="the body model [each scenario's]")
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    passed = total = 0
    print(f"{'scenario':<12} {'seed':>4} {'status':>12} {'iter':>5} {'cost':>10} {'cost vs ref':>12} "
          f"{'durations':>10}  verdict")
    for name in args.scenarios:
        scenario = load_scenario(name, body=args.body)
        ref = predict(scenario)
        d_ref = ref.problem.layout.split(ref.result.x)[1]
        print(f"{name:<12} {'-':>4} {ref.result.status.value:>12} {ref.result.iterations:>5} "
              f"{ref.result.cost:>10.5f}", flush=True)
        for seed in range(args.seeds):
            pred = predict(scenario, perturbation=(1e-9, seed))
            gap = (pred.result.cost - ref.result.cost) / abs(ref.result.cost)
            shift = float(np.abs(pred.problem.layout.split(pred.result.x)[1] - d_ref).max())
            ok = pred.result.converged and abs(gap) <= COST_REL and shift <= DURATION_S
            passed, total = passed + ok, total + 1
            print(f"{name:<12} {seed:>4} {pred.result.status.value:>12} {pred.result.iterations:>5} "
                  f"{pred.result.cost:>10.5f} {100 * gap:>+11.3f}% {1000 * shift:>8.2f}ms  "
                  f"{'same motion' if ok else 'DIFFERENT'}", flush=True)
    print(f"\n{passed} of {total} perturbed solves converge to the same motion")


if __name__ == "__main__":
    main()
