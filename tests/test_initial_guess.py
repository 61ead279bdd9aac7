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


def test_two_links_reach_the_targets_with_the_middle_joint_on_the_asked_side():
    """Vectorized two-link IK: the chain's end is at each reachable target; ``bend`` +1 puts the middle joint
    ahead of the base-target line (a knee), -1 behind it (an elbow); a target out of reach is pointed at."""
    from pipeline.limbs import two_links

    rng = np.random.default_rng(3)
    base = rng.normal(size=(50, 2))
    angle, dist = rng.uniform(-np.pi, np.pi, 50), rng.uniform(0.1, 0.8, 50)
    target = base + dist[:, None] * np.stack([np.sin(angle), -np.cos(angle)], axis=1)
    for bend in (+1.0, -1.0):
        a1, a2 = two_links(base, target, 0.45, 0.4, bend)
        mid = base + 0.45 * np.stack([np.sin(a1), -np.cos(a1)], axis=1)
        end = mid + 0.4 * np.stack([np.sin(a2), -np.cos(a2)], axis=1)
        np.testing.assert_allclose(end, target, atol=1e-9)
        d, m = target - base, mid - base
        side = d[:, 0] * m[:, 1] - d[:, 1] * m[:, 0]   # > 0: ahead of a downward base -> target line
        assert np.all(np.sign(side) == bend)
    a1p, _ = two_links(base, target, 0.45, 0.4, +1.0)
    a1m, _ = two_links(base, target, 0.45, 0.4, -1.0)
    assert np.all(np.abs(np.angle(np.exp(1j * (a1p - a1m)))) > 1e-3)   # the two bends differ
    far = base + 2.0 * (target - base) / dist[:, None]
    a1, a2 = two_links(base, far, 0.45, 0.4, +1.0)
    np.testing.assert_allclose(np.angle(np.exp(1j * (a1 - a2))), 0.0, atol=1e-3)   # straight, at the target
