"""One call from a scenario to an optimized motion: problem, initial guess, continuation, solve."""

from __future__ import annotations

import time
from dataclasses import dataclass, fields, replace

import numpy as np

from pipeline.derivcheck import JacobianCheck, check_jacobian
from pipeline.formulation import Options, Problem
from pipeline.initial_guess import Template, initial_guess, reference_poses
from pipeline.scenario import Scenario
from pipeline.solve import IterationRecord, SolveResult, solve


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
    phases: list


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


KINEMATIC_FAMILIES = ("stance_height", "no_slip")


def predict(scenario: Scenario, backend: str | None = None, max_iterations: int | None = None,
            log=None, gradient_check: bool = False) -> Prediction:
    """Optimize the motion of a scenario from its generic initial guess, by continuation.

    Phase 1 (``kinematic``): the stance, no-slip, boundary and total-time
    constraints with the regularization terms only (no stability cost, no
    ZMP, friction or clearance constraints); it turns the template into a
    kinematically feasible, smooth motion.  Phase 2 (``full``): the whole
    problem from there.  (With the clearance in phase 1, push-250 took 327
    phase-1 iterations instead of 32.)
    ``max_iterations`` applies to each phase.
    """
    start = time.perf_counter()
    backend = backend or scenario.optimizer["backend"]
    iterations = max_iterations or scenario.optimizer["max_iterations"]
    tolerance = scenario.optimizer["tolerance"]
    problem, x0, template = build_problem(scenario)
    initial_violations = problem.violations(x0)
    checks = check_gradients(problem, x0) if gradient_check else []
    kinematic = Problem(scenario, problem.body, replace(problem.options, stability_weight=0.0),
                        reference=problem.reference, families=KINEMATIC_FAMILIES)
    phases = []
    first = solve(kinematic, x0, backend=backend, max_iterations=iterations, tolerance=tolerance, log=log)
    phases.append(_phase("kinematic", first))
    x_start = first.x
    if first.status.value in ("interrupted", "infeasible"):
        # Phase 1's constraints are a subset of phase 2's: infeasible there means infeasible here.
        result = first
    else:
        offset = first.iterations

        def log2(rec):
            if log is not None:
                log(replace(rec, iteration=rec.iteration + offset))

        result = solve(problem, x_start, backend=backend, max_iterations=iterations, tolerance=tolerance,
                       log=log2)
        phases.append(_phase("full", result))
        result = replace(result, iterations=first.iterations + result.iterations,
                         evaluations=first.evaluations + result.evaluations)
    return Prediction(scenario, problem, template, x0, result, initial_violations,
                      time.perf_counter() - start, backend, checks, phases)


def _phase(name: str, res: SolveResult) -> dict:
    return {"phase": name, "status": res.status.value, "iterations": res.iterations,
            "evaluations": res.evaluations, "wall_time_s": res.wall_time_s, "cost": res.cost,
            "message": res.message}


__all__ = ["Prediction", "predict", "build_problem", "check_gradients", "IterationRecord"]
