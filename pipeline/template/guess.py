"""A generic initial guess computed from the scenario: a gait template fitted to the spline basis.

Never a stored solution.  The template

1. places the feet per the stepping pattern (``stepping.footsteps``), with a
   common step length and origin fitted by least squares to the boundary
   targets (a weak prior on the step length keeps it well posed);
2. rolls each stance foot heel-to-toe (toe up at heel strike, flat, heel up
   at push-off) and moves swing feet on smooth arcs; a foot that lifts off
   from flat (a standing stage's rear foot) or lands flat (into a standing
   stage) does so flat, and a toe-only stage between two flat ones (the rear
   foot of ``LDS`` between ``RSS`` and ``LST``) raises the heel and lowers it;
3. inclines the whole body (pelvis ahead of the feet, the trunk leaning
   ``TRUNK_LEAN_RATIO`` times the legs; downhill the legs' share from the
   plumb line, ``Template.legs_incline``) until the static ZMP, with the applied loads and the slope,
   lies mid-support on average, then moves the centre of mass so that the
   linear-inverted-pendulum ZMP ``x_c - (h / g) x_c''`` follows a reference
   that runs through each stage's support and passes, at every stage change,
   the one foot point the two stages share;
4. sets the pelvis as high as the stance legs reach, solves both legs (and
   both arms, for hand targets or a handle) by two-link inverse kinematics, swings the
   arms otherwise, each against its side's ankle's lead over the other (the
   stride), the elbow flexing as the arm swings forward;
5. at an end whose task state is ``rest``, eases the template's clock in
   the first stage, ``tau = T_1 f(t / T_1)``, or the last,
   ``tau = T - T_S f((T - t) / T_S)``, with the quintic
   ``f(s) = 6 s^3 - 8 s^4 + 3 s^5`` (``f'`` and ``f''`` zero at the rest
   end, ``f(1) = 1``, ``f'(1) = 1``, ``f''(1) = 0``: the other stages keep
   their timing; a single stage at rest at both ends gets both, in turn), so
   that the guess stands still there as the task rows ask (the posture
   reference keeps the template's own clock: the problem is the same);
6. fits the spline control points to it by least squares, the three at a
   ``rest`` end tied (zero velocity and acceleration there).

It assumes limbs that are straight in the neutral pose (true of ``human13``).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from pipeline.formulation import Layout
from pipeline.model.body import Body
from pipeline.model.bspline import basis_samples, fit_control_points
from pipeline.model.kinematics import Kinematics
from pipeline.model.limbs import Geometry, hand_target, two_links
from pipeline.model.stepping import FLAT_SHARE, FOOT_OF, stages
from pipeline.model.zmp import ZMPModel
from pipeline.scenario.data import Scenario
from pipeline.template.balance import Balance
from pipeline.template.feet import NOMINAL_STEP, FootPlan

#: Template parameters (how they were chosen: docs/decisions.md#initial-guess).
LEG_REACH = 0.99               # fraction of the leg length a stance leg is stretched to
NOMINAL_DURATION = {"DS": 0.15, "SS": 0.45, "ST": 0.5}    # s, scaled to a fixed total time
ARM_SWING = 0.6                # arm swing against its side's ankle lead [rad per leg length] (docs/decisions.md)
ELBOW_FLEXION = 0.3            # rad, the arm hanging; + ELBOW_SWING per rad the arm swings forward
ELBOW_SWING = 1.1
FIT_SAMPLES_PER_SPAN = 12


def initial_durations(scenario: Scenario) -> np.ndarray:
    """Stage durations [s]: natural ones, scaled uniformly (within bounds) to a fixed total time."""
    kinds = [st.support for st in stages(scenario.pattern)]
    nominal = np.array([NOMINAL_DURATION[k] for k in kinds])
    lo = np.array([scenario.duration_bounds[k][0] for k in kinds])
    hi = np.array([scenario.duration_bounds[k][1] for k in kinds])
    if scenario.total_time is None:
        per_pattern = np.clip(nominal, lo, hi)
    else:
        scale = brentq(lambda c: np.clip(c * nominal, lo, hi).sum() - scenario.total_time, 1e-6, 1e3)
        per_pattern = np.clip(scale * nominal, lo, hi)
    # a rolling single support's parts share it (FLAT_SHARE)
    share = {"": 1.0, "flat": FLAT_SHARE, "heel-off": 1.0 - FLAT_SHARE}
    return np.array([per_pattern[st.pattern_index] * share[st.part] for st in scenario.stages])


class Template(FootPlan, Balance):
    """The gait template of a scenario as a function of time (see the module docstring): where the feet go
    (``pipeline.template.feet``), how the body leans and where its centre of mass goes
    (``pipeline.template.balance``), and the poses that follow (here)."""

    def __init__(self, scenario: Scenario, body: Body, durations: np.ndarray) -> None:
        self.scenario, self.body = scenario, body
        self.geo = Geometry.of(body)
        self.kin = Kinematics(body)
        self.stages = scenario.stages
        self.durations = np.asarray(durations, float)
        self.times = np.concatenate([[0.0], np.cumsum(self.durations)])
        self._time_list = self.times.tolist()          # for scalar lookups (``_stage``)
        self.steps = scenario.footsteps
        self.foot_len = float(self.geo.toe[0] - self.geo.heel[0])
        self.world_down = -scenario.slope           # angle of the plumb line in the ground frame
        self.zmp_model = ZMPModel.on_slope(self.kin, scenario.slope, scenario.loads)
        self.leg = self.geo.thigh + self.geo.shank
        self.origin, self.step = 0.0, NOMINAL_STEP * body.height
        self.lean = 0.0
        self._path = None
        self._foot_cache: dict = {}
        self._plan_cache: dict = {}
        self._line_cache: dict = {}
        self._offset_cache: dict = {}
        self._place_feet()
        self._balance()

    def _pelvis_heights(self, x_pelvis: np.ndarray, t: np.ndarray) -> np.ndarray:
        """As high as the stance legs reach at the times ``t`` (to LEG_REACH of their length), for the pelvis
        at ``x_pelvis`` (both (n,)) [m]."""
        j = self._stages(t)
        reach = LEG_REACH * self.leg
        heights = np.full(len(t), np.inf)
        for side in ("l", "r"):
            down = np.array([any(FOOT_OF[p] == side for p in st.contact) for st in self.stages])[j]
            ankle, _ = self.feet(side, t[down])
            dx = np.minimum(np.abs(x_pelvis[down] - ankle[:, 0]), 0.99 * reach)
            heights[down] = np.minimum(heights[down], ankle[:, 1] + np.sqrt(reach ** 2 - dx ** 2))
        return heights

    def _pelvis_x(self, t: float) -> float:
        return float(self._pelvis_xs(np.array([t]))[0])

    def _pelvis_xs(self, t: np.ndarray) -> np.ndarray:
        """Pelvis x [m] at the times ``t`` (the fitted line with the lean's offset, then the LIPM path)."""
        if self._path is None:
            x0, speed = self._pelvis_line()
            return x0 + speed * t + self._lean_offset()
        return np.interp(t, *self._path)

    def task_time(self, t: np.ndarray) -> np.ndarray:
        """The template's clock [s] at the times ``t`` [s]: ``t`` itself, but eased (module docstring, 5) in the first
        stage when the task starts at ``rest`` and in the last when it ends there."""
        tau = np.array(t, float)
        start, end = self.scenario.boundary_states
        first, last, total = self.durations[0], self.durations[-1], self.times[-1]
        if start == "rest":
            at = tau < first
            tau[at] = first * _ease(tau[at] / first)
        if end == "rest":
            at = tau > total - last
            tau[at] = total - last * _ease((total - tau[at]) / last)
        return tau

    def pose(self, t: float) -> np.ndarray:
        """Generalized coordinates q (13,) of the template at time t."""
        return self.poses(np.array([float(t)]))[0]

    def poses(self, t: np.ndarray) -> np.ndarray:
        """Generalized coordinates q (n, 13) of the template at the times ``t`` (n,)."""
        body = self.body
        t = np.asarray(t, float).ravel()
        n = len(t)
        ix = body.coordinate_index
        x_p = self._pelvis_xs(t)
        times = np.clip(t[:, None] + np.linspace(-0.1, 0.1, 9)[None, :], 0.0, self.times[-1])
        reach = self._pelvis_heights(self._pelvis_xs(times.ravel()), times.ravel()).reshape(n, 9)
        y_p = np.minimum(reach.mean(axis=1), reach[:, 4])
        trunk = self.world_down - self.lean
        q = np.zeros((n, body.n_coordinates))
        q[:, ix("pelvis_x")], q[:, ix("pelvis_y")], q[:, ix("trunk")] = x_p, y_p, trunk
        hip = np.stack([x_p, y_p], axis=1)
        ankles = {}
        for side in ("r", "l"):
            ankle, phi = self.feet(side, t)
            a1, a2 = two_links(hip, ankle, self.geo.thigh, self.geo.shank, +1.0)
            ankles[side] = ankle[:, 0]
            q[:, ix(f"{side}_hip")] = a1 - trunk
            q[:, ix(f"{side}_knee")] = a2 - a1
            q[:, ix(f"{side}_ankle")] = phi - a2
            if body.toes:
                q[:, ix(f"{side}_mtp")] = self.toes(side, t)
        shoulder = hip + self.geo.trunk * np.array([-np.sin(trunk), np.cos(trunk)])
        mean_ankle = 0.5 * (ankles["r"] + ankles["l"])
        for side in ("r", "l"):
            target = hand_target(self.scenario, f"{side}_hand", t, self.times[-1], shoulder,
                                 self.geo.upper_arm + self.geo.forearm)
            if target is not None:
                a1, a2 = two_links(shoulder, target, self.geo.upper_arm, self.geo.forearm, -1.0)
            else:
                a1 = self.world_down - ARM_SWING * (ankles[side] - mean_ankle) / self.leg   # (docstring, 4.)
                a2 = a1 + np.maximum(ELBOW_FLEXION + ELBOW_SWING * (a1 - self.world_down), 0.05)
            q[:, ix(f"{side}_shoulder")] = a1 - trunk
            q[:, ix(f"{side}_elbow")] = a2 - a1
        return q






def _ease(s: np.ndarray) -> np.ndarray:
    """``f(s) = 6 s^3 - 8 s^4 + 3 s^5`` on [0, 1]: ``f(0) = f'(0) = f''(0) = 0``, ``f(1) = f'(1) = 1``, ``f''(1) = 0``,
    increasing (``f' = s^2 (18 - 32 s + 15 s^2) > 0`` for s > 0)."""
    return s ** 3 * (6.0 - 8.0 * s + 3.0 * s ** 2)


def initial_guess(scenario: Scenario, body: Body, layout: Layout, lower: np.ndarray,
                  upper: np.ndarray) -> tuple[np.ndarray, Template]:
    """Design vector of the template fitted to the spline basis, within the bounds ``lower``/``upper``."""
    durations = initial_durations(scenario)
    template = Template(scenario, body, durations)
    knots = layout.knots(durations)
    n_spans = layout.n_spans
    span = np.repeat(np.arange(3, 3 + n_spans), FIT_SAMPLES_PER_SPAN)
    frac = np.tile(np.linspace(0.0, 1.0, FIT_SAMPLES_PER_SPAN), n_spans)
    basis = basis_samples(knots, None, span, frac)
    poses = template.poses(template.task_time(basis.t))
    start, end = (state == "rest" for state in scenario.boundary_states)
    ctrl = fit_control_points(basis, layout.n_ctrl, poses, tie_start=start, tie_end=end)
    x = layout.join(ctrl, durations)
    return np.clip(x, lower, upper), template


def reference_poses(template: Template, samples) -> np.ndarray:
    """Template poses at each sample's stage fraction (n_samples, 13): the posture reference."""
    t = template.times[samples.stage] + samples.p / samples.per_stage * template.durations[samples.stage]
    return template.poses(t)
