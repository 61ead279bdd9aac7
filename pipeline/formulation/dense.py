"""The constraints between the samples: where the optimizer does not look (docs/method.md#constraints).

The optimizer sees the motion at its samples only; ``DenseGrid`` is the
motion of a design vector on a dense time grid, and ``between_samples`` asks
every constraint of the problem what it measures there
(``Constraint.between``), ``between_samples_faults`` which of those figures
lie beyond the term's allowance (``Constraint.between_faults``): one loop
over the problem's terms, so a new constraint checks itself between the
samples by giving those two methods.
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from scipy.interpolate import BSpline

from pipeline.model.bspline import DEGREE
from pipeline.model.stepping import support_points
from pipeline.model.torques import joint_torques

if TYPE_CHECKING:
    from pipeline.formulation.problem import Problem

#: Grid of the between-samples check [s].
DENSE_STEP_S = 0.001


class DenseGrid:
    """The motion of the design vector ``x`` of ``problem`` every ``step`` seconds: times, stage, state, and
    (on first use) the ZMP, the foot points and the joint torques there."""

    def __init__(self, problem: Problem, x: np.ndarray, step: float = DENSE_STEP_S) -> None:
        self.problem, self.step = problem, step
        lay = problem.layout
        ctrl, durations = lay.split(x)
        knots = lay.knots(durations)
        total = float(knots[-1] - knots[0])
        self.t = np.linspace(0.0, total, max(2, int(round(total / step)) + 1))
        spline = BSpline(knots, ctrl, DEGREE)
        tc = np.clip(self.t, knots[0], knots[-1])
        self.q, self.qd, self.qdd = spline(tc), spline(tc, 1), spline(tc, 2)
        ends = np.concatenate([[0.0], np.cumsum(durations)])
        #: stage index at each instant
        self.stage = np.clip(np.searchsorted(ends, self.t, side="right") - 1, 0, len(durations) - 1)

    @cached_property
    def zmp(self):
        """``ZMPModel.evaluate`` at every instant (ZMP x, normal and tangential ground force)."""
        return self.problem.zmp_model.evaluate(self.q, self.qd, self.qdd)

    @cached_property
    def feet(self):
        """Positions and velocities of the foot points (``Body.foot_keys`` order along the second axis)."""
        pr = self.problem
        kin = pr.kin
        return kin.evaluate(self.q, self.qd, points=np.array([kin.index[pr.body.foot_points[k]]
                                                              for k in pr.body.foot_keys]))

    def foot(self, key: str) -> int:
        """The column of a foot point (``LH``, ``LT``, ``RH``, ``RT``, ``LB``, ``RB``) in ``feet``."""
        return self.problem.body.foot_keys.index(key)

    def support(self) -> tuple[np.ndarray, np.ndarray]:
        """The base of support's rear and front edge x at each instant [m]."""
        stages, rows = self.problem.stages, np.arange(len(self.t))
        trailing = np.array([self.foot(st.trailing) for st in stages])[self.stage]
        leading = np.array([self.foot(st.leading) for st in stages])[self.stage]
        return self.feet.pos[rows, trailing, 0], self.feet.pos[rows, leading, 0]

    def listed(self, field: str, values: np.ndarray) -> float | None:
        """The largest of ``values`` (instants, foot points) over the foot points the stage at each instant
        lists in ``field`` (a ``Stage`` field: ``contact``, ``no_slip``, ``free``); None when none does."""
        keys = self.problem.body.foot_keys
        per_stage = np.array([[p in getattr(st, field) for p in keys] for st in self.problem.stages])
        mask = per_stage[self.stage]                                         # (instants, foot points)
        return float(values[mask].max()) if mask.any() else None

    @cached_property
    def all_torques(self) -> np.ndarray:
        """The generalized forces at every instant [N or N m] (n, coordinates), the ground reaction shared as the
        plan shares it (``pipeline.model.torques.joint_torques``)."""
        pr = self.problem
        trailing, leading = support_points(pr.stages, self.stage, pr.body.foot_points)
        return joint_torques(pr.kin, pr.zmp_model, self.q, self.qd, self.qdd, trailing, leading).torque

    @property
    def torques(self) -> np.ndarray:
        """The actuated joints' torques at every instant [N m] (n, J)."""
        return self.all_torques[:, self.problem.body.actuated_index]


def between_samples(problem: Problem, x: np.ndarray, step: float = DENSE_STEP_S) -> dict[str, float]:
    """Every constraint's figures on a dense time grid (``Constraint.between``), and the grid's step [s]."""
    grid = DenseGrid(problem, x, step)
    out: dict[str, float] = {}
    for term in problem.constraints:
        out.update(term.between(grid))
    out["grid_step_s"] = step
    return out


def between_samples_faults(problem: Problem, dense: dict) -> list[str]:
    """What ``dense`` (``between_samples``) shows the motion doing between its samples that the constraints
    forbid at them, beyond each term's allowance, one phrase each with its numbers (empty: none)."""
    return [fault for term in problem.constraints for fault in term.between_faults(dense)]
