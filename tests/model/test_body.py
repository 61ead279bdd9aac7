"""The body model file: scaling, the documented numbers (docs/models.md#body), and one-line errors for bad files."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from pipeline.errors import InputError
from pipeline.model.body import COORDINATES, load_body, model_path, parse_body
from pipeline.model.kinematics import Kinematics
from pipeline.schema import read_yaml


def test_default_body_matches_the_spec_table(body):
    assert body.mass == 80.0 and body.height == 1.75
    assert body.coordinates == COORDINATES
    fractions = {s.name: s.mass / body.mass for s in body.segments}
    assert fractions["trunk"] == pytest.approx(0.578)
    assert fractions["r_thigh"] == fractions["l_thigh"] == pytest.approx(0.100)
    assert fractions["r_foot"] == pytest.approx(0.0145)
    assert sum(fractions.values()) == pytest.approx(1.0)
    kin = Kinematics(body)
    pos = kin.evaluate(np.zeros((1, 13))).pos[0]
    H = body.height
    at = {n: pos[kin.index[n]] for n in kin.names}
    assert at["shoulder"][1] == pytest.approx(0.288 * H)
    assert at["r_knee"][1] == pytest.approx(-0.245 * H)
    assert at["r_ankle"][1] == pytest.approx(-(0.245 + 0.246) * H)
    sole = -(0.245 + 0.246 + 0.039) * H
    foot = 0.152 * H
    np.testing.assert_allclose(at["r_heel"], [-0.2 * foot, sole])
    np.testing.assert_allclose(at["r_toe"], [0.8 * foot, sole])
    np.testing.assert_allclose(at["r_hand"], [0.0, (0.288 - 0.186 - 0.2) * H])
    np.testing.assert_allclose(at["trunk_com"], [0.0, 0.626 * 0.288 * H])
    np.testing.assert_allclose(at["r_forearm_com"], [0.0, (0.288 - 0.186 - 0.682 * 0.146) * H])
    np.testing.assert_allclose(at["r_foot_com"], (at["r_ankle"] + at["r_toe"]) / 2)


def test_scaling_to_mass_and_height():
    ref, big = load_body(), load_body(mass=100.0, height=2.1)
    np.testing.assert_allclose(big.masses, ref.masses * 100.0 / 80.0)
    for a, b in zip(ref.segments, big.segments, strict=True):
        np.testing.assert_allclose(b.com, a.com * 2.1 / 1.75)
        for name in a.points:
            np.testing.assert_allclose(b.points[name], a.points[name] * 2.1 / 1.75)
    np.testing.assert_array_equal(big.lower, ref.lower)


@pytest.fixture()
def model_doc():
    return yaml.safe_load(model_path("human13").read_text())


def _error(doc) -> str:
    with pytest.raises(InputError) as info:
        parse_body(doc, "bad.yaml")
    text = str(info.value)
    assert text.startswith("bad.yaml: ") and "\n" not in text
    return text


def test_unknown_key_is_named_with_a_suggestion(model_doc):
    doc = copy.deepcopy(model_doc)
    doc["segments"][1]["mass_fraktion"] = doc["segments"][1].pop("mass_fraction")
    text = _error(doc)
    assert "segments[1].mass_fraktion" in text and "did you mean 'mass_fraction'" in text


def test_mass_fractions_must_add_up(model_doc):
    doc = copy.deepcopy(model_doc)
    doc["segments"][0]["mass_fraction"] = 0.6
    assert "add up to 1" in _error(doc)


def test_wrong_types_and_limits(model_doc):
    doc = copy.deepcopy(model_doc)
    doc["segments"][2]["points"]["r_ankle"] = [0.0, "long"]
    assert "segments[2].points.r_ankle[1]: expected a number" in _error(doc)
    doc = copy.deepcopy(model_doc)
    doc["coordinates"][3]["limits"] = [0.5, -0.5]
    assert "coordinates[3].limits" in _error(doc)
    doc = copy.deepcopy(model_doc)
    doc["segments"][3]["origin"] = "l_knee"
    assert "segments[3].origin" in _error(doc)
    doc = copy.deepcopy(model_doc)
    del doc["mujoco"]["timestep"]
    assert "mujoco.timestep: missing" in _error(doc)


def test_the_friction_cone_settings_are_optional_body_data(model_doc):
    """``mujoco.friction_cone`` and ``mujoco.impratio`` may be given (checked) or left out (human13's values:
    elliptic, 10, as ``MUJOCO_OPTIONAL`` documents); a bad one is a one-line error naming the field."""
    from pipeline.model.settings import MUJOCO_OPTIONAL

    assert parse_body(model_doc, "m.yaml").mujoco["friction_cone"] == "elliptic"
    doc = copy.deepcopy(model_doc)
    doc["mujoco"].pop("friction_cone"), doc["mujoco"].pop("impratio")
    mj = parse_body(doc, "m.yaml").mujoco
    assert (mj["friction_cone"], mj["impratio"]) == (MUJOCO_OPTIONAL["friction_cone"], MUJOCO_OPTIONAL["impratio"])
    doc["mujoco"]["friction_cone"], doc["mujoco"]["impratio"] = "pyramidal", 1.0
    mj = parse_body(doc, "m.yaml").mujoco
    assert (mj["friction_cone"], mj["impratio"]) == ("pyramidal", 1.0)
    doc["mujoco"]["friction_cone"] = "conical"
    assert "mujoco.friction_cone: unknown value 'conical'" in _error(doc)
    doc["mujoco"]["friction_cone"], doc["mujoco"]["impratio"] = "elliptic", 0.5
    assert "mujoco.impratio" in _error(doc)


def test_missing_model_file_is_one_line():
    with pytest.raises(InputError) as info:
        load_body("no_such_body")
    assert "no body model 'no_such_body'" in str(info.value)


def test_exponent_literals_that_yaml_reads_as_text_are_numbers():
    from pipeline.schema import Reader

    r = Reader("x.yaml")
    assert r.number("5e-5", "f") == 5e-5 and r.number("-1.5E+2", "f") == -150.0
    with pytest.raises(InputError, match="expected a number"):
        r.number("5 m", "f")


def test_strength_is_body_data_scaled_with_the_mass(model_doc):
    """Each actuated joint's strength [N m/kg] is read from the model and scaled with the body."""
    light, heavy = parse_body(model_doc, "m.yaml", mass=60.0), parse_body(model_doc, "m.yaml", mass=90.0)
    np.testing.assert_allclose(heavy.strength() / light.strength(), 1.5)
    assert set(light.strength_per_kg) == set(light.actuated)
    hip = light.actuated.index("r_hip")
    doc = copy.deepcopy(model_doc)
    doc["coordinates"][2]["strength"] = 2.0                        # r_hip
    assert parse_body(doc, "m.yaml", mass=60.0).strength()[hip] == pytest.approx(120.0)


def test_strength_errors_name_the_file_and_the_field(model_doc):
    doc = copy.deepcopy(model_doc)
    doc["coordinates"][8]["strength"] = 3.0                        # trunk: a root coordinate
    assert "coordinates[8].strength: only actuated joints" in _error(doc)
    doc = copy.deepcopy(model_doc)
    doc["coordinates"][3]["strength"] = -1.0
    assert "coordinates[3].strength" in _error(doc)
    doc = copy.deepcopy(model_doc)
    del doc["coordinates"][4]["strength"]                          # r_ankle
    body = parse_body(doc, "weak.yaml")                            # reading it is fine ...
    with pytest.raises(InputError) as info:                        # ... asking for its strength is not
        body.strength()
    text = str(info.value)
    assert text.startswith("weak.yaml: coordinates[4].strength") and "effort_weight: 0" in text


@pytest.mark.parametrize("changes,field,text", [
    ({"LT": "l_heel"}, "foot_points.LT", "'l_heel' is already foot_points.LH; expected four distinct points"),
    ({"LH": "l_toe"}, "foot_points.LT", "'l_toe' is already foot_points.LH; expected four distinct points"),
    ({"LH": "hip"}, "foot_points.LH", "expected a point of the left foot (segment 'l_foot', rotated by l_ankle)"),
    ({"LH": "l_hand", "LT": "r_hand"}, "foot_points.LH", "got 'l_hand', a point of segment 'l_forearm'"),
    ({"LH": "r_heel", "RH": "l_heel"}, "foot_points.LH", "got 'r_heel', a point of segment 'r_foot'"),
    ({"RT": "r_knee"}, "foot_points.RT", "expected a point of the right foot"),
])
def test_foot_points_are_the_heel_and_toe_of_each_foot(model_doc, changes, field, text):
    """The code names a foot's contact points <side>_heel / <side>_toe on the segment its ankle rotates (pipeline.
    limbs, results.step_lengths, the initial guess): anything else was a KeyError after the solve."""
    doc = copy.deepcopy(model_doc)
    doc["foot_points"].update(changes)
    message = _error(doc)
    assert f"bad.yaml: {field}: " in message and text in message
    doc = copy.deepcopy(model_doc)
    foot = next(s for s in doc["segments"] if s["name"] == "l_foot")
    foot["points"]["l_sole"] = [0.05, -0.039]
    doc["foot_points"]["LH"] = "l_sole"                      # on the left foot, but named otherwise
    assert "foot_points.LH: expected 'l_heel' (the code names a foot's contact points" in _error(doc)
    doc = copy.deepcopy(model_doc)
    foot = next(s for s in doc["segments"] if s["name"] == "l_foot")
    foot["points"]["l_heel"], foot["points"]["l_toe"] = foot["points"]["l_toe"], foot["points"]["l_heel"]
    assert "foot_points.LT: expected the toe ahead of the heel" in _error(doc)


def test_a_point_name_that_is_no_string_is_named(model_doc):
    doc = copy.deepcopy(model_doc)
    doc["segments"][0]["points"][1] = [0.0, 0.1]
    assert "segments[0].points.1: expected a point name (a non-empty string) as key, got int 1" in _error(doc)


def test_a_segment_of_no_length_is_refused_at_parse_time(model_doc):
    """Coinciding points (a knee at the hip, a toe on the heel) made MuJoCo's capsules and the limb geometry
    degenerate (a ValueError, NaN); points farther than the body's height are typos."""
    doc = copy.deepcopy(model_doc)
    for seg in doc["segments"]:
        if seg["name"] in ("r_thigh", "l_thigh", "r_shank", "l_shank"):
            seg["points"] = {k: [0.0, 0.0] for k in seg["points"]}
    text = _error(doc)
    assert "segments[1].points.r_knee: expected a point at least 0.01 H" in text and "origin 'hip'" in text
    doc = copy.deepcopy(model_doc)
    doc["segments"][3]["points"]["r_toe"] = [-0.0304, -0.039]                   # on the heel
    assert "segments[3].points.r_toe" in _error(doc) and "point 'r_heel'" in _error(doc)
    doc = copy.deepcopy(model_doc)
    doc["segments"][2]["points"]["r_ankle"] = [0.0, -1e300]
    assert "segments[2].points.r_ankle[1]: expected a number in [-1, 1]" in _error(doc)


@pytest.mark.parametrize("edit,field,text", [
    (lambda d: (d["segments"][0].update(joint="r_hip"), d["segments"][1].update(joint="trunk")),
     "segments[0].joint", "the floating base is rotated by 'trunk'"),
    (lambda d: d["coordinates"][1].update(limits=[-5.0, -1.0]), "coordinates[1].limits",
     "expected limits that admit a hip height above the ground"),
    (lambda d: d["coordinates"][1].update(limits=[3.0, None]), "coordinates[1].limits", "(1.08 m)"),
    (lambda d: d["coordinates"][2].update(limits=[-1e300, 1e300]), "coordinates[2].limits[0]",
     "expected a number in [-6.28319, 6.28319] rad"),
    (lambda d: d["coordinates"][0].update(limits=[None, 1e300]), "coordinates[0].limits[1]",
     "expected a number in [-1000, 1000] m (null for unbounded)"),
    (lambda d: d["mujoco"].update(timestep=1e6), "mujoco.timestep", "expected a number in [1e-05, 0.01] s"),
    (lambda d: d["mujoco"].update(contact_radius=10.0), "mujoco.contact_radius", "expected a number in (0, 0.05] m"),
    (lambda d: d["mujoco"].update(contact_solref=[-1.0, -1.0]), "mujoco.contact_solref[0]", "time constant"),
    (lambda d: d["mujoco"].update(contact_solref=[0.002, 0.0]), "mujoco.contact_solref[1]", "damping ratio"),
    (lambda d: d["mujoco"].update(contact_solref=[0.0001, 1.0]), "mujoco.contact_solref[0]",
     "at least twice the time step (0.0005 s"),
    (lambda d: d["mujoco"].update(contact_solimp=[5.0, -3.0, 0.0, 0.5, 2.0]), "mujoco.contact_solimp[0]",
     "expected a number in [0.0001, 0.9999]"),
    (lambda d: d["mujoco"].update(contact_solimp=[0.99, 0.999, 0.0005, 0.5, 0.5]), "mujoco.contact_solimp[4]",
     "power"),
    (lambda d: d["mujoco"].update(point_inertia=1.0), "mujoco.point_inertia", "tiny inertia"),
    (lambda d: d["mujoco"].update(servo_kp=-1.0), "mujoco.servo_kp", "expected a number in (0, 100000]"),
])
def test_body_values_out_of_any_sensible_range_are_refused(model_doc, edit, field, text):
    doc = copy.deepcopy(model_doc)
    edit(doc)
    message = _error(doc)
    assert f"bad.yaml: {field}: " in message and text in message


def test_the_range_checks_keep_every_body_scenarios_accept_valid():
    """The shipped body at the corners of the scenarios' mass and height range (and bench_campaign --wide's)."""
    from pipeline.model.body import HEIGHT_RANGE_M, MASS_RANGE_KG

    for mass in (*MASS_RANGE_KG, 40.0, 140.0):
        for height in (*HEIGHT_RANGE_M, 1.40, 2.05):
            body = load_body(mass=mass, height=height)
            assert body.foot_points == {"LH": "l_heel", "LT": "l_toe", "RH": "r_heel", "RT": "r_toe"}


@pytest.fixture(scope="module")
def toes_doc():
    return read_yaml(model_path("human15"))


def test_the_body_with_toes_is_human13_with_each_foot_split_at_the_ball(toes_doc):
    """human15: human13's 13 coordinates, then the two MTP hinges (actuated, with a small strength); the same mass
    and, with every angle zero, the same named points (the ball added), the same foot centre of mass."""
    toes, rigid = parse_body(toes_doc, "human15.yaml"), load_body("human13")
    assert toes.coordinates == COORDINATES + ("r_mtp", "l_mtp")
    assert toes.actuated == rigid.actuated + ("r_mtp", "l_mtp") and not toes.passive
    assert toes.toes and not rigid.toes
    assert toes.strength()[-2:] == pytest.approx([0.4 * toes.mass] * 2)
    assert toes.mass == rigid.mass and sum(s.mass for s in toes.segments) == pytest.approx(toes.mass)
    assert toes.foot_points == {**rigid.foot_points, "LB": "l_ball", "RB": "r_ball"}
    kin, kin13 = Kinematics(toes), Kinematics(rigid)
    q = np.zeros((1, toes.n_coordinates))
    pos, pos13 = kin.evaluate(q).pos[0], kin13.evaluate(q[:, :13]).pos[0]
    for i, name in enumerate(kin13.point_names):
        np.testing.assert_allclose(pos[kin.point_names.index(name)], pos13[i], atol=1e-12)
    np.testing.assert_allclose(kin.center_of_mass(q), kin13.center_of_mass(q[:, :13]), atol=1e-12)


@pytest.mark.parametrize("change, field, text", [
    (lambda d: d["coordinates"][13].update(passive={"stiffness": 25.0, "damping": 2.0}), "coordinates[13].passive",
     "without a strength"),
    (lambda d: (d["coordinates"][13].pop("strength"), d["coordinates"][13].update(
        passive={"stiffness": -1.0, "damping": 2.0})), "coordinates[13].passive.stiffness", ""),
    (lambda d: d["mujoco"].update(toes_contact_solref=[0.0001, 1.0]), "mujoco.toes_contact_solref[0]",
     "at least twice the time step"),
    (lambda d: d["foot_points"].pop("LB"), "foot_points", "LB"),
    (lambda d: d["foot_points"].update(LB="l_heel"), "foot_points.LB", "already foot_points.LH"),
    (lambda d: next(s for s in d["segments"] if s["name"] == "l_foot")["points"].update(l_ball=[-0.05, -0.039]),
     "foot_points.LT", "expected l_heel, then l_ball, then l_toe from back to front"),
    (lambda d: d["coordinates"].pop(), "coordinates", "then for a body with toes r_mtp, l_mtp"),
])
def test_a_body_with_toes_refuses_what_it_cannot_be_in_one_line(toes_doc, change, field, text):
    doc = copy.deepcopy(toes_doc)
    change(doc)
    message = _error(doc)
    assert f"bad.yaml: {field}" in message and text in message, message
