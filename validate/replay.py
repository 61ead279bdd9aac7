"""Forward replay of a planned motion in MuJoCo with ground contact (SPEC section 8, check 2).

The root is unactuated; the ten joints are driven by feed-forward torques
from inverse dynamics plus the model's position servos (PD feedback); the
applied loads act at their sites every step; slopes come from the model's
rotated gravity.  The feed-forward torques need the ground force on the
stance foot points: the total ground force (from the root rows of the
inverse dynamics) is split between the stage's trailing and leading contact
points in proportion to where the planned ZMP lies between them.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pipeline.kinematics import Kinematics
from pipeline.zmp import ZMPModel, gravity_vector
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
    ``points`` (n, 4, 2) heel/toe sites (LH, LT, RH, RT) [m].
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


FOOT_KEYS = ("LH", "LT", "RH", "RT")


def feed_forward(plan: Plan, model: mujoco.MjModel, t: np.ndarray, q, qd, qdd, zmp):
    """Joint torques (n, nv) that realize the plan with the ground force on the stage's contact points."""
    body, loads = plan.body, plan.scenario.loads
    data = mujoco.MjData(model)
    idx = qpos_index(model, body)
    root = [idx[body.coordinate_index(c)] for c in ("pelvis_x", "pelvis_y", "trunk")]
    saved = model.opt.disableflags
    model.opt.disableflags = saved | mujoco.mjtDisableBit.mjDSBL_CONTACT
    sites = {k: model.site(body.foot_points[k]).id for k in FOOT_KEYS}
    jacp = np.zeros((3, model.nv))
    stage_of = plan.stage_at(t)
    sts = plan.stages
    tau = np.zeros((len(t), model.nv))
    try:
        for k in range(len(t)):
            needed = generalized_force_needed(model, data, idx, q[k], qd[k], qdd[k], loads)
            force = np.array([needed[root[0]], 0.0, needed[root[1]]])
            st = sts[stage_of[k]]
            a, b = sites[st.trailing], sites[st.leading]
            xa, xb = data.site_xpos[a][0], data.site_xpos[b][0]
            lam = float(np.clip((zmp[k] - xa) / (xb - xa), 0.0, 1.0)) if abs(xb - xa) > 1e-9 else 0.5
            ground = np.zeros(model.nv)
            for site, share in ((a, 1.0 - lam), (b, lam)):
                mujoco.mj_jacSite(model, data, jacp, None, site)
                ground += jacp.T @ (share * force)
            tau[k] = needed - ground
    finally:
        model.opt.disableflags = saved
    tau[:, root] = 0.0
    return tau


def replay(plan: Plan) -> ReplayRecord:
    """Simulate the plan, in its own model, from its initial state."""
    import time

    start = time.perf_counter()
    model = plan.model
    body = plan.body
    loads = plan.scenario.loads
    dt = model.opt.timestep
    n = int(round(plan.total_time / dt))
    t = np.arange(n + 1) * dt
    q, qd, qdd = plan.state(t)
    kin = Kinematics(body)
    zmp_model = ZMPModel(kin, gravity_vector(plan.scenario.slope), plan.scenario.loads)
    planned = zmp_model.evaluate(q, qd, qdd)
    tau = feed_forward(plan, model, t, q, qd, qdd, planned.x)
    data = mujoco.MjData(model)
    idx = qpos_index(model, body)
    names = [model.actuator(i).name for i in range(model.nu)]      # actuator i drives joint names[i]
    act_coord = np.array([body.coordinate_index(name) for name in names])   # pipeline order
    act_dof = idx[act_coord]                                                # MuJoCo dof order
    kv = -model.actuator_biasprm[:, 2]
    data.qpos[idx], data.qvel[idx] = q[0], qd[0]
    mujoco.mj_forward(model, data)
    floor = model.geom("floor").id
    foot_geoms = {model.geom(f"{body.foot_points[k]}_contact").id for k in FOOT_KEYS}
    sites = [model.site(body.foot_points[k]).id for k in FOOT_KEYS]
    weight = body.mass * np.linalg.norm(model.opt.gravity)
    rec_q = np.zeros((n + 1, body.n_coordinates))
    cop = np.full(n + 1, np.nan)
    grf = np.zeros((n + 1, 2))
    cop_moment = np.zeros(n + 1)
    fell = np.zeros(n + 1, bool)
    friction = np.zeros(n + 1)
    points = np.zeros((n + 1, 4, 2))
    f6 = np.zeros(6)
    for k in range(n + 1):
        rec_q[k] = data.qpos[idx]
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
        data.ctrl[:] = q[k + 1, act_coord]
        apply_loads(model, data, loads)
        data.qfrc_applied[:] += tau[k + 1]
        data.qfrc_applied[act_dof] += kv * qd[k + 1, act_coord]
        mujoco.mj_step(model, data)
    grf_ref = np.column_stack([planned.tangential, planned.normal])
    return ReplayRecord(t=t, q=rec_q, q_ref=q, cop=cop, grf=grf, cop_moment=cop_moment, zmp_ref=planned.x,
                        grf_ref=grf_ref,
                        stage=plan.stage_at(t), fell=fell, friction=friction, points=points,
                        wall_time_s=time.perf_counter() - start)
