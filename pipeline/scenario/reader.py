"""Scenarios: a YAML file naming the body, ground, applied loads, stepping pattern and targets.

Schema (every key but ``name``, ``stepping.pattern`` and ``boundary`` is
optional; defaults in brackets)::

    name: push-250
    body: {model: human13, mass: 80.0, height: 1.75}       # [model defaults]
    ground: {slope: 0.0, friction: 1.0}                     # rad, Coulomb [0, 1]
    loads:                                                  # [none]
      - {point: shoulder, force: [-250.0, 0.0], moment: 0.0}   # N, N m, ground frame
      - {name: box, points: [r_hand, l_hand], mass: 25.5}    # a carried object [kg], see below
    stepping:
      pattern: [LDS, LSS, RDS, RSS, LDS, LSS, RDS, RSS, LDS]
      duration_bounds: {DS: [0.05, 0.4], SS: [0.3, 0.9], ST: [0.3, 1.5]}   # s; ST: standing stages
      total_time: 2.6                                       # s, or null = free
      roll: true                    # [true] a body with toes rolls over its feet (heel-off); false: flat-footed
    boundary:
      - {point: l_toe, at: start, x: 0.0}
      - {point: l_toe, at: end, x: 2.0}                     # x, y or both [m]
    boundary_states: {start: steady, end: steady}           # free, rest or the pair steady [see below]
    samples_per_stage: 10                                   # [10]
    optimizer: {backend: ipopt, max_iterations: 500, tolerance: 1.0e-6}
    formulation: {spans_per_stage: 3, posture_weight: 0.1}  # see pipeline.formulation.Options
    validation: {cop_zmp_rms_m: 0.02}                       # thresholds of gaitzmp validate

``boundary_states`` says what the task is at each end: ``free`` (the paper's:
only the ``boundary`` points are fixed), ``rest`` (zero velocity and acceleration: stand, then
walk; walk, then stand) or, as a pair, ``steady`` (a periodic gait: the end
state is the start state advanced by the stride; the mirrored one, left and
right swapped, when the pattern ends in the mirror of its first stage). Absent,
it is ``rest`` at an end on a standing stage (``LST``/``RST``) and ``free`` at
the other, else ``steady`` where the pattern allows it (its last stage is its
first or that stage's mirror) and ``free`` where it does not.

The loads (``loads``: forces, at a point, shared by points or at a handle,
and carried objects) are read by ``pipeline.scenario.loads``.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from pipeline.errors import InputError
from pipeline.formulation.catalog import formulation_keys
from pipeline.formulation.options import CONSTRAINT_FORMS
from pipeline.model.body import HEIGHT_RANGE_M, MASS_RANGE_KG, Body, load_body, model_path
from pipeline.model.stepping import MIRROR_STAGE, mirror_name, periodic, steady_mirrors
from pipeline.scenario.data import BoundaryCondition, Scenario
from pipeline.scenario.loads import check_handle_targets, parse_loads
from pipeline.schema import Reader, check_name, read_yaml
from pipeline.solve.backends import BACKENDS

#: Stage types of the stepping pattern (docs/method.md#stages; ``LST``/``RST`` stand on both flat feet,
#: ``pipeline.model.stepping``) and the ones that may follow each, in the order a walk lifts and lands its feet
#: (a swing foot lands ahead; standing, the rear foot lifts first).
STAGE_TYPES = ("LDS", "LSS", "RDS", "RSS", "LST", "RST")
NEXT_STAGE = {"LDS": ("LSS", "LST"), "LSS": ("RDS", "RST"), "RDS": ("RSS", "RST"), "RSS": ("LDS", "LST"),
              "LST": ("LSS",), "RST": ("RSS",)}
STANDING_STAGES = ("LST", "RST")
#: The stages on both feet: a pattern needs one (a single-support stage alone never sets its swing foot down).
DOUBLE_SUPPORT = ("LDS", "RDS", "LST", "RST")
#: Support kinds (``Stage.support``) and their default duration bounds [s].  A standing stage lasts at least
#: 0.3 s: a person starting to walk from standing first shifts the centre of pressure back and toward the swing
#: foot for about 0.3-0.6 s (the anticipatory postural adjustments of gait initiation; Crenna & Frigo 1991,
#: J Physiol 437:635; Halliday et al. 1998, Gait Posture 8:8).  Measured: with 0.1 s the optimum took the
#: minimum, and walks and a push from standing started so abruptly that their replays left the ZMP by 16-51 cm
#: in the first 30 ms (cop_zmp_max_m failed); with 0.3 s they validate.
DURATION_DEFAULTS = {"DS": (0.05, 0.4), "SS": (0.3, 0.9), "ST": (0.3, 1.5)}
#: The shortest stage duration a scenario may allow [s]: 1 ms, far below any real support phase (a fast walk's
#: double support lasts about 0.05 s) and well above the splines' own floor (``MIN_DURATION_S`` of
#: ``pipeline.formulation.evaluation``); a bound of 1e-9 s is a typo, not a gait.
MIN_STAGE_DURATION_S = 1e-3
#: The most samples per stage a scenario may ask for (and the between-samples refinement may use).
MAX_SAMPLES_PER_STAGE = 100
#: Task states at the ends of a motion (``boundary_states``).
BOUNDARY_STATES = ("free", "rest", "steady")
#: Checks of ``gaitzmp validate`` and their default thresholds (models/validation.yaml, data shared with
#: validate/compare.py); a scenario's ``validation`` section overrides them.
VALIDATION_THRESHOLDS = dict(read_yaml(Path(str(resources.files("models").joinpath("validation.yaml")))))
MAX_SLOPE_RAD = 1.2
def builtin_names() -> list[str]:
    """Names of the built-in scenarios (``models/scenarios/*.yaml``)."""
    folder = resources.files("models").joinpath("scenarios")
    if not folder.is_dir():
        return []
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


def example_paths() -> list[Path]:
    """The example scenarios shipped beside the built-ins (``models/examples/*.yaml``), run by their path."""
    folder = resources.files("models").joinpath("examples")
    if not folder.is_dir():
        return []
    return sorted(Path(str(p)) for p in folder.iterdir() if p.name.endswith(".yaml"))


def scenario_path(name_or_path: str) -> Path:
    """A built-in scenario name or a path to a YAML file."""
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or (candidate.exists() and not candidate.is_dir()):
        return candidate                             # a file, a pipe (<(...)) or /dev/stdin
    if name_or_path in builtin_names():            # a built-in's name, even beside a directory of that name
        return Path(str(resources.files("models").joinpath("scenarios", f"{name_or_path}.yaml")))
    if candidate.is_dir():
        raise InputError(name_or_path, "", "is a directory; expected a scenario YAML file or a built-in "
                         "scenario: " + ", ".join(builtin_names()))
    raise InputError(name_or_path, "", "no such scenario file or built-in scenario; built-in: "
                     + ", ".join(builtin_names()))


def load_scenario(name_or_path: str, body: str | None = None) -> Scenario:
    """Read and validate a scenario; every problem is one InputError line.  ``body``: a body model (name or YAML
    file) in place of the scenario's ``body.model`` (its mass and height kept), checked as if the file said it."""
    path = scenario_path(name_or_path)
    doc = read_yaml(path)
    if body is not None and isinstance(doc, dict):
        given = doc.get("body") or {}
        doc = {**doc, "body": {**(given if isinstance(given, dict) else {}), "model": body}}
    return parse_scenario(doc, str(path))


def parse_scenario(doc: object, source: str) -> Scenario:
    """Validate a parsed scenario document and resolve its defaults."""
    r = Reader(source)
    top = r.mapping(doc, "", {"name", "body", "ground", "loads", "stepping", "boundary", "boundary_states",
                              "samples_per_stage", "optimizer", "formulation", "validation"},
                    {"name", "stepping", "boundary"})
    name = check_name(r, top["name"], "name")
    body_doc = r.mapping(top.get("body", {}), "body", {"model", "mass", "height"})
    model = r.string(body_doc.get("model", "human13"), "body.model")
    if not model_path(model).exists():
        raise r.fail("body.model", f"no body model '{model}' (expected a built-in name or a YAML file)")
    mass = r.optional_number(body_doc.get("mass"), "body.mass", low=MASS_RANGE_KG[0], high=MASS_RANGE_KG[1])
    height = r.optional_number(body_doc.get("height"), "body.height",
                               low=HEIGHT_RANGE_M[0], high=HEIGHT_RANGE_M[1])
    body = load_body(model, mass, height)

    ground = r.mapping(top.get("ground", {}), "ground", {"slope", "friction"})
    slope = r.number(ground.get("slope", 0.0), "ground.slope", -MAX_SLOPE_RAD, MAX_SLOPE_RAD)
    friction = r.number(ground.get("friction", 1.0), "ground.friction", 0.0, 10.0, low_open=True)

    loads = parse_loads(r, top.get("loads", []) or [], body)
    pattern, bounds, total, roll = _parse_stepping(r, top["stepping"])
    boundary = tuple(parse_boundary(r, item, f"boundary[{i}]", body)
                     for i, item in enumerate(r.sequence(top["boundary"], "boundary", min_length=1)))
    _unique_targets(r, boundary)
    check_handle_targets(r, loads, boundary)
    states = _parse_states(r, top.get("boundary_states"), pattern)
    _check_steady_targets(r, boundary, states, pattern, explicit="boundary_states" in top)
    samples = r.integer(top.get("samples_per_stage", 10), "samples_per_stage", 2, MAX_SAMPLES_PER_STAGE)
    optimizer = parse_optimizer(r, top.get("optimizer", {}), "optimizer")
    formulation = parse_formulation(r, top.get("formulation", {}), body.coordinates)
    validation = parse_validation(r, top.get("validation", {}))
    return Scenario(name=name, source=source, body_model=model, mass=body.mass, height=body.height,
                    slope=slope, friction=friction, loads=loads, pattern=pattern, duration_bounds=bounds,
                    total_time=total, boundary=boundary, boundary_states=states, samples_per_stage=samples,
                    optimizer=optimizer, formulation=formulation, validation=validation, roll=roll)


def parse_optimizer(r: Reader, doc: object, field: str, complete: bool = False) -> dict:
    """The optimizer settings, defaults filled in (``complete``: every key given, as in a resolved scenario)."""
    keys = {"backend", "max_iterations", "tolerance"}
    opt = r.mapping(doc, field, keys, keys if complete else set())
    return {"backend": r.string(opt.get("backend", BACKENDS[0]), f"{field}.backend", list(BACKENDS)),
            "max_iterations": r.integer(opt.get("max_iterations", 500), f"{field}.max_iterations", 1),
            "tolerance": r.number(opt.get("tolerance", 1e-6), f"{field}.tolerance", 0.0, 1.0, low_open=True)}


def total_time_range(pattern, bounds) -> tuple[float, float]:
    """The shortest and longest total time [s] that the stage duration bounds ``bounds`` (support kind ``DS`` /
    ``SS`` / ``ST`` -> (min, max) [s]) allow for the stage types ``pattern``."""
    kinds = [s[1:] for s in pattern]
    return sum(bounds[k][0] for k in kinds), sum(bounds[k][1] for k in kinds)


def _parse_states(r: Reader, doc: object, pattern) -> tuple[str, str]:
    """``boundary_states`` resolved: absent = rest at an end that is a standing stage (``LST``/``RST``: a
    person stands still there), else steady where the pattern allows it, else free."""
    if doc is None:
        standing = [pattern[k] in STANDING_STAGES for k in (0, -1)]
        if any(standing):
            return tuple("rest" if s else "free" for s in standing)
        return ("steady", "steady") if periodic(pattern) else ("free", "free")
    d = r.mapping(doc, "boundary_states", {"start", "end"}, {"start", "end"})
    start, end = (r.string(d[k], f"boundary_states.{k}", list(BOUNDARY_STATES)) for k in ("start", "end"))
    return check_states(r, start, end, pattern, "boundary_states")


def check_states(r: Reader, start: str, end: str, pattern, field: str) -> tuple[str, str]:
    """``steady`` is a pair, and needs a periodic pattern."""
    if (start == "steady") != (end == "steady"):
        raise r.fail(field, f"steady is a pair (the end state is the start state advanced by the "
                     f"stride); got start {start}, end {end}")
    if start == "steady" and not periodic(pattern):
        raise r.fail(field, f"steady needs a pattern whose last stage is its first or that stage's "
                     f"mirror; got {pattern[0]} ... {pattern[-1]} (use free or rest)")
    return start, end


#: Two targets that steady ends make equal may differ by this much [m]: far below any target a person notices,
#: far above the rounding of a value written in YAML.
STEADY_TARGET_TOLERANCE_M = 1e-6


def _check_steady_targets(r: Reader, boundary, states, pattern, explicit: bool) -> None:
    """Refuse targets that steady ends cannot meet (``TaskStates``: the end posture is the start posture, mirrored
    when the pattern ends in the mirror of its first stage, advanced by one stride along x).

    Steady ends make a point's height at the end that of its (mirrored) counterpart at the start, and give every
    point the same advance: an end target and the counterpart's start target must then have equal heights, and
    all such pairs of x targets one stride.  Anything else is a task steady ends contradict (no motion meets it),
    which the optimizer could only report as infeasible after its whole kinematic phase.
    """
    if states != ("steady", "steady"):
        return
    mirrored = steady_mirrors(pattern)
    counterpart = mirror_name if mirrored else (lambda name: name)
    where = {(bc.point, bc.at, axis): (i, getattr(bc, axis)) for i, bc in enumerate(boundary)
             for axis in ("x", "y") if getattr(bc, axis) is not None}
    origin = "the default for a periodic pattern" if not explicit else "boundary_states"
    how = (f"the end posture is the start posture mirrored (the pattern ends in {pattern[-1]}, the mirror of "
           f"{pattern[0]})" if mirrored else "the end posture is the start posture")
    fix = "or boundary_states: {start: free, end: free} for a task that changes between its ends"
    stride = None
    for (point, at, axis), (i, value) in sorted(where.items(), key=lambda kv: kv[1][0]):
        if at != "end" or (counterpart(point), "start", axis) not in where:
            continue
        j, start_value = where[(counterpart(point), "start", axis)]
        ends = f"with steady ends ({origin}) {how}"
        if axis == "y" and abs(value - start_value) > STEADY_TARGET_TOLERANCE_M:
            raise r.fail(f"boundary[{i}].y", f"{point} at y {value:g} m at the end, but boundary[{j}] puts "
                         f"{counterpart(point)} at y {start_value:g} m at the start, and {ends}; expected the same "
                         f"height, {fix}")
        if axis == "x":
            advance = value - start_value
            if stride is None:
                stride = (advance, i, j)
            elif abs(advance - stride[0]) > STEADY_TARGET_TOLERANCE_M:
                raise r.fail(f"boundary[{i}].x", f"{point} advances {advance:g} m from boundary[{j}] to "
                             f"boundary[{i}], but boundary[{stride[2]}] to boundary[{stride[1]}] advance "
                             f"{stride[0]:g} m, and {ends}, advanced by one stride; expected one advance, {fix}")


def parse_validation(r: Reader, doc: object, field: str = "validation") -> dict:
    d = r.mapping(doc, field, set(VALIDATION_THRESHOLDS))
    out = {}
    for key, value in d.items():
        f = f"{field}.{key}"
        if isinstance(VALIDATION_THRESHOLDS[key], bool):
            if not isinstance(value, bool):
                raise r.fail(f, f"expected true or false, got {value!r}")
            out[key] = value
        else:
            out[key] = r.number(value, f, 0.0)
    return out


def parse_formulation(r: Reader, doc: object, coordinates: tuple[str, ...], field: str = "formulation") -> dict:
    keys = formulation_keys()
    d = r.mapping(doc, field, set(keys))
    out = {}
    for key, value in d.items():
        kind, low, high = keys[key]
        f = f"{field}.{key}"
        if kind is dict:            # coordinate name -> number
            m = r.mapping(value, f, set(coordinates))
            out[key] = {name: r.number(v, f"{f}.{name}", low, high) for name, v in m.items()}
        elif kind is int:
            out[key] = r.integer(value, f, low, high)
        elif kind is str:
            out[key] = r.string(value, f, list(CONSTRAINT_FORMS))
        else:
            out[key] = r.number(value, f, low, high)
    return out


def _parse_stepping(r: Reader, doc: object):
    d = r.mapping(doc, "stepping", {"pattern", "duration_bounds", "total_time", "roll"}, {"pattern"})
    pattern = parse_pattern(r, d["pattern"], "stepping.pattern")
    bounds = parse_duration_bounds(r, d.get("duration_bounds", {}), "stepping.duration_bounds")
    total = parse_total_time(r, d.get("total_time"), "stepping.total_time", pattern, bounds)
    return pattern, bounds, total, r.boolean(d.get("roll", True), "stepping.roll")


def parse_pattern(r: Reader, value: object, field: str) -> tuple[str, ...]:
    """A stepping pattern: stage types in the order a walk lifts and lands its feet."""
    items = r.sequence(value, field, min_length=1)
    pattern = tuple(r.string(s, f"{field}[{i}]", list(STAGE_TYPES)) for i, s in enumerate(items))
    if len(pattern) == 1 and pattern[0] not in DOUBLE_SUPPORT:
        raise r.fail(field, f"a pattern of one single-support stage ({pattern[0]}) gives its swing "
                     f"foot no place on the ground; expected a stage on both feet ({', '.join(DOUBLE_SUPPORT)}) "
                     f"in the pattern, e.g. [{pattern[0][0]}DS, {pattern[0]}, {MIRROR_STAGE[pattern[0]][0]}DS]")
    for i in range(1, len(pattern)):
        if pattern[i] not in NEXT_STAGE[pattern[i - 1]]:
            raise r.fail(f"{field}[{i}]", f"after {pattern[i - 1]} expected "
                         f"{' or '.join(NEXT_STAGE[pattern[i - 1]])} (the order in which a walk lifts and lands "
                         f"its feet), got {pattern[i]}")
    return pattern


def parse_duration_bounds(r: Reader, doc: object, field: str) -> dict:
    """Stage duration bounds per support kind [s], the defaults filled in."""
    bd = r.mapping(doc, field, set(DURATION_DEFAULTS))
    bounds = {}
    for kind, default in DURATION_DEFAULTS.items():
        f = f"{field}.{kind}"
        pair = r.sequence(bd.get(kind, list(default)), f, length=2)
        lo, hi = (r.number(pair[k], f"{f}[{k}]", 0.0, 10.0, low_open=True) for k in (0, 1))
        for k, value in enumerate((lo, hi)):
            if value < MIN_STAGE_DURATION_S:
                raise r.fail(f"{f}[{k}]", f"expected a stage duration >= {MIN_STAGE_DURATION_S:g} s "
                             f"({1000 * MIN_STAGE_DURATION_S:g} ms), got {value:g}")
        if lo > hi:
            raise r.fail(f, f"expected min <= max, got [{lo:g}, {hi:g}]")
        bounds[kind] = (lo, hi)
    return bounds


def parse_total_time(r: Reader, value: object, field: str, pattern, bounds) -> float | None:
    """The total time [s] or None (free), within what the duration bounds allow for the pattern."""
    total = r.optional_number(value, field, low=0.0, low_open=True)
    if total is not None:
        lo, hi = total_time_range(pattern, bounds)
        if not lo <= total <= hi:
            raise r.fail(field, f"the duration bounds allow a total time in "
                         f"[{lo:g}, {hi:g}] s for this pattern, got {total:g}")
    return total


def _unique_targets(r: Reader, boundary: tuple[BoundaryCondition, ...]) -> None:
    """Each point's x and y at most once at each end: a second target is either the first again (its equality
    row twice: a rank-deficient Jacobian) or another value (no motion meets both)."""
    seen: dict = {}
    for i, bc in enumerate(boundary):
        for axis in ("x", "y"):
            if getattr(bc, axis) is None:
                continue
            key = (bc.point, bc.at, axis)
            if key in seen:
                raise r.fail(f"boundary[{i}].{axis}", f"{bc.point}'s {axis} at the {bc.at} is already prescribed by "
                             f"boundary[{seen[key]}]; expected each point's x and y at most once at each end")
            seen[key] = i


def parse_boundary(r: Reader, item: object, f: str, body: Body) -> BoundaryCondition:
    d = r.mapping(item, f, {"point", "at", "x", "y"}, {"point", "at"})
    point = r.string(d["point"], f"{f}.point", list(body.point_names))
    at = r.string(d["at"], f"{f}.at", ["start", "end"])
    x = r.optional_number(d.get("x"), f"{f}.x")
    y = r.optional_number(d.get("y"), f"{f}.y")
    if x is None and y is None:
        raise r.fail(f, "expected x, y or both")
    if y is not None:
        top = body.max_height(point)
        if not 0.0 <= y <= top:
            raise r.fail(f"{f}.y", f"expected a height in [0, {top:.2f}] m that this body's {point} can reach "
                         f"(ground at 0), got {y:g}")
    return BoundaryCondition(point=point, at=at, x=x, y=y)


def default_scenario(body_model: str = "human13", mass: float | None = None, height: float | None = None,
                     slope: float = 0.0, friction: float = 1.0) -> Scenario:
    """A scenario with only a body and ground (for ``gaitzmp model`` without a scenario)."""
    body = load_body(body_model, mass, height)
    return Scenario(name=body.name, source="defaults", body_model=body_model, mass=body.mass,
                    height=body.height, slope=slope, friction=friction)
