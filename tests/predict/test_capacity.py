"""A scenario too large for the machine's memory is refused before any work, with what would fit."""

from __future__ import annotations

import pytest
import yaml

from pipeline.errors import InputError
from pipeline.predict.capacity import check_fits, estimated_bytes, largest_fitting_stages
from pipeline.scenario.reader import parse_scenario, scenario_path

WALK = yaml.safe_load(scenario_path("walk").read_text())
CYCLE = ["LSS", "RDS", "RSS", "LDS"]


def _walk(n_stages: int) -> dict:
    doc = {**WALK, "name": f"walk-{n_stages}"}
    doc["stepping"] = {**WALK["stepping"], "pattern": ["LDS"] + [CYCLE[i % 4] for i in range(n_stages - 1)],
                       "total_time": None}
    doc["boundary"] = [{"point": "l_toe", "at": "start", "x": 0.0}]
    doc["boundary_states"] = {"start": "free", "end": "free"}
    return doc


def test_the_estimate_grows_with_stages_and_samples_and_the_largest_fit_is_its_inverse():
    assert estimated_bytes(65, 10) > estimated_bytes(33, 10) > estimated_bytes(9, 10)
    assert estimated_bytes(33, 20) > estimated_bytes(33, 10)
    budget = 4 * 2 ** 30
    n = largest_fitting_stages(10, budget)
    assert estimated_bytes(n, 10) <= budget < estimated_bytes(n + 1, 10)


def test_a_scenario_within_memory_passes_and_one_beyond_names_what_fits():
    scenario = parse_scenario(_walk(65), "long.yaml")
    check_fits(scenario, available=24 * 2 ** 30)
    with pytest.raises(InputError) as err:
        check_fits(scenario, available=256 * 2 ** 20)
    message = str(err.value)
    assert message.startswith("long.yaml: stepping.pattern: 65 stages of 10 samples would need about")
    assert "expected at most" in message and "\n" not in message


def test_a_ten_thousand_stage_walk_exits_2_before_any_solve_without_a_traceback(tmp_path, capsys, monkeypatch):
    import pipeline.predict.capacity
    from tests.inputs import refused_before_work

    # the memory of a 24 GiB machine, so that the verdict does not depend on the one running the test
    monkeypatch.setattr(pipeline.predict.capacity, "available_bytes", lambda: 24.0 * 2 ** 30)
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump(_walk(10_001)))
    refused_before_work(path, tmp_path, capsys, monkeypatch, "stepping.pattern: 10001 stages", "at most")
