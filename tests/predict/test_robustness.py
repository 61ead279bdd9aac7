"""Convergence that does not hinge on rounding, and across the load range.

A relative perturbation of 1e-9 of the generic initial guess imitates another
CPU's or BLAS kernel's rounding: every perturbed solve must converge, to the
same motion (the cost within 0.5 %, which a different rounding path of a
correct solve meets: the measured spread over 6 starts is below 1e-4).
Heavy pushes near push-500, and a push past the static limit, end as the
statics say they must.
"""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np
import pytest

from pipeline.model.zmp import AppliedLoad
from pipeline.predict.strategy import predict
from pipeline.scenario.reader import load_scenario
from tests.optimized import optimized
from tests.paths import DATA

pytestmark = pytest.mark.slow

SEEDS = range(5)


@functools.cache
def perturbed(name: str, seed: int, body: str | None = None):
    return predict(load_scenario(name, body=body), perturbation=(1e-9, seed))


#: The body with toes solves 2.5 times as slowly: two seeds each here; all five, for the three scenarios, with
#: ``python benchmarks/bench_rounding.py --body human15`` (docs/benchmarks.md#toes-robustness).
TOES_SEEDS = range(2)


@pytest.mark.parametrize("name", ["push-500", "climb-0.5", "walk"])
@pytest.mark.parametrize("body, seed", [(None, s) for s in SEEDS] + [("human15", s) for s in TOES_SEEDS])
def test_a_perturbed_start_converges_to_the_same_motion(name, seed, body):
    """On the scenario's body (human13) and on the body with toes."""
    pred = perturbed(name, seed, body)
    assert pred.result.converged, f"{name} seed {seed}: {pred.result.status.value} {pred.result.message}"
    reference = optimized(name, body)
    assert pred.result.cost == pytest.approx(reference.result.cost, rel=5e-3)
    d, d_ref = (p.problem.layout.split(p.result.x)[1] for p in (pred, reference))
    np.testing.assert_allclose(d, d_ref, atol=0.01)


def test_the_perturbation_changes_the_start():
    """Negative control: the perturbed start is not the unperturbed one (else the test above proves nothing)."""
    a, b = perturbed("walk", 0), optimized("walk")
    assert not np.array_equal(a.x0, b.x0)
    assert np.max(np.abs(a.x0 - b.x0) / np.maximum(np.abs(b.x0), 1e-12)) < 1e-8


def _push_500(**changes):
    scenario = load_scenario("push-500")
    return replace(scenario, **changes)


NEIGHBOURS = {
    "total time 2.55 s": lambda: _push_500(name="push-500-t2.55", total_time=2.55),
    "end target 2.1 m": lambda: _push_500(name="push-500-x2.1", boundary=(
        load_scenario("push-500").boundary[0], replace(load_scenario("push-500").boundary[1], x=2.1))),
    "75 kg body": lambda: _push_500(name="push-500-75kg", mass=75.0),
    "550 N": lambda: _push_500(name="push-550", loads=(AppliedLoad("shoulder", (-550.0, 0.0)),)),
}
#: Neighbours that converge but whose replay does not pass (none: the ankle's 40 deg of weight-bearing dorsiflexion
#: lets the ZMP reach the toe where the support is handed over; at 30 deg the 550 N push and the 75 kg body stop
#: 8-11 cm short of it and slip 3 cm).  The 70 kg body (0.73 body weights) is at the feasible edge: its own test.
REPLAY_FAILS: set[str] = set()


@pytest.mark.parametrize("label", sorted(NEIGHBOURS))
def test_push_500s_neighbours_converge_and_validate(label, tmp_path, request):
    from pipeline.app.run import write_run
    from validate.compare import validate_plan
    from validate.plan import load_plan

    scenario = NEIGHBOURS[label]()
    pred = predict(scenario)
    assert pred.result.converged, f"{label}: {pred.result.status.value} {pred.result.message}"
    write_run(pred, tmp_path / "run")
    if label in REPLAY_FAILS:
        request.applymarker(pytest.mark.xfail(strict=True, reason="converges; the replay slips: the ZMP stops short "
                                              "of the toe where the rigid foot hands the support over"))
    validation = validate_plan(load_plan(tmp_path / "run"))
    assert validation.passed, f"{label}: {validation.failed()}"


def test_a_push_at_the_feasible_edge_is_never_a_plan_that_fails_between_its_samples(tmp_path):
    """push-500 with a 70 kg body: 0.73 body weights, the 80 kg body's 571 N, between the 550 N that converges and
    the 575 N that does not (docs/limits.md#heavy-push).  At the edge the solve takes one of two paths: the load
    continuation may converge to a plan whose ZMP leaves the support between two samples (measured with 10
    samples per stage: by 7.6 cm, its replay sliding 12 cm), which the prediction solves again from there with
    twice the samples; or the continuation's step from 0.5 to the whole load spends its iteration budget, and
    the prediction ends infeasible there, saying how far it got.  Whatever the path, the outcome is a plan that
    keeps its constraints between the samples and validates, or a solve that says it did not converge and why."""
    from pipeline.app.run import write_run
    from pipeline.formulation.dense import between_samples, between_samples_faults
    from validate.compare import validate_plan
    from validate.plan import load_plan

    pred = predict(_push_500(name="push-500-70kg", mass=70.0))
    if pred.result.converged:
        assert not between_samples_faults(pred.problem, between_samples(pred.problem, pred.result.x))
        write_run(pred, tmp_path / "run")
        validation = validate_plan(load_plan(tmp_path / "run"))
        assert validation.passed, validation.failed()
    else:
        assert pred.result.status.value == "infeasible", pred.result.message
        if "24 samples per stage" in [p["phase"] for p in pred.phases]:     # the gate refused a plan
            assert "between them the ZMP leaves the base of support" in pred.result.message, pred.result.message
        else:
            assert "the load continuation solved up to" in pred.result.message, pred.result.message


def test_a_push_past_the_static_limit_is_infeasible_with_its_reason(tmp_path):
    """750 N at the shoulder: statics allow 706 N (friction 0.9 x 1.0 binds); the solve stops, names the reason,
    writes its files."""
    import json

    from pipeline.app.run import write_run

    scenario = _push_500(name="push-750", loads=(AppliedLoad("shoulder", (-750.0, 0.0)),))
    pred = predict(scenario)
    assert pred.result.status.value == "infeasible"
    assert pred.statics is not None and not pred.statics.feasible
    doc = write_run(pred, tmp_path / "run")
    assert any("need friction |F_t|/F_n = 0.96" in cause and "may use 0.90" in cause
               for cause in doc["diagnosis"]), doc["diagnosis"]
    assert json.loads((tmp_path / "run" / "result.json").read_text())["statics"]["feasible"] is False
    assert pred.strategy["name"] == "direct"              # statics say no: no continuation is tried
    assert pred.diagnosis.probe is None                              # nor the free-ends probe


def test_a_push_the_continuation_cannot_finish_names_the_joints_at_their_limits(tmp_path):
    """600 N at the shoulder: within the statics (706 N; standing reaches the toe up to 624 N), but the steady
    push stops infeasible (the feasible edge lies between 550 and 575 N, docs/limits.md#heavy-push).  The
    diagnosis says how far the continuation got and which joint ranges that motion already uses up, and what the
    same push does with the paper's free ends (measured: converges, its centre of mass from 3.8 to -2.4 m/s, the
    ground resisting 412 of the 600 N on average): the steady ends are what the body cannot meet."""
    from pipeline.app.run import write_run

    scenario = _push_500(name="push-600", loads=(AppliedLoad("shoulder", (-600.0, 0.0)),))
    assert scenario.boundary_states == ("steady", "steady")
    pred = predict(scenario)
    assert pred.result.status.value == "infeasible"
    assert pred.statics is not None and pred.statics.feasible
    assert pred.partial is not None and 0.5 <= pred.partial[0] < 1.0
    doc = write_run(pred, tmp_path / "run")
    first = doc["diagnosis"][0]
    assert first.startswith("the largest load the continuation solved") and "ankle at its upper limit" in first
    probe = doc["free_ends_probe"]
    assert probe["converged"] and [p["phase"] for p in pred.phases][-2:] == ["free ends: kinematic",
                                                                             "free ends: full"]
    # F_t summed over the motion: the mean tangential reaction is the static one plus M dv / T
    mass = scenario.mass
    momentum = mass * (probe["com_velocity_end_m_s"] - probe["com_velocity_start_m_s"]) / scenario.total_time
    assert probe["tangential_reaction_static_N"] == pytest.approx(600.0)
    assert probe["tangential_reaction_mean_N"] == pytest.approx(600.0 + momentum, abs=1.0)
    assert probe["com_velocity_start_m_s"] > probe["com_velocity_end_m_s"] + 1.0      # it spends momentum
    assert any(c.startswith("with free start and end states (the paper's formulation) the same scenario "
                            "converges") and "of the 600 N the loads and slope need at rest" in c
               for c in doc["diagnosis"]), doc["diagnosis"]


def test_a_pickup_that_needs_the_strength_continuation_converges_and_validates(tmp_path, monkeypatch):
    """A short, quick pickup from a campaign (``tests/data/pickup-strength-continuation.yaml``: 73.6 kg, 1.56 m,
    15.5 kg carried 1.5 m in 1.79 s on the paper's stages, strength limit 1.0).  Whether its direct solve
    converges has depended on the path: it stalled with IPOPT's monotone fall-back at 0.1, converged at 0.03,
    and with the template's push-off at 0.5 rad stalled again and was rescued by the strength continuation
    (solved without the limit first, then with it from there).  So: the prediction converges within strength
    and validates, whichever strategy it took; and the continuation itself is exercised by declaring the
    direct solve stalled (its result read as infeasible): it must converge and validate from the kinematic
    phase on its own."""

    import pipeline.predict.strategy as predict_module
    from pipeline.app.run import write_run
    from pipeline.solve.status import Status
    from validate.compare import validate_plan
    from validate.plan import load_plan

    scenario = load_scenario(str(DATA / "pickup-strength-continuation.yaml"))
    first = predict(scenario)
    assert first.result.converged, first.result.message
    assert first.strategy["name"] in ("direct", "strength-continuation"), first.strategy
    write_run(first, tmp_path / "first")
    validation = validate_plan(load_plan(tmp_path / "first"))
    assert validation.passed, validation.failed()

    real = predict_module.direct

    def stalled(run, problem, *args, **kwargs):
        result, kinematic = real(run, problem, *args, **kwargs)
        return replace(result, status=Status.INFEASIBLE, message="declared stalled by the test"), kinematic

    monkeypatch.setattr(predict_module, "direct", stalled)
    pred = predict(scenario)
    assert pred.result.converged and pred.strategy["name"] == "strength-continuation", pred.result.message
    assert [p["phase"] for p in pred.phases[2:]] == ["strength limit off: full", "strength limit on"]
    write_run(pred, tmp_path / "run")
    validation = validate_plan(load_plan(tmp_path / "run"))
    assert validation.passed, validation.failed()


def test_a_tall_bodys_standing_pickup_converges_directly(tmp_path):
    """pickup-250 itself (standing stages at its ends) with a 1.95 m, 80 kg body: no continuation; it
    validates."""
    from pipeline.app.run import write_run
    from validate.compare import validate_plan
    from validate.plan import load_plan

    pred = predict(replace(load_scenario("pickup-250"), name="pickup-250-tall", mass=80.0, height=1.95))
    assert pred.result.converged and pred.strategy["name"] == "direct", pred.result.message
    write_run(pred, tmp_path / "run")
    validation = validate_plan(load_plan(tmp_path / "run"))
    assert validation.passed, validation.failed()


def test_a_longer_heavier_pickup_from_rest_converges_and_validates(tmp_path):
    """pickup-250 with an 89.5 kg, 1.84 m body carrying 20.2 kg 2.49 m in 3.0 s, rest to rest (a scenario of
    the kind a user writes; found in a campaign of random ones): with a guess whose ends did not stand still
    (the fitted walk accelerated at up to 757 rad/s^2 there) its kinematic phase stalled and every strategy ended
    infeasible; from the guess that stands still at a rest end it converges and validates."""
    from pipeline.app.run import write_run
    from validate.compare import validate_plan
    from validate.plan import load_plan

    base = load_scenario("pickup-250")
    box = replace(base.loads[0], mass=20.2)
    ends = tuple(replace(bc, x=0.4 if bc.at == "start" else 2.89, y=0.84 if bc.at == "start" else 0.91)
                 for bc in base.boundary)
    scenario = replace(base, name="pickup-202-long", mass=89.5, height=1.84, total_time=3.0, loads=(box,),
                       boundary=ends)
    pred = predict(scenario)
    assert pred.result.converged, f"{pred.result.status.value} {pred.result.message}"
    write_run(pred, tmp_path / "run")
    validation = validate_plan(load_plan(tmp_path / "run"))
    assert validation.passed, validation.failed()


def test_between_samples_faults_name_each_fault_with_its_numbers():
    """Each constraint's allowance between the samples (``Constraint.between_faults``) on both sides, through the
    one loop of ``between_samples_faults``: the control, a motion within all of them, has none; each figure past
    its term's allowance gives one phrase with its number.  The problems: the small walk, a push on a handle,
    pickup-250 with its box held clear of the trunk and its strength limit."""
    from pipeline.formulation.dense import between_samples_faults
    from pipeline.predict.steps import build_problem
    from pipeline.scenario.reader import parse_scenario
    from tests.problems import small_problem

    handle, _, _ = build_problem(parse_scenario(
        {"name": "cart", "stepping": {"pattern": ["LDS", "LSS", "RDS"]}, "boundary": [{"point": "l_toe", "at": "start",
         "x": 0.0}], "loads": [{"points": ["r_hand", "l_hand"], "force": [-100.0, 0.0], "handle": 1.0}]}, "cart.yaml"))
    pickup, _, _ = build_problem(load_scenario("pickup-250"))
    problem, _ = small_problem()
    ok = {"zmp_outside_support_m": 0.004, "normal_force_min_bw": 0.2, "friction_ratio_max": 0.99,
          "stance_height_max_m": 0.0009, "stance_slip_max_mps": 0.009, "free_point_depth_max_m": 0.0009,
          "handle_grip_max_m": 0.0009, "trunk_clearance_short_m": 0.009, "strength_used_max": 1.03}
    for pr in (problem, handle, pickup):
        assert between_samples_faults(pr, ok) == []
    for pr, key, value, phrase in (
            (problem, "zmp_outside_support_m", 0.076, "leaves the base of support by 7.6 cm"),
            (problem, "friction_ratio_max", 1.04, "needs friction 1.04"),
            (problem, "normal_force_min_bw", 0.1, "falls to 0.10 body weights"),
            (problem, "stance_height_max_m", 0.003, "leaves the ground by 3.0 mm"),
            (problem, "stance_slip_max_mps", 0.02, "slides at 0.020 m/s"),
            (problem, "free_point_depth_max_m", 0.0038, "swinging foot point goes 3.8 mm into the ground"),
            (handle, "handle_grip_max_m", 0.0042, "holding a handle leaves it by 4.2 mm"),
            (pickup, "trunk_clearance_short_m", 0.012, "comes 12.0 mm closer to the trunk"),
            (pickup, "strength_used_max", 1.05, "reaches 1.05 of its strength (limit 0.99)")):
        faults = between_samples_faults(pr, {**ok, key: value})
        assert len(faults) == 1 and phrase in faults[0], (key, faults)


@pytest.mark.parametrize("cured", [True, False])
def test_a_plan_that_fails_between_its_samples_is_solved_again_with_more(cured, monkeypatch):
    """The gate of ``predict``: a converged plan with faults between its samples is solved again from itself with
    twice the samples used; taken when that one is clean (``cured``), else the prediction does not converge and says
    why.  (The faults are imposed here; the 70 kg push above has real ones.)"""
    import pipeline.formulation.dense as between

    real = between.between_samples_faults
    monkeypatch.setattr(between, "between_samples_faults",
                        lambda pr, dense: real(pr, dense) + (["the ZMP leaves the base of support by 9.9 cm"]
                                                             if pr.scenario.samples_per_stage < 20 or not cured
                                                             else []))
    pred = predict(load_scenario("walk"))
    names = [p["phase"] for p in pred.phases]
    assert "24 samples per stage" in names         # twice the 12 used for the 10 asked (3 spans per stage)
    if cured:
        assert pred.result.converged and pred.scenario.samples_per_stage == 24
        assert pred.strategy["samples_per_stage"] == 24 and pred.strategy["samples_per_stage_requested"] == 10
        from pipeline.predict.steps import build_problem

        assert pred.strategy["name"] == "direct, then refined samples"
        assert len(pred.problem.samples) == len(build_problem(pred.scenario)[0].samples)
        assert len(pred.problem.samples) > 1.5 * len(build_problem(load_scenario("walk"))[0].samples)
    else:
        assert "48 samples per stage" in names and pred.result.status.value == "infeasible"
        assert pred.result.message.startswith("converged at the samples, but between them the ZMP leaves")
        assert pred.result.message.endswith("(with 48 samples per stage)")
        assert pred.strategy["load_factor_solved"] is None


def test_a_warm_start_refused_between_its_samples_goes_on_from_the_generic_guess(monkeypatch):
    """A sweep's warm start whose plan the gate refuses at every refinement (faults imposed on the first three
    checks: 12, 24 and 48 samples per stage) is not the answer: the prediction goes on from the generic guess
    (strategy ``warm-start, then direct``), whose plan passes."""
    import pipeline.formulation.dense as between

    base = optimized("walk")
    ctrl, durations = base.problem.layout.split(base.result.x)
    real, calls = between.between_samples_faults, []

    def faults(pr, dense):
        calls.append(pr.samples.per_stage)
        return real(pr, dense) + (["the ZMP leaves the base of support by 9.9 cm"] if len(calls) <= 3 else [])

    monkeypatch.setattr(between, "between_samples_faults", faults)
    pred = predict(load_scenario("walk"), start=(ctrl, durations))
    names = [p["phase"] for p in pred.phases]
    assert calls == [12, 24, 48, 12]
    assert names[:3] == ["warm-start", "24 samples per stage", "48 samples per stage"] and names[3] == "kinematic"
    assert pred.result.converged and pred.strategy["name"] == "warm-start, then direct"
    assert pred.scenario.samples_per_stage == 10


def _direct_from(scenario, seed):
    """Phases 1 and 2 of ``predict`` from the generic guess, perturbed by 1e-9 with ``seed`` (None: as it is)."""
    from pipeline.predict.run import Run, SolveSettings
    from pipeline.predict.steps import build_problem, direct

    problem, x0, _ = build_problem(scenario)
    if seed is not None:
        noise = 1.0 + 1e-9 * np.random.default_rng(seed).standard_normal(x0.shape)
        lay = problem.layout
        ctrl, durations = lay.split(x0)
        x0 = np.clip(lay.join(ctrl * noise[:lay.n_ctrl_vars].reshape(ctrl.shape), durations * noise[lay.time_slice]),
                     *problem.bounds())
    result, _ = direct(Run(SolveSettings("ipopt", 500, 1e-6)), problem, x0)
    return result


def test_pickup_250_without_its_strength_limit_reaches_one_motion_from_every_start():
    """pickup-250 with ``strength_limit: 0``: its full phase starts about 2000 x its tolerance off.  With IPOPT's
    monotone fall-back at 0.1 x the average complementarity instead of 0.03 it stayed at mu ~ 0.25
    for 40 iterations, wandered up to 2e4 x its tolerance and ended, from five starts 1e-9 apart, at four optima
    of cost 4.71-5.28 (with the stands' margins at 2 cm one of four stalled); at ``MONOTONE_MU_FACTOR`` (0.03)
    every start reaches the same motion (measured: 3.6380-3.6384, the 0.99 strength limit's own optimum being
    3.664).  The 0.1 factor is not run as a control here: which optima its chaotic path reaches depends on the
    rounding, so a control asserting a spread could pass or fail by chance on another machine."""
    sc = load_scenario("pickup-250")
    sc = replace(sc, formulation={**sc.formulation, "strength_limit": 0.0})
    results = [_direct_from(sc, seed) for seed in (None, 1, 2)]
    costs = [r.cost for r in results]
    assert all(r.converged for r in results), [r.status.value for r in results]
    assert max(costs) - min(costs) < 5e-3 * min(costs), costs
    assert max(costs) < 3.70, costs                # the good optimum, not one of those at 0.1 (4.7-5.3)


def test_the_stall_rule_waits_its_whole_window():
    """``_Tracker``'s stall rule: a violation that halves its early best only 75 iterations on is not stalled with
    the window of 100 (a slow but sound path, as pickup-250's is at a fall-back factor of 0.1); with a window
    of 60 it would have been; a violation that never halves is stalled once the window has passed."""
    import pipeline.solve.solver as solve_module
    from pipeline.solve.solver import IterationRecord, _Tracker

    def stalled(history, window):
        tracker = _Tracker.__new__(_Tracker)
        tracker.records, tracker.stalled = [], None
        old = solve_module.STALL_WINDOW
        solve_module.STALL_WINDOW = window
        try:
            for i, v in enumerate(history):
                tracker.records.append(IterationRecord(i, 1.0, v, 0.0))
                tracker._check_stall()
                if tracker.stalled:
                    return i
        finally:
            solve_module.STALL_WINDOW = old
        return None

    slow = [2000.0] * 5 + [4000.0] * 70 + [900.0] * 80        # the early best (2000) halved at iteration 75
    assert stalled(slow, 100) is None and stalled(slow, 60) == 61
    assert stalled([2000.0] * 150, solve_module.STALL_WINDOW) == solve_module.STALL_WINDOW + 1


def test_a_swinging_foot_in_the_ground_between_samples_is_solved_again(tmp_path, monkeypatch):
    """A walk from rest with 6 samples per stage: the gate finds the swinging heel in the ground between two
    samples and solves the plan again with more; whatever the path, the plan taken keeps every swinging point
    above the ground (1 mm) and validates.  The control: without the swinging-point check the plan taken goes
    more than 1 mm into the ground (measured: 8.3 mm, and its replay tripped, tracking 0.12 rad)."""

    import pipeline.formulation.dense as between
    from pipeline.app.run import write_run
    from validate.compare import validate_plan
    from validate.plan import load_plan

    scenario = load_scenario(str(DATA / "walk-rest-6-samples.yaml"))

    def depth(pred):
        return between.between_samples(pred.problem, pred.result.x)["free_point_depth_max_m"]

    pred = predict(scenario)
    assert pred.result.converged, pred.result.message
    assert depth(pred) <= 1e-3
    write_run(pred, tmp_path / "run")
    validation = validate_plan(load_plan(tmp_path / "run"))
    assert validation.passed, validation.failed()

    real = between.between_samples_faults
    monkeypatch.setattr(between, "between_samples_faults",
                        lambda pr, dense: real(pr, {**dense, "free_point_depth_max_m": 0.0}))
    blind = predict(scenario)
    assert blind.result.converged and depth(blind) > 1e-3
