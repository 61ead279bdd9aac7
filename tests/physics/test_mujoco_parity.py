"""Pipeline kinematics and ZMP against MuJoCo on the generated MJCF (docs/models.md#mjcf)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pipeline.model.kinematics import Kinematics
from pipeline.model.zmp import AppliedLoad, ZMPModel, gravity_vector
from pipeline.scenario.reader import default_scenario
from tests.conftest import random_state
from validate.inverse import inverse_zmp
from validate.mjcf import build_model, qpos_index, write_mjcf

BODIES = [(80.0, 1.75), (55.0, 1.52), (110.0, 1.98)]
#: The built-in body models: the paper's rigid feet and the feet with toes.
MODELS = ("human13", "human15")


@pytest.mark.parametrize("model_name", MODELS)
@pytest.mark.parametrize("mass,height", BODIES)
def test_named_points_match_mujoco_sites(model_name, mass, height, tmp_path):
    scenario = default_scenario(body_model=model_name, mass=mass, height=height)
    body = scenario.body()
    path = tmp_path / "model.xml"
    write_mjcf(body, scenario, path)
    model = mujoco.MjModel.from_xml_path(str(path))      # the written file, not the in-memory spec
    data = mujoco.MjData(model)
    kin = Kinematics(body)
    idx = qpos_index(model, body)
    q, _, _ = random_state(np.random.default_rng(7), 100, body)
    pos = kin.evaluate(q).pos
    com = kin.center_of_mass(q)
    worst = 0.0
    for k in range(len(q)):
        data.qpos[idx] = q[k]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        for i, name in enumerate(kin.point_names):
            worst = max(worst, np.abs(data.site(name).xpos[[0, 2]] - pos[k, i]).max())
        assert np.abs(data.subtree_com[1][[0, 2]] - com[k]).max() < 1e-9
        assert abs(data.site(kin.point_names[0]).xpos[1]) == 0.0
    assert worst < 1e-9
    assert model.body_mass.sum() == pytest.approx(mass, abs=1e-9)
    assert model.body_subtreemass[1] == pytest.approx(mass, abs=1e-9)


def test_every_named_point_is_a_site(body, default_scenario_fx):
    model = build_model(body, default_scenario_fx)
    sites = {model.site(i).name for i in range(model.nsite)}
    assert set(body.point_names) <= sites
    bodies = {model.body(i).name for i in range(1, model.nbody)}
    assert bodies == {s.name for s in body.segments}
    joints = {model.joint(i).name for i in range(model.njnt)}
    assert joints == set(body.coordinates)


@pytest.mark.parametrize("model_name", MODELS)
@pytest.mark.parametrize("seed", range(4))
def test_zmp_matches_mujoco_inverse_dynamics(model_name, seed, tmp_path):
    rng = np.random.default_rng(100 + seed)
    slope = rng.uniform(-0.6, 0.6)
    scenario = default_scenario(body_model=model_name, mass=rng.uniform(50, 100), height=rng.uniform(1.5, 1.95),
                                slope=slope)
    body = scenario.body()
    write_mjcf(body, scenario, tmp_path / "model.xml")
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "model.xml"))
    loads = [AppliedLoad(point, tuple(rng.uniform(-300, 300, 2)), float(rng.uniform(-20, 20)))
             for point in ("shoulder", "r_hand", "l_hand")]
    zmp_model = ZMPModel(Kinematics(body), gravity_vector(slope), loads)
    q, qd, qdd = random_state(rng, 40, body)
    keep = np.abs(zmp_model.evaluate(q, qd, qdd).normal) > 50.0   # a well-defined ZMP
    q, qd, qdd = q[keep], qd[keep], qdd[keep]
    assert len(q) >= 20
    ours = zmp_model.evaluate(q, qd, qdd)
    theirs = inverse_zmp(model, body, q, qd, qdd, loads)
    np.testing.assert_allclose(ours.x, theirs.zmp, rtol=0, atol=1e-8)
    np.testing.assert_allclose(ours.normal, theirs.force[:, 1], rtol=1e-10, atol=1e-8)
    np.testing.assert_allclose(ours.tangential, theirs.force[:, 0], rtol=1e-10, atol=1e-8)


def test_inverse_zmp_detects_a_missing_load(body, default_scenario_fx):
    """Negative control: dropping the load from one side must break parity."""
    model = build_model(body, default_scenario_fx)
    load = [AppliedLoad("shoulder", (-250.0, 0.0))]
    q, qd, qdd = random_state(np.random.default_rng(3), 5, body)
    ours = ZMPModel(Kinematics(body), gravity_vector(0.0), load).evaluate(q, qd, qdd)
    theirs = inverse_zmp(model, body, q, qd, qdd, ())
    assert np.abs(ours.x - theirs.zmp).min() > 0.05


def test_the_model_has_the_body_models_friction_cone(body, default_scenario_fx):
    """The MJCF's friction cone and impedance ratio are the body model's (human13: elliptic, 10)."""
    from dataclasses import replace

    model = build_model(body, default_scenario_fx)
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and model.opt.impratio == 10.0
    pyramidal = replace(body, mujoco={**body.mujoco, "friction_cone": "pyramidal", "impratio": 1.0})
    model = build_model(pyramidal, default_scenario_fx)
    assert model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL and model.opt.impratio == 1.0


def test_joint_ranges_are_the_bodys_and_the_floating_base_rotates_freely(body, default_scenario_fx):
    """Every actuated joint carries the body model's range; the base's rotation (``trunk``) and the pelvis
    slides are unlimited: a range there would be a torque or force from the world, which the ground never
    carries (a slope -0.4 rad replay's trunk went 7 mrad past the planner's bound and the CoP moved 11 cm)."""
    model = build_model(body, default_scenario_fx)
    for i, name in enumerate(body.coordinates):
        jnt = model.joint(name).id
        if name in ("pelvis_x", "pelvis_y", "trunk"):
            assert not model.jnt_limited[jnt], name
        else:
            assert model.jnt_limited[jnt], name
            np.testing.assert_allclose(model.jnt_range[jnt], [body.lower[i], body.upper[i]], atol=1e-12)


def test_the_drawing_has_scenery_a_head_and_two_sides_and_none_of_it_collides(body, default_scenario_fx):
    """A checkered floor, a sky, a shadow-casting light, a head, left and right in two colours; the head,
    neck and object boxes collide with nothing, so the physics is the same model."""
    model = build_model(body, default_scenario_fx)
    kinds = {int(model.tex_type[i]) for i in range(model.ntex)}
    assert {int(mujoco.mjtTexture.mjTEXTURE_2D), int(mujoco.mjtTexture.mjTEXTURE_SKYBOX)} <= kinds
    assert model.geom_matid[model.geom("floor").id] >= 0
    assert model.light_castshadow.any()
    for name in ("head", "neck"):
        g = model.geom(name).id
        assert model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
        assert model.body(model.geom_bodyid[g]).name == "trunk"
    head = model.geom("head").id
    assert model.geom_pos[head][2] > model.site("shoulder").pos[2]                 # above the shoulder
    left = model.geom_rgba[model.geom("l_thigh_geom0").id]
    right = model.geom_rgba[model.geom("r_thigh_geom0").id]
    assert np.abs(left - right).max() > 0.3


def test_the_toes_are_a_segment_on_an_mtp_hinge_in_mujoco_too():
    """human15: the toe segment hangs on each foot's MTP hinge at the ball point, driven like the other joints
    (12 actuators); a model's passive MTP is a spring-damper of its stiffness and damping with no actuator;
    heel, ball and toe tip are contact spheres; the toes rotate the tip about the ball (the ball stays, the
    tip rises with the toes dorsiflexed).  The control: human13 has no such joint, no spring anywhere."""
    from tests.problems import passive_toes_model

    scenario = default_scenario(body_model="human15")
    body = scenario.body()
    model = build_model(body, scenario)
    assert {"r_mtp", "l_mtp"} <= {model.actuator(i).name for i in range(model.nu)} and model.nu == 12
    passive = default_scenario(body_model=passive_toes_model())
    spring = build_model(passive.body(), passive)
    for side in "rl":
        jnt = spring.joint(f"{side}_mtp").id
        assert (spring.jnt_stiffness[jnt], spring.dof_damping[spring.jnt_dofadr[jnt]]) == \
            passive.body().passive[f"{side}_mtp"]
        assert model.body(model.jnt_bodyid[model.joint(f"{side}_mtp").id]).name == f"{side}_toes"
        for point in ("heel", "ball", "toe"):
            assert model.geom(f"{side}_{point}_contact").type == mujoco.mjtGeom.mjGEOM_SPHERE
        # the light toes' contact is stiffer (``mujoco.toes_contact_solref``), the rest as human13's
        assert tuple(model.geom_solref[model.geom(f"{side}_toe_contact").id]) == body.mujoco["toes_contact_solref"]
        assert tuple(model.geom_solref[model.geom(f"{side}_ball_contact").id]) == body.mujoco["contact_solref"]
        assert body.mujoco["toes_contact_solref"][0] < body.mujoco["contact_solref"][0]
    assert "r_mtp" not in [spring.actuator(i).name for i in range(spring.nu)] and spring.nu == 10
    kin = Kinematics(body)
    q = np.zeros((2, body.n_coordinates))
    q[:, body.coordinate_index("pelvis_y")] = 0.9
    q[1, body.coordinate_index("r_mtp")] = 0.5
    pos = kin.evaluate(q).pos
    ball, toe = kin.point_names.index("r_ball"), kin.point_names.index("r_toe")
    np.testing.assert_allclose(pos[1, ball], pos[0, ball], atol=1e-12)
    assert pos[1, toe, 1] - pos[0, toe, 1] == pytest.approx(np.sin(0.5) * (pos[0, toe, 0] - pos[0, ball, 0]))
    rigid = build_model(default_scenario().body(), default_scenario())
    assert not rigid.jnt_stiffness.any() and not rigid.dof_damping.any()
