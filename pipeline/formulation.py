"""The optimization problem of the paper (Eq. 8-21, SPEC section 6): design vector, cost, constraints.

Design vector ``x = [control points (n_ctrl x 13, row-major), stage durations (S)]``.
The breakpoints of the splines are the stage boundaries, with ``m`` spans per
stage spaced uniformly inside each stage, so every knot is a linear function
of the durations.  Samples sit at fixed fractions ``p / n_s`` of each stage
(Eq. 14) and so move with the knots.

Every term (cost or constraint) computes its value and its Jacobian with
respect to ``x`` from one shared ``Evaluation`` and states its bounds
``lower <= g(x) <= upper``; constants live in the bounds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.body import Body
from pipeline.bspline import basis_samples, clamped_knot_vector
from pipeline.kinematics import Kinematics
from pipeline.scenario import Scenario
from pipeline.stepping import Stage, stages
from pipeline.zmp import ZMPModel, gravity_vector

CONSTRAINT_FORMS = ("per-sample", "integral")


@dataclass(frozen=True)
class Options:
    """Formulation choices (scenario key ``formulation``), with units.

    Attributes
    ----------
    spans_per_stage : int
        B-spline spans per gait stage (1 = the paper's one span per stage).
    constraint_form : str
        ``per-sample`` (a constraint at every sample) or ``integral``
        (the paper's Eq. 10: one ``sum max(h, 0)^2 dt = 0`` per constraint family).
    stance_tolerance : float
        Allowed |y| of a stance point at a sample [m]; 0 makes it an equality.
    slip_tolerance : float
        Allowed |x velocity| of a stance point at a sample [m/s]; 0 = equality.
    zmp_margin : float
        Required distance of the ZMP inside the base of support [m].
    min_normal_force : float
        Lower bound of the normal ground reaction, fraction of body weight.
    clearance : float
        Height foot points in the air must clear at mid-swing [m] (see ``Clearance``).
    friction_use : float
        Largest fraction of the scenario's friction coefficient the motion may
        use: ``|F_t| <= friction_use * mu * F_n`` (the paper assumes enough
        friction; a replay on real ground needs this).
    stability_weight : float
        Weight of the paper's dynamic-stability cost (Eq. 15-16).
    smoothness_weight : float
        Weight of the acceleration regularization ``sum ||qdd||^2 dt``
        (makes the motion smooth; 0 = the paper's cost alone).
    com_acceleration_weight : float
        Weight of ``sum ||a_CoM / g||^2 dt`` (see ``ComAccelerationCost``):
        keeps the whole body's centre of mass from being thrown about, which
        the stability cost alone rewards under large loads (0 = off).
    posture_weight : float
        Weight of ``sum ||q - q_ref||^2 dt``, the distance from a reference
        motion (the gait template of the initial guess) at each sample;
        keeps the motion human-like (0 = off; needs a reference).
    """

    spans_per_stage: int = 3
    constraint_form: str = "per-sample"
    stance_tolerance: float = 5e-4
    slip_tolerance: float = 5e-3
    zmp_margin: float = 0.02
    min_normal_force: float = 0.3
    clearance: float = 0.01
    friction_use: float = 0.9
    stability_weight: float = 1.0
    smoothness_weight: float = 1e-5
    com_acceleration_weight: float = 0.07
    posture_weight: float = 0.1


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


class Evaluation:
    """Everything one design vector implies, computed once and shared by all terms."""

    def __init__(self, problem: Problem, x: np.ndarray) -> None:
        self.x = np.array(x, float)
        lay = problem.layout
        self.ctrl, self.durations = lay.split(self.x)
        self.knots, dknots = lay.knots(self.durations)
        s = problem.samples
        self.basis = basis_samples(self.knots, dknots, s.span, s.frac)
        self.q, self.qd, self.qdd, self.dq, self.dqd, self.dqdd = self.basis.curve(self.ctrl)
        self.dt = self.durations[s.stage] / s.per_stage          # sample spacing (n,) [s]
        self.zmp = problem.zmp_model.evaluate(self.q, self.qd, self.qdd, derivatives=True)
        self.points = problem.kin.evaluate(self.q, self.qd, self.qdd, derivatives=True,
                                           points=problem.point_rows)
        self.problem = problem
        self.cost_cache = None
        self.constraint_cache = None

    @property
    def t(self) -> np.ndarray:
        return self.basis.t

    def point(self, name: str):
        """(pos (n,2), vel (n,2), jac (n,2,13), dvel_dq (n,2,13)) of a named point."""
        k = self.problem.point_slot[name]
        p = self.points
        return p.pos[:, k], p.vel[:, k], p.jac[:, k], p.dvel_dq[:, k]

    def chain(self, rows: np.ndarray, gq: np.ndarray, gqd: np.ndarray | None = None,
              gqdd: np.ndarray | None = None) -> np.ndarray:
        """Jacobian w.r.t. x of per-sample quantities from their gradients in (q, qd, qdd).

        Parameters
        ----------
        rows : ndarray of int, shape (R,)
            The sample of each quantity.
        gq, gqd, gqdd : ndarray, shape (R, 13)
            Gradients w.r.t. q, qd, qdd at that sample (None = zero).
        """
        b = self.basis
        jc = gq[:, None, :] * b.N[rows][:, :, None]
        jd = np.einsum("rk,rkd->rd", gq, self.dq[rows])
        if gqd is not None:
            jc += gqd[:, None, :] * b.N1[rows][:, :, None]
            jd += np.einsum("rk,rkd->rd", gqd, self.dqd[rows])
        if gqdd is not None:
            jc += gqdd[:, None, :] * b.N2[rows][:, :, None]
            jd += np.einsum("rk,rkd->rd", gqdd, self.dqdd[rows])
        return np.concatenate([jc.reshape(len(rows), -1), jd], axis=1)


@dataclass
class TermValue:
    """A term's value, Jacobian (w.r.t. x) and, for constraints, the sample of each row."""

    value: np.ndarray
    jac: np.ndarray
    rows: np.ndarray = field(default_factory=lambda: np.zeros(0, int))


class NonFiniteError(ArithmeticError):
    """A NaN or Inf in a term's value or derivative; the message says which term, stage and sample."""


class Term:
    """Base class: ``evaluate(ev) -> TermValue``; constraints set ``lower``/``upper``."""

    name = "term"
    unit = ""
    kind = "constraint"          # or "cost"

    def __init__(self, problem: Problem) -> None:
        self.problem = problem

    def evaluate(self, ev: Evaluation) -> TermValue:
        raise NotImplementedError


class StabilityCost(Term):
    """Dynamic-stability cost (Eq. 15-16): ``sum_j sum_p w_p f_DS(t_jp) dt_j``,
    ``f_DS = (x_ZMP - xi_m)(x_ZMP - xi_M)`` [m^2 s]; negative inside the support."""

    name, unit, kind = "stability", "m^2 s", "cost"

    def evaluate(self, ev: Evaluation) -> TermValue:
        pr = self.problem
        n = len(pr.samples)
        rows = np.arange(n)
        x, dx = ev.zmp.x, ev.zmp.dx
        lo_x, lo_j, hi_x, hi_j = pr.support_bounds(ev)
        f = (x - lo_x) * (x - hi_x)
        gq = ((2 * x - lo_x - hi_x)[:, None] * dx["q"] - (x - hi_x)[:, None] * lo_j
              - (x - lo_x)[:, None] * hi_j)
        gqd = (2 * x - lo_x - hi_x)[:, None] * dx["qd"]
        gqdd = (2 * x - lo_x - hi_x)[:, None] * dx["qdd"]
        w = pr.samples.weight * ev.dt
        jac = ev.chain(rows, gq * w[:, None], gqd * w[:, None], gqdd * w[:, None]).sum(axis=0)
        jac[pr.layout.n_ctrl_vars:] += np.bincount(pr.samples.stage, pr.samples.weight * f,
                                                   minlength=pr.layout.n_stages) / pr.samples.per_stage
        return TermValue(np.array([w @ f]), jac[None, :])

    def gauss_newton(self, ev: Evaluation) -> np.ndarray:
        """PSD curvature approximation ``sum 2 w dt grad(x_ZMP) grad(x_ZMP)^T`` (d2f/dx_ZMP^2 = 2)."""
        pr = self.problem
        dx = ev.zmp.dx
        g = ev.chain(np.arange(len(pr.samples)), dx["q"], dx["qd"], dx["qdd"])
        c = 2.0 * pr.samples.weight * ev.dt
        return (g * c[:, None]).T @ g


class SmoothnessCost(Term):
    """Acceleration regularization ``sum_j sum_p w_p ||qdd(t_jp)||^2 dt_j`` [(rad/s^2)^2 s]."""

    name, unit, kind = "smoothness", "rad^2/s^3", "cost"

    def evaluate(self, ev: Evaluation) -> TermValue:
        pr = self.problem
        rows = np.arange(len(pr.samples))
        w = pr.samples.weight * ev.dt
        sq = (ev.qdd ** 2).sum(axis=1)
        jac = ev.chain(rows, np.zeros_like(ev.q), None, 2.0 * ev.qdd * w[:, None]).sum(axis=0)
        jac[pr.layout.n_ctrl_vars:] += np.bincount(pr.samples.stage, pr.samples.weight * sq,
                                                   minlength=pr.layout.n_stages) / pr.samples.per_stage
        return TermValue(np.array([w @ sq]), jac[None, :])

    def gauss_newton(self, ev: Evaluation) -> np.ndarray:
        return _coordinate_gauss_newton(ev, ev.basis.N2, ev.dqdd)


class ComAccelerationCost(Term):
    """Whole-body centre-of-mass acceleration ``sum_j sum_p w_p ||a_CoM(t_jp) / g||^2 dt_j`` [s].

    By Newton, ``m a_CoM = F_ground + sum F_load + m g``, so the residual is
    the ground reaction's departure from the static one,
    ``r = (F_ground - F_static) / (m |g|)`` with both components (tangential,
    normal) of the ground frame (Eq. 6-7 numerators and denominator).
    """

    name, unit, kind = "com_acceleration", "s", "cost"

    def _residuals(self, ev: Evaluation):
        pr = self.problem
        weight = pr.body.mass * np.linalg.norm(pr.zmp_model.gravity)
        static = pr.zmp_model.static_reaction(pr.body.mass)
        z = ev.zmp
        return weight, ((z.tangential - static[0]) / weight, z.dtangential), ((z.normal - static[1]) / weight,
                                                                            z.dnormal)

    def evaluate(self, ev: Evaluation) -> TermValue:
        pr = self.problem
        rows = np.arange(len(pr.samples))
        w = pr.samples.weight * ev.dt
        weight, *parts = self._residuals(ev)
        sq = sum(r ** 2 for r, _ in parts)
        jac = np.zeros(pr.layout.n)
        for r, d in parts:
            c = (2.0 * r * w / weight)[:, None]
            jac += ev.chain(rows, c * d["q"], c * d["qd"], c * d["qdd"]).sum(axis=0)
        jac[pr.layout.n_ctrl_vars:] += np.bincount(pr.samples.stage, pr.samples.weight * sq,
                                                   minlength=pr.layout.n_stages) / pr.samples.per_stage
        return TermValue(np.array([w @ sq]), jac[None, :])

    def gauss_newton(self, ev: Evaluation) -> np.ndarray:
        """``sum 2 w dt grad(r) grad(r)^T`` over both residual components."""
        pr = self.problem
        rows = np.arange(len(pr.samples))
        c = 2.0 * pr.samples.weight * ev.dt
        weight, *parts = self._residuals(ev)
        H = np.zeros((pr.layout.n, pr.layout.n))
        for _, d in parts:
            g = ev.chain(rows, d["q"], d["qd"], d["qdd"]) / weight
            H += (g * c[:, None]).T @ g
        return H


#: Fraction of a stage over which the ZMP margin ramps up from 0 (see ``ZMPSupport``).
MARGIN_RAMP = 0.25


class ZMPSupport(Term):
    """ZMP inside the base of support (Eq. 18), in moment form [m]:

        (x_ZMP - xi_m - margin_m) F_n / W >= 0   and   (xi_M - x_ZMP - margin_M) F_n / W >= 0,

    ``W`` the body weight.  With ``F_n > 0`` (``NormalForce``) these are the
    paper's ``xi_m <= x_ZMP <= xi_M`` with margins; multiplied by the normal
    reaction they are the ground moments about the support's edges, which
    are free of the ZMP's division by ``F_n`` (Eq. 6).  Measured: a 525 N
    push warm-started from the 500 N solution converged in 68 iterations in
    this form and stalled in the ratio form; push-250 converged in 70
    iterations instead of 106-145, push-500 directly instead of only by
    load continuation.  The rows' unit is metres of ZMP at one body weight of normal
    reaction.

    At a stage change the ZMP passes over the point both supports share (the
    leading point of one stage is the trailing point of the next), so the
    margin of the trailing side ramps up from 0 over the first
    ``MARGIN_RAMP`` of a stage and that of the leading side down to 0 over
    its last ``MARGIN_RAMP``: ``margin * min(1, s / MARGIN_RAMP)`` and
    ``margin * min(1, (1 - s) / MARGIN_RAMP)``, ``s`` the sample's position in
    its stage (0..1).

    The last sample of a stage and the first of the next are the same
    instant, where ``x_ZMP <= shared`` and ``x_ZMP >= shared`` would be two
    opposing inequalities with an empty interior: no constraint
    qualification holds there, IPOPT's multipliers of such a pair can grow
    without bound, and push-500 converged or stalled depending on rounding
    (1 of 6 perturbed starts stalled).  They are one equality row instead
    (``x_ZMP = shared``, the same feasible set); with it 8 of 8 perturbed
    starts converged in 126-127 iterations.
    """

    name, unit = "zmp_support", "m"

    def _mask(self):
        """Rows kept of ``[lower side (n), upper side (n)]``, and which kept rows are equalities."""
        pr = self.problem
        s = pr.samples
        n = len(s)
        last = (s.p == s.per_stage) & (s.stage < pr.layout.n_stages - 1)
        keep = np.concatenate([np.ones(n, bool), ~last])
        equal = np.concatenate([s.repeat, np.zeros(n, bool)])[keep]
        return keep, equal

    def rows(self):
        n = len(self.problem.samples)
        keep, _ = self._mask()
        return np.concatenate([np.arange(n), np.arange(n)])[keep]

    def margins(self) -> tuple[np.ndarray, np.ndarray]:
        """The ramped margins of the trailing and the leading side at each sample [m], each (n,)."""
        pr = self.problem
        s = pr.samples.p / pr.samples.per_stage
        m = pr.options.zmp_margin
        return m * np.minimum(1.0, s / MARGIN_RAMP), m * np.minimum(1.0, (1.0 - s) / MARGIN_RAMP)

    def bounds(self):
        keep, equal = self._mask()
        lo = np.zeros(int(keep.sum()))
        return lo, np.where(equal, 0.0, np.inf)

    def evaluate(self, ev: Evaluation) -> TermValue:
        pr = self.problem
        rows = np.arange(len(pr.samples))
        x, dx = ev.zmp.x, ev.zmp.dx
        fn = (ev.zmp.normal / pr.weight)[:, None]
        dfn = {k: v / pr.weight for k, v in ev.zmp.dnormal.items()}
        lo_x, lo_j, hi_x, hi_j = pr.support_bounds(ev)
        m_lo, m_hi = self.margins()
        behind, ahead = x - lo_x - m_lo, hi_x - x - m_hi            # distances inside [m]
        b, a = behind[:, None], ahead[:, None]
        above = ev.chain(rows, (dx["q"] - lo_j) * fn + b * dfn["q"], dx["qd"] * fn + b * dfn["qd"],
                         dx["qdd"] * fn + b * dfn["qdd"])
        below = ev.chain(rows, (hi_j - dx["q"]) * fn + a * dfn["q"], -dx["qd"] * fn + a * dfn["qd"],
                         -dx["qdd"] * fn + a * dfn["qdd"])
        keep, _ = self._mask()
        value = np.concatenate([behind * fn[:, 0], ahead * fn[:, 0]])
        return TermValue(value[keep], np.vstack([above, below])[keep], self.rows())


class NormalForce(Term):
    """Positive normal ground reaction (Eq. 6 denominator): ``F_n >= min_normal_force m g`` [N].

    One row per instant (a stage change's two samples are one instant: a
    second, identical row would make the constraint Jacobian rank-deficient).
    """

    name, unit = "normal_force", "N"

    def rows(self):
        return np.flatnonzero(~self.problem.samples.repeat)

    def bounds(self):
        pr = self.problem
        n = len(self.rows())
        return np.full(n, pr.options.min_normal_force * pr.weight), np.full(n, np.inf)

    def evaluate(self, ev: Evaluation) -> TermValue:
        d = ev.zmp.dnormal
        rows = self.rows()
        return TermValue(ev.zmp.normal[rows], ev.chain(rows, d["q"][rows], d["qd"][rows], d["qdd"][rows]), rows)


class Friction(Term):
    """Friction cone of the total ground reaction: ``mu' F_n - F_t >= 0`` and ``mu' F_n + F_t >= 0`` [N],
    with ``mu' = friction_use * mu``; one pair of rows per instant (as ``NormalForce``)."""

    name, unit = "friction", "N"

    def _instants(self) -> np.ndarray:
        return np.flatnonzero(~self.problem.samples.repeat)

    def rows(self):
        one = self._instants()
        return np.concatenate([one, one])

    def bounds(self):
        m = len(self.rows())
        return np.zeros(m), np.full(m, np.inf)

    def evaluate(self, ev: Evaluation) -> TermValue:
        pr = self.problem
        mu = pr.options.friction_use * pr.scenario.friction
        rows = self._instants()
        z = ev.zmp
        dn = {k: v[rows] for k, v in z.dnormal.items()}
        dt = {k: v[rows] for k, v in z.dtangential.items()}
        plus = ev.chain(rows, mu * dn["q"] - dt["q"], mu * dn["qd"] - dt["qd"], mu * dn["qdd"] - dt["qdd"])
        minus = ev.chain(rows, mu * dn["q"] + dt["q"], mu * dn["qd"] + dt["qd"], mu * dn["qdd"] + dt["qdd"])
        fn, ft = z.normal[rows], z.tangential[rows]
        return TermValue(np.concatenate([mu * fn - ft, mu * fn + ft]), np.vstack([plus, minus]), self.rows())


class _PointRows(Term):
    """Rows (sample, foot point) chosen per stage; value from a point's y or x velocity."""

    def point_rows(self, stage: Stage) -> tuple[str, ...]:
        raise NotImplementedError

    def _layout(self):
        pr = self.problem
        rows, names = [], []
        repeat = pr.samples.repeat
        for n, j in enumerate(pr.samples.stage):
            # a stage change's two samples are one instant: a point listed by both stages gets one row
            before = self.point_rows(pr.stages[j - 1]) if repeat[n] else ()
            for pt in self.point_rows(pr.stages[j]):
                if pt not in before:
                    rows.append(n)
                    names.append(pt)
        return np.array(rows, int), names

    def rows(self):
        return self._layout()[0]

    def _values(self, ev: Evaluation, component: str):
        rows, names = self._layout()
        val = np.empty(len(rows))
        gq = np.zeros((len(rows), ev.q.shape[1]))
        gqd = np.zeros_like(gq)
        feet = self.problem.body.foot_points
        for name in set(names):
            sel = np.array([nm == name for nm in names])
            pos, vel, jac, dvel = ev.point(feet[name])
            r = rows[sel]
            if component == "y":
                val[sel] = pos[r, 1]
                gq[sel] = jac[r, 1]
            else:                                   # x velocity
                val[sel] = vel[r, 0]
                gq[sel] = dvel[r, 0]
                gqd[sel] = jac[r, 0]
        return rows, val, ev.chain(rows, gq, gqd if component == "xd" else None)


class _Band(_PointRows):
    """Rows ``|value| <= tolerance`` for the points ``point_rows`` names; subclasses set the value and tolerance."""

    component = "y"              # "y" or "xd" (x velocity), see _PointRows._values
    tolerance = "stance_tolerance"

    def bounds(self):
        tol = getattr(self.problem.options, self.tolerance)
        m = len(self.rows())
        return np.full(m, -tol), np.full(m, tol)

    def evaluate(self, ev):
        rows, val, jac = self._values(ev, self.component)
        return TermValue(val, jac, rows)


class StanceHeight(_Band):
    """Ground points on the ground (Eq. 20): ``|y| <= stance_tolerance`` [m] (= 0 when the tolerance is 0)."""

    name, unit = "stance_height", "m"
    component, tolerance = "y", "stance_tolerance"

    def point_rows(self, stage):
        return stage.contact


class NoSlip(_Band):
    """No slip of ground points (Eq. 19): ``|x velocity| <= slip_tolerance`` [m/s]."""

    name, unit = "no_slip", "m/s"
    component, tolerance = "xd", "slip_tolerance"

    def point_rows(self, stage):
        return stage.no_slip


class Clearance(_PointRows):
    """No ground penetration of free foot points (Eq. 20): ``y >= clearance * 4 s (1 - s)`` [m].

    ``s`` runs from 0 to 1 over the stages in which the point is in the air,
    so a swinging toe lifts off and lands at 0 and clears ``clearance`` at
    mid-swing (a scuff would trip the replay); ``clearance = 0`` is the
    paper's ``y >= 0``.
    """

    name, unit = "clearance", "m"

    def point_rows(self, stage):
        return stage.free

    def bounds(self):
        pr = self.problem
        rows, names = self._layout()
        lows = np.empty(len(rows))
        n_st = len(pr.stages)
        for i, (n, point) in enumerate(zip(rows, names, strict=True)):
            j = pr.samples.stage[n]
            first = j
            while first > 0 and point in pr.stages[first - 1].free:
                first -= 1
            last = j
            while last < n_st - 1 and point in pr.stages[last + 1].free:
                last += 1
            s = (j - first + pr.samples.p[n] / pr.samples.per_stage) / (last - first + 1)
            open_start = first == 0          # in the air before the motion starts: no lift-off here
            open_end = last == n_st - 1
            if open_start and open_end:
                shape = 1.0
            elif open_start:
                shape = 1.0 - s ** 2
            elif open_end:
                shape = 1.0 - (1.0 - s) ** 2
            else:
                shape = 4.0 * s * (1.0 - s)
            lows[i] = pr.options.clearance * shape
        return lows, np.full(len(rows), np.inf)

    def evaluate(self, ev):
        rows, val, jac = self._values(ev, "y")
        return TermValue(val, jac, rows)


class Boundary(Term):
    """Prescribed start/end positions of named points (Eq. 21) [m]."""

    name, unit = "boundary", "m"

    def _items(self):
        pr = self.problem
        n = len(pr.samples)
        items = []
        for bc in pr.scenario.boundary:
            row = 0 if bc.at == "start" else n - 1
            for axis, target in ((0, bc.x), (1, bc.y)):
                if target is not None:
                    items.append((bc.point, row, axis, target))
        return items

    def rows(self):
        return np.array([row for _, row, _, _ in self._items()], int)

    def bounds(self):
        targets = np.array([t for *_, t in self._items()], float)
        return targets, targets.copy()

    def evaluate(self, ev):
        items = self._items()
        rows = self.rows()
        val = np.empty(len(items))
        gq = np.zeros((len(items), ev.q.shape[1]))
        for i, (point, row, axis, _) in enumerate(items):
            pos, _, jac, _ = ev.point(point)
            val[i] = pos[row, axis]
            gq[i] = jac[row, axis]
        return TermValue(val, ev.chain(rows, gq), rows)


class TotalTime(Term):
    """Fixed total time: ``sum of durations = total_time`` [s] (only when the scenario fixes it)."""

    name, unit = "total_time", "s"
    dense = True

    def rows(self):
        return np.array([len(self.problem.samples) - 1])

    def bounds(self):
        t = self.problem.scenario.total_time
        return np.array([t]), np.array([t])

    def evaluate(self, ev):
        lay = self.problem.layout
        jac = np.zeros((1, lay.n))
        jac[0, lay.n_ctrl_vars:] = 1.0
        return TermValue(np.array([ev.durations.sum()]), jac, self.rows())


class Integral(Term):
    """The paper's aggregated form (Eq. 10) of a per-sample constraint term:
    ``H = sum_rows w dt max(h, 0)^2 = 0`` with ``h`` the bound violation of each row."""

    unit = "m^2 s"
    dense = True

    def __init__(self, problem: Problem, inner: Term) -> None:
        super().__init__(problem)
        self.inner = inner
        self.name = f"{inner.name}_integral"

    def rows(self):
        return np.array([len(self.problem.samples) - 1])

    def bounds(self):
        return np.zeros(1), np.zeros(1)

    def evaluate(self, ev):
        tv = self.inner.evaluate(ev)
        lo, hi = self.inner.bounds()
        over = np.maximum(tv.value - hi, 0.0)
        under = np.maximum(lo - tv.value, 0.0)
        w = self.problem.samples.weight[tv.rows] * ev.dt[tv.rows]
        h = w @ (over ** 2 + under ** 2)
        jac = (2 * w * (over - under)) @ tv.jac
        stage = self.problem.samples.stage[tv.rows]
        sq = self.problem.samples.weight[tv.rows] * (over ** 2 + under ** 2) / self.problem.samples.per_stage
        jac[self.problem.layout.n_ctrl_vars:] += np.bincount(stage, sq, minlength=self.problem.layout.n_stages)
        return TermValue(np.array([h]), jac[None, :], self.rows())


class PostureCost(Term):
    """Distance from a reference motion ``sum_j sum_p w_p ||q(t_jp) - q_ref_jp||^2 dt_j`` [rad^2 s].

    The reference is given per sample (stage, p), so it moves with the stages.
    """

    name, unit, kind = "posture", "rad^2 s", "cost"

    def evaluate(self, ev: Evaluation) -> TermValue:
        pr = self.problem
        rows = np.arange(len(pr.samples))
        w = pr.samples.weight * ev.dt
        diff = ev.q - pr.reference
        sq = (diff ** 2).sum(axis=1)
        jac = ev.chain(rows, 2.0 * diff * w[:, None]).sum(axis=0)
        jac[pr.layout.n_ctrl_vars:] += np.bincount(pr.samples.stage, pr.samples.weight * sq,
                                                   minlength=pr.layout.n_stages) / pr.samples.per_stage
        return TermValue(np.array([w @ sq]), jac[None, :])

    def gauss_newton(self, ev: Evaluation) -> np.ndarray:
        return _coordinate_gauss_newton(ev, ev.basis.N, ev.dq)


def _coordinate_gauss_newton(ev: Evaluation, basis: np.ndarray, dcurve: np.ndarray) -> np.ndarray:
    """``sum_n 2 w_n dt_n J_n^T J_n`` for residuals ``r_n = curve(t_n)`` (13 per sample).

    ``J_n = [basis_n (x) I_13, d curve_n / d durations]``; exact for quadratic terms at fixed durations.
    """
    pr = ev.problem
    lay = pr.layout
    c = 2.0 * pr.samples.weight * ev.dt
    nc, k = lay.n_ctrl, lay.n_coord
    H = np.zeros((lay.n, lay.n))
    H[:lay.n_ctrl_vars, :lay.n_ctrl_vars] = np.kron((basis * c[:, None]).T @ basis, np.eye(k))
    cross = np.einsum("n,ni,nkd->ikd", c, basis, dcurve).reshape(nc * k, -1)
    H[:lay.n_ctrl_vars, lay.n_ctrl_vars:] = cross
    H[lay.n_ctrl_vars:, :lay.n_ctrl_vars] = cross.T
    H[lay.n_ctrl_vars:, lay.n_ctrl_vars:] = np.einsum("n,nkd,nke->de", c, dcurve, dcurve)
    return H


#: The constraint families of a problem, in report order.
CONSTRAINT_TERMS = (ZMPSupport, NormalForce, Friction, StanceHeight, NoSlip, Clearance)


class Problem:
    """The NLP of one scenario: samples, terms, bounds, and their evaluation."""

    def __init__(self, scenario: Scenario, body: Body | None = None, options: Options | None = None,
                 reference: np.ndarray | None = None, families: tuple[str, ...] | None = None) -> None:
        self.scenario = scenario
        self.body = body or scenario.body()
        self.options = options or Options()
        self.stages = stages(scenario.pattern)
        self.layout = Layout(len(self.stages), self.options.spans_per_stage, self.body.n_coordinates)
        self.samples = Samples.build(len(self.stages), self.options.spans_per_stage,
                                     samples_per_stage(scenario.samples_per_stage, self.options.spans_per_stage))
        self.kin = Kinematics(self.body)
        #: body weight [N]
        self.weight = self.body.mass * float(np.linalg.norm(gravity_vector(scenario.slope)))
        self.zmp_model = ZMPModel(self.kin, gravity_vector(scenario.slope), scenario.loads)
        names = sorted(set(self.body.foot_points.values()) | {bc.point for bc in scenario.boundary})
        self.point_slot = {name: i for i, name in enumerate(names)}
        self.point_rows = np.array([self.kin.index[name] for name in names], int)
        feet = self.body.foot_points
        self._trailing = [self.point_slot[feet[st.trailing]] for st in self.stages]
        self._leading = [self.point_slot[feet[st.leading]] for st in self.stages]
        self.costs: list[tuple[float, Term]] = []
        if self.options.stability_weight:
            self.costs.append((self.options.stability_weight, StabilityCost(self)))
        if self.options.smoothness_weight:
            self.costs.append((self.options.smoothness_weight, SmoothnessCost(self)))
        if self.options.com_acceleration_weight:
            self.costs.append((self.options.com_acceleration_weight, ComAccelerationCost(self)))
        self.reference = reference
        if self.options.posture_weight and reference is not None:
            self.costs.append((self.options.posture_weight, PostureCost(self)))
        sampled = [cls(self) for cls in CONSTRAINT_TERMS if families is None or cls.name in families]
        if self.options.constraint_form == "integral":
            sampled = [Integral(self, t) for t in sampled]
        self.constraints: list[Term] = sampled + [Boundary(self)]
        if scenario.total_time is not None:
            self.constraints.append(TotalTime(self))
        self._cache: Evaluation | None = None
        self._bounds_cache: dict = {}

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
        """Gauss-Newton (PSD) approximation of the weighted cost's Hessian, shape (n, n)."""
        ev = self.evaluate(x)
        H = np.zeros((self.layout.n, self.layout.n))
        for weight, term in self.costs:
            H += weight * term.gauss_newton(ev)
        return H

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on x: joint limits on control points (B-spline convex hull), stage durations."""
        lay = self.layout
        lo = np.tile(self.body.lower, lay.n_ctrl)
        hi = np.tile(self.body.upper, lay.n_ctrl)
        b = self.scenario.duration_bounds
        dlo = np.array([b[st.support][0] for st in self.stages])
        dhi = np.array([b[st.support][1] for st in self.stages])
        return np.concatenate([lo, dlo]), np.concatenate([hi, dhi])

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
        bad_rows = ~np.isfinite(tv.value) | ~np.all(np.isfinite(tv.jac), axis=1)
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

    def _bounds_of(self, term: Term):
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
