"""The design vector's layout, its sparsity, and the samples of the discretization (Eq. 8-9, 14).

Design vector ``x = [control points (n_ctrl x 13, row-major), stage end times T_1 .. T_S]`` [rad or m, s]
(``T_0 = 0``; stage ``j`` lasts ``d_j = T_j - T_{j-1}``).  The breakpoints of
the splines are the stage boundaries, with ``m`` spans per stage spaced
uniformly inside each stage, so every knot is a linear function of the two
end times of its stage.  Samples sit at fixed fractions ``p / n_s`` of each
stage (Eq. 14) and so move with the knots.

Why end times and not durations (docs/decisions.md#end-times): a knot is the
sum of all earlier durations, so with durations as variables every sample
would depend on every earlier duration: dense columns in the constraint
Jacobian, dense rows in the cost Hessian.  With end times, a sample's basis functions depend on its
span's ``WINDOW`` knots only, and those on a few neighbouring end times
(``time_window``): every row of every term touches 52 control-point columns
and at most ``W`` time columns, whatever the number of stages.  The duration
bounds become the linear rows of ``StageDurations``; the total time is one
column (``TotalTime``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from pipeline.model.bspline import DEGREE, WINDOW, knot_sources

#: Control points a sample's row touches (its span's four).
ACTIVE = DEGREE + 1


class Layout:
    """Slicing of the design vector and its sparsity, in one place."""

    def __init__(self, n_stages: int, spans_per_stage: int, n_coordinates: int) -> None:
        self.n_stages = n_stages
        self.spans = spans_per_stage
        self.n_spans = n_stages * spans_per_stage
        self.n_ctrl = self.n_spans + 3
        self.n_coord = n_coordinates
        self.n_ctrl_vars = self.n_ctrl * n_coordinates
        #: the end times' columns of x
        self.time_slice = slice(self.n_ctrl_vars, self.n_ctrl_vars + n_stages)
        self.n = self.n_ctrl_vars + n_stages
        # breaks = D T: break (j, r) = (1 - r/m) T_{j-1} + (r/m) T_j, T_{-1} := 0; D has at most two entries a row,
        # kept as the two (column, weight) pairs of each row, so that nothing here grows with stages x spans
        rows = np.arange(self.n_spans + 1)
        stage, r = np.minimum(rows // spans_per_stage, n_stages - 1), rows % spans_per_stage
        r[-1] = spans_per_stage                                       # the last break is T_S itself
        #: per break: the end time before its stage (-1: none, the start at 0), its weight, the stage's own, its weight
        self._break_cols = (stage - 1, 1.0 - r / spans_per_stage, stage, r / spans_per_stage)
        self._knot_source = knot_sources(self.n_spans + 1)
        # per span s (3 .. 3 + n_spans - 1): the end times its WINDOW knots depend on, a contiguous run; the
        # window's outer two knots cancel (``bspline.WINDOW``)
        before, w_before, own, w_own = self._break_cols
        entries = []                                                  # per span: {end time: d knot / d T} per knot
        for s in range(DEGREE, DEGREE + self.n_spans):
            block = []
            for k in range(s - DEGREE, s - DEGREE + WINDOW):
                row: dict[int, float] = {}
                if s - DEGREE < k < s - DEGREE + WINDOW - 1:
                    b = self._knot_source[k]
                    for col, w in ((before[b], w_before[b]), (own[b], w_own[b])):
                        if col >= 0 and w != 0.0:
                            row[int(col)] = row.get(int(col), 0.0) + float(w)
                block.append(row)
            entries.append(block)
        used = [sorted({c for row in block for c, w in row.items() if w != 0.0}) for block in entries]
        width = max(len(u) for u in used)
        self.time_width = width
        start = np.array([min(max(u[0] if len(u) else 0, 0), n_stages - width) for u in used])
        self._window_start = start                                      # per span group
        window = np.zeros((len(entries), WINDOW, width))                # (G, 8, W)
        for g, (block, a) in enumerate(zip(entries, start, strict=True)):
            for i, row in enumerate(block):
                for col, w in row.items():
                    if a <= col < a + width:
                        window[g, i, col - a] = w
        self._window = window

    # --- the design vector ---------------------------------------------------------
    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Control points (n_ctrl, 13) and the stage durations the curves have, ``T_j - T_{j-1}`` (S,) [s]."""
        return (x[: self.n_ctrl_vars].reshape(self.n_ctrl, self.n_coord),
                np.diff(x[self.time_slice], prepend=0.0))

    def join(self, ctrl: np.ndarray, durations: np.ndarray) -> np.ndarray:
        """The design vector of control points (n_ctrl, 13) and stage durations (S,) [s] (end times their sums)."""
        return np.concatenate([np.asarray(ctrl, float).ravel(), np.cumsum(np.asarray(durations, float))])

    def breaks(self, end_times: np.ndarray) -> np.ndarray:
        """The knot spans' breakpoints [s] (n_spans + 1,) of the stage end times (S,): each stage's spans divide
        it evenly."""
        before, w_before, own, w_own = self._break_cols
        t = np.asarray(end_times, float)
        return np.where(before >= 0, w_before * t[np.maximum(before, 0)], 0.0) + w_own * t[own]

    def knots(self, durations: np.ndarray) -> np.ndarray:
        """Full clamped knot vector [s] of stage durations (S,)."""
        return self.breaks(np.cumsum(np.asarray(durations, float)))[self._knot_source]

    def duration_gradient(self, g: np.ndarray) -> np.ndarray:
        """Gradient w.r.t. the end times (S,) of a function with gradient ``g`` (S,) w.r.t. the durations
        (``d_j = T_j - T_{j-1}``: ``dF/dT_j = g_j - g_{j+1}``)."""
        return g - np.append(g[1:], 0.0)

    # --- sparsity ------------------------------------------------------------------
    def time_window(self, span: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For samples in knot spans ``span`` (n,): the columns of x of the end times their basis depends on
        (n, W) and ``d knots[span - 3 .. span + 4] / d those times`` (n, WINDOW, W)."""
        g = np.asarray(span, int) - DEGREE
        cols = self.n_ctrl_vars + self._window_start[g][:, None] + np.arange(self.time_width)
        return cols, self._window[g]

    def row_columns(self, span: np.ndarray) -> np.ndarray:
        """The columns of x a sample in knot span ``span`` touches (n, 52 + W): its four control points'
        coordinates, then its end times (ascending, so a row of them is a canonical CSR row)."""
        span = np.asarray(span, int)
        ctrl = (span[:, None] - DEGREE) * self.n_coord + np.arange(ACTIVE * self.n_coord)
        return np.concatenate([ctrl, self.time_window(span)[0]], axis=1)

    def column_mask(self, depends: np.ndarray) -> np.ndarray:
        """Which of ``row_columns`` (R, 52 + W) a row keeps when it depends on the coordinates ``depends``
        (R, 13) bool only: those coordinates of its four control points, and every end time (the basis moves
        with them).  The order stays ``row_columns``'s, so a kept row is still a canonical CSR row."""
        depends = np.asarray(depends, bool)
        ctrl = np.broadcast_to(depends[:, None, :], (len(depends), ACTIVE, self.n_coord)).reshape(
            len(depends), ACTIVE * self.n_coord)
        return np.concatenate([ctrl, np.ones((len(depends), self.time_width), bool)], axis=1)

    @functools.cached_property
    def hessian(self) -> HessianPattern:
        """The cost Hessian's sparsity: each span's (52 + W)^2 block, and the diagonal (``HessianPattern``)."""
        n = self.n
        cols = self.row_columns(np.arange(DEGREE, DEGREE + self.n_spans))         # (G, c)
        a, b = cols[:, :, None], cols[:, None, :]
        lower = np.broadcast_to(a >= b, (len(cols), cols.shape[1], cols.shape[1]))
        keys = (a * n + b)[lower]
        diag = np.arange(n) * (n + 1)
        times = np.arange(self.n_ctrl_vars + 1, n)
        beside = times * n + times - 1                                   # (T_j, T_{j-1})
        uniq = np.unique(np.concatenate([keys, diag, beside]))
        position = np.full(lower.shape, -1)
        position[lower] = np.searchsorted(uniq, keys)
        rows, columns = np.divmod(uniq, n)
        # D^T D of d = D T (d_j = T_j - T_{j-1}): 2 on the time diagonal (1 on the last), -1 beside it
        metric_at = np.concatenate([np.searchsorted(uniq, diag), np.searchsorted(uniq, beside)])
        metric = np.concatenate([np.ones(self.n_ctrl_vars), np.full(self.n_stages, 2.0), np.full(len(beside), -1.0)])
        metric[self.n_ctrl_vars + self.n_stages - 1] = 1.0
        return HessianPattern(rows, columns, position, lower, np.searchsorted(uniq, diag), n, metric_at, metric)


@dataclass(frozen=True)
class HessianPattern:
    """Lower-triangle sparsity of the cost Hessian and where each span's block goes in it.

    ``rows``, ``cols`` (nnz,): the entries (row >= col); ``position`` (G, c, c): index into them of entry
    (a, b) of span group ``G``'s block over ``Layout.row_columns`` (-1 above the diagonal, ``lower``
    False), so a block's lower half scatters with one ``bincount``; ``diagonal`` (n,): the diagonal's.
    ``metric_at``, ``metric``: the lower triangle of the identity on the control points and of ``D^T D`` on
    the end times (``d = D T``, the durations): the solver's damping is the identity in the control points
    and the durations, as when the durations were the variables.
    """

    rows: np.ndarray
    cols: np.ndarray
    position: np.ndarray
    lower: np.ndarray
    diagonal: np.ndarray
    n: int
    metric_at: np.ndarray
    metric: np.ndarray

    def matrix(self, values: np.ndarray):
        """The symmetric (n, n) matrix (``scipy.sparse.csr_array``) of lower-triangle ``values`` (nnz,)."""
        off = self.rows != self.cols
        r = np.concatenate([self.rows, self.cols[off]])
        c = np.concatenate([self.cols, self.rows[off]])
        return sparse.csr_array((np.concatenate([values, values[off]]), (r, c)), shape=(self.n, self.n))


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
