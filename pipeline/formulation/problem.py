"""The NLP of one scenario (Eq. 8-21): samples, the registered terms, bounds, and their evaluation."""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from scipy import sparse

import pipeline.formulation.catalog  # noqa: F401  (registers the built-in terms)
from pipeline.formulation.evaluation import Evaluation
from pipeline.formulation.integral import Integral
from pipeline.formulation.layout import Layout, Samples, samples_per_stage
from pipeline.formulation.options import CONSTRAINT_FORMS, Options
from pipeline.formulation.term import PHASES, REGISTRY, Constraint, Cost, NonFiniteError, TermValue, stack_rows, terms
from pipeline.model.kinematics import Kinematics
from pipeline.model.zmp import ZMPModel

if TYPE_CHECKING:
    from pipeline.model.body import Body
    from pipeline.scenario.data import Scenario


class Problem:
    """The NLP of one scenario: samples, terms, bounds, and their evaluation."""

    def __init__(self, scenario: Scenario, body: Body | None = None, options: Options | None = None,
                 reference: np.ndarray | None = None, phase: str = "full") -> None:
        if phase not in PHASES:
            raise ValueError(f"phase must be one of {PHASES}, got {phase!r}")
        self.scenario = scenario
        #: the solve phase whose terms the problem has (``pipeline.formulation.term.PHASES``)
        self.phase_name = phase
        self.body = body or scenario.body()
        self.options = options or Options()
        if self.options.constraint_form not in CONSTRAINT_FORMS:
            raise ValueError(f"constraint_form must be one of {CONSTRAINT_FORMS}, got {self.options.constraint_form!r}")
        self.stages = scenario.stages
        self.layout = Layout(len(self.stages), self.options.spans_per_stage, self.body.n_coordinates)
        self.samples = Samples.build(len(self.stages), self.options.spans_per_stage,
                                     samples_per_stage(scenario.samples_per_stage, self.options.spans_per_stage))
        #: per sample: the end-time columns and knot derivatives of its basis (``Layout.time_window``),
        #: and every column its rows touch (``Layout.row_columns``)
        self.sample_window = self.layout.time_window(self.samples.span)
        self.sample_columns = self.layout.row_columns(self.samples.span)
        self.kin = Kinematics(self.body)
        #: body weight [N]
        self.weight = self.body.weight
        self.zmp_model = ZMPModel.on_slope(self.kin, scenario.slope, scenario.loads)
        names = sorted(set(self.body.foot_points.values()) | {bc.point for bc in scenario.boundary}
                       | {p for cls in REGISTRY.values() for p in cls.named_points(scenario)})
        self.point_slot = {name: i for i, name in enumerate(names)}
        self.point_rows = np.array([self.kin.index[name] for name in names], int)
        #: the points an evaluation computes (``Evaluation.kinematics``): the ZMP's masses and loads, and the
        #: named points of the terms (the feet among them, which the torques' ground forces act on)
        self.kinematic_points = np.union1d(self.zmp_model.points, self.point_rows)
        feet = self.body.foot_points
        self._trailing = [self.point_slot[feet[st.trailing]] for st in self.stages]
        self._leading = [self.point_slot[feet[st.leading]] for st in self.stages]
        self.reference = reference
        self.costs: list[tuple[float, Cost]] = []
        for cls in terms("cost", phase):
            weight = self.options.weight_of(cls)
            if weight and cls.applies(self):
                self.costs.append((weight, cls(self)))
        self.constraints: list[Constraint] = []
        for cls in terms("constraint", phase):
            if not cls.applies(self):
                continue
            term = cls(self)
            if cls.sampled and self.options.constraint_form == "integral":
                term = Integral(self, term)
            self.constraints.append(term)
        self._cache: Evaluation | None = None
        self._bounds_cache: dict = {}

    def phase(self, name: str) -> Problem:
        """The same problem with the terms of one solve phase only (``PHASES``; ``kinematic``: no ground
        reaction)."""
        return Problem(self.scenario, self.body, self.options, reference=self.reference, phase=name)

    @cached_property
    def memo(self) -> dict:
        """Index arrays derived from the problem's fixed structure, built on first use and kept (read-only):
        ``Evaluation.gauss_newton``'s span groups per row set, ``coordinate_gauss_newton``'s scatter positions."""
        return {}

    @cached_property
    def strength(self) -> np.ndarray:
        """Maximal torque of each actuated joint [N m] (``Body.strength``; the body model must give them)."""
        return self.body.strength()

    # --- evaluation -----------------------------------------------------------------
    def evaluate(self, x: np.ndarray) -> Evaluation:
        """The shared evaluation at x (cached for the last x)."""
        if self._cache is None or not np.array_equal(self._cache.x, x):
            self._cache = Evaluation(self, x)
        return self._cache

    @property
    def last_x(self) -> np.ndarray | None:
        """The design vector evaluated last (None before any evaluation)."""
        return None if self._cache is None else self._cache.x

    def support_bounds(self, ev: Evaluation):
        """``xi_m``, ``d xi_m / dq``, ``xi_M``, ``d xi_M / dq`` per sample (Eq. 13)."""
        st = self.samples.stage
        slot_lo = np.array(self._trailing)[st]
        slot_hi = np.array(self._leading)[st]
        n = np.arange(len(st))
        p = ev.points
        return p.pos[n, slot_lo, 0], p.jac[n, slot_lo, 0], p.pos[n, slot_hi, 0], p.jac[n, slot_hi, 0]

    def cost(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """Weighted total cost and its gradient (cached with the evaluation)."""
        ev = self.evaluate(x)
        if ev.cost_cache is not None:
            return ev.cost_cache
        total, grad = 0.0, np.zeros(self.layout.n)
        for weight, term in self.costs:
            tv = term.evaluate(ev)
            self._check_finite(term.name, tv)
            total += weight * float(tv.value[0])
            grad += weight * tv.jac[0]
        ev.cost_cache = (total, grad)
        return total, grad

    def cost_hessian(self, x: np.ndarray) -> np.ndarray:
        """Gauss-Newton (PSD) approximation of the weighted cost's Hessian: the values (nnz,) of its lower
        triangle on ``layout.hessian`` (``layout.hessian.matrix`` makes the (n, n) sparse matrix)."""
        ev = self.evaluate(x)
        H = np.zeros(len(self.layout.hessian.rows))
        parts, weights = [], []
        for weight, term in self.costs:
            rows = term.gauss_newton_rows(ev)
            if rows is None:
                H += weight * term.gauss_newton(ev)
            else:
                parts += rows
                weights += [weight] * len(rows)
        if parts:
            H += ev.gauss_newton(*stack_rows(parts, weights))
        return H

    def duration_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bound of each stage's duration (S,) [s] (the scenario's, per support kind)."""
        lo, hi = np.array([st.duration_bounds(self.scenario.duration_bounds) for st in self.stages]).T
        return lo, hi

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on x: joint limits on control points (B-spline convex hull).  The end times have none of
        their own: the duration bounds are the rows of ``StageDurations`` (cumulative bounds on the end
        times would be redundant, and an interior-point solver's barrier on them would bend its path)."""
        lay = self.layout
        lo = np.tile(self.body.lower, lay.n_ctrl)
        hi = np.tile(self.body.upper, lay.n_ctrl)
        free = np.full(lay.n_stages, np.inf)
        return np.concatenate([lo, -free]), np.concatenate([hi, free])

    def constraint_values(self, x: np.ndarray):
        """Per constraint term: (term, TermValue, lower, upper); cached with the evaluation."""
        ev = self.evaluate(x)
        if ev.constraint_cache is None:
            values = [(t, t.evaluate(ev), *self._bounds_of(t)) for t in self.constraints]
            for term, tv, _, _ in values:
                self._check_finite(term.name, tv)
            ev.constraint_cache = values
        return ev.constraint_cache

    def _check_finite(self, name: str, tv: TermValue) -> None:
        """Raise NonFiniteError naming the term, stage and sample of the first NaN/Inf in a value or Jacobian."""
        bad_rows = ~np.isfinite(tv.value) | _bad_jacobian_rows(tv.jac)
        if not np.any(bad_rows):
            return
        row = int(np.argmax(bad_rows))
        where = ""
        if len(tv.rows):
            sample = int(tv.rows[row])
            stage = int(self.samples.stage[sample])
            where = f" at stage {stage} ({self.stages[stage].kind}), sample {int(self.samples.p[sample])}"
        what = "value" if not np.isfinite(tv.value[row]) else "derivative"
        raise NonFiniteError(f"non-finite {what} in {name}{where}")

    def _bounds_of(self, term: Constraint):
        if term not in self._bounds_cache:
            self._bounds_cache[term] = term.bounds()
        return self._bounds_cache[term]

    def violations(self, x: np.ndarray) -> dict[str, float]:
        """Largest bound violation of each constraint family, in its unit; and of the bounds on x."""
        out = {}
        for term, tv, lo, hi in self.constraint_values(x):
            out[term.name] = float(np.max(np.maximum(lo - tv.value, 0) + np.maximum(tv.value - hi, 0),
                                          initial=0.0))
        blo, bhi = self.bounds()
        out["bounds"] = float(np.max(np.maximum(blo - x, 0) + np.maximum(x - bhi, 0), initial=0.0))
        return out

    def violations_by_stage(self, x: np.ndarray) -> dict[str, list[float]]:
        """Largest violation of each constraint family in each stage, in its unit."""
        out = {}
        for term, tv, lo, hi in self.constraint_values(x):
            v = np.maximum(lo - tv.value, 0) + np.maximum(tv.value - hi, 0)
            stage = self.samples.stage[tv.rows]
            per = np.zeros(self.layout.n_stages)
            np.maximum.at(per, stage, v)
            out[term.name] = per.tolist()
        return out

    def tolerances(self) -> dict[str, float]:
        """Feasibility tolerance of each constraint family and of the bounds on x, in their units."""
        return {**{t.name: t.tolerance for t in self.constraints}, "bounds": BOUNDS_TOLERANCE}

    def units(self) -> dict[str, str]:
        """Unit of each cost and constraint family's rows."""
        return {**{t.name: t.unit for _, t in self.costs}, **{t.name: t.unit for t in self.constraints}}


def _bad_jacobian_rows(jac) -> np.ndarray:
    """(rows,) bool: a row of a dense or CSR Jacobian holds a NaN or Inf."""
    if not sparse.issparse(jac):
        return ~np.all(np.isfinite(jac), axis=1)
    bad = np.zeros(jac.shape[0], bool)
    entries = ~np.isfinite(jac.data)
    if np.any(entries):
        bad[np.repeat(np.arange(jac.shape[0]), np.diff(jac.indptr))[entries]] = True
    return bad


#: The bounds on x (the joint limits on the control points) hold to this [rad or m].
BOUNDS_TOLERANCE = 1e-9
