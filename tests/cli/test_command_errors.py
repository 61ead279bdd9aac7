"""The command line asked for the impossible: it ends quickly with a report, or refuses bad options and paths in one
line before any work."""

from __future__ import annotations

import json

import pytest
import yaml

from tests.inputs import write_scenario


@pytest.mark.slow
@pytest.mark.parametrize("name,changes,cause", [
    ("push-5000", {"loads": [{"point": "shoulder", "force": [-5000.0, 0.0]}]}, "need friction |F_t|/F_n = 6.37"),
    ("slope-1.1", {"ground.slope": 1.1}, "need friction |F_t|/F_n = 1.96"),
    ("stride-6", {"boundary": [{"point": "l_toe", "at": "start", "x": 0.0},
                               {"point": "l_toe", "at": "end", "x": 6.0}]}, None),
])
def test_impossible_scenarios_stop_as_infeasible_with_a_report(tmp_path, capsys, name, changes, cause):
    from pipeline.app.cli import main

    path = write_scenario(tmp_path, name, **changes)
    out = tmp_path / "out"
    assert main(["optimize", str(path), "-o", str(out), "--quiet"]) == 3
    doc = json.loads((out / "result.json").read_text())
    assert doc["status"] == "infeasible" and "has not halved" in doc["message"]
    assert doc["iterations"] < 400                          # stopped by the stall rule, not the iteration limit
    assert len(doc["violations_by_stage"]["zmp_support"]) == len(doc["stage_names"])
    assert doc["initial_violations_by_stage"]
    if cause:
        assert any(cause in c for c in doc["diagnosis"])
    err = capsys.readouterr().err
    assert "initial guess: largest violation per stage" in err and "final iterate" in err
    assert "0:LDS" in err and "Traceback" not in err


def test_a_target_no_body_can_reach_is_an_input_error(tmp_path, capsys):
    from pipeline.app.cli import main

    path = write_scenario(tmp_path, "reach", boundary=[{"point": "r_hand", "at": "end", "x": 2.0, "y": 2.9},
                                                {"point": "l_toe", "at": "start", "x": 0.0}])
    assert main(["optimize", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "boundary[0].y" in err and "can reach" in err


@pytest.mark.parametrize("command,kind", [
    (["optimize", "walk", "-o", "{file}"], "is a file; expected a directory"),
    (["run", "walk", "-o", "{file}"], "is a file; expected a directory"),
    (["optimize", "walk", "-o", "{file}/sub"], "is a file; expected a directory"),
    (["model", "-o", "{dir}"], "is a directory; expected a file"),
    (["model", "-o", "{file}/model.xml"], "is a file; expected a directory"),
    (["export", "{dir}", "--format", "csv", "-o", "{dir}"], "is a directory; expected a file"),
    (["render", "{dir}", "-o", "{dir}"], "is a directory; expected a file"),
    (["sweep", "{sweep}", "-o", "{file}"], "is a file; expected a directory"),
])
def test_an_output_path_of_the_wrong_kind_is_refused_before_any_work(tmp_path, capsys, monkeypatch, command, kind):
    """``-o`` naming a file where a directory goes (or the reverse) is one line, exit 2, before the solve."""
    import pipeline.app.run
    from pipeline.app.cli import main

    def no_solve(*args, **kwargs):
        raise AssertionError("solved before checking -o")

    monkeypatch.setattr(pipeline.app.run, "optimize_to", no_solve)
    (tmp_path / "afile").write_text("")
    (tmp_path / "adir").mkdir()
    sweep = tmp_path / "s.yaml"
    sweep.write_text("base: walk\naxes: {body.mass: [70, 80]}\n")
    args = [a.format(file=tmp_path / "afile", dir=tmp_path / "adir", sweep=sweep) for a in command]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "-o " in err and kind in err and "Traceback" not in err
    assert (tmp_path / "afile").read_text() == "" and not list((tmp_path / "adir").iterdir())


@pytest.mark.parametrize("option,value", [("--fps", "nan"), ("--fps", "0"), ("--fps", "-5"), ("--fps", "inf"),
                                          ("--height", "-5"), ("--width", "0"), ("--width", "100000")])
def test_render_numbers_must_be_finite_and_positive(tmp_path, capsys, option, value):
    from pipeline.app.cli import main

    assert main(["render", str(tmp_path), "-o", str(tmp_path / "v.gif"), option, value]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"command line: {option}: expected" in err and "Traceback" not in err


@pytest.mark.parametrize("value", ["nan", "0", "-2", "inf", "100"])
def test_a_view_speed_must_be_finite_positive_and_at_most_thirty(tmp_path, capsys, value):
    """Checked before the display is looked for: the same one line with or without a screen."""
    from pipeline.app.cli import main

    assert main(["view", str(tmp_path), "--speed", value]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "command line: --speed: expected" in err and "Traceback" not in err


@pytest.mark.parametrize("value", ["nan", "-1", "inf", "-inf"])
def test_a_validate_threshold_must_be_finite_and_not_negative(tmp_path, capsys, value):
    from pipeline.app.cli import main

    assert main(["validate", str(tmp_path), "--threshold", f"cop_zmp_rms_m={value}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--threshold cop_zmp_rms_m: expected a finite number >= 0" in err


def test_model_takes_body_options_without_a_scenario_only_and_honours_body(tmp_path, capsys):
    """``model SCENARIO --body B`` is refused (the scenario names its body); ``model --body B`` uses B."""
    from pipeline.app.cli import main
    from pipeline.model.body import model_path

    assert main(["model", "walk", "--body", "other.yaml", "-o", str(tmp_path / "m.xml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--body" in err and "not both" in err
    assert not (tmp_path / "m.xml").exists()
    model = yaml.safe_load(model_path("human13").read_text())
    model["defaults"]["mass"] = 65.0
    body_file = tmp_path / "light.yaml"
    body_file.write_text(yaml.safe_dump(model))
    assert main(["model", "--body", str(body_file), "-o", str(tmp_path / "m.xml")]) == 0
    assert "total mass 65.000 kg" in capsys.readouterr().out


def test_a_sweep_figure_naming_no_column_is_refused_with_the_valid_names(tmp_path, capsys):
    from pipeline.app.cli import main
    from pipeline.app.sweepfile import load_sweep

    sweep = tmp_path / "s.yaml"
    sweep.write_text("base: pickup-250\naxes: {body.mass: [70, 80], ground.friction: [0.8, 1.0]}\n"
                     "figure: peak_torqe_max_Nm\n")
    assert main(["sweep", str(sweep), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "figure: unknown value 'peak_torqe_max_Nm'" in err
    assert "did you mean 'peak_torque_max_Nm'" in err and "validation.cop_zmp_rms_m" in err
    assert not (tmp_path / "out").exists()
    for figure in ("peak_torque_Nm.r_knee", "validation.cop_zmp_rms_m", "object.box.inertial_force_peak_N",
                   "stage_duration_s[0]", "step_length_m[0]", "ground.friction"):
        sweep.write_text(f"base: pickup-250\naxes: {{body.mass: [70, 80], ground.friction: [0.8, 1.0]}}\n"
                         f"figure: {figure}\n")
        assert load_sweep(sweep).figure == figure


def test_a_body_for_the_run_is_checked_as_the_scenario_file_would_be(tmp_path, capsys):
    """``--body``: an unknown model is one line naming ``body.model``, exit 2, before any work; a known one
    gets its own default directory, so that a scenario on two bodies keeps both runs."""
    from pipeline.app.cli import default_output, main

    assert main(["optimize", "walk", "--body", "human16", "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "body.model: no body model 'human16'" in err and not (tmp_path / "o").exists()
    assert default_output("walk", None) == "runs/walk"
    assert default_output("walk", "human15") == "runs/walk-human15"
    assert default_output("walk", "bodies/tall.yaml") == "runs/walk-tall"
