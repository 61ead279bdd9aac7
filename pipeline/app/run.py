"""One scenario from YAML to checked files: optimize, validate in MuJoCo, draw (``gaitzmp run``, a sweep's point).

Each step is one call, used by the command line and by every point of a
sweep alike, so a sweep's point is exactly ``gaitzmp run`` of its scenario.
"""

from __future__ import annotations

from pathlib import Path

from pipeline.files.motion import load_motion
from pipeline.predict.strategy import Prediction, predict
from pipeline.results.writer import write_results
from validate.compare import validate_plan, write_replay, write_validation
from validate.mjcf import write_mjcf
from validate.plan import load_plan
from validate.report.figures import write_report


def write_run(prediction: Prediction, out_dir) -> dict:
    """A run directory: the prediction's result files (``pipeline.results.writer.write_results``) and the MuJoCo
    model of its body and scenario beside them (model.xml).  Returns result.json's data."""
    summary = write_results(prediction, out_dir)
    write_mjcf(prediction.problem.body, prediction.scenario, Path(out_dir) / "model.xml")
    return summary


def optimize_to(scenario, out, *, backend: str | None = None, max_iterations: int | None = None, log=None,
                gradient_check: bool = False, start=None, time_limit_s: float | None = None):
    """Optimize ``scenario`` (``pipeline.predict.strategy.predict``) and write its run directory ``out``.

    Returns ``(prediction, summary)``: the ``Prediction`` and result.json's data.
    """
    prediction = predict(scenario, backend=backend, max_iterations=max_iterations, log=log,
                         gradient_check=gradient_check, start=start, time_limit_s=time_limit_s)
    return prediction, write_run(prediction, out)


def validate_directory(directory, thresholds: dict | None = None, gain: float = 1.0):
    """Replay a run directory in MuJoCo, check it, write validation.json and replay.npz (``gain``: the replay
    controller's feedback gains scaled, ``validate.compare.validate_plan``).

    Returns ``(validation, document)``: the ``validate.compare.Validation`` and validation.json's data.
    """
    plan = load_plan(directory)
    validation = validate_plan(plan, thresholds, gain)
    document = write_validation(validation, plan.directory / "validation.json")
    write_replay(validation, plan.directory / "replay.npz")
    return validation, document


def report_directory(directory, frames: str = "spread") -> list[Path]:
    """Draw a run directory's figures and report.html (``validate.report.figures.write_report``); the files
    written.  ``frames``: the chronophotograph's layout, ``spread`` or ``overlay``."""
    return write_report(load_motion(directory), frames)
