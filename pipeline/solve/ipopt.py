"""The IPOPT backend (cyipopt): sparse Jacobians, a damped Gauss-Newton Hessian, acceptable-stop options.

``pipeline.solve.solver.solve`` calls ``run_ipopt`` with the scaled problem and its tracker
(best point, progress log, stall rule).  IPOPT is given the true sparsity:
the constraint Jacobian's from ``_structure`` (each term's ``structure``: a
row touches its samples' 4 control points, in the coordinates it can depend
on, ``Constraint.depends``, and a few end times), the cost
Hessian's from ``Layout.hessian`` (one block per knot span).  A trial point
whose stages would not last (``DegenerateStages``) is an evaluation error,
after which IPOPT shortens its step.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy import sparse

from pipeline.formulation import DegenerateStages, Problem


class BackendUnavailable(RuntimeError):
    """The chosen optimizer is not installed."""


#: Levenberg-Marquardt damping added to the Gauss-Newton cost Hessian, relative to its largest diagonal entry, on the
#: control points and stage durations (``HessianPattern.metric``), adapted during an IPOPT solve (``_Damping``): it
#: starts at and never goes below the floor, grows tenfold (up to the cap) when the line search cuts a step below
#: ``DAMPING_CUT`` and falls tenfold after ``DAMPING_GOOD`` full steps in a row.  The Hessian lacks the constraints'
#: curvature: undamped, IPOPT took wandering steps; a fixed 1e-5 (the largest diagonal, of the acceleration terms, is
#: ~1e5 times the median) damped most directions so much that push-500 crawled to an "acceptable" stop whose cost
#: depended on the rounding (0.86-0.93 over 6 starts); a fixed 1e-7 did not converge on push-500, a fixed 1e-6 not on
#: push-550 or a 75 kg push-500.  Adapted, all of them and the five built-ins converge directly.
HESSIAN_DAMPING = (1e-6, 1e-4)
DAMPING_CUT = 0.1
DAMPING_GOOD = 3


def _structure(problem: Problem) -> tuple[np.ndarray, np.ndarray, list]:
    """Sparsity of the constraint Jacobian: the columns each row of each term may touch (``Constraint.structure``)."""
    rows, cols, blocks, offset = [], [], [], 0
    for term in problem.constraints:
        per_row = term.structure()
        for r, c in enumerate(per_row):
            rows.append(np.full(len(c), offset + r))
            cols.append(np.asarray(c, int))
        blocks.append((term, offset, len(per_row)))
        offset += len(per_row)
    return np.concatenate(rows), np.concatenate(cols), blocks


def _term_pattern(rows: np.ndarray, cols: np.ndarray, offset: int, count: int) -> tuple:
    """One term's part of ``_structure`` as CSR ``(indptr, indices)`` (its rows from 0)."""
    mine = (rows >= offset) & (rows < offset + count)
    indptr = np.concatenate([[0], np.cumsum(np.bincount(rows[mine] - offset, minlength=count))])
    return indptr, cols[mine]


def _values_on(jac: sparse.csr_array, pattern: tuple) -> np.ndarray:
    """A term's Jacobian values at its declared pattern, in its order.  A Jacobian built on exactly that
    pattern (every ``Evaluation.chain``) gives its data as it is; one whose pattern differs (a sum of two
    CSR arrays drops entries that came out 0.0) is read entry by entry (zeros where it has none)."""
    indptr, indices = pattern
    if np.array_equal(jac.indptr, indptr) and np.array_equal(jac.indices, indices):
        return jac.data
    r = np.repeat(np.arange(len(indptr) - 1), np.diff(indptr))
    return np.asarray(jac[r, indices]).ravel()


def _evaluation_error(fn):
    """An IPOPT callback in which a degenerate trial point is an evaluation error (IPOPT cuts the step)."""
    import cyipopt

    @functools.wraps(fn)
    def wrapped(*args):
        try:
            return fn(*args)
        except DegenerateStages as exc:
            raise cyipopt.CyIpoptEvaluationError(str(exc)) from None
    return wrapped


class _Damping:
    """The adapted Hessian damping of one IPOPT solve (see ``HESSIAN_DAMPING``)."""

    def __init__(self) -> None:
        self.floor, self.cap = HESSIAN_DAMPING
        self.value, self.full_steps = self.floor, 0

    def update(self, alpha_primal: float) -> None:
        """After an iteration whose primal step length was ``alpha_primal`` (1 = the full step)."""
        if alpha_primal < DAMPING_CUT:
            self.value, self.full_steps = min(10.0 * self.value, self.cap), 0
        elif alpha_primal >= 1.0 - 1e-9:
            self.full_steps += 1
            if self.full_steps >= DAMPING_GOOD:
                self.value, self.full_steps = max(0.1 * self.value, self.floor), 0
        else:
            self.full_steps = 0


#: IPOPT's "acceptable" termination, and the strict one of ``solve(strict=True)``.  The kinematic phase
#: stopped at the loose level ended where its path happened to be, and the full phase started there reached
#: one of two local optima of push-500 depending on the rounding (costs 0.842 and 0.883 over 7 starts);
#: stopped at the strict level, all starts reach the same point (spread 1e-9).  Without any acceptable
#: stop the same held, but a hopeless template ran to the iteration limit (push-5000: 500 iterations).
ACCEPTABLE = {"acceptable_tol": 5e-2, "acceptable_iter": 5, "acceptable_constr_viol_tol": 5e-3,
              "acceptable_obj_change_tol": 1e-3}
ACCEPTABLE_STRICT = {**ACCEPTABLE, "acceptable_tol": 1e-4, "acceptable_obj_change_tol": 1e-6}


#: IPOPT's gradient-based scaling divides each row (and the objective) whose largest gradient at the start
#: exceeds ``nlp_scaling_max_gradient`` down to it.  The rows are already scaled per family (``Constraint.scale``:
#: one scaled unit about equally hard in every family) and the objective by its start value, so the full phase
#: rescales only outliers (1000): IPOPT's default, 100, rescales nearly every row by factors that depend on how
#: the variables are laid out, and sends pickup-250's full phase to a costlier local optimum; with no scaling at
#: all the kinematic phase stalls, so it keeps IPOPT's 100 (measured: docs/decisions.md#solver).
FULL_MAX_GRADIENT, KINEMATIC_MAX_GRADIENT = 1000.0, 100.0


#: IPOPT's adaptive barrier strategy falls back to a monotone mode when the KKT error has not fallen for a few
#: iterations, with the barrier parameter fixed at this factor times the average complementarity (IPOPT's default
#: 0.8).  A full phase starts where the kinematic phase ended, with the ZMP rows violated and large slacks
#: (complementarity about 2), and a factor this low lets the barrier fall instead of holding it there for dozens of
#: iterations, which also brings a far-off start such as pickup-250's without its strength limit to one optimum
#: whatever its rounding (measured: docs/decisions.md#solver).
MONOTONE_MU_FACTOR = 0.03


def run_ipopt(nlp, x0, lo, hi, max_iterations, tolerance, tracker, strict: bool = False,
              scaling_max_gradient: float = FULL_MAX_GRADIENT):
    """Solve the scaled NLP ``nlp`` (``pipeline.solve.solver._Scaled``) with IPOPT; the backend contract of
    ``solver.solve``."""
    try:
        import cyipopt
    except ImportError:
        raise BackendUnavailable("the ipopt backend needs cyipopt: pip install cyipopt-wheels "
                                 "(or choose --backend scipy-slsqp)") from None

    problem = nlp.problem
    rows, cols, blocks = _structure(problem)
    patterns = [_term_pattern(rows, cols, offset, count) for _, offset, count in blocks]
    cl, cu, scale = [], [], []
    for term, _, _ in blocks:
        tlo, thi = term.bounds()
        s = term.scale
        cl.append(tlo / s)
        cu.append(thi / s)
        scale.append(np.full(len(tlo), s))
    cl, cu, scale = (np.concatenate(a) for a in (cl, cu, scale))
    count = [0]
    hess = problem.layout.hessian
    damping = _Damping()

    class _NLP:
        @_evaluation_error
        @tracker.guard
        def objective(self, x):
            return nlp.f(x)[0]

        @_evaluation_error
        @tracker.guard
        def gradient(self, x):
            return nlp.f(x)[1]

        @_evaluation_error
        @tracker.guard
        def constraints(self, x):
            return np.concatenate([tv.value for _, tv, _, _ in problem.constraint_values(x)]) / scale

        @_evaluation_error
        @tracker.guard
        def jacobian(self, x):
            values = [_values_on(tv.jac, pattern) for (_, tv, _, _), pattern in
                      zip(problem.constraint_values(x), patterns, strict=True)]
            return np.concatenate(values) / scale[rows]

        def jacobianstructure(self):
            return rows, cols

        def hessianstructure(self):
            return hess.rows, hess.cols

        def hessian(self, x, lagrange, obj_factor):
            H = nlp.f_scale * problem.cost_hessian(x)
            H[hess.metric_at] += damping.value * np.abs(H[hess.diagonal]).max() * hess.metric
            return obj_factor * H

        def intermediate(self, alg_mod, iter_count, obj_value, inf_pr, inf_du, mu, d_norm,
                         regularization_size, alpha_du, alpha_pr, ls_trials):
            count[0] = iter_count
            if iter_count > 0:
                damping.update(alpha_pr)
            if problem.last_x is not None and iter_count > 0:
                tracker.visit(problem.last_x, iter_count)
            return not tracker.stop

    big = 1e19
    solver = cyipopt.Problem(n=len(x0), m=len(cl), problem_obj=_NLP(),
                             lb=np.where(np.isfinite(lo), lo, -big), ub=np.where(np.isfinite(hi), hi, big),
                             cl=np.where(np.isfinite(cl), cl, -big), cu=np.where(np.isfinite(cu), cu, big))
    options = {"hessian_approximation": "exact", "print_level": 0, "max_iter": int(max_iterations),
               "tol": float(tolerance), "constr_viol_tol": 5e-3, "mu_strategy": "adaptive",
               "bound_relax_factor": 0.0, "nlp_scaling_max_gradient": float(scaling_max_gradient), "sb": "yes",
               "adaptive_mu_monotone_init_factor": MONOTONE_MU_FACTOR}
    options.update(ACCEPTABLE_STRICT if strict else ACCEPTABLE)
    for key, value in options.items():
        solver.add_option(key, value)
    x, info = solver.solve(np.asarray(x0, float))
    status = info["status"]
    tracker.visit(x, count[0])
    ok = status in (0, 1)
    # user requested stop: SIGINT unless the tracker stopped it for a reason of its own
    if status == 5 and tracker.stalled is None and tracker.numerical is None and not tracker.timed_out:
        tracker.interrupted = True
    return x, ok, count[0], info["status_msg"].decode() if isinstance(info["status_msg"], bytes) \
        else str(info["status_msg"]), status == -1
