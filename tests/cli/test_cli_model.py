"""``gaitzmp model``: writes an MJCF MuJoCo opens, prints the table, refuses bad input in one line."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import pytest
import yaml

from pipeline.app.cli import main


def test_model_writes_a_loadable_file_and_a_table(tmp_path, capsys):
    out = tmp_path / "model.xml"
    assert main(["model", "-o", str(out), "--mass", "70", "--height", "1.6", "--slope", "0.3"]) == 0
    text = capsys.readouterr().out
    assert "total mass 70.000 kg" in text and "r_thigh" in text and "[-30, +120]" in text     # degrees
    assert "com y m" in text and "trunk              [-90, +30]" in text        # the body's axes and limits
    assert "points loads and targets may name: hip, shoulder" in text
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.body_mass.sum() == pytest.approx(70.0)
    assert model.opt.gravity[0] == pytest.approx(-9.81 * 0.29552020666133955)
    assert model.nu == 10


def test_model_from_a_scenario_file(tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump({
        "name": "heavy", "body": {"mass": 95.0, "height": 1.85}, "ground": {"slope": -0.2, "friction": 0.6},
        "loads": [{"point": "shoulder", "force": [-100.0, 0.0]}],
        "stepping": {"pattern": ["LDS", "LSS", "RDS"]},
        "boundary": [{"point": "l_toe", "at": "start", "x": 0.0}]}))
    out = tmp_path / "m.xml"
    assert main(["model", str(scenario), "-o", str(out)]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.body_mass.sum() == pytest.approx(95.0)
    assert model.geom("r_toe_contact").friction[0] == pytest.approx(0.6)


@pytest.mark.parametrize("args,expected", [
    (["model", "--mass", "5"], "--mass: expected a value in [20, 250], got 5"),
    (["model", "--slope", "2"], "--slope"),
    (["model", "--mass", "abc"], "invalid float value"),
    (["model", "no/such/file.yaml"], "no/such/file.yaml"),
])
def test_bad_input_is_one_line_and_exit_2(args, expected):
    proc = subprocess.run([sys.executable, "-m", "pipeline.app.cli", *args], capture_output=True, text=True)
    assert proc.returncode == 2
    assert expected in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
