"""The template's limb geometry: limb lengths, rotations, two-link inverse kinematics, the motion of a
foot over a stage and where a hand goes (vectorized).

Used by ``pipeline.template.guess`` to pose the legs and arms of the gait
template; angles are absolute, from the downward vertical, CCW [rad].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.model.body import Body

#: A hand on a handle (``loads[i].handle``) is put this fraction of the arm's length from the shoulder.
HANDLE_REACH = 0.9


def rot(phi: float) -> np.ndarray:
    """The 2-D rotation matrix of ``phi`` [rad], CCW."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def smoothsteps(u: np.ndarray) -> np.ndarray:
    """The quintic smooth step ``u^3 (10 - 15 u + 6 u^2)`` of each element, ``u`` clipped to [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return u ** 3 * (10 - 15 * u + 6 * u ** 2)


def rotated(phi: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``rot(phi_i) @ v`` for each angle ``phi`` (n,) [rad] and one vector ``v`` (2,): (n, 2), in ``v``'s unit."""
    c, s = np.cos(phi), np.sin(phi)
    return np.stack([c * v[0] - s * v[1], s * v[0] + c * v[1]], axis=1)


def two_links(base: np.ndarray, target: np.ndarray, l1: float, l2: float, bend: float) -> tuple[np.ndarray, np.ndarray]:
    """Absolute angles (n,), (n,) [rad] (from the downward vertical, CCW) of two-link chains of lengths
    ``l1``, ``l2`` [m] from each row of ``base`` reaching the same row of ``target`` (n, 2) [m].

    ``bend = +1`` puts the middle joint ahead of the base-target line (a knee),
    ``-1`` behind it (an elbow).  Out of reach, the chain points at the target.
    """
    d_vec = target - base
    d = np.clip(np.sqrt(d_vec[:, 0] ** 2 + d_vec[:, 1] ** 2), abs(l1 - l2) + 1e-9, (l1 + l2) * (1 - 1e-9))
    psi = np.arctan2(d_vec[:, 0], -d_vec[:, 1])
    gamma = np.arccos(np.clip((l1 ** 2 + d ** 2 - l2 ** 2) / (2 * l1 * d), -1.0, 1.0))
    a1 = psi + bend * gamma
    e = target - (base + l1 * np.stack([np.sin(a1), -np.cos(a1)], axis=1))
    a2 = np.where(np.sqrt(e[:, 0] ** 2 + e[:, 1] ** 2) > 1e-12, np.arctan2(e[:, 0], -e[:, 1]), a1)
    return a1, a2


@dataclass
class Geometry:
    """Limb lengths and foot points of a body [m]: the foot points in the (rear) foot's frame, the toe tip with
    the toes straight (``mtp = 0``); ``ball`` (the MTP hinge on the sole) None on a rigid foot."""

    thigh: float
    shank: float
    upper_arm: float
    forearm: float
    heel: np.ndarray
    toe: np.ndarray
    trunk: float
    ball: np.ndarray | None = None

    @classmethod
    def of(cls, body: Body) -> Geometry:
        def length(point):
            return float(np.linalg.norm(body.local_point(point)))
        return cls(length("r_knee"), length("r_ankle"), length("r_elbow"), length("r_hand"),
                   body.local_point("r_heel"), body.foot_local("r_toe"), length("shoulder"),
                   body.local_point("r_ball") if body.toes else None)


def foot_motion(plan: tuple, t: np.ndarray, u: np.ndarray, geo: Geometry, landing: float, pushoff: float,
                clearance: float) -> tuple[np.ndarray, np.ndarray]:
    """Ankle positions (n, 2) [m] and foot angles (n,) [rad] of a foot that follows ``plan`` over a stage, at
    the times ``t`` [s] (n,), ``u`` their fractions of the stage (0..1).

    ``plan`` is ``("flat", ankle)``; ``("heel", heel point)``: rolling about the heel from ``landing`` to flat;
    ``("toe", toe point)``: rolling about the toe from flat to ``pushoff``; ``("rock", toe point)``: the heel
    raised to ``pushoff`` and lowered again; ``("ball", ball point, start time, end time, angle, rock)``: a foot
    with toes rolling about its ball, the rear foot pitched from flat to ``angle`` (and back, ``rock``) over the
    times given, the toes flat; or ``("swing", lift ankle, land ankle, lift time, land time, lift
    angle, land angle)``: a smooth arc between them, ``clearance`` [m] above the straight path at mid-swing.
    """
    kind, *rest = plan
    if kind == "flat":
        return np.broadcast_to(rest[0], (len(t), 2)).copy(), np.zeros(len(t))
    if kind == "heel":
        phi = landing * (1.0 - smoothsteps(u))
        return rest[0] - rotated(phi, geo.heel), phi
    if kind in ("toe", "rock"):
        phi = pushoff * (smoothsteps(u) if kind == "toe" else 16.0 * u ** 2 * (1.0 - u) ** 2)
        return rest[0] - rotated(phi, geo.toe), phi
    if kind == "ball":
        ball, t0, t1, angle, rock = rest
        v = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
        phi = angle * (16.0 * v ** 2 * (1.0 - v) ** 2 if rock else smoothsteps(v))
        return ball - rotated(phi, geo.ball), phi
    lift, land, t_lift, t_land, lift_angle, land_angle = rest
    v = (t - t_lift) / (t_land - t_lift)
    sm = smoothsteps(v)
    ankle = lift + sm[:, None] * (land - lift)
    ankle[:, 1] += clearance * 16 * v ** 2 * (1 - v) ** 2
    return ankle, lift_angle + sm * (land_angle - lift_angle)


def hand_target(scenario, hand: str, t: np.ndarray, total: float, shoulder: np.ndarray, arm: float):
    """Where the template puts ``hand`` at the times ``t`` (n, 2) [m]: between its boundary targets (start, end),
    blended linearly; else on its handle (``loads[i].handle``): at the handle's height, ``HANDLE_REACH`` of the
    arm's length ``arm`` [m] ahead of the shoulder ``shoulder`` (n, 2) (at least 0.3 of that reach ahead, the
    height first), so that two hands on one handle meet; None when it has neither."""
    targets = {bc.at: bc for bc in scenario.boundary if bc.point == hand and bc.x is not None and bc.y is not None}
    if targets:
        start, end = targets.get("start"), targets.get("end")
        start, end = start or end, end or start
        u = (t / total)[:, None]
        return (1 - u) * np.array([start.x, start.y]) + u * np.array([end.x, end.y])
    height = next((ld.handle for ld in scenario.loads if ld.point == hand and ld.handle is not None), None)
    if height is None:
        return None
    reach = HANDLE_REACH * arm
    dy = np.clip(height - shoulder[:, 1], -reach, reach)
    ahead = np.sqrt(np.maximum(reach ** 2 - dy ** 2, (0.3 * reach) ** 2))
    return np.stack([shoulder[:, 0] + ahead, np.full(len(shoulder), height)], axis=1)
