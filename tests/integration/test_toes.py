"""The body with toes end to end: a walk that rolls over its feet, optimized, checked between the samples and
replayed in MuJoCo; the support check's negative control; the roll switched off; the body chosen per run."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from pipeline.app.run import write_run
from pipeline.formulation.dense import between_samples, between_samples_faults
from pipeline.scenario.reader import load_scenario
from tests.optimized import optimized

pytestmark = pytest.mark.slow           # optimizes a whole scenario (see pyproject markers)


@pytest.fixture(scope="module")
def walk15():
    return optimized("walk", body="human15")


def test_the_walk_on_toes_rolls_heel_to_ball_to_toe(walk15):
    """Each single support is a flat part (heel and ball down) and a heel-off part (the heel up, the toes flat
    and bent at the ball); the trailing foot of a double support stands on its forefoot."""
    problem, x = walk15.problem, walk15.result.x
    assert walk15.result.converged
    names = [st.name for st in problem.stages]
    assert names[:4] == ["LDS", "LSS/flat", "LSS/heel-off", "RDS"] and len(names) == 13
    ev = problem.evaluate(x)
    pos = ev.points.pos
    heel, ball, toe = (problem.point_slot[f"l_{p}"] for p in ("heel", "ball", "toe"))
    mtp = ev.q[:, problem.body.coordinate_index("l_mtp")]
    s = problem.samples
    flat, rise = s.stage == 1, s.stage == 2
    assert abs(pos[flat, heel, 1]).max() < 1e-3 and abs(pos[flat, ball, 1]).max() < 1e-3
    assert np.all(np.diff(pos[rise, heel, 1]) > 0) and pos[rise, heel, 1][-1] > 0.01     # the heel rises
    assert abs(pos[rise, toe, 1]).max() < 1e-3 and np.degrees(mtp[rise][-1]) > 5.0      # the toes flat, bent
    dense = between_samples(problem, x)
    assert between_samples_faults(problem, dense) == []


def test_a_heel_that_rises_with_the_zmp_behind_the_ball_fails_the_support_check(walk15):
    """The negative control: the same plan with its first heel-off begun at a third of the flat part has the
    ZMP behind the ball while the support is ball to toe tip: the support rows and the between-samples check
    fail there, and hold on the plan itself."""
    problem, x = walk15.problem, walk15.result.x
    support = next(t for t in problem.constraints if t.name == "zmp_support")

    def worst(z):
        problem._cache = None
        value = support.evaluate(problem.evaluate(z)).value
        lo, _ = support.bounds()
        return float(np.min(value - lo))

    assert worst(x) > -1e-4
    early = x.copy()
    lay = problem.layout
    c = lay.time_slice.start
    early[c + 1] = x[c] + (x[c + 1] - x[c]) / 3.0              # the end of LSS/flat, 2/3 of it earlier
    assert worst(early) < -0.01
    faults = between_samples_faults(problem, between_samples(problem, early))
    assert any("ZMP" in f for f in faults), faults


def test_the_walk_on_toes_is_physically_possible_in_mujoco(walk15, tmp_path):
    """Replayed through its heel-off stages: every check passes, the inverse-dynamics ZMP matches to 1e-8 m."""
    from validate.compare import validate_plan
    from validate.plan import load_plan

    write_run(walk15, tmp_path)
    validation = validate_plan(load_plan(tmp_path))
    assert validation.passed, validation.failed()
    assert next(c.value for c in validation.checks if c.name == "zmp_inverse_max_err_m") <= 1e-8
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["scenario"]["body_model"] == "human15" and "tau_l_mtp" in (tmp_path / "trajectory.csv").read_text()
    realism = result["realism"]
    assert realism["heel_off_stance"]["outside"] is False
    assert 0.0 < realism["mtp_dorsiflexion_peak"]["value"] < 60.0


def test_a_scenario_may_walk_flat_footed_on_toes():
    """``stepping.roll: false``: the pattern's stages as on a rigid foot, no single-support parts."""
    scenario = load_scenario("walk", body="human15")
    flat = dataclasses.replace(scenario, roll=False)
    assert scenario.rolls and not flat.rolls
    assert [st.name for st in flat.stages] == list(scenario.pattern)
    assert len(scenario.stages) == len(scenario.pattern) + sum(k.endswith("SS") for k in scenario.pattern)
    rigid = load_scenario("walk")
    assert not rigid.rolls and rigid.stages == flat.stages
