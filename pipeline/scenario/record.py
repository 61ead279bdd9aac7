"""The resolved scenario as ``result.json`` records it (``pipeline.scenario.record.to_dict``), read back.

``validate``, ``report``, ``export`` and ``render`` read a run directory's scenario from there; it is checked
like a scenario file (the same parsers and ranges), every problem one InputError line naming
``scenario.<field>``.
"""

from __future__ import annotations

from dataclasses import asdict

from pipeline.model.body import HEIGHT_RANGE_M, MASS_RANGE_KG, Body, load_body, model_path
from pipeline.model.zmp import AppliedLoad
from pipeline.scenario.data import Scenario
from pipeline.scenario.loads import HANDLE_HEIGHT_RANGE_M, MAX_CLEAR_OF_TRUNK_M
from pipeline.scenario.reader import (
    BOUNDARY_STATES,
    MAX_SAMPLES_PER_STAGE,
    MAX_SLOPE_RAD,
    check_states,
    parse_boundary,
    parse_duration_bounds,
    parse_formulation,
    parse_optimizer,
    parse_pattern,
    parse_total_time,
    parse_validation,
)
from pipeline.schema import Reader, check_name, describe


def to_dict(scenario: Scenario) -> dict:
    """The fully resolved scenario as plain data (``result.json``'s ``scenario``; ``from_dict`` reads it back)."""
    d = asdict(scenario)
    d["loads"] = [asdict(ld) for ld in scenario.loads]
    d["boundary"] = [asdict(bc) for bc in scenario.boundary]
    d["pattern"] = list(scenario.pattern)
    d["boundary_states"] = list(scenario.boundary_states)
    d["duration_bounds"] = {k: list(v) for k, v in scenario.duration_bounds.items()}
    return d


def from_dict(d: dict, source: str) -> Scenario:
    """A Scenario from its resolved form (``result.json``'s ``scenario``, ``pipeline.scenario.record.to_dict``),
    checked like a scenario file (the same parsers and ranges); every problem is one InputError line naming
    ``scenario.<field>``."""
    r = Reader(source)
    keys = {f for f in Scenario.__dataclass_fields__}
    doc = r.mapping(d, "scenario", keys, keys - {"source"})
    name = check_name(r, doc["name"], "scenario.name")
    model = r.string(doc["body_model"], "scenario.body_model")
    if not model_path(model).exists():
        raise r.fail("scenario.body_model", f"no body model '{model}' (expected a built-in name or a YAML file)")
    mass = r.number(doc["mass"], "scenario.mass", *MASS_RANGE_KG)
    height = r.number(doc["height"], "scenario.height", *HEIGHT_RANGE_M)
    body = load_body(model, mass, height)
    slope = r.number(doc["slope"], "scenario.slope", -MAX_SLOPE_RAD, MAX_SLOPE_RAD)
    friction = r.number(doc["friction"], "scenario.friction", 0.0, 10.0, low_open=True)
    loads = tuple(_resolved_load(r, ld, f"scenario.loads[{i}]", body)
                  for i, ld in enumerate(r.sequence(doc["loads"], "scenario.loads")))
    pattern = parse_pattern(r, doc["pattern"], "scenario.pattern")
    bounds = parse_duration_bounds(r, doc["duration_bounds"], "scenario.duration_bounds")
    total = parse_total_time(r, doc["total_time"], "scenario.total_time", pattern, bounds)
    boundary = tuple(parse_boundary(r, bc, f"scenario.boundary[{i}]", body)
                     for i, bc in enumerate(r.sequence(doc["boundary"], "scenario.boundary", min_length=1)))
    pair = r.sequence(doc["boundary_states"], "scenario.boundary_states", length=2)
    start, end = (r.string(pair[k], f"scenario.boundary_states[{k}]", list(BOUNDARY_STATES)) for k in (0, 1))
    states = check_states(r, start, end, pattern, "scenario.boundary_states")
    samples = r.integer(doc["samples_per_stage"], "scenario.samples_per_stage", 2, MAX_SAMPLES_PER_STAGE)
    optimizer = parse_optimizer(r, doc["optimizer"], "scenario.optimizer", complete=True)
    formulation = parse_formulation(r, doc["formulation"], body.coordinates, "scenario.formulation")
    validation = parse_validation(r, doc["validation"], "scenario.validation")
    return Scenario(name=name, source=source, body_model=model, mass=mass, height=height, slope=slope,
                    friction=friction, loads=loads, pattern=pattern, duration_bounds=bounds, total_time=total,
                    boundary=boundary, boundary_states=states, samples_per_stage=samples, optimizer=optimizer,
                    formulation=formulation, validation=validation,
                    roll=r.boolean(doc["roll"], "scenario.roll"))


def _resolved_load(r: Reader, item: object, f: str, body: Body) -> AppliedLoad:
    """One resolved load (``AppliedLoad`` as data): a force at a point, or a carried object's share."""
    keys = {"point", "force", "moment", "mass", "object", "clear_of_trunk", "handle", "handle_name"}
    d = r.mapping(item, f, keys, keys)
    point = r.string(d["point"], f"{f}.point", list(body.point_names))
    force = r.vector2(d["force"], f"{f}.force")
    moment = r.number(d["moment"], f"{f}.moment")
    mass = r.number(d["mass"], f"{f}.mass", 0.0, MASS_RANGE_KG[1])
    clear = r.number(d["clear_of_trunk"], f"{f}.clear_of_trunk", 0.0, MAX_CLEAR_OF_TRUNK_M)
    if not mass:
        obj = d["object"]
        if obj != "":
            raise r.fail(f"{f}.object", f"only a carried object's share (a load with a mass) has one, got "
                         f"{describe(obj)}")
        handle = d["handle"]
        handle = None if handle is None else r.number(handle, f"{f}.handle", *HANDLE_HEIGHT_RANGE_M)
        name = d["handle_name"]
        if (handle is None) != (name == ""):
            raise r.fail(f"{f}.handle_name", "expected a handle's name exactly when the load has a handle height, "
                         f"got handle {describe(handle)}, handle_name {describe(name)}")
        if name:
            name = check_name(r, name, f"{f}.handle_name", "a handle")
        return AppliedLoad(point=point, force=force, moment=moment, clear_of_trunk=clear, handle=handle,
                           handle_name=name)
    if d["handle"] is not None or d["handle_name"]:
        raise r.fail(f"{f}.handle", "a carried object's share has no handle (only a force load takes one)")
    obj = check_name(r, d["object"], f"{f}.object", "the object's bodies in the MJCF")
    if force != (0.0, 0.0) or moment != 0.0:
        raise r.fail(f, f"a carried object's share has no force or moment (its weight follows from its mass), got "
                     f"force {list(force)}, moment {moment:g}")
    return AppliedLoad(point=point, force=force, moment=moment, mass=mass, object=obj, clear_of_trunk=clear)
