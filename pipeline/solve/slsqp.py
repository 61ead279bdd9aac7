"""The SLSQP backends: SciPy's ``minimize(method="SLSQP")`` and NLopt's ``LD_SLSQP``, on the scaled NLP of
``pipeline.solve.solver`` (each returns ``(x, ok, iterations, message, iteration_limit)``).  NLopt counts
objective evaluations, not iterations: for ``nlopt-slsqp`` ``max_iterations`` caps the evaluations and the
count returned is theirs."""

from __future__ import annotations

import numpy as np


def run_scipy(nlp, x0, lo, hi, max_iterations, tolerance, tracker):
    from scipy.optimize import Bounds, minimize  # lazy: scipy.optimize takes 0.2 s to import, IPOPT runs without it

    count = [0]

    def callback(xk):
        count[0] += 1
        tracker.visit(xk, count[0])
        if tracker.stop:
            raise StopIteration

    cons = [{"type": "eq", "fun": lambda x: nlp.eq(x)[0], "jac": lambda x: nlp.eq(x)[1]},
            {"type": "ineq", "fun": lambda x: nlp.ineq(x)[0], "jac": lambda x: nlp.ineq(x)[1]}]
    lo_b = np.where(np.isfinite(lo), lo, -np.inf)
    hi_b = np.where(np.isfinite(hi), hi, np.inf)
    res = minimize(nlp.f, x0, jac=True, method="SLSQP", bounds=Bounds(lo_b, hi_b), constraints=cons,
                   callback=callback, options={"maxiter": max_iterations, "ftol": tolerance})
    limit = res.status == 9
    return res.x, bool(res.success), int(res.nit), str(res.message), limit


def run_nlopt(nlp, x0, lo, hi, max_iterations, tolerance, tracker):
    import nlopt  # lazy: only this backend needs it

    n = len(x0)
    opt = nlopt.opt(nlopt.LD_SLSQP, n)
    count = [0]

    def objective(x, grad):
        f, g = nlp.f(x)
        if grad.size:
            grad[:] = g
        count[0] += 1
        if count[0] % 5 == 0:
            tracker.visit(x, count[0])
        if tracker.stop:
            opt.force_stop()
        return float(f)

    def eq(result, x, grad):
        v, j = nlp.eq(x)
        result[:] = v
        if grad.size:
            grad[:] = j

    def ineq(result, x, grad):              # nlopt wants c(x) <= 0
        v, j = nlp.ineq(x)
        result[:] = -v
        if grad.size:
            grad[:] = -j

    m_eq = len(nlp.eq(x0)[0])
    m_in = len(nlp.ineq(x0)[0])
    opt.set_min_objective(objective)
    if m_eq:
        opt.add_equality_mconstraint(eq, np.full(m_eq, 1e-3))
    if m_in:
        opt.add_inequality_mconstraint(ineq, np.full(m_in, 1e-3))
    opt.set_lower_bounds(np.where(np.isfinite(lo), lo, -1e20))
    opt.set_upper_bounds(np.where(np.isfinite(hi), hi, 1e20))
    opt.set_maxeval(max_iterations)
    opt.set_ftol_rel(tolerance)
    try:
        x = opt.optimize(x0)
        code = opt.last_optimize_result()
    except nlopt.RoundoffLimited:
        x, code = tracker.best_x, nlopt.ROUNDOFF_LIMITED
    except nlopt.ForcedStop:
        x, code = tracker.best_x, nlopt.FORCED_STOP
    except (RuntimeError, ValueError) as exc:
        return tracker.best_x, False, count[0], f"nlopt: {exc}", False
    ok = code > 0 and code != nlopt.MAXEVAL_REACHED
    return x, ok, count[0], f"nlopt result code {code}", code == nlopt.MAXEVAL_REACHED
