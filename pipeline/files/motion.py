"""A planned motion as data: the splines, the stages, and the state and stage at any time (docs/method.md#stages).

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

from pipeline.errors import InputError
from pipeline.files.formats import check_format_version
from pipeline.model.body import Body
from pipeline.scenario.data import Scenario
from pipeline.scenario.reader import MAX_SAMPLES_PER_STAGE
from pipeline.scenario.record import from_dict as scenario_from_dict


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
        return self.scenario.stages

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
    check_format_version(result, str(d / "result.json"))
    if "scenario" not in result:
        raise InputError(str(d / "result.json"), "scenario", "missing")
    scenario = scenario_from_dict(result["scenario"], str(d / "result.json"))
    body = scenario.body()
    knots, ctrl, durations, per_stage = _read_solution(d / "solution.npz", body.n_coordinates,
                                                       len(scenario.stages))
    return Motion(scenario, body, knots, ctrl, durations, per_stage, d, result)


#: The most samples per stage a solution may record: the scenario's most, rounded up to a multiple of the spans
#: per stage (``pipeline.formulation.layout.samples_per_stage``; at most 8 spans).
MAX_RECORDED_SAMPLES = MAX_SAMPLES_PER_STAGE + 7


def _read_solution(path: Path, n_coordinates: int, n_stages: int):
    """knots (m,), control points (m - 4, n_coordinates), stage durations (n_stages,) and the samples per stage
    of a solution.npz, each checked: numbers, finite, a clamped cubic's knots rising
    from 0, positive durations whose stage boundaries are knots; anything else is an InputError."""
    source = str(path)
    keys = ("knots", "control_points", "stage_durations", "samples_per_stage")
    arrays: dict[str, np.ndarray] = {}
    field = ""                   # the array being read when reading fails ("": the archive itself)
    try:
        with np.load(path) as sol:
            for key in keys:
                if key in sol.files:
                    field = key
                    arrays[key] = sol[key]
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(source, field, f"unreadable or truncated ({exc})") from None
    for key in keys:
        if key not in arrays:
            raise InputError(source, key, "missing: expected the arrays written by 'gaitzmp optimize'")
    recorded = arrays.pop("samples_per_stage")
    knots, ctrl, durations = (_finite(source, key, arrays[key]) for key in arrays)
    if knots.ndim != 1 or len(knots) < 8:
        raise InputError(source, "knots", f"expected a clamped cubic's knot vector (one row of at least 8), got "
                         f"shape {knots.shape}")
    if ctrl.ndim != 2 or ctrl.shape[1] != n_coordinates or len(knots) != len(ctrl) + 4:
        raise InputError(source, "control_points",
                         f"expected (len(knots) - 4, {n_coordinates}), got {ctrl.shape}")
    falling = np.diff(knots) < 0.0
    if falling.any():
        i = int(np.argmax(falling))
        raise InputError(source, "knots", f"expected non-decreasing knots (times), got {knots[i]:g} then "
                         f"{knots[i + 1]:g} s at index {i}")
    if knots[0] != 0.0 or not knots[-1] > 0.0:
        raise InputError(source, "knots", f"expected knots from 0 s to the motion's end (> 0 s), got "
                         f"{knots[0]:g} ... {knots[-1]:g} s")
    total = knots[-1] - knots[0]
    if durations.shape != (n_stages,):
        raise InputError(source, "stage_durations", f"expected one duration per stage of the pattern "
                         f"({n_stages}), got shape {durations.shape}")
    if np.any(durations <= 0.0):
        j = int(np.argmax(durations <= 0.0))
        raise InputError(source, "stage_durations", f"expected positive durations, got {durations[j]:g} s for "
                         f"stage {j}")
    ends = np.cumsum(durations)
    tol = 1e-9 * max(1.0, total)
    if abs(ends[-1] - total) > tol or np.any(np.min(np.abs(ends[:, None] - knots[None, :]), axis=1) > tol):
        raise InputError(source, "stage_durations", "do not match the pattern and the knots (each stage "
                         "should end at a knot, the last at the last knot)")
    if recorded.shape != () or recorded.dtype.kind not in "iu":
        raise InputError(source, "samples_per_stage", f"expected one integer, got an array of "
                         f"{recorded.dtype} with shape {recorded.shape}")
    per_stage = int(recorded)
    if not 1 <= per_stage <= MAX_RECORDED_SAMPLES:
        raise InputError(source, "samples_per_stage", f"expected an integer in [1, {MAX_RECORDED_SAMPLES}], "
                         f"got {per_stage}")
    return knots, ctrl, durations, per_stage


def _finite(source: str, key: str, a: np.ndarray) -> np.ndarray:
    """``a`` as floats, if it holds numbers, all finite."""
    if a.dtype.kind not in "iuf":
        raise InputError(source, key, f"expected numbers, got an array of {a.dtype}")
    a = np.asarray(a, float)
    bad = ~np.isfinite(a)
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InputError(source, key, f"expected finite numbers, got {a[where]} at index "
                         f"{where[0] if len(where) == 1 else list(where)} ({int(bad.sum())} in all)")
    return a
