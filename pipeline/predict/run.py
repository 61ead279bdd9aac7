"""What every solve of a prediction shares (``SolveSettings``) and the record they add up to (``Run``).

A prediction is a sequence of solves (``pipeline.predict.steps``).  They all
take the same backend, iteration cap, tolerance, progress log and deadline;
their phase records, iteration and evaluation counts and the progress log's
numbering add up over the whole prediction.  ``Run.solve`` is the one place a
step solves through, so the counts need no merging by hand.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from pipeline.formulation import Problem
from pipeline.solve.ipopt import FULL_MAX_GRADIENT
from pipeline.solve.solver import IterationRecord, SolveResult, phase_record, shifted_log, solve
from pipeline.solve.status import Status

#: Outcomes that end a prediction at once, whatever the strategy: the user's Ctrl-C, the time limit.
STOPPED = (Status.INTERRUPTED, Status.TIMEOUT)


def stopped(result: SolveResult) -> bool:
    """The solve ended the prediction: interrupted by the user or at the time limit."""
    return result.status in STOPPED


@dataclass(frozen=True)
class SolveSettings:
    """What every solve of one prediction shares.

    backend : str
        ``pipeline.solve.backends.BACKENDS``.
    iterations : int
        The iteration cap of each solve (a step may cap its own lower).
    tolerance : float
        The solver's convergence tolerance.
    log : callable or None
        Called with every ``IterationRecord``, numbered over the whole prediction.
    deadline : float or None
        A ``time.monotonic()`` instant: every solve stops at the first iterate past it (status ``timeout``).
    """

    backend: str
    iterations: int
    tolerance: float
    log: Callable[[IterationRecord], None] | None = None
    deadline: float | None = None


@dataclass
class Run:
    """The accumulated record of one prediction's solves: the phase records (``result.json``'s ``phases``) and the
    iteration and evaluation counts over all of them (the progress log goes on from the count)."""

    settings: SolveSettings
    phases: list = field(default_factory=list)
    iterations: int = 0
    evaluations: int = 0
    #: put before every phase name (``prefixed``): "free ends: ", "continuation 0: "
    prefix: str = ""

    def solve(self, problem: Problem, x0: np.ndarray, name: str, max_iterations: int | None = None,
              strict: bool = False, scaling_max_gradient: float = FULL_MAX_GRADIENT) -> SolveResult:
        """Solve ``problem`` from ``x0`` with the run's settings (``max_iterations`` caps the run's own), record it
        as phase ``name`` and add its counts."""
        s = self.settings
        cap = s.iterations if max_iterations is None else min(s.iterations, max_iterations)
        result = solve(problem, x0, backend=s.backend, max_iterations=cap, tolerance=s.tolerance,
                       log=shifted_log(s.log, self.iterations), strict=strict,
                       scaling_max_gradient=scaling_max_gradient, deadline=s.deadline)
        self.phases.append(phase_record(self.prefix + name, result))
        self.iterations += result.iterations
        self.evaluations += result.evaluations
        return result

    def counted(self, result: SolveResult, **changes) -> SolveResult:
        """``result`` with the run's counts (every solve so far) and any other ``changes``."""
        return replace(result, iterations=self.iterations, evaluations=self.evaluations, **changes)

    @contextlib.contextmanager
    def prefixed(self, prefix: str):
        """Within it, every phase name begins with ``prefix`` (after the run's own)."""
        outer = self.prefix
        self.prefix = outer + prefix
        try:
            yield self
        finally:
            self.prefix = outer
