"""One call from a scenario to an optimized motion: the strategy, a list of steps run on one record.

``predict`` builds the problem and its generic initial guess and runs the
steps of ``STRATEGY`` in order on one ``Attempt`` (the prediction as it
goes) and one ``Run`` (every solve's phase record and counts).  Each step
says when it applies and what it does; the strategy record of
``result.json`` is built from the steps that ran (``Attempt.record``).
"""

from __future__ import annotations

import contextvars
import time
from dataclasses import dataclass, field, replace

import numpy as np
from threadpoolctl import threadpool_limits

from pipeline.analysis.statics import StaticBalance
from pipeline.formulation import Problem
from pipeline.formulation.derivcheck import check_gradients
from pipeline.predict.capacity import check_fits
from pipeline.predict.diagnosis import Diagnosis, diagnose, free_ends_probe
from pipeline.predict.refine import refine
from pipeline.predict.run import Run, SolveSettings, stopped
from pipeline.predict.steps import (
    build_problem,
    direct,
    load_continuation,
    loaded,
    static_check,
    strength_continuation,
)
from pipeline.scenario.data import Scenario
from pipeline.solve.signals import deferred_sigint
from pipeline.solve.solver import SolveResult
from pipeline.solve.status import Status
from pipeline.template.guess import Template


class IncompatibleStart(ValueError):
    """A start (``predict(start=...)``) shaped for another layout: other stages or spans."""


@dataclass
class Prediction:
    """Everything an optimize run produced (``pipeline.results.writer`` writes its files)."""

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
    strategy: dict
    statics: StaticBalance | None = None
    #: ``(factor, x)``: the largest fraction of the loads and slope the load continuation solved, and that
    #: motion (a design vector of ``problem``'s layout), when the whole load was not (None otherwise)
    partial: tuple[float, np.ndarray] | None = None
    diagnosis: Diagnosis = field(default_factory=lambda: Diagnosis([], []))
    #: the result's figures between its samples, when the refinement measured them (result.json's
    #: ``between_samples``; None: not measured, the writer measures them)
    between_samples: dict | None = None


@dataclass
class Attempt:
    """The prediction as its steps go: the problem, the current result, what the steps found, and the steps
    that shaped the strategy (``labels``)."""

    scenario: Scenario
    problem: Problem
    template: Template
    x0: np.ndarray
    start: np.ndarray | None = None          # a warm start's design vector (``predict(start=...)``)
    result: SolveResult | None = None
    kinematic: SolveResult | None = None     # the direct solve's phase 1
    statics: StaticBalance | None = None
    partial: tuple[float, np.ndarray] | None = None
    probe: dict | None = None
    labels: list[str] = field(default_factory=list)
    load_factor: float | None = None
    samples_per_stage: int | None = None     # the refined samples per stage, when refined
    between: dict | None = None              # the figures between the samples of ``result``, when measured
    done: bool = False                       # a result to keep: converged and taken, or stopped

    @property
    def open(self) -> bool:
        """A generic solve ran and did not converge, and nothing stopped it (the fall-backs apply)."""
        r = self.result
        return (self.kinematic is not None and not r.converged and not stopped(r)
                and r.status is not Status.FAILED)

    def take(self, label: str, result: SolveResult, load_factor: float | None) -> None:
        """A step's result replaces the current one: the strategy is named after that step alone."""
        self.result, self.labels, self.load_factor = result, [label], load_factor

    def record(self, requested: int) -> dict:
        """``result.json``'s ``strategy``: the steps that led to the result, joined by ", then ", and the
        fraction of the loads and slope solved (None when the result did not converge and no load
        continuation ran); with the samples per stage used and requested when refined."""
        out = {"name": ", then ".join(self.labels), "load_factor_solved": self.load_factor}
        if self.samples_per_stage is not None:
            out.update(samples_per_stage=self.samples_per_stage, samples_per_stage_requested=requested)
        return out


class Step:
    """One step of the strategy: ``applies`` says whether it runs on the attempt, ``run`` runs it."""

    def applies(self, a: Attempt) -> bool:
        raise NotImplementedError

    def run(self, a: Attempt, run: Run) -> None:
        raise NotImplementedError


class WarmStart(Step):
    """Strategy ``warm-start``: the full problem from a given motion of the same layout (a sweep's neighbour,
    kinematically feasible already)."""

    def applies(self, a):
        return a.start is not None and a.result is None

    def run(self, a, run):
        res = run.solve(a.problem, a.start, "warm-start")
        a.result, a.labels, a.load_factor = res, ["warm-start"], 1.0 if res.converged else None
        a.done = stopped(res)


class Direct(Step):
    """Strategy ``direct``: phase 1 (kinematic), then phase 2 (full) from the generic guess
    (``pipeline.predict.steps.direct``)."""

    def applies(self, a):
        return not a.done

    def run(self, a, run):
        if a.start is not None:                 # the warm start was not taken: on from the generic guess
            a.labels = ["warm-start"]
        result, a.kinematic = direct(run, a.problem, a.x0)
        a.result, a.load_factor = result, 1.0 if result.converged else None
        a.labels.append("direct")


class StrengthContinuation(Step):
    """Strategy ``strength-continuation``, when the direct solve did not converge and the scenario limits the
    torques: without the limit from phase 1's motion, then with it (``pipeline.predict.steps``)."""

    def applies(self, a):
        return (a.open and a.problem.options.strength_limit > 0.0 and not stopped(a.kinematic)
                and a.kinematic.status is not Status.INFEASIBLE)

    def run(self, a, run):
        strong = strength_continuation(run, a.problem, a.kinematic)
        if strong.converged or stopped(strong):
            a.take("strength-continuation", strong, 1.0 if strong.converged else None)
        else:
            a.result = replace(a.result, message=f"{a.result.message}; without the strength limit first: "
                                                 f"{strong.status.value}")
            a.labels.append("strength-continuation")
            a.load_factor = None


class LoadContinuation(Step):
    """When nothing converged yet: the static balance first (``pipeline.analysis.statics``; when no standing
    posture carries the loads the continuation is skipped and the diagnosis gives the static reasons); then,
    for a scenario with loads or a slope, strategy ``load-continuation``, the loads and slope scaled up from
    zero (``pipeline.predict.steps``)."""

    def applies(self, a):
        return a.open

    def run(self, a, run):
        a.statics = static_check(a.scenario, a.problem)
        if not loaded(a.scenario) or (a.statics is not None and not a.statics.feasible):
            return
        cont, solved, solved_x = load_continuation(run, a.scenario, a.problem)
        if (cont.converged and solved == 1.0) or stopped(cont):
            a.take("load-continuation", cont, solved)
            return
        reached = (f"the load continuation solved up to {solved:.3g} of the loads and slope" if solved > 0
                   else "the load continuation did not solve even the unloaded problem")
        a.result = replace(a.result, message=f"{a.result.message}; {reached}")
        a.labels.append("load-continuation")
        a.load_factor = solved
        a.partial = (solved, solved_x) if solved > 0 else None


class FreeEndsProbe(Step):
    """For a task with steady or rest ends that nothing solved, whose statics allow the loads and whose
    kinematics are sound (phase 1 converged, or the continuation solved part of the loads): the same task with
    free ends, for the diagnosis (``pipeline.predict.diagnosis.free_ends_probe``)."""

    def applies(self, a):
        return (a.open and tuple(a.scenario.boundary_states) != ("free", "free")
                and (a.statics is None or a.statics.feasible) and (a.kinematic.converged or a.partial is not None))

    def run(self, a, run):
        a.probe, free = free_ends_probe(run, a.scenario)
        if free is not None and free.status is Status.INTERRUPTED:    # the user's Ctrl-C ends it as anywhere
            a.result = replace(a.result, status=free.status,
                               message=f"{a.result.message}; interrupted during the free-ends probe")
        # a time limit reached in the probe leaves the verdict it explains (only the probe's record says so)


class RefinedSamples(Step):
    """A converged plan is taken only if it keeps its constraints between the samples; else it is solved again
    with more samples per stage (``pipeline.predict.refine``; strategy ``..., then refined samples``)."""

    def applies(self, a):
        return not a.done and a.result is not None and a.result.converged

    def run(self, a, run):
        base = (a.scenario, a.problem)
        refined = refine(run, a.scenario, a.problem, a.template, a.result)
        a.scenario, a.problem, a.result = refined.scenario, refined.problem, refined.result
        a.between = refined.between
        if refined.samples_per_stage is not None:
            a.labels.append("refined samples")
            a.samples_per_stage = refined.samples_per_stage
            if not a.result.converged:
                a.load_factor = None
        a.done = a.result.converged or stopped(a.result)
        if not a.done and a.kinematic is None:      # a warm start rejected between its samples: the generic
            a.scenario, a.problem = base            # guess goes on with the problem as asked
            a.samples_per_stage, a.between = None, None


#: The steps of a prediction, in order (each runs when it ``applies``).
STRATEGY = (WarmStart(), RefinedSamples(), Direct(), StrengthContinuation(), LoadContinuation(), FreeEndsProbe(),
            RefinedSamples())

#: BLAS threads during a prediction.  Its products are small (a few thousand rows by 11-13 columns), where
#: OpenBLAS's second thread gains nothing and spins: push-250 took 2.5 s either way on an idle 2-core machine, but
#: 4.8 s of CPU with two threads against 2.6 s with one; with the other core busy, one evaluation of the walk's
#: terms took 35 ms with two threads and 16.5 ms with one.  The IPOPT wheel's own OpenBLAS is single-threaded.
BLAS_THREADS = 1

#: ``(relative, seed)``: the perturbation of the generic guess a ``predict`` call that names none (and no warm
#: start) applies, when set (the test suite's ``--perturb-starts``: another machine's rounding).
DEFAULT_PERTURBATION: contextvars.ContextVar[tuple[float, int] | None] = contextvars.ContextVar(
    "default_perturbation", default=None)


def predict(scenario: Scenario, backend: str | None = None, max_iterations: int | None = None,
            log=None, gradient_check: bool = False, perturbation: tuple[float, int] | None = None,
            start: tuple[np.ndarray, np.ndarray] | None = None, time_limit_s: float | None = None) -> Prediction:
    """Optimize the motion of a scenario from its generic initial guess, by the steps of ``STRATEGY``.

    ``max_iterations`` applies to each solve (the load continuation spends at
    most ``pipeline.predict.steps.CONTINUATION_MAX_ITERATIONS`` iterations, so
    the verdict does not depend on the machine's speed).  ``perturbation = (relative, seed)`` multiplies the
    initial guess by ``1 + relative * N(0, 1)`` noise (tests of robustness to
    rounding; ``DEFAULT_PERTURBATION`` when not given).  ``start =
    (control_points, stage_durations)``, shaped as in ``solution.npz``: a
    motion of this problem's layout to start from (strategy ``warm-start``; a
    different layout is an ``IncompatibleStart``); when it is not taken, the
    prediction goes on from the generic guess and the strategy says so.
    ``time_limit_s`` stops every solve at the first iterate past it (status
    ``timeout``, the best point kept).

    A SIGINT anywhere in it (between two solves too:
    ``pipeline.solve.signals.deferred_sigint``) ends it with status
    ``interrupted`` and the best point so far (the initial guess when no
    solve had begun).  BLAS runs on ``BLAS_THREADS`` thread(s) meanwhile.  A
    scenario too large for the machine's memory is an InputError before any
    work (``pipeline.predict.capacity``).
    """
    check_fits(scenario)
    if perturbation is None and start is None:
        perturbation = DEFAULT_PERTURBATION.get()
    with deferred_sigint(), threadpool_limits(limits=BLAS_THREADS):
        return _predict(scenario, backend, max_iterations, log, gradient_check, perturbation, start, time_limit_s)


def _perturbed(problem: Problem, x0: np.ndarray, relative: float, seed: int) -> np.ndarray:
    """``x0`` times ``1 + relative * N(0, 1)`` noise, on the control points and on the durations (kept within
    their bounds)."""
    noise = 1.0 + relative * np.random.default_rng(seed).standard_normal(x0.shape)
    lay = problem.layout
    ctrl, durations = lay.split(x0)
    lo, hi = problem.duration_bounds()
    x = lay.join(ctrl * noise[:lay.n_ctrl_vars].reshape(ctrl.shape), np.clip(durations * noise[lay.time_slice], lo, hi))
    return np.clip(x, *problem.bounds())


def _warm_start(problem: Problem, x0: np.ndarray, start) -> np.ndarray:
    """The design vector of a warm start ``(control_points, stage_durations)``, within the bounds."""
    ctrl, durations = (np.asarray(a, float) for a in start)
    expected = problem.layout.split(x0)
    if ctrl.shape != expected[0].shape or durations.shape != expected[1].shape:
        raise IncompatibleStart(f"start: {ctrl.shape} control points and {durations.shape} durations; this "
                                f"problem has {expected[0].shape} and {expected[1].shape}")
    return np.clip(problem.layout.join(ctrl, durations), *problem.bounds())


def _predict(scenario: Scenario, backend: str | None, max_iterations: int | None, log, gradient_check: bool,
             perturbation: tuple[float, int] | None, start: tuple[np.ndarray, np.ndarray] | None,
             time_limit_s: float | None) -> Prediction:
    begin = time.perf_counter()
    settings = SolveSettings(backend=backend or scenario.optimizer["backend"],
                             iterations=max_iterations or scenario.optimizer["max_iterations"],
                             tolerance=scenario.optimizer["tolerance"], log=log,
                             deadline=None if time_limit_s is None else time.monotonic() + time_limit_s)
    problem, x0, template = build_problem(scenario)
    if perturbation is not None:
        x0 = _perturbed(problem, x0, *perturbation)
    checks = check_gradients(problem, x0) if gradient_check else []
    attempt = Attempt(scenario, problem, template, x0,
                      start=None if start is None else _warm_start(problem, x0, start))
    run = Run(settings)
    for step in STRATEGY:
        if step.applies(attempt):
            step.run(attempt, run)
    a = attempt
    warm_taken = a.kinematic is None                 # the warm start's result is the answer
    first = a.start if warm_taken else x0
    result = run.counted(a.result, wall_time_s=sum(p["wall_time_s"] for p in run.phases))
    diagnosis = diagnose(a.problem, template, result, run.phases, a.statics, a.partial, a.probe)
    return Prediction(a.scenario, a.problem, template, first, result,
                      a.problem.violations(first) if warm_taken else problem.violations(x0),
                      time.perf_counter() - begin, settings.backend, checks, run.phases,
                      a.record(scenario.samples_per_stage), a.statics, a.partial, diagnosis, a.between)


__all__ = ["Attempt", "IncompatibleStart", "Prediction", "STRATEGY", "Step", "predict"]
