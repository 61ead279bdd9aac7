"""Everything one design vector implies (splines, ZMP, foot points), computed once and shared by all terms."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from scipy import sparse

from pipeline.model.bspline import basis_samples
from pipeline.model.torques import plan_torques

if TYPE_CHECKING:
    from pipeline.formulation.problem import Problem


class DegenerateStages(ArithmeticError):
    """A design vector whose stage end times do not increase (a stage of zero or negative duration): the
    splines are undefined there.  The duration rows (``StageDurations``) keep the iterates away from it;
    an optimizer's trial step may still land there, and is then refused (IPOPT: an evaluation error)."""


#: Shortest stage the splines are evaluated for [s].
MIN_DURATION_S = 1e-6


class Evaluation:
    """Everything one design vector implies, computed once and shared by all terms.

    Derivatives are local (``pipeline.formulation.layout``): a sample's quantities depend on its span's four
    control points and on ``W`` end times (``Layout.time_window``), so every Jacobian here is sparse: ``chain`` gives
    a ``scipy.sparse.csr_array`` and ``gauss_newton`` the values of ``Layout.hessian``.
    """

    def __init__(self, problem: Problem, x: np.ndarray) -> None:
        self.x = np.array(x, float)
        lay = problem.layout
        self.ctrl, self.durations = lay.split(self.x)
        if np.any(self.durations < MIN_DURATION_S):
            j = int(np.argmin(self.durations))
            raise DegenerateStages(f"stage {j} lasts {self.durations[j]:.3g} s")
        self.knots = lay.knots(self.durations)
        s = problem.samples
        _, window = problem.sample_window
        self.basis = basis_samples(self.knots, window, s.span, s.frac)
        self.q, self.qd, self.qdd, self.dq, self.dqd, self.dqdd = self.basis.curve(self.ctrl)
        b = self.basis
        n = len(s)
        # for ``local``: the basis of (q, qd, qdd) (n, 3, 4), and their end-time derivatives (n, 3 * 13, W)
        self._basis3 = np.stack([b.N, b.N1, b.N2], axis=1)
        self._dcurve3 = np.stack([self.dq, self.dqd, self.dqdd], axis=1).reshape(n, 3 * self.q.shape[1], -1)
        self.dt = self.durations[s.stage] / s.per_stage          # sample spacing (n,) [s]
        #: kinematics of the points the terms use (``Problem.kinematic_points``) with derivatives, once; the
        #: ZMP, the named points and the torques all read it
        self.kinematics = problem.kin.evaluate(self.q, self.qd, self.qdd, derivatives=True,
                                               points=problem.kinematic_points)
        self.zmp = problem.zmp_model.from_kinematics(self.kinematics.subset(problem.zmp_model.points))
        self.points = self.kinematics.subset(problem.point_rows)
        self.problem = problem
        self.cost_cache = None
        self.constraint_cache = None

    @cached_property
    def torques(self):
        """Joint torques at the samples with their derivatives (``pipeline.model.torques.plan_torques``), on first
        use."""

        return plan_torques(self.problem, self, derivatives=True)

    @property
    def t(self) -> np.ndarray:
        return self.basis.t

    def point(self, name: str):
        """(pos (n,2), vel (n,2), jac (n,2,13), dvel_dq (n,2,13)) of a named point."""
        k = self.problem.point_slot[name]
        p = self.points
        return p.pos[:, k], p.vel[:, k], p.jac[:, k], p.dvel_dq[:, k]

    def local(self, rows: np.ndarray, gq: np.ndarray, gqd: np.ndarray | None = None,
              gqdd: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Rows of the Jacobian w.r.t. x of per-sample quantities, in local form.

        Parameters
        ----------
        rows : ndarray of int, shape (R,)
            The sample of each quantity.
        gq, gqd, gqdd : ndarray, shape (R, 13)
            Gradients w.r.t. q, qd, qdd at that sample (None = zero).

        Returns
        -------
        cols, vals : ndarray, shape (R, 52 + W)
            The columns each row touches (``Layout.row_columns`` of its sample's span) and the values there.
        """
        zero = np.zeros_like(gq)
        g = np.stack([gq, zero if gqd is None else gqd, zero if gqdd is None else gqdd], axis=1)   # (R, 3, 13)
        v = np.matmul(self._basis3[rows].transpose(0, 2, 1), g)                                     # (R, 4, 13)
        t = np.matmul(g.reshape(len(rows), 1, g.shape[1] * g.shape[2]), self._dcurve3[rows])[:, 0]      # (R, W)
        flat = v.reshape(len(rows), v.shape[1] * v.shape[2])                                       # (R, 52)
        return self.problem.sample_columns[rows], np.concatenate([flat, t], axis=1)

    def chain(self, rows: np.ndarray, gq: np.ndarray, gqd: np.ndarray | None = None,
              gqdd: np.ndarray | None = None, depends: np.ndarray | None = None) -> sparse.csr_array:
        """The Jacobian (R, n) w.r.t. x of per-sample quantities (``local``), as a CSR array.

        ``depends`` (R, 13) bool: the coordinates each row can depend on at all (its gradients are 0 in the
        others at every x); the CSR array then holds only those columns (``Layout.column_mask``), the
        pattern its term declares (``Constraint.structure``).  None: all 13.
        """
        cols, vals = self.local(rows, gq, gqd, gqdd)
        n = self.problem.layout.n
        if depends is None:
            indptr = np.arange(len(rows) + 1) * cols.shape[1]
            return sparse.csr_array((vals.ravel(), cols.ravel(), indptr), shape=(len(rows), n))
        keep = self.problem.layout.column_mask(depends)
        indptr = np.concatenate([[0], np.cumsum(keep.sum(axis=1))])
        return sparse.csr_array((vals[keep], cols[keep], indptr), shape=(len(rows), n))

    def gradient(self, rows: np.ndarray, gq: np.ndarray, gqd: np.ndarray | None = None,
                 gqdd: np.ndarray | None = None) -> np.ndarray:
        """The sum (n,) of the rows of ``chain``: the gradient of a sum of per-sample quantities."""
        cols, vals = self.local(rows, gq, gqd, gqdd)
        return np.bincount(cols.ravel(), vals.ravel(), minlength=self.problem.layout.n)

    def coordinate_gauss_newton(self, order: int, weight: np.ndarray, coordinate_weight: np.ndarray | None = None
                                ) -> np.ndarray:
        """``gauss_newton`` for the 13 residuals per sample ``r_nk = q_k(t_n)`` (``order`` 0), ``qd_k`` (1) or
        ``qdd_k`` (2), with weight ``weight_n c_k`` (``weight`` (n,), ``coordinate_weight`` c (k,), 1 when
        None): the same values, built from the basis directly.

        Such a row touches 4 control-point columns and the end times only, so a sample's block has
        ``w b_i b_j`` on control points of the same coordinate, ``w b_i d_kw`` between a control point and
        an end time (``d`` the curve's end-time derivative) and ``w sum_k d_kw d_kv`` between end times.
        """
        pattern = self.problem.layout.hessian
        n, k = self.q.shape
        b = self._basis3[:, order, :]                                            # (n, 4)
        d = (self.dq, self.dqd, self.dqdd)[order]                                # (n, k, W)
        pairs = _coordinate_pairs(k, d.shape[2])
        cc = b[:, pairs.i] * b[:, pairs.j]                                       # (n, 10 k)
        tc = b[:, None, :, None] * d.transpose(0, 2, 1)[:, :, None, :]           # (n, W, 4, k)
        if coordinate_weight is None:
            tt = np.einsum("nkw,nkv->nwv", d, d)[:, pairs.w1, pairs.w2]          # (n, W (W + 1) / 2)
        else:
            cc = cc * np.tile(coordinate_weight, len(pairs.i) // k)              # columns: coordinate fastest
            tc = tc * coordinate_weight
            tt = np.einsum("nkw,nkv,k->nwv", d, d, coordinate_weight)[:, pairs.w1, pairs.w2]
        tc = tc.reshape(n, -1)
        values = np.concatenate([cc, tc, tt], axis=1) * weight[:, None]
        where = _coordinate_where(self.problem, k, d.shape[2])
        return np.bincount(where, values.ravel(), minlength=len(pattern.rows))

    def gauss_newton(self, rows: np.ndarray, weight: np.ndarray, gq: np.ndarray, gqd: np.ndarray | None = None,
                     gqdd: np.ndarray | None = None) -> np.ndarray:
        """``sum_r weight_r J_r^T J_r`` for the rows ``J_r = chain(rows, gq, gqd, gqdd)[r]``, as the values
        (nnz,) of ``Layout.hessian``'s lower triangle.

        Rows are grouped by their sample's span (same columns): one (52 + W)^2 block per span, all computed
        by one batched product, scattered with one ``bincount``.
        """
        pattern = self.problem.layout.hessian
        _, v = self.local(rows, gq, gqd, gqdd)
        plan = _span_groups(self.problem, rows)
        pad = np.zeros((len(plan.used), plan.width, v.shape[1]))
        pad[plan.at] = v[plan.order]
        wpad = np.zeros(pad.shape[:2])
        wpad[plan.at] = weight[plan.order]
        blocks = np.matmul((pad * wpad[:, :, None]).transpose(0, 2, 1), pad)
        return np.bincount(plan.where, blocks[plan.lower], minlength=len(pattern.rows))


@dataclass(frozen=True)
class _CoordinatePairs:
    """The entries of a coordinate residual's Gauss-Newton block (``Evaluation.coordinate_gauss_newton``):
    local ``row`` >= ``col`` over ``Layout.row_columns``, in the order of its values: control point pairs
    ``(i, j)``, i >= j, of the same coordinate; end time x control point; end time pairs ``(w1, w2)``."""

    row: np.ndarray
    col: np.ndarray
    i: np.ndarray
    j: np.ndarray
    w1: np.ndarray
    w2: np.ndarray


@dataclass(frozen=True)
class _SpanGroups:
    """How ``Evaluation.gauss_newton`` pads rows by span and scatters the blocks (fixed by the rows): the rows'
    ``order`` (stable, by span), the spans ``used``, each sorted row's (group, place) ``at`` in a pad of
    ``width`` places, the blocks' lower-triangle mask ``lower`` and their entries' positions ``where``."""

    order: np.ndarray
    used: np.ndarray
    at: tuple[np.ndarray, np.ndarray]
    width: int
    lower: np.ndarray
    where: np.ndarray


def _span_groups(problem: Problem, rows: np.ndarray) -> _SpanGroups:
    """``_SpanGroups`` of ``rows`` (sample indices), computed once per problem and rows."""
    memo = problem.memo
    key = ("span groups", rows.dtype.str, rows.tobytes())
    if key not in memo:
        pattern = problem.layout.hessian
        group = problem.samples.span[rows] - 3
        order = np.argsort(group, kind="stable")
        g = group[order]
        used, start, count = np.unique(g, return_index=True, return_counts=True)
        slot = np.searchsorted(used, g)
        lower = pattern.lower[used]
        plan = _SpanGroups(order, used, (slot, np.arange(len(g)) - start[slot]), int(count.max()), lower,
                           pattern.position[used][lower])
        for a in (plan.order, plan.used, *plan.at, plan.lower, plan.where):
            a.flags.writeable = False
        memo[key] = plan
    return memo[key]


def _coordinate_where(problem: Problem, k: int, width: int) -> np.ndarray:
    """Where ``Evaluation.coordinate_gauss_newton``'s values go in ``Layout.hessian`` (raveled (n, pairs)),
    computed once per problem."""
    memo, key = problem.memo, ("coordinate where", k, width)
    if key not in memo:
        pairs = _coordinate_pairs(k, width)
        where = problem.layout.hessian.position[problem.samples.span - 3][:, pairs.row, pairs.col].ravel()
        where.flags.writeable = False
        memo[key] = where
    return memo[key]


@functools.lru_cache(maxsize=8)
def _coordinate_pairs(k: int, width: int) -> _CoordinatePairs:
    """``_CoordinatePairs`` for ``k`` coordinates and ``width`` end times (computed once per shape)."""
    i, j, c = np.meshgrid(np.arange(4), np.arange(4), np.arange(k), indexing="ij")
    keep = i >= j
    cc = (i[keep] * k + c[keep], j[keep] * k + c[keep])
    w, a = np.meshgrid(np.arange(width), np.arange(4 * k), indexing="ij")
    tc = (4 * k + w.ravel(), a.ravel())
    w1, w2 = np.tril_indices(width)
    tt = (4 * k + w1, 4 * k + w2)
    row, col = (np.concatenate(p) for p in zip(cc, tc, tt, strict=True))
    return _CoordinatePairs(row, col, i[keep], j[keep], w1, w2)
