"""One call from a scenario to an optimized motion: problem, initial guess, continuation, solve."""

from __future__ import annotations

import time
from dataclasses import dataclass, fields

import numpy as np

from pipeline.derivcheck import JacobianCheck, check_jacobian
from pipeline.formulation import Options, Problem
from pipeline.initial_guess import Template, initial_guess, reference_poses
from pipeline.scenario import Scenario
from pipeline.solve import IterationRecord, SolveResult, restore, solve


@dataclass
class Prediction:
    """Everything an optimize run produced (see ``pipeline.results`` for the files)."""

    scenario: Scenario
    problem: Problem
    template: Template
    x0: np.ndarray
    result: SolveResult
    initial_violations: dict
    wall_time_s: float
    backend: str
    gradient_checks: list


def options_for(scenario: Scenario) -> Options:
    """Formulation options: the defaults of ``Options`` overridden by the scenario's ``formulation``."""
    known = {f.name for f in fields(Options)}
    return Options(**{k: v for k, v in scenario.formulation.items() if k in known})


def build_problem(scenario: Scenario) -> tuple[Problem, np.ndarray, Template]:
    """The NLP of a scenario with its generic initial guess and the template as posture reference."""
    options = options_for(scenario)
    body = scenario.body()
    bare = Problem(scenario, body, options)
    lo, hi = bare.bounds()
    x0, template = initial_guess(scenario, body, bare.layout, lo, hi)
    problem = Problem(scenario, body, options, reference=reference_poses(template, bare.samples))
    return problem, x0, template


def check_gradients(problem: Problem, x: np.ndarray, columns: int = 40, seed: int = 0,
                    rtol: float = 1e-5) -> list[JacobianCheck]:
    """Finite-difference check of the cost gradient and every constraint Jacobian at x.

    Checks ``columns`` random columns (always including every stage duration).
    """
    lay = problem.layout
    rng = np.random.default_rng(seed)
    picked = rng.choice(lay.n_ctrl_vars, size=min(columns, lay.n_ctrl_vars), replace=False)
    cols = np.sort(np.concatenate([picked, np.arange(lay.n_ctrl_vars, lay.n)]))
    checks = [check_jacobian("cost", lambda z: problem.cost(z)[0], lambda z: problem.cost(z)[1][None, :],
                             x, rtol=rtol, columns=cols)]
    for term in problem.constraints:
        checks.append(check_jacobian(term.name, lambda z, t=term: t.evaluate(problem.evaluate(z)).value,
                                     lambda z, t=term: t.evaluate(problem.evaluate(z)).jac, x, rtol=rtol,
                                     columns=cols))
    return checks


def predict(scenario: Scenario, backend: str | None = None, max_iterations: int | None = None,
            log=None, gradient_check: bool = False) -> Prediction:
    """Optimize the motion of a scenario from its generic initial guess.

    The SLSQP backends first restore kinematic feasibility by least squares
    (they converge poorly from an infeasible start); IPOPT starts from the
    template directly.
    """
    start = time.perf_counter()
    backend = backend or scenario.optimizer["backend"]
    iterations = max_iterations or scenario.optimizer["max_iterations"]
    problem, x0, template = build_problem(scenario)
    initial_violations = problem.violations(x0)
    checks = check_gradients(problem, x0) if gradient_check else []
    x_start = x0
    if backend != "ipopt":
        x_start, _ = restore(problem, x0, ("stance_height", "no_slip", "clearance", "boundary"),
                             max_iterations=60, targets=("stance_height", "no_slip", "boundary"))
    result = solve(problem, x_start, backend=backend, max_iterations=iterations,
                   tolerance=scenario.optimizer["tolerance"], log=log)
    return Prediction(scenario, problem, template, x0, result, initial_violations,
                      time.perf_counter() - start, backend, checks)


__all__ = ["Prediction", "predict", "build_problem", "check_gradients", "IterationRecord"]
