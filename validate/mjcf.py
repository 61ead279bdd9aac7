"""MJCF generation: the same linkage as the pipeline, as a planar MuJoCo model (docs/models.md#mjcf).

Ground ``y`` is MJCF ``z``.  Root joints on the trunk body at the hip:
slide-x ``pelvis_x``, slide-z ``pelvis_y``, hinge ``trunk`` (axis 0 -1 0, so
that positive angles are counter-clockwise as in the pipeline).  Each segment
is a body with an explicit point-mass inertial; every named point is a site;
heel and toe contact spheres are centred on the foot points and the floor
plane lies one contact radius below ``z = 0``, so a foot point touches the
ground exactly when its height is 0.  Slopes rotate gravity; the floor stays
level in the model frame.  Drawn capsules collide with the floor only (a
fall), never with each other; the head is drawn only.  The scenery (checkered
floor, sky, shadows) is drawing only.

A carried object (a load with a mass) is one body per holding point, welded to
the segment that owns the point (no joint, so no kinematic loop is closed): a
point mass of its share at the point, drawn as a box that does not collide.
Its weight and inertia are then MuJoCo's own; no force is applied for it.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from pipeline.files.atomic import atomic_write_text
from pipeline.model.body import ROOT_POINT, TOE_COORDINATES, Body
from pipeline.model.zmp import STANDARD_GRAVITY, carried_objects, gravity_vector
from pipeline.scenario.data import Scenario

#: Collision bits: the floor collides with body geoms, body geoms not with each other.
FLOOR_BITS = (1, 2)      # contype, conaffinity
BODY_BITS = (2, 1)
SLIDE_AXIS = {"slide_x": (1.0, 0.0, 0.0), "slide_y": (0.0, 0.0, 1.0)}
HINGE_AXIS = (0.0, -1.0, 0.0)
METADATA = "gaitzmp"


def to_mj(xy) -> list[float]:
    """Ground-frame (x, y) to MJCF (x, 0, z)."""
    return [float(xy[0]), 0.0, float(xy[1])]


def build_spec(body: Body, scenario: Scenario) -> mujoco.MjSpec:
    """The MJCF model of ``body`` on the scenario's ground, as an MjSpec."""
    mj = body.mujoco
    spec = mujoco.MjSpec()
    spec.modelname = f"{body.name}_{scenario.name}"
    spec.compiler.degree = False
    spec.option.timestep = mj["timestep"]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL,
                        "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}[mj["friction_cone"]]
    spec.option.impratio = float(mj["impratio"])
    spec.option.gravity = to_mj(gravity_vector(scenario.slope, STANDARD_GRAVITY))
    spec.add_text(name=METADATA, data=json.dumps(_metadata(body, scenario), sort_keys=True))
    r_contact = mj["contact_radius"]
    _add_scenery(spec)
    world = spec.worldbody
    world.add_light(name="sun", pos=[0.0, -3.0, 4.0], dir=[0.0, 0.6, -0.8],
                    type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, castshadow=True,
                    diffuse=[0.6, 0.6, 0.6], specular=[0.1, 0.1, 0.1])
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05],
                   pos=[0.0, 0.0, -r_contact], contype=FLOOR_BITS[0], conaffinity=FLOOR_BITS[1],
                   friction=[scenario.friction, 0.005, 0.0001], material="floor",
                   solref=list(mj["contact_solref"]), solimp=list(mj["contact_solimp"]))
    bodies: dict[str, mujoco.MjsBody] = {}
    feet = set(body.foot_points.values())
    for seg in body.segments:
        if seg.parent is None:
            mb = world.add_body(name=seg.name, pos=[0.0, 0.0, 0.0])
            for coord, kind in zip(body.coordinates, body.kinds, strict=True):
                if kind in SLIDE_AXIS:
                    mb.add_joint(name=coord, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=SLIDE_AXIS[kind])
            pos = np.zeros(2)
        else:
            pos = body.local_point(seg.origin)                     # zero for the root point
            mb = bodies[seg.parent].add_body(name=seg.name, pos=to_mj(pos))
        i = body.coordinate_index(seg.joint)
        # The base's hinge is the floating base's rotation, not a joint: a range on it would be a torque
        # from the world that the ground never carries (a replayed trunk 7 mrad past the planner's bound
        # moved the CoP 11 cm).  The planner keeps the bound; the MJCF leaves the rotation free.
        limited = seg.parent is not None and np.isfinite(body.lower[i]) and np.isfinite(body.upper[i])
        # a passive joint (the toes' MTP hinge) is MuJoCo's spring-damper about the neutral angle, unactuated
        stiffness, damping = body.passive.get(seg.joint, (0.0, 0.0))
        mb.add_joint(name=seg.joint, type=mujoco.mjtJoint.mjJNT_HINGE, axis=HINGE_AXIS,
                     limited=mujoco.mjtLimited.mjLIMITED_TRUE if limited else mujoco.mjtLimited.mjLIMITED_FALSE,
                     range=[body.lower[i], body.upper[i]] if limited else [0.0, 0.0],
                     stiffness=stiffness, damping=damping)
        mb.explicitinertial = True
        mb.mass = seg.mass
        mb.ipos = to_mj(seg.com)
        mb.inertia = [mj["point_inertia"]] * 3
        bodies[seg.name] = mb
        if seg.parent is None:
            mb.add_site(name=ROOT_POINT, pos=[0.0, 0.0, 0.0], size=[0.01, 0, 0])
        for pname, xy in seg.points.items():
            mb.add_site(name=pname, pos=to_mj(xy), size=[0.01, 0, 0])
            if pname in feet:
                mb.add_geom(name=f"{pname}_contact", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                            size=[r_contact, 0, 0], pos=to_mj(xy), contype=BODY_BITS[0],
                            conaffinity=BODY_BITS[1], friction=[scenario.friction, 0.005, 0.0001],
                            solref=list(mj["toes_contact_solref" if seg.joint in TOE_COORDINATES
                                            else "contact_solref"]),
                            solimp=list(mj["contact_solimp"]), rgba=[0.9, 0.2, 0.2, 1.0])
        _add_segment_geoms(mb, seg, feet, mj["segment_radius"])
        if seg.parent is None and "shoulder" in seg.points:
            _add_head(mb, seg.points["shoulder"], body.height)
    for shares in carried_objects(scenario.loads).values():
        total = sum(ld.mass for ld in shares)
        for load in shares:
            _add_object_share(bodies, body, load, total, mj["point_inertia"])
    for coord in body.actuated:
        spec.add_actuator(name=coord, target=coord, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gaintype=mujoco.mjtGain.mjGAIN_FIXED, biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                          gainprm=[mj["servo_kp"]] + [0.0] * 9,
                          biasprm=[0.0, -mj["servo_kp"], -mj["servo_kv"]] + [0.0] * 7)
    return spec


#: Drawn colours: left limbs, right limbs, the trunk and head (the chronophotograph's, validate.report.chrono).
SIDE_RGBA = {"l_": [0.12, 0.47, 0.71, 1.0], "r_": [1.0, 0.5, 0.05, 1.0], "": [0.2, 0.2, 0.22, 1.0]}
#: Head and neck from the shoulder to the vertex, and the head's radius, as fractions of body height (Winter
#: 2009, Biomechanics and motor control of human movement, Fig. 4.1: 0.182 H); drawing only (the head's mass is
#: the trunk's).
HEAD_NECK_H, HEAD_RADIUS_H = 0.182, 0.055


def _add_scenery(spec) -> None:
    """What MuJoCo's own models have: a checkered floor, a sky, a soft headlight and shadows (drawing only)."""
    spec.add_texture(name="floor", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                     rgb1=[0.32, 0.36, 0.4], rgb2=[0.22, 0.26, 0.3], mark=mujoco.mjtMark.mjMARK_EDGE,
                     markrgb=[0.7, 0.7, 0.7], width=300, height=300)
    floor = spec.add_material(name="floor", texuniform=True, texrepeat=[2.0, 2.0], reflectance=0.15)
    floor.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor"
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.55, 0.7, 0.88], rgb2=[0.95, 0.97, 1.0],
                     width=512, height=3072)
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.visual.quality.shadowsize = 4096


def _add_head(mb, shoulder, height: float) -> None:
    """A drawn head on the trunk above the shoulder, along the trunk's axis (it collides with nothing)."""
    axis = np.asarray(shoulder, float) / max(float(np.linalg.norm(shoulder)), 1e-9)
    centre = np.asarray(shoulder, float) + axis * (HEAD_NECK_H - HEAD_RADIUS_H) * height
    mb.add_geom(name="head", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[HEAD_RADIUS_H * height, 0, 0],
                pos=to_mj(centre), contype=0, conaffinity=0, rgba=SIDE_RGBA[""])
    mb.add_geom(name="neck", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.02 * height, 0, 0],
                fromto=to_mj(shoulder) + to_mj(centre), contype=0, conaffinity=0, rgba=SIDE_RGBA[""])


def _add_segment_geoms(mb, seg, feet: set, radius: float) -> None:
    """Drawn capsules from a segment's origin to each of its points, left and right in two colours.

    Foot capsules (ankle to heel and toe, and the sole) are drawn only: the
    contact spheres carry the foot's contact.  Other capsules collide with
    the floor, so that a fall shows as a contact.
    """
    is_foot = any(p in feet for p in seg.points)
    bits, r = ((0, 0), 0.5 * radius) if is_foot else (BODY_BITS, radius)
    ends = list(seg.points.values())
    segments = [(np.zeros(2), xy) for xy in ends]
    if is_foot and len(ends) == 2:
        segments.append((ends[0], ends[1]))
    for k, (a, b) in enumerate(segments):
        mb.add_geom(name=f"{seg.name}_geom{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[r, 0, 0],
                    fromto=to_mj(a) + to_mj(b), contype=bits[0], conaffinity=bits[1],
                    rgba=SIDE_RGBA.get(seg.name[:2], SIDE_RGBA[""]))


#: Density [kg/m^3] of the drawn box of a carried object (a packed carton); drawing only.
OBJECT_DENSITY = 300.0


def object_body_name(load) -> str:
    """MJCF body of one share of a carried object: ``<object>_<point>``."""
    return f"{load.object}_{load.point}"


def _add_object_share(bodies: dict, body: Body, load, total: float, point_inertia: float) -> None:
    """A welded body of ``load.mass`` [kg] at ``load.point``, child of the point's segment.

    Each share draws the whole object's box (``total`` [kg] at ``OBJECT_DENSITY``), so that an object held
    in both hands shows as one box where the hands meet."""
    ob = bodies[body.owning_segment(load.point)].add_body(name=object_body_name(load),
                                                          pos=to_mj(body.local_point(load.point)))
    ob.explicitinertial = True
    ob.mass = load.mass
    ob.ipos = [0.0, 0.0, 0.0]
    ob.inertia = [point_inertia] * 3
    half = 0.5 * (total / OBJECT_DENSITY) ** (1.0 / 3.0)
    ob.add_geom(name=f"{object_body_name(load)}_box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[half, half, half],
                contype=0, conaffinity=0, mass=0.0, rgba=[0.78, 0.6, 0.38, 1.0])


def _metadata(body: Body, scenario: Scenario) -> dict:
    """What the model was built for: checked by ``validate`` against the result files."""
    return {"body_model": body.name, "mass": body.mass, "height": body.height, "slope": scenario.slope,
            "friction": scenario.friction, "scenario": scenario.name,
            "loads": [{"point": ld.point, "force": list(ld.force), "moment": ld.moment, "mass": ld.mass}
                      for ld in scenario.loads]}


def build_model(body: Body, scenario: Scenario) -> mujoco.MjModel:
    """Compiled MjModel of ``build_spec``."""
    return build_spec(body, scenario).compile()


def write_mjcf(body: Body, scenario: Scenario, path) -> str:
    """Write the MJCF XML to ``path`` atomically; returns the XML text."""

    xml = mjcf_text(build_spec(body, scenario))
    atomic_write_text(path, xml)
    return xml


def mjcf_text(spec: mujoco.MjSpec) -> str:
    """The spec as MJCF XML with every body-defining number at full double precision.

    ``MjSpec.to_xml`` prints 6 significant digits, which moves points by up
    to ~1e-7 m; positions, masses, inertias, joint ranges, contact sizes and
    gravity are rewritten here with ``repr`` (exact round trip), so that the
    file is the same model as the spec.
    """
    spec.compile()
    root = ET.fromstring(spec.to_xml())
    exact = _exact

    option = root.find("option")
    if option is not None and "gravity" in option.attrib:
        option.set("gravity", exact(spec.option.gravity))
    for el in root.iter("body"):
        sb = spec.body(el.get("name"))
        el.set("pos", exact(sb.pos))
        inertial = el.find("inertial")
        if inertial is not None:
            inertial.set("pos", exact(sb.ipos))
            inertial.set("mass", exact([sb.mass]))
            inertial.set("diaginertia", exact(sb.inertia))
    for el in root.iter("site"):
        el.set("pos", exact(spec.site(el.get("name")).pos))
    for el in root.iter("joint"):
        if "range" in el.attrib:
            el.set("range", exact(spec.joint(el.get("name")).range))
    for el in root.iter("geom"):
        sg = spec.geom(el.get("name"))
        if sg.type in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_PLANE):
            el.set("pos", exact(sg.pos))
            el.set("size", exact(sg.size[:1] if sg.type == mujoco.mjtGeom.mjGEOM_SPHERE else sg.size))
    for el in root.iter("text"):      # to_xml writes the data as content; MJCF wants the attribute
        if el.text and "data" not in el.attrib:
            el.set("data", el.text.strip())
            el.text = None
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _exact(values) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def qpos_index(model: mujoco.MjModel, body: Body) -> np.ndarray:
    """qpos (= qvel, hinge/slide only) address of each pipeline coordinate, shape (13,)."""
    return np.array([model.joint(name).qposadr[0] for name in body.coordinates])


def model_table(model: mujoco.MjModel, body: Body) -> str:
    """A text table of the model in the body model's axes (x forward, y up; MuJoCo's z is our y): bodies,
    masses, centres of mass [m] relative to each body's origin, each joint's range in degrees as the body model
    limits it (the trunk's too, which MuJoCo's floating base leaves free), the total mass, and the named points
    a scenario's loads and targets may name."""
    lines = [f"{'body':<13} {'mass kg':>8} {'com x m':>8} {'com y m':>8}  {'joint':<11} {'range deg':>17}"]
    for b in range(1, model.nbody):
        name = model.body(b).name
        if model.body_jntnum[b] == 0:                   # a carried object's share, welded
            jname, rtxt = "(welded)", ""
        else:
            jnt = model.body_jntadr[b] + model.body_jntnum[b] - 1
            jname = model.joint(jnt).name
            if jname in body.coordinates:
                i = body.coordinate_index(jname)
                lo, hi = (np.degrees(v) if np.isfinite(v) else v for v in (body.lower[i], body.upper[i]))
                rtxt = "unlimited" if not (np.isfinite(lo) or np.isfinite(hi)) else f"[{lo:+.0f}, {hi:+.0f}]"
            else:                                       # the floating base's own joint
                rtxt = "free"
        ipos = model.body_ipos[b]
        lines.append(f"{name:<13} {model.body_mass[b]:8.3f} {ipos[0]:8.4f} {ipos[2]:8.4f}  {jname:<11} {rtxt:>17}")
    lines.append(f"total mass {model.body_mass.sum():.3f} kg; {model.nsite} sites, "
                 f"{model.nu} actuators, gravity {np.round(model.opt.gravity[[0, 2]], 4).tolist()} m/s^2 (x, y)")
    lines.append("points loads and targets may name: " + ", ".join(body.point_names))
    return "\n".join(lines)
