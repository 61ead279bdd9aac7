"""Cubic clamped B-splines with derivatives w.r.t. control points and knots (Eq. 8-9; docs/method.md#splines).

A coordinate is ``q(t) = sum_i c_i N_i(t; k)``.  Samples are given as a span
index and a fraction of that span, so that a sample *moves with the knots*:
``t = k[span] + frac * (k[span+1] - k[span])`` (Eq. 14).  The basis
functions and their first and second time derivatives at the samples are
computed by the Cox-de Boor recursion carried out in forward-mode
differentiation with respect to the design knots, so the knot derivatives
include both the basis functions' own dependence on the knots and the
movement of the sample times.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solveh_banded

DEGREE = 3


def clamped_knot_vector(breaks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Full clamped cubic knot vector from strictly increasing breakpoints.

    Parameters
    ----------
    breaks : ndarray, shape (B,)
        Breakpoints ``t_0 < t_1 < ... < t_{B-1}`` [s].

    Returns
    -------
    knots : ndarray, shape (B + 6,)
        ``[t_0]*4, t_1 .. t_{B-2}, [t_{B-1}]*4`` [s]; ``B + 2`` control points.
    dknots : ndarray, shape (B + 6, B)
        ``d knots / d breaks`` (0/1).
    """
    breaks = np.asarray(breaks, float)
    source = knot_sources(len(breaks))
    dknots = np.zeros((len(source), len(breaks)))
    dknots[np.arange(len(source)), source] = 1.0
    return breaks[source], dknots


def knot_sources(n_breaks: int) -> np.ndarray:
    """The breakpoint each knot of the clamped cubic knot vector of ``n_breaks`` breakpoints is, (B + 6,): the
    knots without the dense (B + 6, B) derivative matrix of ``clamped_knot_vector``."""
    return np.concatenate([[0] * DEGREE, np.arange(n_breaks), [n_breaks - 1] * DEGREE])


def locate(knots: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Span index and fraction of each time ``t`` (the last span includes its end) [s]."""
    t = np.asarray(t, float)
    lo, hi = DEGREE, len(knots) - DEGREE - 2
    span = np.clip(np.searchsorted(knots, t, side="right") - 1, lo, hi)
    width = knots[span + 1] - knots[span]
    return span, (t - knots[span]) / width


class _Dual:
    """Array with a forward-mode tangent: ``val`` shape S, ``tan`` shape S + (d,)."""

    __slots__ = ("val", "tan")

    def __init__(self, val, tan):
        self.val, self.tan = val, tan

    def __add__(self, o):
        return _Dual(self.val + o.val, self.tan + o.tan)

    def __sub__(self, o):
        return _Dual(self.val - o.val, self.tan - o.tan)

    def __mul__(self, o):
        return _Dual(self.val * o.val, self.tan * o.val[..., None] + self.val[..., None] * o.tan)

    def scale(self, c: float):
        return _Dual(c * self.val, c * self.tan)

    def safe_div(self, o):
        """Quotient with 0/0 := 0 (zero-width knot spans of a clamped vector)."""
        zero = o.val == 0.0
        den = np.where(zero, 1.0, o.val)
        val = np.where(zero, 0.0, self.val / den)
        tan = np.where(zero[..., None], 0.0, (self.tan - val[..., None] * o.tan) / den[..., None])
        return _Dual(val, tan)

    def slice(self, sl):
        return _Dual(self.val[..., sl], self.tan[..., sl, :])


#: Knots the recursion for a sample's four nonzero basis functions ``N_{span-3} .. N_span`` runs on:
#: ``knots[span - 3 .. span + 4]``.  The outer two enter only multiplied by degree-2 functions that vanish
#: on the span, so the basis (and its derivatives) depends on the six ``knots[span - 2 .. span + 3]``.
WINDOW = 2 * (DEGREE + 1)


@dataclass(frozen=True)
class BasisSamples:
    """The four nonzero basis functions at each sample and their derivatives w.r.t. ``d`` design variables.

    A sample in knot span ``s`` sees only the control points ``s - 3 .. s`` and the knots ``s - 3 .. s + 4``
    (``WINDOW``), so everything here is local: nothing has a dimension of the whole knot vector.

    Attributes
    ----------
    first : ndarray of int, shape (n,)
        Index of the first of each sample's four control points (``span - 3``).
    t : ndarray, shape (n,)
        Sample times [s]; ``dt`` shape (n, d): ``d t / d design variables``.
    N, N1, N2 : ndarray, shape (n, 4)
        The nonzero basis functions and their first [1/s] and second [1/s^2] time derivatives.
    dN, dN1, dN2 : ndarray, shape (n, 4, d)
        Their total derivatives w.r.t. the design variables (sample times moving).
    """

    first: np.ndarray
    t: np.ndarray
    dt: np.ndarray
    N: np.ndarray
    N1: np.ndarray
    N2: np.ndarray
    dN: np.ndarray
    dN1: np.ndarray
    dN2: np.ndarray

    def active(self) -> np.ndarray:
        """(n, 4) indices of each sample's control points."""
        return self.first[:, None] + np.arange(DEGREE + 1)

    def curve(self, ctrl: np.ndarray) -> tuple[np.ndarray, ...]:
        """Values, rates, accelerations of curves with control points ``ctrl`` (n_ctrl, k).

        Returns ``q, qd, qdd`` of shape (n, k) and their derivatives w.r.t. the
        design variables ``dq, dqd, dqdd`` of shape (n, k, d).  The derivatives
        w.r.t. the control points ``active()`` are ``N``, ``N1``, ``N2`` (the
        same for every column of ``ctrl``).
        """
        c = np.asarray(ctrl, float)[self.active()]                       # (n, 4, k)
        ein = np.einsum
        return (ein("ni,nik->nk", self.N, c), ein("ni,nik->nk", self.N1, c), ein("ni,nik->nk", self.N2, c),
                ein("nid,nik->nkd", self.dN, c), ein("nid,nik->nkd", self.dN1, c),
                ein("nid,nik->nkd", self.dN2, c))

    def dense(self, n_ctrl: int, order: int = 0) -> np.ndarray:
        """The basis (order 0), its rate (1) or acceleration (2) as a dense (n, n_ctrl) matrix (fits and tests)."""
        out = np.zeros((len(self.first), n_ctrl))
        np.put_along_axis(out, self.active(), (self.N, self.N1, self.N2)[order], axis=1)
        return out


def window_derivatives(dknots: np.ndarray, span: np.ndarray) -> np.ndarray:
    """``d knots[span - 3 .. span + 4] / d design variables`` (n, WINDOW, d) from the whole vector's (m, d)."""
    return np.asarray(dknots, float)[np.asarray(span, int)[:, None] - DEGREE + np.arange(WINDOW)]


def basis_samples(knots: np.ndarray, dwindow: np.ndarray, span: np.ndarray, frac: np.ndarray) -> BasisSamples:
    """Cubic basis functions (and time derivatives) at samples fixed to knot spans.

    The Cox-de Boor recursion runs on each sample's ``WINDOW`` knots only, in forward-mode
    differentiation w.r.t. the design variables.

    Parameters
    ----------
    knots : ndarray, shape (m,)
        Full clamped knot vector [s]; ``m - 4`` control points.
    dwindow : ndarray, shape (n, WINDOW, d), or None
        ``d knots[span - 3 .. span + 4] / d design variables`` per sample (``window_derivatives`` makes it
        from the whole vector's derivative); None: no design derivatives (d = 0).
    span : ndarray of int, shape (n,)
        Knot span of each sample: ``knots[span] <= t <= knots[span + 1]``, a
        span of nonzero width, ``3 <= span <= m - 5``.
    frac : ndarray, shape (n,)
        Position of each sample in its span, in [0, 1].
    """
    knots = np.asarray(knots, float)
    span = np.asarray(span, int)
    frac = np.asarray(frac, float)
    n, m = len(span), WINDOW
    dwindow = np.zeros((n, WINDOW, 0)) if dwindow is None else np.asarray(dwindow, float)
    d = dwindow.shape[2]
    if np.any(span < DEGREE) or np.any(span > len(knots) - DEGREE - 2) or \
            np.any(knots[np.minimum(span + 1, len(knots) - 1)] <= knots[span]):
        raise ValueError("every sample must lie in a knot span of nonzero width")
    kw = knots[span[:, None] - DEGREE + np.arange(WINDOW)]             # (n, 8)
    k = _Dual(kw, dwindow)
    t_lo, t_hi = k.slice(slice(DEGREE, DEGREE + 1)), k.slice(slice(DEGREE + 1, DEGREE + 2))
    fr = _Dual(frac[:, None], np.zeros((n, 1, d)))
    t = t_lo + fr * (t_hi - t_lo)                                       # (n, 1)
    # degree 0: indicator of the sample's span (local index 3), constant
    N0 = np.zeros((n, m - 1))
    N0[:, DEGREE] = 1.0
    levels = [_Dual(N0, np.zeros((n, m - 1, d)))]
    for p in range(1, DEGREE + 1):
        prev = levels[-1]
        cnt = m - p - 1
        ki, kip = k.slice(slice(0, cnt)), k.slice(slice(p, p + cnt))
        ki1, kip1 = k.slice(slice(1, 1 + cnt)), k.slice(slice(p + 1, p + 1 + cnt))
        left = _bcast(t, cnt) - ki
        right = kip1 - _bcast(t, cnt)
        a = (left * prev.slice(slice(0, cnt))).safe_div(kip - ki)
        b = (right * prev.slice(slice(1, 1 + cnt))).safe_div(kip1 - ki1)
        levels.append(a + b)
    N1_3 = _derivative(levels[2], k, DEGREE, m)               # dN_{i,3}/dt
    N1_2 = _derivative(levels[1], k, DEGREE - 1, m)           # dN_{i,2}/dt
    N2_3 = _derivative(N1_2, k, DEGREE, m)                    # d2N_{i,3}/dt2
    N3 = levels[3]
    return BasisSamples(span - DEGREE, t.val[:, 0], t.tan[:, 0], N3.val, N1_3.val, N2_3.val,
                        N3.tan, N1_3.tan, N2_3.tan)


def _bcast(tt: _Dual, cnt: int) -> _Dual:
    """A (n, 1) dual broadcast to (n, cnt)."""
    n, d = tt.tan.shape[0], tt.tan.shape[-1]
    return _Dual(np.broadcast_to(tt.val, (n, cnt)), np.broadcast_to(tt.tan, (n, cnt, d)))


def _derivative(lower: _Dual, k: _Dual, p: int, m: int) -> _Dual:
    """Time derivative of degree-p basis from degree-(p-1) values ``lower``.

    ``N'_{i,p} = p [B_i / (k_{i+p} - k_i) - B_{i+1} / (k_{i+p+1} - k_{i+1})]``
    where ``B`` is ``lower`` (degree p-1 functions, or their derivatives).
    """
    cnt = m - p - 1
    a = lower.slice(slice(0, cnt)).safe_div(k.slice(slice(p, p + cnt)) - k.slice(slice(0, cnt)))
    b = lower.slice(slice(1, 1 + cnt)).safe_div(k.slice(slice(p + 1, p + 1 + cnt)) - k.slice(slice(1, 1 + cnt)))
    return (a - b).scale(float(p))


def fit_control_points(basis: BasisSamples, n_ctrl: int, values: np.ndarray, tie_start: bool = False,
                       tie_end: bool = False) -> np.ndarray:
    """Control points (n_ctrl, k) fitting ``values`` (samples, k) at the samples of ``basis`` by least squares;
    ``tie_start`` (``tie_end``) makes the first (last) three one point, which on a clamped knot vector is zero
    velocity and acceleration at that end exactly (``c_1 = c_0`` and ``c_2 = c_1``).  Where the two ends' three
    overlap (five control points or fewer), both ties make the points there one.

    Each sample's row of the basis has four consecutive entries, so the normal equations ``B^T B c = B^T v``
    are banded (three diagonals above the main one, the ties merging neighbours only) and solved by a banded
    Cholesky factorization: time and memory linear in the control points (a dense least-squares solve of
    the samples x control points matrix asked for 30,010 x 30,004 numbers at 10,001 stages).  A cubic
    B-spline's collocation matrix is well conditioned, so the normal equations lose no accuracy that
    matters here (``tests/model/test_bspline.py`` compares them with a dense QR solve).
    """
    group = np.arange(n_ctrl)
    if tie_start:
        group[:3] = 0
    if tie_end:
        group[n_ctrl - 3:] = group[n_ctrl - 3]   # with six points or fewer the two ends share points: one group
    used, tied = np.unique(group, return_inverse=True)
    cols = tied[basis.active()]                                           # (n, 4), non-decreasing along a row
    m, band = len(used), DEGREE
    ab = np.zeros((band + 1, m))                                          # upper form of ``solveh_banded``
    for a in range(DEGREE + 1):
        for b in range(DEGREE + 1):
            i, j = cols[:, a], cols[:, b]
            keep = i <= j
            np.add.at(ab, (band + i[keep] - j[keep], j[keep]), basis.N[keep, a] * basis.N[keep, b])
    values = np.asarray(values, float)
    rhs = np.zeros((m, values.shape[1]))
    np.add.at(rhs, cols, basis.N[:, :, None] * values[:, None, :])
    return solveh_banded(ab, rhs)[tied]
