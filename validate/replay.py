"""Forward replay of a planned motion in MuJoCo with ground contact (docs/validation.md#replay).

The root is unactuated; the ten joints are driven by torques from MuJoCo's
inverse dynamics (``mj_inverse``, contacts off) evaluated at the *simulated*
state for the planned acceleration plus PD feedback on every coordinate,

    qdd_cmd = qdd_plan + kp (q_plan - q) + kd (qd_plan - qd),   kp = w^2, kd = 2 w,

(computed torque; the feedback on the three root coordinates acts through
the joints and the ground, as a person's balance does).  The ground's part of
the inverse-dynamics wrench (its three root rows) is assumed on the stage's
trailing and leading contact points, split where the commanded ZMP lies
between them, and removed from the joint torques.  The applied loads act at
their sites every step; slopes come from the model's rotated gravity.  The
model's position servos are neutralized (their target follows the joint) so
that all joint feedback is the one above; the implicit integration of their
damping is compensated.

MuJoCo's joint-limit constraints are off during the replay (``mjDSBL_LIMIT``,
in the simulation and the controller's inverse dynamics alike; the MJCF keeps
the ranges): a plan uses a joint's whole range where it must (the heavy
pushes hold the stance ankle at its dorsiflexion limit for a third of the
motion), its feed-forward torques know no limit force, and the replayed
joint, a few mrad past the bound by tracking error, met a stiff stop that
the plan never asked for: a 550 N push's stance ankle chattered at 15 Hz
there and moved the CoP 3 cm (CoP-ZMP RMS in single support 12.4 mm; 6.2 mm
with the limits off).  The ranges are checked on the plan itself instead
(``compare.joint_range_excess``), and how far the replay strays past them is
reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pipeline.model.kinematics import Kinematics
from pipeline.model.torques import leading_share
from pipeline.model.zmp import ZMPModel
from validate.inverse import apply_loads, generalized_force_needed
from validate.mjcf import qpos_index
from validate.plan import Plan


@dataclass
class ReplayRecord:
    """What the simulation measured at each step (n steps).

    ``t`` (n,) [s]; ``q`` (n, 13) simulated coordinates; ``q_ref`` planned;
    ``cop`` (n,) centre of pressure x [m] (nan without contact); ``grf``
    (n, 2) total ground reaction (F_x, F_y) [N]; ``cop_moment`` (n,) the
    moment ``sum F_y x`` of the contact forces about the origin [N m], from
    which a filtered CoP is formed; ``zmp_ref`` (n,) planned ZMP
    [m]; ``grf_ref`` (n, 2) planned ground reaction [N]; ``stage`` (n,);
    ``fell`` (n,) a non-foot geom touches the floor; ``friction`` (n,) the
    largest |F_t / F_n| of a contact carrying more than 1 % of body weight;
    ``points`` (n, k, 2) foot point sites, in ``Body.foot_keys`` order (LH, LT, RH, RT, and LB, RB with toes) [m].
    ``diverged_at_s``: when the replay was stopped because the motion could
    not be followed (a coordinate off its plan by more than
    ``DIVERGENCE_LIMIT``, or MuJoCo's accelerations blowing up); the records
    then end there.  None when the whole motion was replayed.
    """

    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    cop: np.ndarray
    grf: np.ndarray
    cop_moment: np.ndarray
    zmp_ref: np.ndarray
    grf_ref: np.ndarray
    stage: np.ndarray
    fell: np.ndarray
    friction: np.ndarray
    points: np.ndarray
    wall_time_s: float = 0.0
    diverged_at_s: float | None = None


#: Natural frequency of the tracking feedback [rad/s] (critically damped).
FEEDBACK_OMEGA = 20.0
#: A replay whose coordinates stray this far from the plan [rad or m] has failed; it is stopped there.
DIVERGENCE_LIMIT = 1.0


def replay_times(plan: Plan) -> np.ndarray:
    """The replay's instants [s]: every MuJoCo time step of the whole motion (one that diverges records fewer)."""
    dt = plan.model.opt.timestep
    return np.arange(int(round(plan.total_time / dt)) + 1) * dt


def replay(plan: Plan, omega: float = FEEDBACK_OMEGA, gain: float = 1.0) -> ReplayRecord:
    """Simulate the plan, in its own model, from its initial state."""
    import time

    start = time.perf_counter()
    model = plan.model
    body = plan.body
    loads = plan.scenario.loads
    dt = model.opt.timestep
    t = replay_times(plan)
    n = len(t) - 1
    q, qd, qdd = plan.state(t)
    kin = Kinematics(body)
    zmp_model = ZMPModel.on_slope(kin, plan.scenario.slope, plan.scenario.loads)
    planned = zmp_model.evaluate(q, qd, qdd)
    data = mujoco.MjData(model)
    inverse = mujoco.MjData(model)                     # the controller's own inverse dynamics
    idx = qpos_index(model, body)
    names = [model.actuator(i).name for i in range(model.nu)]      # actuator i drives joint names[i]
    act_coord = np.array([body.coordinate_index(name) for name in names])   # pipeline order
    act_dof = idx[act_coord]                                                # MuJoCo dof order
    kv = -model.actuator_biasprm[:, 2]
    root = [idx[body.coordinate_index(c)] for c in ("pelvis_x", "pelvis_y", "trunk")]
    ix, iy = (body.coordinate_index(c) for c in ("pelvis_x", "pelvis_y"))
    kp, kd = gain * omega ** 2, gain * 2.0 * omega          # ``gain``: a weaker (< 1) or stiffer controller
    floor = model.geom("floor").id
    keys = body.foot_keys
    foot_geoms = {model.geom(f"{body.foot_points[k]}_contact").id for k in keys}
    site_of = {k: model.site(body.foot_points[k]).id for k in keys}
    sites = [site_of[k] for k in keys]
    stage_of = plan.stage_at(t)
    sts = plan.stages
    weight = body.weight
    rec_q = np.zeros((n + 1, body.n_coordinates))
    cop = np.full(n + 1, np.nan)
    grf = np.zeros((n + 1, 2))
    cop_moment = np.zeros(n + 1)
    fell = np.zeros(n + 1, bool)
    friction = np.zeros(n + 1)
    points = np.zeros((n + 1, len(keys), 2))
    f6 = np.zeros(6)
    jacp = np.zeros((3, model.nv))
    diverged = None
    bad_qacc = mujoco.mjtWarning.mjWARN_BADQACC
    outer_flags = model.opt.disableflags
    flags = outer_flags | mujoco.mjtDisableBit.mjDSBL_LIMIT      # see the module docstring
    mujoco.set_mju_user_warning(_swallow)     # MuJoCo's blow-up warning: counted in data.warning
    try:
        model.opt.disableflags = flags
        data.qpos[idx], data.qvel[idx] = q[0], qd[0]
        mujoco.mj_forward(model, data)
        for k in range(n + 1):
            qs, vs = data.qpos[idx].copy(), data.qvel[idx].copy()
            if data.warning[bad_qacc].number > 0 or not np.all(np.abs(qs - q[k]) <= DIVERGENCE_LIMIT):
                diverged = k
                break
            rec_q[k] = qs
            points[k] = data.site_xpos[sites][:, [0, 2]]
            fz_sum, fx_sum, moment = 0.0, 0.0, 0.0
            for c in range(data.ncon):
                con = data.contact[c]
                if floor not in (con.geom1, con.geom2):
                    continue
                other = con.geom2 if con.geom1 == floor else con.geom1
                if other not in foot_geoms:
                    fell[k] = True
                mujoco.mj_contactForce(model, data, c, f6)
                world = con.frame.reshape(3, 3).T @ f6[:3]
                if con.geom1 != floor:
                    world = -world                      # force on the foot
                fx_sum += world[0]
                fz_sum += world[2]
                moment += world[2] * con.pos[0]
                if world[2] > 0.01 * weight:
                    friction[k] = max(friction[k], abs(world[0]) / world[2])
            grf[k] = (fx_sum, fz_sum)
            cop_moment[k] = moment
            if fz_sum > 1e-6 * weight:
                cop[k] = moment / fz_sum
            if k == n:
                break
            command = qdd[k] + kp * (q[k] - qs) + kd * (qd[k] - vs)
            model.opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_CONTACT
            try:
                needed = generalized_force_needed(model, inverse, idx, qs, vs, command, loads)
            finally:
                model.opt.disableflags = flags
            tau = needed - _ground_share(model, inverse, needed, root, qs[ix], qs[iy],
                                         site_of[sts[stage_of[k]].trailing], site_of[sts[stage_of[k]].leading], jacp)
            tau[root] = 0.0
            apply_loads(model, data, loads)                 # sets qfrc_applied to the loads
            data.ctrl[:] = qs[act_coord]                    # servos neutral: their force is -kv qd ...
            data.qfrc_applied[act_dof] += kv * (vs[act_coord] + dt * command[act_coord])   # ... cancelled
            data.qfrc_applied[:] += tau
            mujoco.mj_step(model, data)
    finally:
        mujoco.set_mju_user_warning(None)
        model.opt.disableflags = outer_flags
    grf_ref = np.column_stack([planned.tangential, planned.normal])
    m = n + 1 if diverged is None else diverged
    return ReplayRecord(t=t[:m], q=rec_q[:m], q_ref=q[:m], cop=cop[:m], grf=grf[:m], cop_moment=cop_moment[:m],
                        zmp_ref=planned.x[:m], grf_ref=grf_ref[:m], stage=stage_of[:m], fell=fell[:m],
                        friction=friction[:m], points=points[:m], wall_time_s=time.perf_counter() - start,
                        diverged_at_s=None if diverged is None else float(t[diverged]))


def _swallow(message: str) -> None:
    """MuJoCo warning handler that drops the message (the count stays in ``data.warning``).

    MuJoCo resets the state when accelerations blow up; ``replay`` stops there.
    """


def _ground_share(model, data, needed, root, px, pz, trailing, leading, jacp) -> np.ndarray:
    """Generalized force (nv,) of the ground wrench in ``needed``'s root rows, put on two contact sites.

    The wrench ``(F_x, F_z, M)`` (M about the trunk hinge at the pelvis point
    ``(px, pz)``) has its zero-moment point at ``px + (M - pz F_x) / F_z``; the
    force is split between the trailing and leading sites in proportion to
    where that point lies between them (clipped to the segment).  ``data``
    holds the kinematics of the state ``needed`` was computed at.
    """
    fx, fz, m = needed[root[0]], needed[root[1]], needed[root[2]]
    xa, xb = data.site_xpos[trailing][0], data.site_xpos[leading][0]
    x = px + (m - pz * fx) / fz if fz > 1e-9 else 0.5 * (xa + xb)
    lam = float(leading_share(x, xa, xb))
    force = np.array([fx, 0.0, fz])
    ground = np.zeros(model.nv)
    for site, share in ((trailing, 1.0 - lam), (leading, lam)):
        mujoco.mj_jacSite(model, data, jacp, None, site)
        ground += jacp.T @ (share * force)
    return ground
