"""Whether a scenario's problem fits in this machine's memory, checked before any work.

The memory a solve takes grows with its samples: each sample's kinematics, dynamics and constraint rows with
their Jacobians, and the solver's copies of them (nothing grows with the square of the stages: the template's fit
is banded, the knot layout keeps two entries a breakpoint).  A scenario whose estimate (``estimated_bytes``)
exceeds the memory available is refused as an input error that says how many stages would fit, instead of running
out of memory in the middle of a solve with a traceback.
"""

from __future__ import annotations

import os

from pipeline.errors import InputError

#: Peak resident memory of a solve [bytes]: a fixed part (the interpreter, numpy, scipy, IPOPT) and a part per
#: sample, from the peak RSS of ``gaitzmp optimize`` on walks of 9, 33 and 65 stages at 10 samples per stage
#: (0.70 MB per sample on both intervals); ``benchmarks/bench_memory.py`` compares the estimate with the
#: measure (docs/benchmarks.md, "Memory").
BASE_BYTES = 130 * 2 ** 20
BYTES_PER_SAMPLE = 0.72 * 2 ** 20
#: The share of the available memory a solve may plan to take: the rest is the headroom of the estimate.
USABLE_SHARE = 0.8


def estimated_bytes(n_stages: int, samples_per_stage: int) -> float:
    """Peak memory [bytes] of optimizing a pattern of ``n_stages`` stages (the spans' own arrays are a few
    numbers per span: within the per-sample part)."""
    return BASE_BYTES + BYTES_PER_SAMPLE * (n_stages * samples_per_stage + 1)


def available_bytes() -> float | None:
    """Memory available to a new allocation [bytes] (``MemAvailable`` of /proc/meminfo, else the physical
    memory), or None where neither can be read."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def largest_fitting_stages(samples_per_stage: int, budget: float) -> int:
    """The most stages whose estimate stays within ``budget`` [bytes] (0 when not even one does)."""
    low, high = 0, 1
    while estimated_bytes(high, samples_per_stage) <= budget:
        low, high = high, high * 2
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (mid, high) if estimated_bytes(mid, samples_per_stage) <= budget else (low, mid)
    return low


def check_fits(scenario, available: float | None = None) -> None:
    """Raise an InputError on ``stepping.pattern`` when the scenario's problem would not fit in memory."""
    available = available_bytes() if available is None else available
    if available is None:
        return
    n, per_stage = len(scenario.stages), scenario.samples_per_stage
    need, budget = estimated_bytes(n, per_stage), USABLE_SHARE * available
    if need <= budget:
        return
    fits = largest_fitting_stages(per_stage, budget)
    gib = 2.0 ** 30
    raise InputError(scenario.source, "stepping.pattern",
                     f"{n} stages of {per_stage} samples would need about {need / gib:.1f} GiB, more than the "
                     f"{budget / gib:.1f} GiB this machine can give a solve ({USABLE_SHARE:.0%} of the "
                     f"{available / gib:.1f} GiB available); expected at most {fits} stages at samples_per_stage "
                     f"{per_stage} (fewer samples per stage, or a pattern split into shorter motions)")
