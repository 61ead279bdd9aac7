"""The generic initial guess: a gait template computed from the scenario alone."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.initial_guess import Template, initial_durations
from pipeline.kinematics import Kinematics
from pipeline.scenario import load_scenario
from pipeline.stepping import stages


@pytest.mark.parametrize("name", ["walk", "push-250", "climb-0.5", "pickup-250"])
def test_template_is_kinematically_consistent_with_the_pattern(name):
    scenario = load_scenario(name)
    body = scenario.body()
    durations = initial_durations(scenario)
    template = Template(scenario, body, durations)
    kin = Kinematics(body)
    sts = stages(scenario.pattern)
    times = np.concatenate([[0.0], np.cumsum(durations)])
    worst_height, worst_free = 0.0, 0.0
    for j, st in enumerate(sts):
        for u in np.linspace(0.05, 0.95, 7):
            t = times[j] + u * durations[j]
            q = template.pose(t)
            pos = kin.evaluate(q[None]).pos[0]
            for p in st.contact:
                worst_height = max(worst_height, abs(pos[kin.index[body.foot_points[p]], 1]))
            for p in st.free:
                worst_free = min(worst_free, pos[kin.index[body.foot_points[p]], 1])
    assert worst_height < 2e-3, "stance points of the template pose must be on the ground"
    assert worst_free > -2e-3, "free foot points must not be below the ground"


def test_durations_fill_a_fixed_total_time_within_bounds():
    scenario = load_scenario("walk")
    d = initial_durations(scenario)
    assert d.sum() == pytest.approx(scenario.total_time)
    for st, dj in zip(stages(scenario.pattern), d, strict=True):
        lo, hi = scenario.duration_bounds[st.support]
        assert lo <= dj <= hi


def test_feet_follow_the_boundary_targets():
    scenario = load_scenario("walk")
    template = Template(scenario, scenario.body(), initial_durations(scenario))
    start = template.foot_point("l_toe", 0.0)[0]
    end = template.foot_point("l_toe", template.times[-1])[0]
    assert start == pytest.approx(0.0, abs=0.02) and end == pytest.approx(2.0, abs=0.02)


def test_a_push_leans_the_template_forward_more_for_a_larger_load():
    leans = [Template(s, s.body(), initial_durations(s)).lean
             for s in (load_scenario(n) for n in ("walk", "push-250", "push-500"))]
    assert leans[0] < leans[1] < leans[2]
