"""The design vector's layout and the samples of the discretization (Eq. 8-9, 14).

Design vector ``x = [control points (n_ctrl x 13, row-major), stage durations (S)]``.
The breakpoints of the splines are the stage boundaries, with ``m`` spans per
stage spaced uniformly inside each stage, so every knot is a linear function
of the durations.  Samples sit at fixed fractions ``p / n_s`` of each stage
(Eq. 14) and so move with the knots.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.bspline import clamped_knot_vector


class Layout:
    """Slicing of the design vector, in one place."""

    def __init__(self, n_stages: int, spans_per_stage: int, n_coordinates: int) -> None:
        self.n_stages = n_stages
        self.spans = spans_per_stage
        self.n_spans = n_stages * spans_per_stage
        self.n_ctrl = self.n_spans + 3
        self.n_coord = n_coordinates
        self.n_ctrl_vars = self.n_ctrl * n_coordinates
        self.n = self.n_ctrl_vars + n_stages
        # breaks = B @ [0, cumsum(d)] expanded with uniform sub-knots: breaks = D @ d
        D = np.zeros((self.n_spans + 1, n_stages))
        for j in range(n_stages):
            for r in range(spans_per_stage):
                row = j * spans_per_stage + r
                D[row, :j] = 1.0
                D[row, j] = r / spans_per_stage
        D[-1, :] = 1.0
        self.breaks_from_durations = D

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Control points (n_ctrl, 13) and stage durations (S,) [s] of a design vector."""
        return x[: self.n_ctrl_vars].reshape(self.n_ctrl, self.n_coord), x[self.n_ctrl_vars:]

    def join(self, ctrl: np.ndarray, durations: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(ctrl, float).ravel(), np.asarray(durations, float)])

    def knots(self, durations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full clamped knot vector [s] and its derivative w.r.t. the durations."""
        breaks = self.breaks_from_durations @ durations
        knots, dk_db = clamped_knot_vector(breaks)
        return knots, dk_db @ self.breaks_from_durations


def samples_per_stage(requested: int, spans: int) -> int:
    """Samples per stage actually used: ``requested`` rounded up to a multiple of ``spans``.

    Every interior knot is then a sample.  The accelerations of a cubic
    B-spline are linear between knots, so the ground reaction and the ZMP
    peak at or near the knots: with 10 samples on 3 spans the knots fell
    between samples and the friction ratio reached 1.6 (climb-0.5, friction
    1.0) and the ZMP left the support by 1.9 cm (push-500) there; with 12,
    at most 0.98 and 0.
    """
    return spans * -(-requested // spans)


@dataclass(frozen=True)
class Samples:
    """Sample times of the discretization (Eq. 14): per stage, p = 0 .. n_s.

    ``stage`` (n,), ``p`` (n,), ``span`` index into the knot vector (n,),
    ``frac`` in the span (n,), ``weight`` trapezoid weights (n,) (the sample
    times' spacing is ``duration[stage] / n_s``).
    """

    stage: np.ndarray
    p: np.ndarray
    span: np.ndarray
    frac: np.ndarray
    weight: np.ndarray
    per_stage: int

    @classmethod
    def build(cls, n_stages: int, spans: int, per_stage: int) -> Samples:
        stage, p = np.divmod(np.arange(n_stages * (per_stage + 1)), per_stage + 1)
        s = p / per_stage * spans                       # position in spans within the stage
        local = np.minimum(np.floor(s).astype(int), spans - 1)
        span = 3 + stage * spans + local
        frac = s - local
        weight = np.where((p == 0) | (p == per_stage), 0.5, 1.0)
        return cls(stage, p, span, frac, weight, per_stage)

    def __len__(self) -> int:
        return len(self.stage)

    @property
    def repeat(self) -> np.ndarray:
        """(n,) bool: the sample is the instant of the one before it (the first sample of a later stage).

        Constraints that do not depend on the stage (normal force, friction,
        the height of a point on the ground in both stages) have one row per
        instant: duplicated rows make the constraint Jacobian rank-deficient.
        """
        return (self.p == 0) & (self.stage > 0)
