"""The plan between its samples: a converged plan is taken only if it keeps its constraints there too.

The optimizer sees the samples only (docs/method.md#constraints);
``pipeline.formulation.dense`` measures the motion on a grid between them
(every constraint checks itself there), and this step solves a plan that
breaks a constraint there again with more samples per stage.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pipeline.formulation import Problem, dense
from pipeline.predict.run import Run
from pipeline.scenario.data import Scenario
from pipeline.scenario.reader import MAX_SAMPLES_PER_STAGE
from pipeline.solve.solver import SolveResult
from pipeline.solve.status import Status
from pipeline.template.guess import Template, reference_poses

#: A converged plan that breaks its constraints between the samples (``between_samples_faults``) is solved again
#: from itself with this many times the samples per stage, up to ``REFINE_STEPS`` times (and at most
#: ``MAX_SAMPLES_PER_STAGE``).
REFINE_FACTOR = 2
REFINE_STEPS = 2


@dataclass(frozen=True)
class Refined:
    """The outcome of ``refine``: the scenario and problem of the last solve (the refined ones when it solved
    again), its result, the samples per stage used (None when the plan was taken as it was), and the figures
    between the samples of that result's motion (``dense.between_samples``; None when the last solve did not
    converge and was not measured)."""

    scenario: Scenario
    problem: Problem
    result: SolveResult
    samples_per_stage: int | None
    between: dict | None = None


def measured(problem: Problem, x: np.ndarray) -> tuple[dict, list[str]]:
    """The figures of the motion ``x`` on its dense grid and what it breaks there (``between_samples_faults``)."""
    figures = dense.between_samples(problem, x)
    return figures, dense.between_samples_faults(problem, figures)


def refine(run: Run, scenario: Scenario, problem: Problem, template: Template, result: SolveResult) -> Refined:
    """Take a converged ``result`` only if its motion keeps the constraints between the samples too.

    The optimizer sees the samples only; a plan at the edge of feasibility
    can meet every constraint there and leave the base of support between
    them (the replay then fails).  Such a plan is solved again from itself
    with ``REFINE_FACTOR`` times the samples (phase ``"<n> samples per
    stage"``).  When the faults remain after ``REFINE_STEPS`` refinements,
    the status is ``infeasible``; when a refined solve does not converge, its
    own status (``infeasible``, ``iteration_limit``, ``timeout``, ...);
    either way the message names what happens between the samples, with its
    numbers.  A plan without faults returns unchanged.
    """
    if not result.converged:
        return Refined(scenario, problem, result, None)
    figures, found = measured(problem, result.x)
    sc, pr, res = scenario, problem, result
    faulty_with = pr.samples.per_stage                  # the samples per stage of the last converged plan
    for _ in range(REFINE_STEPS):
        n = min(MAX_SAMPLES_PER_STAGE, pr.samples.per_stage * REFINE_FACTOR)   # of the samples used
        if not found or n <= pr.samples.per_stage:
            break
        sc = replace(sc, samples_per_stage=n)
        bare = Problem(sc, pr.body, pr.options)
        pr = Problem(sc, pr.body, pr.options, reference=reference_poses(template, bare.samples))
        res = run.solve(pr, np.clip(res.x, *pr.bounds()), f"{pr.samples.per_stage} samples per stage")
        if not res.converged:
            figures = None                              # of the motion before this solve, not of its result
            break
        faulty_with = pr.samples.per_stage
        figures, found = measured(pr, res.x)
    if res.converged and found:
        res = replace(res, status=Status.INFEASIBLE,
                      message=f"converged at the samples, but between them {'; '.join(found)} "
                              f"(with {faulty_with} samples per stage)")
    elif not res.converged:
        res = replace(res, message=f"{res.message}; the plan converged with {faulty_with} samples "
                                   f"per stage but between them {'; '.join(found)}")
    return Refined(sc, pr, res, None if pr is problem else pr.samples.per_stage, figures)
