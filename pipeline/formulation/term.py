"""The contract every cost and constraint term keeps, and the one registry of terms (docs/architecture.md#terms).

A term computes its value and its Jacobian with respect to the design vector
from one shared ``Evaluation`` and declares everything the rest of the
program needs to know about it: its name and unit, the solve phases it
belongs to (``phases``) and whether it reads the ground reaction; a cost
(``Cost``) its weight option and a Gauss-Newton curvature (written once, from
its residuals, for a ``ResidualCost``); a constraint (``Constraint``) the
scale the solver divides its rows by, the violation it tolerates, which
samples its rows belong to and which columns of the design vector each row
may touch, its bounds, what it measures between the samples on a dense time
grid (``between``) with the allowance beyond which a plan is not taken
(``between_faults``), and what it says when a failed motion presses against
it (``binding``).  ``register`` adds a class to ``REGISTRY``: the problem,
the solver's scaling and feasibility test, the result files, the scenario
schema, the derivative tests, the between-samples check and the binding
report all read it; the built-in terms are registered in one place,
``pipeline.formulation.catalog``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from pipeline.formulation.dense import DenseGrid
    from pipeline.formulation.evaluation import Evaluation
    from pipeline.formulation.problem import Problem

#: The solve phases (``Problem.phase``): ``kinematic`` has no ground reaction (stance, no slip, the boundary
#: targets and end states, the regularizations); ``full`` is the whole problem.
PHASES = ("kinematic", "full")


@dataclass
class TermValue:
    """A term's value, Jacobian (w.r.t. x) and, for constraints, the sample of each row.

    ``jac``: constraints, a ``scipy.sparse.csr_array`` (rows, n) whose entries lie inside ``Constraint.structure``;
    costs, the gradient as a dense (1, n) array.
    """

    value: np.ndarray
    jac: np.ndarray
    rows: np.ndarray = field(default_factory=lambda: np.zeros(0, int))


class NonFiniteError(ArithmeticError):
    """A NaN or Inf in a term's value or derivative; the message says which term, stage and sample."""


class Term:
    """What every term declares.

    Class attributes
    ----------------
    name, unit : str
        The family's name (in result files and logs) and the unit of its rows.
    phases : tuple of str
        The solve phases the term is part of (``PHASES``).
    needs_ground_reaction : bool
        It reads the ZMP, the ground force or the joint torques: never in the ``kinematic`` phase.
    order : int
        Position among the terms of its kind: the report order of the
        constraints, the summation order of the costs.
    """

    name = "term"
    unit = ""
    kind = ""
    phases: tuple[str, ...] = PHASES
    needs_ground_reaction = False
    order = 100

    def __init__(self, problem: Problem) -> None:
        self.problem = problem

    @classmethod
    def applies(cls, problem: Problem) -> bool:
        """Whether the problem has this term at all (e.g. a fixed total time only when the scenario fixes it)."""
        return True

    @classmethod
    def named_points(cls, scenario) -> set[str]:
        """Named points the term reads with ``Evaluation.point`` besides the feet and the boundary points."""
        return set()

    def evaluate(self, ev: Evaluation) -> TermValue:
        raise NotImplementedError


class Cost(Term):
    """A cost term: a scalar value and its gradient (a dense (1, n) ``TermValue.jac``), weighted by the
    ``formulation`` option ``weight_option`` (``default_weight`` when ``Options`` has no such field; 0 = off).

    ``gauss_newton`` gives a positive semi-definite approximation of its Hessian; a cost that is a sum of
    squares instead gives its rows (``gauss_newton_rows``), so that the problem builds the Gauss-Newton Hessian
    of all such costs in one pass.
    """

    kind = "cost"
    weight_option: str | None = None
    default_weight = 0.0

    def gauss_newton_rows(self, ev: Evaluation) -> list[tuple] | None:
        """Costs ``sum_r c_r g_r(x)^2 / 2``: their residuals' rows as ``(rows, c, gq, gqd, gqdd)``
        (``Evaluation.gauss_newton``'s arguments); None when the term gives ``gauss_newton``."""
        return None

    def gauss_newton(self, ev: Evaluation) -> np.ndarray:
        """The values (nnz,) of the lower triangle of the curvature on ``Layout.hessian`` (by default from
        ``gauss_newton_rows``)."""
        parts = self.gauss_newton_rows(ev)
        if parts is None:
            raise NotImplementedError
        return ev.gauss_newton(*stack_rows(parts))


class ResidualCost(Cost):
    """A time integral of squared residuals, ``sum_j sum_p w_p sum_k r_k(t_jp)^2 dt_j``, written once as its
    residuals (``residuals``): the value, the gradient and the Gauss-Newton rows all follow from them."""

    def residuals(self, ev: Evaluation) -> list[tuple[np.ndarray, dict[str, np.ndarray], float]]:
        """The residuals in parts ``(r, d, s)``: ``r`` (n, K) per sample and component, ``d`` ``{"q", "qd",
        "qdd"} -> (n, K, 13)`` and ``s`` a constant with ``d r / d state = d / s``."""
        raise NotImplementedError

    def evaluate(self, ev: Evaluation) -> TermValue:
        parts = self.residuals(ev)
        grads = [sum(2.0 * np.einsum("nk,nkc->nc", r / s, d[w]) for r, d, s in parts) for w in ("q", "qd", "qdd")]
        return time_integral(ev, sum((r ** 2).sum(axis=1) for r, _, _ in parts), *grads)

    def gauss_newton_rows(self, ev: Evaluation) -> list[tuple]:
        """``sum 2 w dt grad(r_k) grad(r_k)^T`` over the components and samples."""
        out = []
        for _, d, s in self.residuals(ev):
            n, k = d["q"].shape[:2]
            c = np.repeat(2.0 * self.problem.samples.weight * ev.dt / s ** 2, k)
            out.append((np.repeat(np.arange(n), k), c, *(d[w].reshape(n * k, -1) for w in ("q", "qd", "qdd"))))
        return out


class CoordinateResidualCost(Cost):
    """A time integral of one weighted squared residual per coordinate, ``sum_j sum_p w_p sum_k c_k
    r_k(t_jp)^2 dt_j``, whose residual ``r_k`` is coordinate k's value, velocity or acceleration (``derivative``
    0, 1 or 2) less a constant: its gradient and its Gauss-Newton curvature
    (``Evaluation.coordinate_gauss_newton``, exact here) follow from ``residual``."""

    #: the order of the time derivative the residual is of (0: q, 1: qd, 2: qdd)
    derivative = 0

    def coordinate_weights(self) -> np.ndarray | None:
        """``c_k`` (13,) [1]; None: 1 for every coordinate."""
        return None

    def residual(self, ev: Evaluation) -> np.ndarray:
        """``r`` (n, 13)."""
        raise NotImplementedError

    def evaluate(self, ev: Evaluation) -> TermValue:
        r, c = self.residual(ev), self.coordinate_weights()
        grads = [np.zeros_like(ev.q), None, None]
        if c is None:
            f, grads[self.derivative] = (r ** 2).sum(axis=1), 2.0 * r
        else:
            f, grads[self.derivative] = (c * r ** 2).sum(axis=1), 2.0 * c * r
        return time_integral(ev, f, *grads)

    def gauss_newton(self, ev: Evaluation) -> np.ndarray:
        return ev.coordinate_gauss_newton(self.derivative, 2.0 * self.problem.samples.weight * ev.dt,
                                          self.coordinate_weights())


class Constraint(Term):
    """A constraint term: rows ``lower <= g(x) <= upper`` with a sparse Jacobian.

    Class attributes
    ----------------
    scale : float
        The solver divides the rows by this [unit], so that one scaled unit is about equally hard in every
        family.
    tolerance : float
        A violation up to this [unit] counts as feasible.
    dense : bool
        A row depends on every column of x (not only its samples' local ones).
    sampled : bool
        A per-sample family: ``constraint_form: integral`` aggregates it (Eq. 10).
    """

    kind = "constraint"
    scale = 1.0
    tolerance = 1e-6
    dense = False
    sampled = False

    def rows(self) -> np.ndarray:
        """The sample of each row."""
        return np.zeros(0, int)

    def row_samples(self) -> list[tuple[int, ...]]:
        """The samples each row depends on: by default its own sample (``rows``); a row that couples a few
        distant samples lists them."""
        return [(int(s),) for s in self.rows()]

    def depends(self) -> np.ndarray | None:
        """(rows, 13) bool: the coordinates each row can depend on at all, at any x (None: all 13).  A term
        that gives it builds its Jacobian on that pattern (``Evaluation.chain``'s ``depends``)."""
        return None

    def structure(self) -> list[np.ndarray]:
        """The columns of x each row may touch: the union of its samples' ``Layout.row_columns`` (4 control
        points and their end times each), of the coordinates ``depends`` names, or every column when
        ``dense``."""
        pr = self.problem
        if self.dense:
            return [np.arange(pr.layout.n) for _ in self.rows()]
        columns, samples = pr.sample_columns, self.row_samples()
        depends = self.depends()
        if depends is None:
            return [np.unique(columns[list(s)]) for s in samples]
        out = []
        for s, mask in zip(samples, depends, strict=True):
            keep = pr.layout.column_mask(np.broadcast_to(mask, (len(s), len(mask))))
            out.append(np.unique(columns[list(s)][keep]))
        return out

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``lower <= g(x) <= upper`` per row."""
        raise NotImplementedError

    def between(self, grid: DenseGrid) -> dict[str, float]:
        """What the constraint measures on the dense grid between the samples (``result.json``'s
        ``between_samples``), each figure named with its unit; empty for a constraint on the ends or the
        durations alone, which the samples see exactly."""
        return {}

    def between_faults(self, figures: dict[str, float]) -> list[str]:
        """The phrases, with their numbers, for the figures of ``between`` beyond the term's allowance (a plan
        with any is not taken: ``pipeline.predict.refine``)."""
        return []

    def binding(self, ev: Evaluation) -> list[str]:
        """What a motion that did not converge presses against in this constraint, one phrase each (the share
        of the instants it is used to within 1 %, the stages at a bound): what a user may relax."""
        return []


#: Every term class by name (``terms`` gives them in their ``order``).
REGISTRY: dict[str, type[Term]] = {}


def register(cls: type[Term]) -> type[Term]:
    """Add a term class to ``REGISTRY`` (its name must be new; a cost or a constraint; its phases known, and
    not the kinematic one if it reads the ground reaction).  Usable as a class decorator."""
    if cls.name in REGISTRY and REGISTRY[cls.name] is not cls:
        raise ValueError(f"a term named {cls.name!r} is already registered")
    if not issubclass(cls, (Cost, Constraint)):
        raise TypeError(f"term {cls.name!r}: a term is a Cost or a Constraint")
    if not set(cls.phases) <= set(PHASES) or "full" not in cls.phases:
        raise ValueError(f"term {cls.name!r}: phases {cls.phases!r}, expected a subset of {PHASES} with 'full'")
    if cls.needs_ground_reaction and "kinematic" in cls.phases:
        raise ValueError(f"term {cls.name!r} reads the ground reaction: it cannot be in the kinematic phase")
    REGISTRY[cls.name] = cls
    return cls


def unregister(cls: type[Term]) -> None:
    """Take a term class out of ``REGISTRY`` (a test's toy term)."""
    if REGISTRY.get(cls.name) is cls:
        del REGISTRY[cls.name]


def terms(kind: str, phase: str = "full") -> list[type[Term]]:
    """The registered classes of one kind (``"cost"`` or ``"constraint"``) in one phase, in their ``order``."""
    return sorted((cls for cls in REGISTRY.values() if cls.kind == kind and phase in cls.phases),
                  key=lambda cls: cls.order)


def stack_rows(parts: list[tuple], weights: list[float] | None = None) -> tuple:
    """One ``(rows, c, gq, gqd, gqdd)`` of several (``Cost.gauss_newton_rows``), each scaled by its weight;
    a missing gradient is zero."""
    weights = weights or [1.0] * len(parts)
    rows = np.concatenate([p[0] for p in parts])
    c = np.concatenate([w * p[1] for w, p in zip(weights, parts, strict=True)])
    grads = []
    for k in (2, 3, 4):
        grads.append(np.concatenate([p[k] if len(p) > k and p[k] is not None else np.zeros_like(p[2])
                                     for p in parts]))
    return rows, c, *grads


def time_integral(ev: Evaluation, f: np.ndarray, grad_q: np.ndarray, grad_qd: np.ndarray | None = None,
                  grad_qdd: np.ndarray | None = None) -> TermValue:
    """``sum_j sum_p w_p f(t_jp) dt_j`` (Eq. 15-16's quadrature) and its gradient w.r.t. x.

    ``f`` (n,) per sample and its gradients w.r.t. q, qd, qdd (n, 13); the
    durations enter through ``dt_j = d_j / n_s = (T_j - T_{j-1}) / n_s`` (and
    through the sample times, via the gradients).
    """
    pr = ev.problem
    lay = pr.layout
    rows = np.arange(len(pr.samples))
    w = pr.samples.weight * ev.dt
    wc = w[:, None]
    jac = ev.gradient(rows, grad_q * wc, None if grad_qd is None else grad_qd * wc,
                      None if grad_qdd is None else grad_qdd * wc)
    jac[lay.time_slice] += lay.duration_gradient(
        np.bincount(pr.samples.stage, pr.samples.weight * f, minlength=lay.n_stages) / pr.samples.per_stage)
    return TermValue(np.array([w @ f]), jac[None, :])


def share_phrase(problem: Problem, label: str, mask: np.ndarray) -> list[str]:
    """``"<label> at N % of the instants"`` for the share of the problem's instants (a stage change's two
    samples are one) where ``mask`` (n,) holds; empty when it holds at none (``Constraint.binding``)."""
    share = float(np.mean(mask[~problem.samples.repeat]))
    return [f"{label} at {100 * share:.0f} % of the instants"] if share > 0.0 else []
