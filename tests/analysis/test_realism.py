"""Realism figures (pipeline.analysis.realism) on motions whose figures are known by construction, and controls."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.analysis.realism import outside, realism
from pipeline.files.motion import Motion
from pipeline.model.kinematics import Kinematics
from pipeline.model.zmp import ZMPModel
from pipeline.predict.steps import build_problem
from pipeline.scenario.reader import load_scenario


def _motion(pelvis_x, knee=-0.3, trunk=-0.1, hip=0.2, scenario="walk"):
    """A walk-pattern motion with fixed joint angles and ``pelvis_x(t)`` given at the Greville abscissae."""
    problem, x0, _ = build_problem(load_scenario(scenario))
    _, durations = problem.layout.split(x0)
    knots = problem.layout.knots(durations)
    body = problem.body
    ctrl = np.zeros((problem.layout.n_ctrl, body.n_coordinates))
    greville = np.array([knots[i + 1:i + 4].mean() for i in range(problem.layout.n_ctrl)])
    ix = body.coordinate_index
    ctrl[:, ix("pelvis_x")] = pelvis_x(greville)
    ctrl[:, ix("pelvis_y")] = 0.9
    ctrl[:, ix("trunk")] = trunk
    for s in "rl":
        ctrl[:, ix(f"{s}_knee")], ctrl[:, ix(f"{s}_hip")] = knee, hip
    motion = Motion(problem.scenario, body, knots, ctrl, durations, problem.samples.per_stage)
    kin = Kinematics(body)
    return motion, realism(motion, kin, ZMPModel.on_slope(kin, problem.scenario.slope, ())), problem


def test_figures_of_a_constructed_motion():
    """Pelvis at 1.3 m/s exactly (a cubic reproduces a line), knees at 0.3 rad, trunk 0.1 rad forward."""
    motion, r, problem = _motion(lambda t: 1.3 * t)
    assert r["speed_mean"]["value"] == pytest.approx(1.3, abs=1e-9)
    assert r["speed_start"]["value"] == pytest.approx(1.3, abs=1e-9)
    assert r["speed_end"]["value"] == pytest.approx(1.3, abs=1e-9)
    assert r["speed_change"]["value"] == pytest.approx(0.0, abs=1e-9) and r["speed_change"]["outside"] is False
    assert r["speed_peak_ratio"]["value"] == pytest.approx(1.0, abs=1e-9)
    n_single = sum(st.support == "SS" for st in motion.stages)
    assert r["cadence"]["value"] == pytest.approx(60.0 * n_single / motion.total_time)
    ds = sum(d for d, st in zip(motion.durations, motion.stages, strict=True) if st.support == "DS")
    assert r["double_support_fraction"]["value"] == pytest.approx(ds / motion.total_time)
    assert r["knee_swing_peak"]["value"] == pytest.approx(np.degrees(0.3), abs=1e-9)
    assert r["knee_stance_min"]["value"] == pytest.approx(np.degrees(0.3), abs=1e-9)
    assert r["trunk_lean_mean"]["value"] == pytest.approx(np.degrees(0.1), abs=1e-9)
    assert r["trunk_pitch_per_step"]["value"] == pytest.approx(0.0, abs=1e-9)
    assert r["pelvis_vertical_excursion"]["value"] == pytest.approx(0.0, abs=1e-9)
    upper = problem.body.upper[problem.body.coordinate_index("r_hip")]
    assert r["hip_flexion_margin"]["value"] == pytest.approx(np.degrees(upper - 0.2), abs=1e-9)
    assert r["knee_range"]["value"] == pytest.approx(0.0, abs=1e-9)
    # the legs straight below the hip (the hip angle is the thigh's from the trunk): legs incline 0,
    # jackknife = trunk lean; with the hip at 0 the legs lean with the trunk and the jackknife is 0
    _, straight, _ = _motion(lambda t: 1.3 * t, knee=0.0, hip=0.1, trunk=-0.1)
    assert straight["legs_incline_mean"]["value"] == pytest.approx(0.0, abs=1e-6)
    assert straight["jackknife_max"]["value"] == pytest.approx(np.degrees(0.1), abs=1e-6)
    _, along, _ = _motion(lambda t: 1.3 * t, knee=0.0, hip=0.0, trunk=-0.1)
    assert along["legs_incline_mean"]["value"] == pytest.approx(np.degrees(0.1), abs=1e-6)
    assert along["jackknife_max"]["value"] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("lean", [0.0, 0.2])
def test_leans_on_a_slope_are_from_gravity_vertical(lean):
    """On climb-0.5's slope a body whose straight legs and trunk lean ``lean`` forward of the plumb line
    (trunk = -(slope + lean) in the ground frame, hip and knee 0) has trunk lean, legs incline and whole-body
    incline ``lean`` and no jackknife; with the legs plumb instead (hip = ``lean``), legs incline 0 and the
    jackknife is the trunk's lean, as on level ground."""
    slope = load_scenario("climb-0.5").slope
    _, r, _ = _motion(lambda t: 1.3 * t, knee=0.0, hip=0.0, trunk=-(slope + lean), scenario="climb-0.5")
    assert r["trunk_lean_mean"]["value"] == pytest.approx(np.degrees(lean), abs=1e-6)
    assert r["legs_incline_mean"]["value"] == pytest.approx(np.degrees(lean), abs=1e-6)
    assert r["jackknife_max"]["value"] == pytest.approx(0.0, abs=1e-6)
    _, bent, _ = _motion(lambda t: 1.3 * t, knee=0.0, hip=lean, trunk=-(slope + lean), scenario="climb-0.5")
    assert bent["legs_incline_mean"]["value"] == pytest.approx(0.0, abs=1e-6)
    assert bent["jackknife_max"]["value"] == pytest.approx(np.degrees(lean), abs=1e-6)


def test_torques_per_kg_are_the_inverse_dynamics_peaks_over_the_mass():
    from pipeline.model.stepping import support_points
    from pipeline.model.torques import joint_torques

    motion, r, _ = _motion(lambda t: 1.3 * t + 0.2 * np.sin(3.0 * t))
    body = motion.body
    kin = Kinematics(body)
    t = np.linspace(0.0, motion.total_time, 2001)
    q, qd, qdd = motion.state(t)
    trailing, leading = support_points(motion.stages, motion.stage_at(t), body.foot_points)
    tau = joint_torques(kin, ZMPModel.on_slope(kin, 0.0, ()), q, qd, qdd, trailing, leading).actuated(body)
    knee = max(abs(tau[:, body.actuated.index(f"{s}_knee")]).max() for s in "rl") / body.mass
    assert r["peak_torque_knee"]["value"] == pytest.approx(knee, rel=0.02)       # 200 Hz grid vs 2001 points
    assert r["peak_torque_knee"]["range"] == [0.0, 3.0]


def test_a_lunge_that_ends_moving_backward_is_flagged():
    """Negative control: 3 m/s at the start, -1.5 m/s at the end (a decelerating lunge) fails steadiness."""
    motion, r, _ = _motion(lambda t: 3.0 * t - 4.5 * t ** 2 / (2 * 2.6))
    assert r["speed_start"]["value"] > 2.9             # (a quadratic is only nearly reproduced by Greville points)
    assert r["speed_end"]["value"] < -1.0
    assert r["speed_change"]["outside"] and r["speed_peak_ratio"]["outside"]
    assert any(line.startswith("speed_change") for line in outside(r))


def test_speeds_are_those_of_the_walking_time_without_the_standing_stages():
    """pickup-250 stands (``LST``) 0.3 s at each end: its mean speed and peak ratio are those of the walk in
    between (as cadence), not diluted by the stands; the control is the whole motion's mean, 20 % lower."""
    def walk_only(t):
        return 1.0 * np.clip(t - 0.3, 0.0, 2.0)

    motion, r, _ = _motion(walk_only, scenario="pickup-250")
    assert [motion.stages[i].support for i in (0, -1)] == ["ST", "ST"]
    t0, t1 = motion.durations[0], motion.total_time - motion.durations[-1]
    px = motion.state(np.array([0.0, t0, t1, motion.total_time]))[0][:, motion.body.coordinate_index("pelvis_x")]
    walking = (px[2] - px[1]) / (t1 - t0)
    whole = (px[3] - px[0]) / motion.total_time
    assert r["speed_mean"]["value"] == pytest.approx(walking, rel=0.02)
    assert whole < 0.85 * walking                        # the control: the stands would dilute the mean
    t = np.linspace(t0, t1, 2001)
    peak = np.abs(motion.state(t)[1][:, motion.body.coordinate_index("pelvis_x")]).max()
    assert r["speed_peak_ratio"]["value"] == pytest.approx(peak / walking, rel=0.02)


def test_the_trunk_pitch_is_that_of_the_steady_steps():
    """pickup-250's pattern (``LST``, steps, ``LST``): a trunk that pitches 0.3 rad over the last step into the
    final stand (the box raised to the shelf) is termination, not gait: its pitch per step is 0; the control,
    the same pitch in a middle step, is reported (17 deg)."""
    motion, _, problem = _motion(lambda t: 1.0 * t, scenario="pickup-250")
    ends = np.cumsum(motion.durations)
    singles = [j for j, st in enumerate(motion.stages) if st.support == "SS"]
    ix = motion.body.coordinate_index("trunk")
    greville = np.array([motion.knots[i + 1:i + 4].mean() for i in range(len(motion.ctrl))])
    kin = Kinematics(motion.body)
    model = ZMPModel.on_slope(kin, problem.scenario.slope, ())
    pitch = {}
    for label, j in (("last", singles[-1]), ("middle", singles[1])):
        ctrl = motion.ctrl.copy()
        start, end = ends[j - 1], ends[j + 1]            # the step: its single support and the stage after it
        ctrl[:, ix] = -0.1 - 0.3 * np.clip((greville - start) / (end - start), 0.0, 1.0)
        moved = Motion(motion.scenario, motion.body, motion.knots, ctrl, motion.durations, motion.per_stage)
        pitch[label] = realism(moved, kin, model)["trunk_pitch_per_step"]["value"]
    assert pitch["last"] < 0.5
    assert pitch["middle"] > 12.0


def test_a_pause_mid_walk_is_left_out_of_the_speeds(tmp_path):
    """A walk that pauses on both feet (``RST``) mid-way, its pelvis standing still there: the mean speed is that
    of the walking stages, their displacement over their time; the control, the span from the first to the last
    walking instant (the pause inside it), is more than 10 % lower."""
    import yaml

    from pipeline.scenario.reader import scenario_path

    doc = yaml.safe_load(scenario_path("walk").read_text())
    doc.update(name="pause", boundary_states={"start": "free", "end": "free"})
    doc["stepping"] = {**doc["stepping"], "pattern": ["LDS", "LSS", "RDS", "RST", "RSS", "LDS", "LSS", "RDS"],
                       "total_time": 3.0}
    path = tmp_path / "pause.yaml"
    path.write_text(yaml.safe_dump(doc))
    first, _, _ = _motion(lambda t: t, scenario=str(path))
    pause = next(j for j, st in enumerate(first.stages) if st.support == "ST")
    t0, t1 = first.stage_times[pause], first.stage_times[pause + 1]
    motion, r, _ = _motion(lambda t: np.minimum(t, t0) + np.maximum(t - t1, 0.0), scenario=str(path))
    bounds = motion.stage_times
    walking = [j for j, st in enumerate(motion.stages) if st.support != "ST"]
    px = motion.state(bounds)[0][:, motion.body.coordinate_index("pelvis_x")]
    expected = sum(px[j + 1] - px[j] for j in walking) / sum(motion.durations[j] for j in walking)
    assert r["speed_mean"]["value"] == pytest.approx(expected, rel=1e-9)
    span = (px[-1] - px[0]) / motion.total_time                      # (the pause lies inside the walking span)
    assert (t1 - t0) > 0.25 and span < 0.9 * expected


def test_the_ankle_push_off_is_read_at_each_toe_off():
    """The swinging foot's ankle at the instant its single support begins.  The right ankle dorsiflexes
    steadily, ``0.1 t - 0.2`` rad, the left one plantarflexes, ``-0.1 t`` rad (a cubic reproduces a line): at
    each toe-off ``T_j`` the figure reads the foot that leaves the ground, and reports the weakest push-off over
    the steady steps (the walk has no standing stage).  Controls: the stance foot's ankle, or the value at the
    stage's end, would give another number."""
    motion, _, problem = _motion(lambda t: 1.0 * t)
    greville = np.array([motion.knots[i + 1:i + 4].mean() for i in range(len(motion.ctrl))])
    ctrl = motion.ctrl.copy()
    ankle = {"r": lambda t: 0.1 * t - 0.2, "l": lambda t: -0.1 * t}
    for s, fn in ankle.items():
        ctrl[:, motion.body.coordinate_index(f"{s}_ankle")] = fn(greville)
    moved = Motion(motion.scenario, motion.body, motion.knots, ctrl, motion.durations, motion.per_stage)
    kin = Kinematics(motion.body)
    r = realism(moved, kin, ZMPModel.on_slope(kin, problem.scenario.slope, ()))
    pushoff, stance, at_end = [], [], []
    for j, st in enumerate(motion.stages):
        if st.support != "SS" or j == 0:
            continue
        (swing,) = {"r", "l"} - {p[0].lower() for p in st.contact}
        (other,) = {"r", "l"} - {swing}
        t0, t1 = motion.stage_times[j], motion.stage_times[j + 1]
        pushoff.append(-np.degrees(ankle[swing](t0)))
        stance.append(-np.degrees(ankle[other](t0)))
        at_end.append(-np.degrees(ankle[swing](t1)))
    assert r["ankle_pushoff"]["value"] == pytest.approx(min(pushoff), abs=1e-9)
    assert r["ankle_pushoff"]["outside"] is True
    assert abs(min(stance) - min(pushoff)) > 1.0 and abs(min(at_end) - min(pushoff)) > 1.0
    assert int(np.argmin(pushoff)) != 0              # the weakest is not the first step's: a min, not the first


def test_arm_swing_figures_of_constructed_arms():
    """Each arm swings against the leg of its side: shoulder ``-0.25 sin(w t)`` against hip ``0.3 sin(w t)``
    (r; the left side in anti-phase), the elbow ``0.3 + 0.2 sin(w t)``.  The shoulder's range is
    ``2 x 0.25 rad`` and the elbow's ``2 x 0.2 rad`` (to the sampling of the 200 Hz grid), the phase -1.
    Controls: arms swinging with their legs give +1 (outside its band), still arms no phase (NaN, outside)."""
    motion, _, problem = _motion(lambda t: 1.0 * t)
    greville = np.array([motion.knots[i + 1:i + 4].mean() for i in range(len(motion.ctrl))])
    ix = motion.body.coordinate_index
    kin = Kinematics(motion.body)
    model = ZMPModel.on_slope(kin, problem.scenario.slope, ())
    w = 2 * np.pi / motion.total_time * 2.0

    def arms(sign):
        ctrl = motion.ctrl.copy()
        for s, phase in (("r", 0.0), ("l", np.pi)):
            wave = np.sin(w * greville + phase)
            ctrl[:, ix(f"{s}_hip")] = 0.3 * wave
            ctrl[:, ix(f"{s}_shoulder")] = sign * 0.25 * wave
            ctrl[:, ix(f"{s}_elbow")] = 0.3 + 0.2 * wave
        moved = Motion(motion.scenario, motion.body, motion.knots, ctrl, motion.durations, motion.per_stage)
        return realism(moved, kin, model), moved

    r, moved = arms(-1.0)
    t = np.linspace(0.0, moved.total_time, 4001)
    q = moved.state(t)[0]
    for joint in ("shoulder", "elbow"):
        expected = max(np.ptp(np.degrees(q[:, ix(f"{s}_{joint}")])) for s in "rl")
        assert r[f"{joint}_range"]["value"] == pytest.approx(expected, rel=0.01)
    assert r["shoulder_range"]["value"] > 25.0 and r["shoulder_range"]["outside"] is False
    assert r["arm_leg_phase"]["value"] == pytest.approx(-1.0, abs=0.01) and r["arm_leg_phase"]["outside"] is False
    together, _ = arms(1.0)
    assert together["arm_leg_phase"]["value"] == pytest.approx(1.0, abs=0.01) and together["arm_leg_phase"]["outside"]
    still, _ = arms(0.0)
    assert np.isnan(still["arm_leg_phase"]["value"]) and still["arm_leg_phase"]["outside"]
    assert still["shoulder_range"]["value"] == pytest.approx(0.0, abs=1e-9) and still["shoulder_range"]["outside"]


def test_the_terminal_names_joints_driven_beyond_their_strength():
    """``gaitzmp optimize`` prints the peak torques with their share of strength and warns of every joint
    beyond it, with the option that asks for a plan within it; control: at 0.99 x strength no warning, and
    a plan that did not converge gets no realism lines at all."""
    from copy import deepcopy

    from pipeline.app.console import realism_lines

    _, r, _ = _motion(lambda t: 1.3 * t)
    summary = {"status": "converged", "converged": True, "realism": deepcopy(r)}
    for joint, share in (("hip", 0.5), ("knee", 0.99), ("ankle", 1.41)):
        summary["realism"][f"peak_torque_{joint}"].update(value=3.0 * share, strength_fraction=share)
    lines = realism_lines(summary)
    assert lines[0].startswith("peak torque N m/kg (x strength): hip 1.50 (0.50), knee 2.97 (0.99), ankle 4.23 (1.41)")
    (warning,) = [line for line in lines if "beyond" in line]
    assert "ankle 1.41 x" in warning and "knee" not in warning and "strength_limit" in warning
    ranged = [name for name, f in summary["realism"].items() if isinstance(f, dict) and f.get("outside") is not None]
    for name in ranged:                                   # two figures outside their ranges, the rest inside
        summary["realism"][name]["outside"] = name in ("cadence", "speed_mean")
    assert realism_lines(summary)[-1].startswith(f"realism: 2 of {len(ranged)} judged figures outside")
    assert len(ranged) > 20                               # every figure with a range is counted

    # a scenario that already limits the torques (at the samples) is told what its limit does not cover
    limited = realism_lines({**summary, "formulation": {"strength_limit": 1.0}})
    (warning,) = [line for line in limited if "beyond" in line]
    assert "strength_limit 1 holds at the samples" in warning and "asks for a plan" not in warning

    summary["realism"]["peak_torque_ankle"].update(value=2.97, strength_fraction=0.99)
    assert not any("beyond" in line for line in realism_lines(summary))
    assert realism_lines({**summary, "status": "infeasible", "converged": False}) == []


def test_a_figure_is_judged_only_where_its_range_means_something():
    """The walking norms on unloaded level walking only, the arm swing with free arms only; the strength ceilings
    and the product rules for every task (pickup-250: a carried box at both hands)."""
    from pipeline.analysis.realism import ARM_SWING, WALKING_NORMS, judged
    from pipeline.scenario.reader import load_scenario

    assert judged(load_scenario("walk")) == {}
    carry = judged(load_scenario("pickup-250"))
    assert set(carry) == set(WALKING_NORMS) | set(ARM_SWING)
    push = judged(load_scenario("push-250"))                     # a shoulder push leaves the arms free
    assert set(push) == set(WALKING_NORMS) and "loaded" in push["cadence"]
    climb = judged(load_scenario("climb-0.5"))
    assert set(climb) == set(WALKING_NORMS) and "slope" in climb["cadence"]
    for figures in (carry, push, climb):
        assert not any(name.startswith("peak_torque_") or name in ("jackknife_max", "speed_change")
                       for name in figures)
