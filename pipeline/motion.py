"""A planned motion as data: the splines, the stages, and the state and stage at any time (SPEC section 5).

``Motion`` is what a run directory holds (``result.json``'s resolved scenario
and ``solution.npz``'s knots, control points and stage durations), read back
by ``load_motion`` with every inconsistency reported as an ``InputError``.
The figures, exports and the physics checks all read a ``Motion``; the physics
package adds its ``MjModel`` to it (``validate.plan.Plan``).
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import BSpline

from pipeline.body import Body
from pipeline.errors import InputError
from pipeline.formulation.layout import samples_per_stage
from pipeline.scenario import Scenario, scenario_from_dict
from pipeline.stepping import stages


@dataclass
class Motion:
    """The optimized motion and what it was optimized for.

    ``knots`` (m,) [s], ``ctrl`` (n_ctrl, 13), ``durations`` (S,) [s];
    ``per_stage`` samples per stage used by the optimization (Eq. 14).
    """

    scenario: Scenario
    body: Body
    knots: np.ndarray
    ctrl: np.ndarray
    durations: np.ndarray
    per_stage: int
    directory: Path | None = None
    result: dict = field(default_factory=dict)

    @classmethod
    def of_solution(cls, problem, x: np.ndarray) -> Motion:
        """The motion of a design vector of ``problem`` (``pipeline.formulation.Problem``)."""
        ctrl, durations = problem.layout.split(x)
        knots = problem.layout.knots(durations)
        return cls(problem.scenario, problem.body, knots, ctrl, durations, problem.samples.per_stage)

    @property
    def total_time(self) -> float:
        return float(self.knots[-1] - self.knots[0])

    @property
    def stage_times(self) -> np.ndarray:
        """Stage boundaries [s], (S + 1,)."""
        return np.concatenate([[0.0], np.cumsum(self.durations)])

    @property
    def stages(self):
        return stages(self.scenario.pattern)

    def state(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, qd, qdd at times t [s], each (n, 13) (t clipped to the motion)."""
        spline = BSpline(self.knots, self.ctrl, 3)
        t = np.clip(np.asarray(t, float), self.knots[0], self.knots[-1])
        return spline(t), spline(t, 1), spline(t, 2)

    def stage_at(self, t) -> np.ndarray:
        """Stage index at times t."""
        return np.clip(np.searchsorted(self.stage_times, t, side="right") - 1, 0, len(self.durations) - 1)

    def sample_times(self) -> np.ndarray:
        """The optimization's sample times [s] (Eq. 14; a stage change's instant twice)."""
        return np.concatenate([self.stage_times[j] + np.linspace(0, 1, self.per_stage + 1) * self.durations[j]
                               for j in range(len(self.durations))])


def load_motion(directory) -> Motion:
    """Read and cross-check a run directory's result.json and solution.npz; any inconsistency is an InputError."""
    d = Path(directory)
    for name in ("result.json", "solution.npz"):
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
        per_stage = int(sol["samples_per_stage"]) if "samples_per_stage" in sol.files else None
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(str(d / "solution.npz"), "", f"unreadable or truncated ({exc})") from None
    if ctrl.ndim != 2 or ctrl.shape[1] != body.n_coordinates or len(knots) != len(ctrl) + 4:
        raise InputError(str(d / "solution.npz"), "control_points",
                         f"expected (len(knots) - 4, {body.n_coordinates}), got {ctrl.shape}")
    if len(durations) != len(scenario.pattern) or abs(durations.sum() - (knots[-1] - knots[0])) > 1e-9:
        raise InputError(str(d / "solution.npz"), "stage_durations", "do not match the pattern and the knots")
    if per_stage is None:        # written before solution.npz recorded it: the clamped cubic has spans + 3 points
        per_stage = samples_per_stage(scenario.samples_per_stage, (len(knots) - 7) // len(durations))
    return Motion(scenario, body, knots, ctrl, durations, per_stage, d, result)
