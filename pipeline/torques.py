"""Joint torques by inverse dynamics of the point-mass linkage (issue 5; SPEC sections 2-3).

For point masses the generalized forces follow from virtual work,

    Q = sum_i J_i^T m_i (a_i - g) - sum_B (J_B^T phi_B + mu_B dphi_B/dq) - sum_c J_c^T F_c,

with ``J_i = d p_i / d q`` the point Jacobians, ``g`` gravity in the ground
frame, ``phi_B`` / ``mu_B`` the applied forces / moments (a moment acts on the
segment that owns its point, whose absolute angle is ``phi_s = A_s q``) and
``F_c`` the ground's forces on the contact points.  The total ground reaction
``(F_t, F_n)`` of Eq. 6-7 is split between the stage's trailing and leading
points in proportion to where the ZMP lies between them (the same rule as the
MuJoCo replay's feed-forward).  The rows of the ten actuated joints are the
joint torques [N m], positive in the joint angle's positive sense (the torque
the parent segment exerts on the child); the three root rows are a residual
that vanishes when the ZMP lies on the segment between the two points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.kinematics import Kinematics
from pipeline.zmp import ZMPModel


@dataclass(frozen=True)
class JointTorques:
    """``torque`` (n, 13) generalized forces in coordinate order [N or N m]; ``share`` (n,) of the leading point."""

    torque: np.ndarray
    share: np.ndarray

    def actuated(self, body) -> np.ndarray:
        """Torques of the actuated joints (n, len(body.actuated)) [N m], in ``body.actuated`` order."""
        return self.torque[:, [body.coordinate_index(c) for c in body.actuated]]


def leading_share(x_zmp, x_trailing, x_leading) -> np.ndarray:
    """Fraction of the ground force on the leading point: where the ZMP lies between the points, in [0, 1]."""
    x_zmp, xa, xb = (np.asarray(v, float) for v in (x_zmp, x_trailing, x_leading))
    gap = xb - xa
    safe = np.where(np.abs(gap) > 1e-9, gap, 1.0)
    return np.where(np.abs(gap) > 1e-9, np.clip((x_zmp - xa) / safe, 0.0, 1.0), 0.5)


def joint_torques(kin: Kinematics, zmp_model: ZMPModel, q, qd, qdd, trailing, leading) -> JointTorques:
    """Inverse dynamics at samples (q, qd, qdd), each (n, 13).

    ``trailing``, ``leading`` (n,) name each sample's two contact points (body point names).
    """
    body = kin.body
    q, qd, qdd = (np.atleast_2d(np.asarray(a, float)) for a in (q, qd, qdd))
    n = len(q)
    data = kin.evaluate(q, qd, qdd, derivatives=True)
    masses = kin.mass_index
    m = kin.masses
    inertial = m[None, :, None] * (data.acc[:, masses] - zmp_model.gravity[None, None, :])     # (n, M, 2)
    Q = np.einsum("nkdq,nkd->nq", data.jac[:, masses], inertial)
    for load in zmp_model.loads:
        k = kin.index[load.point]
        Q -= np.einsum("ndq,d->nq", data.jac[:, k], np.asarray(load.force, float))
        owner = body.point_owner.get(load.point) or next(s.name for s in body.segments if s.parent is None)
        seg = [s.name for s in body.segments].index(owner)        # the root point belongs to the base
        Q -= load.moment * kin.A[seg][None, :]
    zmp = zmp_model.from_kinematics(_subset(data, zmp_model.points))
    ground = np.column_stack([zmp.tangential, zmp.normal])                       # (n, 2)
    ia = np.array([kin.index[p] for p in trailing])
    ib = np.array([kin.index[p] for p in leading])
    rows = np.arange(n)
    share = leading_share(zmp.x, data.pos[rows, ia, 0], data.pos[rows, ib, 0])
    Q -= np.einsum("ndq,nd->nq", data.jac[rows, ia], (1.0 - share)[:, None] * ground)
    Q -= np.einsum("ndq,nd->nq", data.jac[rows, ib], share[:, None] * ground)
    return JointTorques(Q, share)


def _subset(data, points):
    """The kinematics of ``points`` only (positions, velocities, accelerations)."""
    from pipeline.kinematics import KinematicsData

    return KinematicsData(data.pos[:, points], data.vel[:, points], data.acc[:, points])


def plan_torques(problem, ev) -> JointTorques:
    """Joint torques at the samples of a formulation evaluation (contact points from each sample's stage)."""
    from pipeline.stepping import support_points

    trailing, leading = support_points(problem.stages, problem.samples.stage, problem.body.foot_points)
    return joint_torques(problem.kin, problem.zmp_model, ev.q, ev.qd, ev.qdd, trailing, leading)
