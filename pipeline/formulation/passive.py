"""A passive joint's torque (the toes' MTP hinge of a body with toes): what the motion asks of the joint is what
its spring and damper give, at every instant.

A passive joint has no actuator (``Body.passive``): the torque the inverse dynamics needs there,
``tau_j(q, qd, qdd)`` (``pipeline.model.torques``, with the ground reaction shared as the plan shares it), must
be the joint's own ``-k q_j - c qd_j`` [N m].  One row per instant and passive joint:

    tau_j + k q_j + c qd_j = 0.
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from pipeline.formulation.term import Constraint, TermValue

if TYPE_CHECKING:
    from pipeline.formulation.dense import DenseGrid
    from pipeline.formulation.evaluation import Evaluation

#: How far the torque between the samples may depart from the spring's before a converged plan is not taken
#: [N m per kg of body mass]: a twentieth of the 1 N m/kg an elbow's strength is.
DENSE_PASSIVE_NMKG = 0.05


class PassiveTorque(Constraint):
    """``tau_j + k_j q_j + c_j qd_j = 0`` at every instant for each passive joint ``j`` [N m] (a stage change's
    second sample is the first one's instant and has no rows)."""

    name, unit, order, scale, tolerance, sampled = "passive_torque", "N m", 78, 1.0, 1e-2, True
    phases, needs_ground_reaction = ("full",), True

    @classmethod
    def applies(cls, problem) -> bool:
        return bool(problem.body.passive)

    @cached_property
    def _layout(self):
        """(instants, joint indices, stiffness (J,), damping (J,))."""
        body = self.problem.body
        joints = list(body.passive)
        return (np.flatnonzero(~self.problem.samples.repeat), np.array([body.coordinate_index(j) for j in joints]),
                np.array([body.passive[j][0] for j in joints]), np.array([body.passive[j][1] for j in joints]))

    def rows(self) -> np.ndarray:
        instants, joints, _, _ = self._layout
        return np.repeat(instants, len(joints))

    def bounds(self):
        n = len(self.rows())
        return np.zeros(n), np.zeros(n)

    def evaluate(self, ev: Evaluation) -> TermValue:
        instants, joints, k, c = self._layout
        tq = ev.torques
        value = tq.torque[instants][:, joints] + k * ev.q[instants][:, joints] + c * ev.qd[instants][:, joints]
        n_q = ev.q.shape[1]
        unit = np.eye(n_q)[joints]                                                    # (J, 13)
        grads = {w: tq.dtorque[w][instants][:, joints, :] for w in ("q", "qd", "qdd")}     # (m, J, 13)
        grads["q"] = grads["q"] + k[None, :, None] * unit[None]
        grads["qd"] = grads["qd"] + c[None, :, None] * unit[None]
        rows = self.rows()
        jac = ev.chain(rows, *(grads[w].reshape(len(rows), n_q) for w in ("q", "qd", "qdd")))
        return TermValue(value.ravel(), jac, rows)

    def between(self, grid: DenseGrid) -> dict[str, float]:
        """The largest departure of a passive joint's torque from its spring's [N m]."""
        _, joints, k, c = self._layout
        tau = grid.all_torques[:, joints]
        return {"passive_torque_max_Nm": float(np.abs(tau + k * grid.q[:, joints] + c * grid.qd[:, joints]).max())}

    def between_faults(self, figures: dict[str, float]) -> list[str]:
        off, allowed = figures["passive_torque_max_Nm"], DENSE_PASSIVE_NMKG * self.problem.body.mass
        return [f"a passive joint's torque departs from its spring's by {off:.1f} N m"] if off > allowed else []
