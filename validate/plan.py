"""The planned motion, read from the files of an optimize output directory only.

``result.json`` (the resolved scenario), ``solution.npz`` (the splines) and
``model.xml`` (the MJCF, whose ``gaitzmp`` metadata must match the scenario).
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from scipy.interpolate import BSpline

from pipeline.body import Body
from pipeline.errors import InputError
from pipeline.scenario import Scenario, scenario_from_dict
from pipeline.stepping import stages
from validate.mjcf import METADATA


@dataclass
class Plan:
    """The optimized motion and what it was optimized for.

    ``knots`` (m,) [s], ``ctrl`` (n_ctrl, 13), ``durations`` (S,) [s].
    """

    directory: Path
    scenario: Scenario
    body: Body
    knots: np.ndarray
    ctrl: np.ndarray
    durations: np.ndarray
    model: mujoco.MjModel
    result: dict

    @property
    def total_time(self) -> float:
        return float(self.knots[-1] - self.knots[0])

    @property
    def stage_times(self) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum(self.durations)])

    def state(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, qd, qdd at times t [s], each (n, 13)."""
        spline = BSpline(self.knots, self.ctrl, 3)
        t = np.clip(np.asarray(t, float), self.knots[0], self.knots[-1])
        return spline(t), spline(t, 1), spline(t, 2)

    def stage_at(self, t: np.ndarray) -> np.ndarray:
        """Stage index at times t."""
        return np.clip(np.searchsorted(self.stage_times, t, side="right") - 1, 0, len(self.durations) - 1)

    @property
    def stages(self):
        return stages(self.scenario.pattern)


def load_plan(directory) -> Plan:
    """Read and cross-check an optimize output directory; any inconsistency is an InputError."""
    d = Path(directory)
    for name in ("result.json", "solution.npz", "model.xml"):
        if not (d / name).is_file():
            raise InputError(str(d / name), "", "missing: expected the files written by 'gaitzmp optimize'")
    try:
        result = json.loads((d / "result.json").read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(str(d / "result.json"), "", f"not valid JSON ({exc})") from None
    if not isinstance(result, dict) or "scenario" not in result:
        raise InputError(str(d / "result.json"), "scenario", "missing")
    scenario = scenario_from_dict(result["scenario"], str(d / "result.json"))
    body = scenario.body()
    try:
        sol = np.load(d / "solution.npz")
        knots, ctrl, durations = (np.asarray(sol[k], float) for k in ("knots", "control_points", "stage_durations"))
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(str(d / "solution.npz"), "", f"unreadable or truncated ({exc})") from None
    if ctrl.ndim != 2 or ctrl.shape[1] != body.n_coordinates or len(knots) != len(ctrl) + 4:
        raise InputError(str(d / "solution.npz"), "control_points",
                         f"expected (len(knots) - 4, {body.n_coordinates}), got {ctrl.shape}")
    if len(durations) != len(scenario.pattern) or abs(durations.sum() - (knots[-1] - knots[0])) > 1e-9:
        raise InputError(str(d / "solution.npz"), "stage_durations", "do not match the pattern and the knots")
    try:
        model = mujoco.MjModel.from_xml_path(str(d / "model.xml"))
    except ValueError as exc:
        raise InputError(str(d / "model.xml"), "", f"not a loadable MJCF ({str(exc).splitlines()[0]})") from None
    _check_metadata(model, scenario, str(d / "model.xml"))
    return Plan(d, scenario, body, knots, ctrl, durations, model, result)


def _check_metadata(model: mujoco.MjModel, scenario: Scenario, source: str) -> None:
    """The model must have been built for this body, slope, friction and loads."""
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, METADATA)
    try:
        if i < 0:
            raise KeyError(METADATA)
        raw = bytes(model.text_data[model.text_adr[i]:model.text_adr[i] + model.text_size[i]])
        meta = json.loads(raw.rstrip(b"\x00").decode())
    except (KeyError, json.JSONDecodeError, UnicodeDecodeError):
        raise InputError(source, f"custom/text[{METADATA}]", "missing: not a gaitzmp model") from None
    expected = {"mass": scenario.mass, "height": scenario.height, "slope": scenario.slope,
                "friction": scenario.friction}
    for key, value in expected.items():
        if abs(float(meta.get(key, np.nan)) - value) > 1e-9:
            raise InputError(source, key, f"the model was built for {key} {meta.get(key)}, "
                             f"the result for {value}")
    loads = [(ld.point, list(ld.force), ld.moment) for ld in scenario.loads]
    theirs = [(ld["point"], list(ld["force"]), ld["moment"]) for ld in meta.get("loads", [])]
    if loads != theirs:
        raise InputError(source, "loads", f"the model was built for loads {theirs}, the result for {loads}")
