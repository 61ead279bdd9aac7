"""Why a solve failed, as one value: the free-ends probe (a diagnostic solve) and every sentence of the diagnosis.

``diagnose`` reads what the prediction's steps left (the last result, the
phase records, the statics, the load the continuation solved, the probe's
record) and returns a ``Diagnosis``: the likely causes that follow from the
scenario's data (static balance, reach, end states), what the motion presses
against (``binding``: each constraint says so itself,
``Constraint.binding``) and the probe's record.  ``result.json`` stores it as
it is (``diagnosis``, ``binding``, ``free_ends_probe``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pipeline.analysis.reach import end_reach
from pipeline.analysis.realism import GRID_HZ
from pipeline.analysis.statics import StaticBalance
from pipeline.files.motion import Motion
from pipeline.formulation import Problem
from pipeline.predict.run import STOPPED, Run, stopped
from pipeline.predict.steps import build_problem, direct, load_continuation, loaded, momentum_figures, scaled_scenario
from pipeline.scenario.data import Scenario, describe_loads
from pipeline.solve.solver import SolveResult
from pipeline.solve.status import Status
from pipeline.template.guess import Template

#: Iterations each full phase of the free-ends probe (``free_ends_probe``) may take.
PROBE_MAX_ITERATIONS = 300


@dataclass(frozen=True)
class Diagnosis:
    """What a prediction that did not converge says about why (all empty for a converged one).

    causes : list of str
        The likely causes, most telling first (``result.json``'s ``diagnosis``).
    binding : list of str
        The scenario's limits the motion presses against, when the causes do not already explain the failure
        (``binding``).
    probe : dict or None
        ``free_ends_probe``'s record (``free_ends_probe``), when it ran.
    """

    causes: list[str]
    binding: list[str]
    probe: dict | None = None


def diagnose(problem: Problem, template: Template, result: SolveResult, phases: list,
             statics: StaticBalance | None, partial: tuple[float, np.ndarray] | None,
             probe: dict | None) -> Diagnosis:
    """The ``Diagnosis`` of a prediction's last ``result`` (empty when it converged).

    First the causes that follow from the data (``static_causes``); when
    there are none and the prediction was not stopped, the kinematic phase's
    failure (``kinematic_failure``); then what binds at the largest load the
    continuation solved (``partial_limits``) and the probe's sentence
    (``probe_notes``).  ``binding`` (``binding_limits``) is left out when the
    statics or an infeasible kinematic phase already explain the failure (the
    ground's limits are not what to relax then).
    """
    if result.converged:
        return Diagnosis([], [], probe)
    causes = static_causes(problem, statics)
    diagnosed = bool(causes)
    if not causes and not stopped(result):
        causes = kinematic_failure(problem, template, result, phases)
        diagnosed = bool(causes) and kinematic_phases(phases)[-1]["status"] == Status.INFEASIBLE
    if partial is not None:
        causes += partial_limits(problem, *partial)
    causes += probe_notes(probe, problem.scenario)
    return Diagnosis(causes, [] if diagnosed else binding_limits(problem, result.x), probe)


def binding_limits(problem: Problem, x: np.ndarray) -> list[str]:
    """The scenario's limits a (non-converged) motion presses against, one sentence each: every constraint's
    own (``Constraint.binding``: stage durations at their bounds, the share of the instants at which the
    friction, the normal force, the ZMP margin or the strength limit is used to within 1 %): what a user may
    relax when the statics allow the loads but no motion was found."""
    ev = problem.evaluate(x)
    return [phrase for term in problem.constraints for phrase in term.binding(ev)]


def free_ends_probe(run: Run, scenario: Scenario) -> tuple[dict, SolveResult | None]:
    """Why a task with steady or rest ends failed: the same scenario with free start and end states.

    The paper's ends (``free``) let a motion start fast and end slow: over the
    motion the ground then resists only part of the loads on average
    (``pipeline.model.zmp.momentum_balance``), the body's momentum the rest; a
    steady task, or one at rest at both ends, cannot do that.  So when the
    free-ended problem converges by losing momentum and the steady one did
    not converge, the numbers say how much of the loads the free motion
    carries on its momentum.  The free problem is solved as a prediction
    solves one: directly (phases 1 and 2, each at most
    ``PROBE_MAX_ITERATIONS`` iterations) from its own generic guess, and,
    when that does not converge and the scenario has loads or a slope, by the
    load continuation (its own iteration budget); not checked between its
    samples nor validated (a diagnostic, not a plan).  Its solves go on
    ``run`` (phases ``free ends: ...``: they count as the prediction's work).
    A failure to set it up is recorded (status ``error``), never raised: the
    verdict it explains stands.

    Returns the record (``result.json``'s ``free_ends_probe``: status,
    strategy, iterations, cost and, when it converged, ``momentum_figures``)
    and the last solve's result (None when it could not be set up).
    """
    record = {"boundary_states": ["free", "free"], "status": "error", "converged": False, "strategy": None,
              "iterations": 0, "cost": None, "com_velocity_start_m_s": None, "com_velocity_end_m_s": None,
              "tangential_reaction_mean_N": None, "tangential_reaction_static_N": None}
    begin = run.iterations
    with run.prefixed("free ends: "):
        try:
            free = replace(scenario, boundary_states=("free", "free"))
            problem, x0, _ = build_problem(free)
            result, _ = direct(run, problem, x0, PROBE_MAX_ITERATIONS)
            strategy = "direct"
            if not result.converged and not stopped(result) and result.status is not Status.FAILED and loaded(free):
                cont, solved, _ = load_continuation(run, free, problem, PROBE_MAX_ITERATIONS)
                strategy = ("by the load continuation" if solved == 1.0 else
                            f"directly nor by the load continuation, which solved {solved:.3g} of the loads and slope")
                if (cont.converged and solved == 1.0) or stopped(cont):
                    result = cont
            figures = momentum_figures(problem, result.x) if result.converged else {}
        except (ValueError, ArithmeticError) as exc:     # e.g. a degenerate guess: say so, keep the verdict
            return {**record, "error": f"{type(exc).__name__}: {exc}"}, None
    record.update(status=result.status.value, converged=result.converged, strategy=strategy,
                  iterations=run.iterations - begin, cost=float(result.cost), **figures)
    return record, result


#: A coordinate within this of a limit is "at" it (``partial_limits``) [rad, or m for the pelvis].
AT_LIMIT = np.radians(1.0)
#: Shares of the motion's time at a limit that ``partial_limits`` names (smaller ones are left out).
AT_LIMIT_SHARE = 0.05


def partial_limits(problem: Problem, factor: float, x: np.ndarray) -> list[str]:
    """What binds in the motion the load continuation solved at ``factor`` of the loads and slope, when it
    could not solve them whole: the coordinates it holds at a limit of their range, with the share of the
    time (``AT_LIMIT``, ``AT_LIMIT_SHARE``, on ``pipeline.analysis.realism.GRID_HZ``), and the scenario's limits it
    presses against there (``binding_limits`` of the scaled problem).  Empty when ``factor`` is 0.
    """
    if factor <= 0.0:
        return []
    scaled = Problem(scaled_scenario(problem.scenario, factor), problem.body, problem.options,
                     reference=problem.reference)
    motion = Motion.of_solution(scaled, x)
    t = np.linspace(0.0, motion.total_time, max(3, int(round(motion.total_time * GRID_HZ)) + 1))
    q, _, _ = motion.state(t)
    body = problem.body
    held = []
    for i, name in enumerate(body.coordinates):
        for bound, side in ((body.lower[i], "lower"), (body.upper[i], "upper")):
            if np.isfinite(bound):
                share = float(np.mean(np.abs(q[:, i] - bound) <= AT_LIMIT))
                if share >= AT_LIMIT_SHARE:
                    value = f"{bound:g} m" if name.startswith("pelvis") else f"{np.degrees(bound):.0f} deg"
                    held.append((share, f"{name} at its {side} limit ({value}) {100 * share:.0f} %"))
    parts = [describe_loads(scaled.scenario.loads)] if scaled.scenario.loads else []
    if problem.scenario.slope:
        parts.append(f"slope {scaled.scenario.slope:+.3g} rad")
    loads = "; ".join(parts)
    what = f"{factor:.3g} of the loads and slope" + (f" ({loads})" if loads else "")
    out = []
    if held:
        out.append(f"the largest load the continuation solved, {what}, already holds "
                   + ", ".join(text for _, text in sorted(held, reverse=True))
                   + " of the time: the joint ranges leave little room for the whole load")
    else:
        out.append(f"the largest load the continuation solved is {what}; no joint is held at a limit there")
    out += [f"at {factor:.3g} of the loads: {text}" for text in binding_limits(scaled, x)]
    return out


def _ends_phrase(states) -> str:
    """What a task's ``boundary_states`` ask, for a sentence: "a steady motion", "a motion at rest at its start"."""
    start, end = states
    if start == "steady":
        return "a steady motion"
    rest = [side for side, state in (("start", start), ("end", end)) if state == "rest"]
    return f"a motion at rest at its {' and '.join(rest)}" if rest else "these end states"


#: Below this share of the static tangential reaction the free motion's momentum is not what carried the loads.
MOMENTUM_SHARE = 0.05


def probe_notes(probe: dict | None, scenario: Scenario) -> list[str]:
    """The diagnosis sentence of ``free_ends_probe``'s record (empty for None).

    Claims what the probe shows and no more: that the free-ended motion loses
    momentum, how much of the loads the ground resists over it, and that a
    task pinned at both ends (steady, or at rest at both) cannot do that; a
    probe that did not converge (directly, nor by the load continuation for a
    loaded task) shows nothing either way.
    """
    if probe is None:
        return []
    what = _ends_phrase(scenario.boundary_states)
    head = "with free start and end states (the paper's formulation)"
    status = probe["status"]
    if status == "error":
        return [f"{head} the same scenario could not be set up ({probe.get('error', 'unknown')})"]
    if status in STOPPED:
        return [f"{head} the same scenario was being solved when the prediction stopped ({status})"]
    if not probe["converged"]:
        how = "directly" if probe.get("strategy") in (None, "direct") else probe["strategy"]
        return [f"{head} the same scenario does not converge either, {how} ({status} after "
                f"{probe['iterations']} iterations): this does not tell whether {what} is the obstacle"]
    v0, v1 = probe["com_velocity_start_m_s"], probe["com_velocity_end_m_s"]
    mean, static = probe["tangential_reaction_mean_N"], probe["tangential_reaction_static_N"]
    how = "" if probe.get("strategy") in (None, "direct") else f", {probe['strategy']}"      # by the continuation
    text = (f"{head} the same scenario converges ({probe['iterations']} iterations{how}; not validated), its "
            f"centre of mass moving at {v0:.2f} m/s at the start and {v1:.2f} m/s at the end")
    pinned = tuple(scenario.boundary_states) in (("steady", "steady"), ("rest", "rest"))
    if abs(static) > 1.0 and (static - mean) / static > MOMENTUM_SHARE:
        text += (f": over it the ground resists on average {mean:.0f} N of the {static:.0f} N the loads and "
                 f"slope need at rest, the momentum it loses the rest")
        text += (f"; {what} loses none and must resist all {static:.0f} N, which the solves above found no way "
                 f"to do" if pinned else f"; {what} fixes its speed at that end, and the solves above found no "
                 f"motion that does")
    elif abs(static) > 1.0:
        text += (f"; it hardly draws on its momentum (the ground resists {mean:.0f} of the {static:.0f} N the loads "
                 f"and slope need at rest), so momentum does not explain why {what} failed")
    else:
        text += f"; with no load or slope to carry, momentum does not explain why {what} failed"
    return [text]


def static_causes(problem: Problem, statics: StaticBalance | None = None) -> list[str]:
    """Likely causes of an infeasible scenario that follow from its data alone (empty when none is seen).

    With ``statics`` (``pipeline.analysis.statics.StaticBalance``), its reasons: no
    standing posture within the joint ranges keeps the static ZMP on the
    foot, or the static ground reaction needs more friction or normal force
    than the plan may use; when those hold, how far standing leaves the ZMP
    short of the heel or toe where the pattern hands the support over (the
    acceleration the gait must make up at every hand-over).  Without (a pattern with no single support), the
    posture-free part only: over a motion the ground must, on average, carry
    the loads and gravity, so the static reaction must press on the ground
    and stay inside the friction cone, or the body has to be thrown about.
    """
    if statics is not None:
        return statics.reasons() or statics.gait_notes()
    out = []
    ft, fn = problem.zmp_model.static_reaction(problem.body.mass)
    mu = problem.options.friction_use * problem.scenario.friction
    weight = problem.weight
    if fn <= 0:
        out.append(f"the loads lift the body: the static normal reaction is {fn:.0f} N (body weight {weight:.0f} N)")
    elif abs(ft) > mu * fn:
        out.append(f"the loads and the slope need |F_t|/F_n = {abs(ft) / fn:.2f} of the ground at rest "
                   f"(F_t {ft:.0f} N, F_n {fn:.0f} N); the friction allows {mu:.2f}")
    return out


def kinematic_failure(problem: Problem, template: Template, result: SolveResult, phases: list) -> list[str]:
    """When even the kinematic phase (stance, no slip, the boundary targets and end states; no ground reaction)
    did not converge, the one sentence that says so, with those families still violated at the end in their
    units: then the ground's limits (``binding_limits``) are not what to relax, the targets may be out of reach;
    and, for each end where a posture search finds no standing posture that meets the targets
    (``pipeline.analysis.reach``), that search's sentence with its closest miss."""
    res = result
    kinematic = kinematic_phases(phases)
    if not kinematic or any(p["status"] == Status.CONVERGED for p in kinematic):
        return []
    tol, units = problem.tolerances(), problem.units()
    families = [t.name for t in problem.constraints if "kinematic" in t.phases]
    off = sorted(((res.violations[k] / max(tol[k], 1e-12), k) for k in families if res.violations.get(k, 0.0) > tol[k]),
                 reverse=True)
    if not off:
        return []
    worst = ", ".join(f"{k} {ratio:.3g} x its tolerance" if "," in units[k] else
                      f"{k} {res.violations[k]:.3g} {units[k]}" for ratio, k in off[:3])
    reach = [r.sentence() for r in end_reach(problem, template) if not r.reached]
    first = [_end_states_sentence(problem.scenario)] if any(k == "task_states" for _, k in off) else []
    if kinematic[-1]["status"] == Status.INFEASIBLE:
        return first + [f"even without the ground reaction no motion meets the stance, the boundary targets and "
                f"the end states (the kinematic phase ended infeasible; still off at the end: {worst}): a target may "
                f"be out of the body's reach within its joint ranges, or the stepping pattern may not allow it"] + reach
    return first + [f"the kinematic phase (stance, boundary targets and end states, no ground reaction) ended "
            f"{kinematic[-1]['status']} and the motion still misses them at the end ({worst}): a target may be "
            f"hard to reach within the joint ranges"] + reach


def _end_states_sentence(scenario) -> str:
    """What the end states ask, named first when they are among the families still off: a task that changes
    between its ends (a load raised, a stride longer than the pattern allows) contradicts steady or rest ends."""
    start, end = scenario.boundary_states
    asks = {"steady": "the end state is the start state advanced by the stride",
            "rest": "the body stands still there"}
    what = "; ".join(dict.fromkeys(f"{state}: {asks[state]}" for state in (start, end) if state in asks))
    return (f"the end states (boundary_states: {{start: {start}, end: {end}}}; {what}) are among the constraints "
            f"still off: a task that changes between its ends needs boundary_states: {{start: free, end: free}}, "
            f"else the causes below")


def kinematic_phases(phases: list) -> list[dict]:
    """The phase records of a prediction's kinematic phases (the direct one, the continuation's unloaded one)."""
    return [p for p in phases if p["phase"].endswith("kinematic")
            and not p["phase"].startswith("free ends:")]
