"""Joint angles and moments in the field's conventions (docs/outputs.md#anatomical), for figures and tables.

The model's coordinates are counter-clockwise angles (docs/models.md#body): the hip, ankle, MTP, shoulder and
elbow are positive in flexion (dorsiflexion at the ankle and the toes), the knee negative in flexion, the trunk
an absolute angle in the ground frame.  A biomechanist reads angles with flexion (and dorsiflexion) positive
and the trunk as a forward lean from the gravity-vertical, and the joints' internal moments per kg of body mass
with extensor and plantarflexor moments positive (Winter, Biomechanics and Motor Control of Human Movement,
2009, ch. 5): the hip's and the knee's extensors hold the body up, the ankle's plantarflexors push it off.

| joint | angle, positive | moment, positive |
|---|---|---|
| hip | flexion | extensor |
| knee | flexion | extensor |
| ankle | dorsiflexion | plantarflexor |
| mtp | dorsiflexion (toes up) | flexor (toes pressing down) |
| shoulder | flexion | flexor |
| elbow | flexion | flexor |
"""

from __future__ import annotations

import numpy as np

#: joint kind -> (sign of the angle, what its positive angle is; sign of the moment, what its positive moment is).
#: The moment's sign turns the torque in the coordinate's positive sense (``pipeline.model.torques``) into the
#: internal moment the table names.
CONVENTIONS = {
    "hip": (1.0, "flexion", -1.0, "extensor"),
    "knee": (-1.0, "flexion", 1.0, "extensor"),
    "ankle": (1.0, "dorsiflexion", -1.0, "plantarflexor"),
    "mtp": (1.0, "dorsiflexion", -1.0, "flexor"),
    "shoulder": (1.0, "flexion", 1.0, "flexor"),
    "elbow": (1.0, "flexion", 1.0, "flexor"),
}


def joint_kind(coordinate: str) -> str | None:
    """``knee`` of ``r_knee``; None for a coordinate outside ``CONVENTIONS`` (the pelvis, the trunk)."""
    kind = coordinate.split("_", 1)[-1]
    return kind if kind in CONVENTIONS else None


def anatomical_angles(q: np.ndarray, coordinates, slope: float) -> dict[str, tuple[str, np.ndarray]]:
    """Per coordinate: a title with its unit and sign, and its values (n,) — joint angles in degrees, flexion
    (dorsiflexion) positive; the trunk's forward lean from the gravity-vertical [deg], ``-(trunk + slope)``; the
    pelvis translations as they are [m].  ``q`` (n, len(coordinates)) [m or rad]."""
    out = {}
    for i, name in enumerate(coordinates):
        kind = joint_kind(name)
        if kind is not None:
            sign, positive, _, _ = CONVENTIONS[kind]
            out[name] = (f"{name}: {positive} + [deg]", sign * np.degrees(q[:, i]))
        elif name == "trunk":
            out[name] = ("trunk: forward lean from vertical + [deg]", -np.degrees(q[:, i] + slope))
        else:
            out[name] = (f"{name} [m]", np.asarray(q[:, i], float))
    return out


def anatomical_moments(tau: np.ndarray, joints, mass: float) -> dict[str, tuple[str, np.ndarray]]:
    """Per actuated joint: a title with its sign and unit, and its internal moment (n,) [N m/kg] (``CONVENTIONS``:
    extensor and plantarflexor moments positive).  ``tau`` (n, len(joints)): torques in the coordinates' positive
    sense [N m]; ``mass`` [kg]."""
    out = {}
    for i, name in enumerate(joints):
        kind = joint_kind(name)
        sign, positive = (CONVENTIONS[kind][2], CONVENTIONS[kind][3]) if kind else (1.0, f"{name} +")
        out[name] = (f"{name}: {positive} + [N m/kg]", sign * np.asarray(tau[:, i], float) / mass)
    return out
