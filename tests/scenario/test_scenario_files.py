"""Scenario files a user writes: a wrong field is one line naming it (exit 2), what YAML allows still parses."""

from __future__ import annotations

import json

import pytest
import yaml

from pipeline.errors import InputError
from pipeline.scenario.reader import parse_scenario, scenario_path
from tests.inputs import WALK, write_scenario


@pytest.mark.parametrize("old,new,field", [
    ("mass: 80.0", "mass: .nan", "body.mass"),
    ("mass: 80.0", "mass: 400", "body.mass"),
    ("slope: 0.0", "slope: 1.5", "ground.slope"),
    ("[LDS, LSS, RDS,", "[LDS, RSS, RDS,", "stepping.pattern[1]"),
    ("DS: [0.08, 0.4]", "DS: [0.5, 0.1]", "stepping.duration_bounds.DS"),
    ("total_time: 2.6", "total_time: 60", "stepping.total_time"),
    ("loads: []", "loads: [{point: shouldr, force: [1, 2]}]", "loads[0].point"),
    ("loads: []", "loads: [{point: shoulder, force: [1]}]", "loads[0].force"),
    ("loads: []", "loads: [{point: shoulder, force: [1, 2], torque: 3}]", "loads[0].torque"),
    ("samples_per_stage: 10", "samples_per_stage: ten", "samples_per_stage"),
    ("mass: 80.0", "mass: !!python/object/apply:os.system [ls]", "invalid YAML"),
    ("mass: 80.0", "mass: !!int eighty", "invalid YAML"),
    ("mass: 80.0", "mass: !!float x", "invalid YAML"),
    ("mass: 80.0", "mass: !!bool maybe", "invalid YAML"),
    ("mass: 80.0", "mass: !!timestamp never", "invalid YAML"),
    ("samples_per_stage: 10", "samples_per_stage: 10\nsamples_per_stage: 12", "samples_per_stage: given twice"),
    ("mass: 80.0", "mass: 80.0, mass: 60.0", "mass: given twice (on line"),
    ("mass: 80.0", "mass: " + "9" * 400, "body.mass: expected a finite number"),          # beyond any float
    ("slope: 0.0", "slope: -" + "9" * 400, "ground.slope: expected a finite number"),
    ("x: 2.0", "x: " + "9" * 400, "boundary[1].x: expected a finite number"),
    ("loads: []", "loads: [{point: shoulder, force: [" + "9" * 400 + ", 0]}]", "loads[0].force[0]: expected a finite"),
    ("[LDS, LSS, RDS, RSS, LDS, LSS, RDS, RSS, LDS]", "[LSS]", "stepping.pattern: a pattern of one single-support"),
    ("DS: [0.08, 0.4]", "DS: [1.0e-9, 1.0e-9]", "duration_bounds.DS[0]: expected a stage duration >= 0.001 s"),
    ("DS: [0.08, 0.4]", "DS: [1.0e-300, 1.0e-300]", "duration_bounds.DS[0]: expected a stage duration >= 0.001"),
    ("total_time: 2.6", "total_time: 2.6\n  roll: yes please", "stepping.roll: expected true or false"),
    ("model: human13", "model: human16", "body.model: no body model 'human16'"),
])
def test_bad_scenario_files_exit_2_with_one_line_naming_the_field(tmp_path, capsys, old, new, field):
    from pipeline.app.cli import main

    text = scenario_path("walk").read_text()
    assert old in text
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(old, new, 1))
    assert main(["optimize", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and field in err and "Traceback" not in err


def test_merge_keys_may_still_override_and_a_single_key_is_no_duplicate(tmp_path):
    """Control of the duplicate-key check: YAML merge keys (``<<``) override as YAML says, and a document
    with each key once loads as before."""
    from pipeline.schema import read_yaml

    path = tmp_path / "merge.yaml"
    path.write_text("base: &b {x: 1, y: 2}\nc:\n  <<: *b\n  x: 3\n")
    assert read_yaml(path) == {"base": {"x": 1, "y": 2}, "c": {"x": 3, "y": 2}}
    assert read_yaml(scenario_path("walk"))["samples_per_stage"] == 10


def test_a_body_model_without_strength_is_an_input_error_once_effort_is_on(tmp_path, capsys):
    """A body model whose joints have no ``strength`` runs with ``effort_weight: 0``; with the effort cost
    (the default) ``gaitzmp optimize`` exits 2 with one line naming the model file and the field."""
    from pipeline.app.cli import main
    from pipeline.model.body import model_path

    model = yaml.safe_load(model_path("human13").read_text())
    for coordinate in model["coordinates"]:
        coordinate.pop("strength", None)
    body_file = tmp_path / "weak-body.yaml"
    body_file.write_text(yaml.safe_dump(model))
    path = write_scenario(tmp_path, "weak", body={"model": str(body_file), "mass": 80.0, "height": 1.75})
    assert main(["optimize", str(path), "-o", str(tmp_path / "o"), "--max-iterations", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "weak-body.yaml: coordinates[2].strength" in err and "effort_weight: 0" in err
    from pipeline.predict.steps import build_problem
    build_problem(parse_scenario({**yaml.safe_load(path.read_text()), "formulation": {"effort_weight": 0.0}},
                                 str(path)))                        # builds without strength


def test_a_built_in_name_beside_a_directory_of_that_name_is_the_built_in(tmp_path, monkeypatch):
    """``gaitzmp run walk -o walk`` then ``gaitzmp optimize walk``: the second must not read the directory."""
    from pipeline.scenario.reader import load_scenario

    (tmp_path / "walk").mkdir()
    monkeypatch.chdir(tmp_path)
    assert load_scenario("walk").name == "walk"


def test_a_one_stage_pattern_on_both_feet_still_parses():
    """Control of the one-stage check: only a lone single-support stage (its swing foot never down) is refused."""
    for stage in ("LDS", "LST"):
        doc = {**WALK, "stepping": {"pattern": [stage], "total_time": None}}
        assert parse_scenario(doc, "one.yaml").pattern == (stage,)
    with pytest.raises(InputError, match=r"stepping\.pattern: .*expected a stage on both feet"):
        parse_scenario({**WALK, "stepping": {"pattern": ["RSS"], "total_time": None}}, "one.yaml")


def test_every_built_in_scenario_reads_back_from_its_resolved_form_and_an_incomplete_one_is_refused():
    """The strict reader of result.json's scenario accepts whatever optimize writes (carried objects' shares, free
    total times, every built-in) and refuses a scenario missing a field it writes, rather than guess it."""
    from dataclasses import replace

    from pipeline.scenario.reader import builtin_names, load_scenario
    from pipeline.scenario.record import from_dict as scenario_from_dict
    from pipeline.scenario.record import to_dict as scenario_to_dict

    for name in builtin_names():
        scenario = load_scenario(name)
        assert scenario_from_dict(json.loads(json.dumps(scenario_to_dict(scenario))), "r.json") == replace(
            scenario, source="r.json"), name
    old = json.loads(json.dumps(scenario_to_dict(load_scenario("push-250"))))
    old.pop("boundary_states")
    with pytest.raises(InputError, match=r"r\.json: scenario\.boundary_states: missing"):
        scenario_from_dict(old, "r.json")
