"""Shared problem builders of the tests: a small problem on which every term is non-trivial, and a
derivative case per registered term (used by test_derivatives, test_formulation and test_registry)."""

from __future__ import annotations

import functools

import numpy as np


@functools.lru_cache(maxsize=1)
def passive_toes_model() -> str:
    """A model file: human15 with passive MTP joints (PredSim's spring-damper, 25 N m/rad and 2 N m s/rad, no
    actuator), the body on which the passive joint's terms apply."""
    import tempfile
    from pathlib import Path

    import yaml

    from pipeline.model.body import TOE_COORDINATES, model_path
    from pipeline.schema import read_yaml

    doc = read_yaml(model_path("human15"))
    doc["name"] = "human15-passive"
    for c in doc["coordinates"]:
        if c["name"] in TOE_COORDINATES:
            c.pop("strength")
            c["passive"] = {"stiffness": 25.0, "damping": 2.0}
    path = Path(tempfile.mkdtemp(prefix="gaitzmp-tests-")) / "human15-passive.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return str(path)


@functools.lru_cache(maxsize=4)
def small_problem(form: str = "per-sample", standing: bool = False, body: str = "human13"):
    """A 7-stage problem with a load, a carried object, a handle (held at the elbows: both kinds of its rows)
    and a slope, so that every term is non-trivial; its
    pattern ends in the mirror of its first stage, so its ends are steady and mirrored (``TaskStates``).
    ``standing``: the pattern starts and ends on standing stages (``LST ... RST``), so its ends are at rest
    and the ZMP support rows at those changes are inequalities.  ``body``: the body model (``human15``: toes, its
    single supports rolling over the feet, its passive MTP joints).

    Its 2.6 s keep random points near the initial guess away from a vanishing normal reaction, where the
    ZMP's division by it makes central differences (not the derivatives) inaccurate; the derivative cases
    draw again where one comes within ``MIN_NORMAL`` of it (a negative one, the ground pulling, is far
    from 0 and as good).
    """
    from pipeline.formulation import Options
    from pipeline.predict.steps import build_problem
    from pipeline.scenario.reader import parse_scenario

    doc = {"name": "small", "body": {"model": body}, "ground": {"slope": 0.1},
           "loads": [{"point": "shoulder", "force": [-80.0, 10.0], "moment": 3.0},
                     {"name": "bag", "points": ["r_hand", "l_hand"], "mass": 6.0, "clear_of_trunk": 0.2},
                     {"points": ["r_elbow", "l_elbow"], "force": [-20.0, 4.0], "handle": 1.0}],
           "stepping": {"pattern": STANDING if standing else WALKING if body == "human13" else TOES_WALKING,
                        "total_time": 2.6 if standing or body == "human13" else 1.3},
           "boundary": [{"point": "l_toe", "at": "start", "x": 0.0},
                        {"point": "r_hand", "at": "end", "x": 1.0, "y": 0.8}],
           "samples_per_stage": 4,
           "formulation": {"spans_per_stage": 2, "constraint_form": form, "effort_weight": 0.1,
                           "strength_limit": 2.0}}
    problem, x0, _ = build_problem(parse_scenario(doc, "inline"))
    assert isinstance(problem.options, Options)
    return problem, x0


#: The derivative cases' random points keep the normal reaction above this fraction of the body weight at every
#: sample: near 0 the ZMP's division by it makes central differences inaccurate, not the derivatives (the
#: standing problem's stability term with the template's push-off at 0.5 rad drew a point at 14.9 N, 2 % of the
#: weight: relative error 3.4e-4, 3.1e-5, 3.4e-6, 3.1e-7 and 3.3e-8 at steps 1e-5 to 1e-7, the h^2 of a correct
#: derivative; the sign-flip controls in test_derivatives fail either way).
MIN_NORMAL = 0.1
#: Draws tried before a case fails (the first passes in every case but the standing problem's).
MAX_DRAWS = 50

#: The small problem's pattern, and on another body (with toes: each single support two stages) one step, so
#: that its derivative cases cost no more than the rigid body's: a double support on the forefoot, a single
#: support's flat and heel-off parts, a double support; mirrored ends.
WALKING = ["LDS", "LSS", "RDS", "RSS", "LDS", "LSS", "RDS"]
TOES_WALKING = ["LDS", "LSS", "RDS"]

#: The standing problem's pattern: off a standing stage, three steps, onto one.
STANDING = ["LST", "LSS", "RDS", "RSS", "LDS", "LSS", "RST"]


def formulation_case(term_name: str, form: str = "per-sample", standing: bool = False, body: str = "human13"):
    def build(rng, _body, kin):
        problem, x0 = small_problem(form, standing, body)
        lay = problem.layout
        for _ in range(MAX_DRAWS):      # a point whose normal reaction keeps away from 0 (see ``small_problem``)
            problem._cache = None
            x = x0 + rng.normal(0.0, 0.01, x0.shape)
            ctrl, _ = lay.split(x)
            x = lay.join(ctrl, lay.split(x0)[1] * rng.uniform(0.9, 1.1, lay.n_stages))
            if np.abs(problem.evaluate(x).zmp.normal).min() > MIN_NORMAL * problem.weight:
                break
        else:
            raise AssertionError(f"{term_name}: no random point of {MAX_DRAWS} keeps |normal reaction| above "
                                 f"{MIN_NORMAL} body weights")
        problem._cache = None
        terms = {t.name: t for _, t in problem.costs} | {t.name: t for t in problem.constraints}
        if term_name == "cost":
            return (lambda z: np.array([problem.cost(z)[0]]), lambda z: problem.cost(z)[1][None, :], x)
        term = terms[term_name]

        def fun(z):
            return term.evaluate(problem.evaluate(z)).value

        def jac(z):
            return term.evaluate(problem.evaluate(z)).jac

        return fun, jac, x
    return build


def formulation_cases() -> dict:
    """A derivative case per registered term (pipeline.formulation.REGISTRY), its integral form, the term on
    the standing problem (``small_problem(standing=True)``), on the body with toes (``small_problem(body=
    "human15")``: the terms of toes and rolling feet apply only there), and the cost."""
    from pipeline.formulation import terms

    toes_only = {"passive_torque", "single_support_durations"}
    every = terms("cost") + terms("constraint")
    cases = {f"formulation.{cls.name}": formulation_case(cls.name) for cls in every if cls.name not in toes_only}
    cases |= {f"formulation.toes.{cls.name}": formulation_case(cls.name, body="human15") for cls in every
              if cls.name != "passive_torque"}
    cases["formulation.toes.passive_torque"] = formulation_case("passive_torque", body=passive_toes_model())
    cases |= {f"formulation.{cls.name}_integral": formulation_case(f"{cls.name}_integral", "integral")
              for cls in terms("constraint") if cls.sampled and cls.name not in toes_only}
    cases |= {f"formulation.standing.{cls.name}": formulation_case(cls.name, standing=True)
              for cls in every if cls.name not in toes_only}
    return cases | {"formulation.cost": formulation_case("cost")}
