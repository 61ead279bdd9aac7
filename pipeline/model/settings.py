"""The body model's MuJoCo settings (its ``mujoco`` section): the MJCF a plan is validated in takes them as data.

Parsed and range-checked here, when the body model is read; the core never imports MuJoCo (``validate.mjcf``
builds the model from these values).
"""

from __future__ import annotations

from pipeline.schema import Reader


def ranged_number(r: Reader, value: object, field: str, low: float, high: float, note: str,
            *, low_open: bool = False) -> float:
    """A finite number in [low, high] (``(low, high]`` when ``low_open``); ``note`` (the unit, why the range)
    completes the message."""
    x = r.number(value, field)
    if x < low or (low_open and x <= low) or x > high:
        raise r.fail(field, f"expected a number in {'(' if low_open else '['}{low:g}, {high:g}] {note}, got {x:g}")
    return x


#: MuJoCo settings of a body model: key -> number of values (1 = a scalar).
MUJOCO_KEYS = {"point_inertia": 1, "contact_radius": 1, "contact_solref": 2, "contact_solimp": 5,
               "segment_radius": 1, "timestep": 1, "servo_kp": 1, "servo_kv": 1}
#: Optional MuJoCo settings and the values a body model that omits them gets (those of ``human13``): the friction
#: cone (``pyramidal`` or ``elliptic``) and the ratio of frictional to normal constraint impedance.  MuJoCo's soft
#: friction lets a stance foot creep below the friction limit; its defaults (pyramidal, 1) let a 70 kg body pushing
#: 500 N slide 11 mm in the replay (limit 10 mm) at |F_t|/F_n 0.94 of 1.0, elliptic at 10 kept it to 7 mm and lowered
#: every heavy push's slip by 10-40 %, the other figures unchanged (docs/decisions.md#validation).
MUJOCO_OPTIONAL = {"friction_cone": "elliptic", "impratio": 10.0}
FRICTION_CONES = ("pyramidal", "elliptic")
#: Optional too: the contact ``solref`` of the toes' contact spheres (a body with toes), by default
#: ``contact_solref``.  MuJoCo's contact stiffness scales with the mass a contact moves; the toes are so light
#: (0.17 kg of an 80 kg body) that at 2 ms their tip sank 2.8 mm under a walk's forefoot load and the replayed
#: toes left the plan by 0.059 rad, at 0.5 ms by 0.042 rad; a 550 N push's replay then passed its tracking
#: and slip checks (0.17 rad and 12 mm at 2 ms) (docs/decisions.md#toe-contact).
TOES_SOLREF = "toes_contact_solref"
#: Accepted range of each MuJoCo value, (low, high, low open, what it is), our choice of sanity bounds; human13's
#: values in brackets.  ``timestep`` [0.25 ms]: from 10 us (a 2.6 s replay then takes 260 000 steps) to 10 ms (five
#: times MuJoCo's default; coarser steps cannot follow a 0.1 s stance stage).  The contact is near-rigid, a sphere
#: on each foot point [5 mm, at most 5 cm] on a floor one radius lower: MuJoCo's ``solref`` is (time constant
#: [2 ms], damping ratio [1]), both positive (a negative pair would mean stiffness and damping instead), the time
#: constant at least twice the time step (MuJoCo's refsafe would otherwise silently raise it); ``solimp`` is (dmin,
#: dmax, width [0.5 mm], midpoint, power) with impedances and midpoint within MuJoCo's [0.0001, 0.9999] and power
#: >= 1.  ``point_inertia`` stays tiny [1e-9 kg m^2] so that MuJoCo's bodies act as the planner's point masses; the
#: drawn capsules [2 cm] stay within a limb's thickness, the servo gains [2000 N m/rad, 100 N m s/rad] finite.
MUJOCO_RANGES = {
    "point_inertia": (0.0, 1e-4, True, "kg m^2 (a point mass's tiny inertia)"),
    "contact_radius": (0.0, 0.05, True, "m (a contact sphere on a foot point)"),
    "contact_solref[0]": (0.0, 0.1, True, "s (the contact's time constant)"),
    "contact_solref[1]": (0.0, 10.0, True, "(the contact's damping ratio)"),
    "contact_solimp[0]": (1e-4, 0.9999, False, "(dmin, an impedance)"),
    "contact_solimp[1]": (1e-4, 0.9999, False, "(dmax, an impedance)"),
    "contact_solimp[2]": (0.0, 0.1, True, "m (the impedance's width)"),
    "contact_solimp[3]": (1e-4, 0.9999, False, "(the impedance's midpoint)"),
    "contact_solimp[4]": (1.0, 10.0, False, "(the impedance's power)"),
    "segment_radius": (0.0, 0.1, True, "m (a drawn limb's radius)"),
    "timestep": (1e-5, 0.01, False, "s (the replay's time step)"),
    "servo_kp": (0.0, 1e5, True, "N m/rad (a servo's stiffness)"),
    "servo_kv": (0.0, 1e4, True, "N m s/rad (a servo's damping)"),
}


def parse_mujoco(r: Reader, doc: object) -> dict:
    """The body model's ``mujoco`` section, each value within ``MUJOCO_RANGES``."""
    mj = r.mapping(doc, "mujoco", set(MUJOCO_KEYS) | set(MUJOCO_OPTIONAL) | {TOES_SOLREF}, set(MUJOCO_KEYS))
    out: dict[str, object] = {
        "friction_cone": r.string(mj.get("friction_cone", MUJOCO_OPTIONAL["friction_cone"]), "mujoco.friction_cone",
                                  FRICTION_CONES),
        "impratio": r.number(mj.get("impratio", MUJOCO_OPTIONAL["impratio"]), "mujoco.impratio", 1.0)}
    keys = {**MUJOCO_KEYS, **({TOES_SOLREF: 2} if TOES_SOLREF in mj else {})}
    for key, count in keys.items():
        f = f"mujoco.{key}"
        if count == 1:
            low, high, low_open, note = MUJOCO_RANGES[key]
            out[key] = ranged_number(r, mj[key], f, low, high, note, low_open=low_open)
        else:
            items = r.sequence(mj[key], f, length=count)
            values = []
            for i, v in enumerate(items):
                low, high, low_open, note = MUJOCO_RANGES[f"{'contact_solref' if key == TOES_SOLREF else key}[{i}]"]
                values.append(ranged_number(r, v, f"{f}[{i}]", low, high, note, low_open=low_open))
            out[key] = tuple(values)
    out.setdefault(TOES_SOLREF, out["contact_solref"])
    for key in ("contact_solref", TOES_SOLREF):
        if out[key][0] < 2.0 * out["timestep"]:
            raise r.fail(f"mujoco.{key}[0]", f"expected a contact time constant at least twice the time step "
                         f"({2.0 * out['timestep']:g} s; MuJoCo would silently raise it), got {out[key][0]:g}")
    return out
