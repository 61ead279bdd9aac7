"""Angles and moments in the field's conventions: flexion and dorsiflexion positive, extensor and plantarflexor
moments positive, the trunk as a forward lean from the gravity-vertical."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.analysis.anatomy import anatomical_angles, anatomical_moments


def test_a_flexed_knee_and_a_forward_lean_read_positive():
    coordinates = ("pelvis_x", "trunk", "r_knee", "r_ankle", "r_hip")
    q = np.array([[0.5, -0.1, -0.6, 0.2, 0.3]])           # the knee flexed 34 deg, the trunk 0.1 rad forward
    angles = anatomical_angles(q, coordinates, slope=0.05)
    assert angles["r_knee"][1][0] == pytest.approx(np.degrees(0.6)) and "flexion" in angles["r_knee"][0]
    assert angles["r_ankle"][1][0] == pytest.approx(np.degrees(0.2)) and "dorsiflexion" in angles["r_ankle"][0]
    assert angles["r_hip"][1][0] == pytest.approx(np.degrees(0.3))
    assert angles["trunk"][1][0] == pytest.approx(np.degrees(0.05))          # 0.1 forward, 0.05 of it the slope
    assert angles["pelvis_x"][1][0] == 0.5 and "[m]" in angles["pelvis_x"][0]


def test_a_push_off_is_a_positive_plantarflexor_moment_and_an_extended_knee_a_positive_extensor_one():
    """The torque in the coordinate's positive sense: a plantarflexing ankle torque is negative there (the ankle's
    positive sense is dorsiflexion), an extending knee torque positive (the knee's positive sense is extension),
    a hip torque that extends the thigh negative."""
    joints = ("r_ankle", "r_knee", "r_hip", "r_elbow")
    tau = np.array([[-160.0, 40.0, -80.0, 8.0]])
    moments = anatomical_moments(tau, joints, mass=80.0)
    assert moments["r_ankle"][1][0] == pytest.approx(2.0) and "plantarflexor" in moments["r_ankle"][0]
    assert moments["r_knee"][1][0] == pytest.approx(0.5) and "extensor" in moments["r_knee"][0]
    assert moments["r_hip"][1][0] == pytest.approx(1.0) and "extensor" in moments["r_hip"][0]
    assert moments["r_elbow"][1][0] == pytest.approx(0.1) and "flexor" in moments["r_elbow"][0]
