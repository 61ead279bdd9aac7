"""Cubic clamped B-splines with derivatives w.r.t. control points and knots (Eq. 8-9, SPEC section 4).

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
    n = len(breaks)
    source = np.concatenate([[0] * DEGREE, np.arange(n), [n - 1] * DEGREE])
    dknots = np.zeros((len(source), n))
    dknots[np.arange(len(source)), source] = 1.0
    return breaks[source], dknots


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


@dataclass(frozen=True)
class BasisSamples:
    """Basis functions at samples and their derivatives w.r.t. the design knots.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times [s]; ``dt`` shape (n, d): ``d t / d design knots``.
    N, N1, N2 : ndarray, shape (n, n_ctrl)
        Basis functions and their first [1/s] and second [1/s^2] time derivatives.
    dN, dN1, dN2 : ndarray, shape (n, n_ctrl, d)
        Their total derivatives w.r.t. the design knots (sample times moving).
    """

    t: np.ndarray
    dt: np.ndarray
    N: np.ndarray
    N1: np.ndarray
    N2: np.ndarray
    dN: np.ndarray
    dN1: np.ndarray
    dN2: np.ndarray

    def curve(self, ctrl: np.ndarray) -> tuple[np.ndarray, ...]:
        """Values, rates, accelerations of curves with control points ``ctrl`` (n_ctrl, k).

        Returns ``q, qd, qdd`` of shape (n, k) and their derivatives w.r.t. the
        design knots ``dq, dqd, dqdd`` of shape (n, k, d).  The derivatives
        w.r.t. the control points are ``N``, ``N1``, ``N2`` (the same for
        every column of ``ctrl``).
        """
        ein = np.einsum
        return (self.N @ ctrl, self.N1 @ ctrl, self.N2 @ ctrl,
                ein("nid,ik->nkd", self.dN, ctrl), ein("nid,ik->nkd", self.dN1, ctrl),
                ein("nid,ik->nkd", self.dN2, ctrl))


def basis_samples(knots: np.ndarray, dknots: np.ndarray, span: np.ndarray, frac: np.ndarray) -> BasisSamples:
    """Cubic basis functions (and time derivatives) at samples fixed to knot spans.

    Parameters
    ----------
    knots : ndarray, shape (m,)
        Full clamped knot vector [s]; ``m - 4`` control points.
    dknots : ndarray, shape (m, d)
        ``d knots / d design knots``: the knots are functions of ``d`` design
        variables (stage boundaries).
    span : ndarray of int, shape (n,)
        Knot span of each sample: ``knots[span] <= t <= knots[span + 1]``, a
        span of nonzero width.
    frac : ndarray, shape (n,)
        Position of each sample in its span, in [0, 1].
    """
    knots = np.asarray(knots, float)
    dknots = np.asarray(dknots, float)
    span = np.asarray(span, int)
    frac = np.asarray(frac, float)
    n, m, d = len(span), len(knots), dknots.shape[1]
    if np.any(knots[span + 1] <= knots[span]):
        raise ValueError("every sample must lie in a knot span of nonzero width")
    k = _Dual(np.broadcast_to(knots, (n, m)), np.broadcast_to(dknots, (n, m, d)))
    t_lo = _Dual(knots[span], dknots[span])
    t_hi = _Dual(knots[span + 1], dknots[span + 1])
    fr = _Dual(frac, np.zeros((n, d)))
    t = t_lo + fr * (t_hi - t_lo)
    tt = _Dual(t.val[:, None], t.tan[:, None, :])
    # degree 0: indicator of the sample's span, constant
    N0 = np.zeros((n, m - 1))
    N0[np.arange(n), span] = 1.0
    levels = [_Dual(N0, np.zeros((n, m - 1, d)))]
    for p in range(1, DEGREE + 1):
        prev = levels[-1]
        cnt = m - p - 1
        ki, kip = k.slice(slice(0, cnt)), k.slice(slice(p, p + cnt))
        ki1, kip1 = k.slice(slice(1, 1 + cnt)), k.slice(slice(p + 1, p + 1 + cnt))
        left = _bcast(tt, cnt) - ki
        right = kip1 - _bcast(tt, cnt)
        a = (left * prev.slice(slice(0, cnt))).safe_div(kip - ki)
        b = (right * prev.slice(slice(1, 1 + cnt))).safe_div(kip1 - ki1)
        levels.append(a + b)
    N1_3 = _derivative(levels[2], k, DEGREE, m)               # dN_{i,3}/dt
    N1_2 = _derivative(levels[1], k, DEGREE - 1, m)           # dN_{i,2}/dt
    N2_3 = _derivative(N1_2, k, DEGREE, m)                    # d2N_{i,3}/dt2
    N3 = levels[3]
    return BasisSamples(t.val, t.tan, N3.val, N1_3.val, N2_3.val, N3.tan, N1_3.tan, N2_3.tan)


def _bcast(tt: _Dual, cnt: int) -> _Dual:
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
