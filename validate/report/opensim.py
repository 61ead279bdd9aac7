"""The motion in OpenSim's names and frame: the coordinates as OpenSim's gait models name and sign them.

OpenSim's sagittal gait models (gait10dof18musc, the 2-D reduction of gait2392; Delp et al. 1990, Anderson and
Pandy 1999) and the full-body model's arms (Rajagopal et al. 2016) turn every sagittal joint about the axis Z
that points to the body's right, X forward and Y up.  That is this model's frame (x forward, y up, angles
counter-clockwise, docs/models.md#body), so each angle keeps its sign:

| gaitzmp | OpenSim | positive |
|---|---|---|
| ``trunk`` + slope | ``pelvis_tilt`` | the trunk (and pelvis) tilted back, from the gravity-vertical |
| ``pelvis_x``, ``pelvis_y`` | ``pelvis_tx``, ``pelvis_ty`` | forward, up, in the gravity frame (turned by the slope) |
| ``r_hip`` | ``hip_flexion_r`` | flexion, the thigh forward of the trunk |
| ``r_knee`` | ``knee_angle_r`` | extension: flexion is negative, as in OpenSim |
| ``r_ankle`` | ``ankle_angle_r`` | dorsiflexion |
| ``r_mtp`` | ``mtp_angle_r`` | the toes dorsiflexed |
| ``r_shoulder`` | ``arm_flex_r`` | flexion, the arm forward |
| ``r_elbow`` | ``elbow_flex_r`` | flexion |
| (none) | ``lumbar_extension`` | always 0: the trunk and the pelvis are one segment here |

and the same with ``_l``.  The translations are the hip joint centre's, where OpenSim's are the pelvis
frame's origin: a model played from this file stands as high as this body's hips.
"""

from __future__ import annotations

import numpy as np

from pipeline.errors import InputError

#: gaitzmp coordinate -> OpenSim coordinate (the module docstring's table); ``trunk`` and the pelvis translations
#: are also turned into the gravity frame (``opensim_columns``).
OPENSIM_NAMES = {"pelvis_x": "pelvis_tx", "pelvis_y": "pelvis_ty", "trunk": "pelvis_tilt"}
for _side in "rl":
    OPENSIM_NAMES |= {f"{_side}_hip": f"hip_flexion_{_side}", f"{_side}_knee": f"knee_angle_{_side}",
                      f"{_side}_ankle": f"ankle_angle_{_side}", f"{_side}_mtp": f"mtp_angle_{_side}",
                      f"{_side}_shoulder": f"arm_flex_{_side}", f"{_side}_elbow": f"elbow_flex_{_side}"}
#: OpenSim coordinates a sagittal model has that this body does not move, written as zeros.
FIXED_ZERO = ("lumbar_extension",)


def opensim_columns(q: np.ndarray, coordinates, slope: float) -> tuple[list[str], np.ndarray, list[bool]]:
    """OpenSim's column names, values (n, k) [rad or m] and which columns are angles, for the coordinates ``q``
    (n, len(coordinates)) in the ground frame of a slope of ``slope`` [rad].

    Raises InputError naming the first coordinate OpenSim's gait models have no name for.
    """
    unknown = [c for c in coordinates if c not in OPENSIM_NAMES]
    if unknown:
        raise InputError("command line", "--names", f"no OpenSim name for the body's coordinate '{unknown[0]}' "
                         f"(known: {', '.join(OPENSIM_NAMES)}); export with --names gaitzmp")
    index = {c: i for i, c in enumerate(coordinates)}
    values = np.array(q, float, copy=True)
    x, y = values[:, index["pelvis_x"]].copy(), values[:, index["pelvis_y"]].copy()
    c, s = np.cos(slope), np.sin(slope)
    values[:, index["pelvis_x"]], values[:, index["pelvis_y"]] = c * x - s * y, s * x + c * y
    values[:, index["trunk"]] += slope
    names = [OPENSIM_NAMES[name] for name in coordinates] + list(FIXED_ZERO)
    values = np.column_stack([values, np.zeros((len(values), len(FIXED_ZERO)))])
    angles = [name not in ("pelvis_x", "pelvis_y") for name in coordinates] + [True] * len(FIXED_ZERO)
    return names, values, angles
