"""Is it human? The realism figures of a planned motion against normative ranges (docs: Human realism).

Computed on a dense grid of the motion (``GRID_HZ``), as the docs' Human realism
page defines them, so that everyone computes the same ones:

- lean from gravity-vertical: ``-(trunk + slope)`` [deg], forward positive;
- incline of the legs: the line from the stance ankle (the midpoint of both
  ankles in double support) to the hip, in the gravity frame; whole-body
  incline: the same line to the centre of mass; jackknife = trunk lean -
  legs incline;
- ankle push-off: the plantarflexion of the ankle of the foot that leaves
  the ground at the start of each steady single support, at that instant
  (the smallest over the steps: the weakest push-off);
- swing knee peak: the largest flexion of the swinging leg over its
  pre-swing double support and its swing (the smallest such peak over the
  steps is reported: the stiffest step); stance minimum: the smallest flexion
  of the stance leg during single support (the largest over the steps); both,
  and the trunk's pitch per step, over the steps of steady gait, without those
  out of or into a standing stage (``LST``/``RST``: initiation and termination);
- cadence and double-support fraction over the walking time (without the
  standing stages);
- on a body with toes: the peak MTP dorsiflexion over the motion, and the
  heel-off instant of each steady single support in % of its foot's stance
  (heel strike, the start of the double support before, to toe-off, the end
  of the one after), their mean; the stage figures above are of the
  pattern's stages, a rolling single support's two parts one stage;
- torques per kg: the largest |tau| of each joint kind over the motion (both
  sides) divided by body mass;
- arm swing: each shoulder's and elbow's range over the motion (the larger
  side's), and the arm-leg phase: the correlation of a side's shoulder
  flexion with its hip flexion (people swing each arm against the leg of
  its side: near -1), the less opposed side's;
- steadiness: pelvis x velocity at the start and at the end, and its peak
  against the mean speed; the mean and the peak (and ``speed_mean``) over
  the walking time, as cadence.

Each figure is ``{"value", "unit", "range" (or None), "source", "outside", "applies"}``;
the ranges are those of healthy adults walking at a self-selected speed
(Winter 1991 and the others cited), and a figure is judged only where its
range means something (``judged``): the walking norms (``WALKING_NORMS``) on
unloaded walking on the level, the arm swing (``ARM_SWING``) with free arms;
elsewhere ``outside`` is None, ``applies`` false and ``note`` says why.  The
strength ceilings and the product rules hold for every task.
"""

from __future__ import annotations

import numpy as np

from pipeline.model.stepping import FOOT_OF, stages, support_points
from pipeline.model.torques import joint_torques

#: Samples per second of the grid the figures are computed on.
GRID_HZ = 200.0

WINTER = "Winter 1991, The biomechanics and motor control of human gait"
PERRY = "Perry & Burnfield 2010, Gait analysis"
STRENGTH = "Anderson, Madigan & Nussbaum 2007 (J Biomech 40:3105); Harbo et al. 2012 (Eur J Appl Physiol 112:267)"
#: figure -> (unit, normative range or None, source)
REFERENCE = {
    "speed_mean": ("m/s", (1.2, 1.4), f"{WINTER}; Bohannon 1997"),
    "speed_start": ("m/s", None, "pelvis x velocity at the start"),
    "speed_end": ("m/s", None, "pelvis x velocity at the end"),
    "speed_change": ("m/s", (-0.1, 0.1), "steady task: end minus start (product rule)"),
    "speed_peak_ratio": ("1", (0.0, 1.5), "steady or rest task: peak over mean speed while walking (product rule)"),
    "cadence": ("steps/min", (105.0, 115.0), WINTER),
    "step_length": ("m", None, f"{WINTER}: about 0.4 x height"),
    "double_support_fraction": ("1", (0.15, 0.3), f"{PERRY}: about 0.2, more when slow"),
    "knee_swing_peak": ("deg", (60.0, 65.0), f"{WINTER}; {PERRY}"),
    "knee_stance_min": ("deg", (0.0, 10.0), f"{WINTER}; {PERRY}"),
    "hip_range": ("deg", (35.0, 45.0), WINTER),
    "knee_range": ("deg", (55.0, 65.0), WINTER),
    "ankle_range": ("deg", (25.0, 30.0), WINTER),
    "ankle_pushoff": ("deg", (15.0, 20.0), f"{WINTER}: 15-20 deg plantarflexion at toe-off"),
    "trunk_lean_mean": ("deg", (-5.0, 5.0), "Thorstensson et al. 1984: within a few degrees of vertical"),
    "trunk_lean_max": ("deg", (-5.0, 5.0), "Thorstensson et al. 1984"),
    "trunk_pitch_per_step": ("deg", (0.0, 5.0), "Thorstensson et al. 1984: 3-5 deg per step"),
    "legs_incline_mean": ("deg", None, "stance ankle to hip, gravity frame"),
    "whole_body_incline_mean": ("deg", None, "stance ankle to centre of mass, gravity frame"),
    "jackknife_max": ("deg", (-90.0, 25.0), "Hoozemans et al. 1998: the trunk leans moderately more than "
                                            "the legs (product rule: at most 25 deg)"),
    "hip_flexion_margin": ("deg", (10.0, 360.0), "hip flexion at least 10 deg from its limit (product rule)"),
    "pelvis_vertical_excursion": ("cm", (4.0, 5.0), "Saunders, Inman & Eberhart 1953; Winter 1991"),
    "shoulder_range": ("deg", (25.0, 40.0), f"{PERRY}: each arm flexes and extends through about 30 deg; "
                                            "Collins, Adamczyk & Kuo 2009 (Proc R Soc B 276:3679)"),
    "elbow_range": ("deg", (20.0, 30.0), "Kang et al. 2023 (Clin Shoulder Elb 26:126): 29.7 +- 10.2 deg; "
                                         "Elftman 1939"),
    "mtp_dorsiflexion_peak": ("deg", (20.0, 55.0), "D'Hondt, De Groote & Afschrift 2024 (PLoS Comput Biol "
                                                   "20:e1012219): about 35 deg measured late in stance"),
    "heel_off_stance": ("%", (45.0, 80.0), f"{PERRY}: the heel rises at 31 % of the cycle, about half of "
                                           "stance; later in a slow walk"),
    "arm_leg_phase": ("1", (-1.0, -0.5), "Elftman 1939; Collins et al. 2009: each arm swings against the leg "
                                         "of its side (the correlation of shoulder and hip flexion; -1 opposite)"),
}
#: The figures whose ranges are those of unloaded level walking (judged only there, ``judged``), and those of the
#: arms' swing (judged only with free arms: no load, object, handle or target at a hand or an elbow).
WALKING_NORMS = ("speed_mean", "cadence", "double_support_fraction", "knee_swing_peak", "knee_stance_min",
                 "hip_range", "knee_range", "ankle_range", "ankle_pushoff", "trunk_lean_mean", "trunk_lean_max",
                 "trunk_pitch_per_step", "pelvis_vertical_excursion", "mtp_dorsiflexion_peak", "heel_off_stance")
ARM_SWING = ("shoulder_range", "elbow_range", "arm_leg_phase")
#: The steepest ground still judged by the level-walking norms [rad]: about 1 deg.
LEVEL_SLOPE_RAD = 0.02
ARM_POINTS = {"r_hand", "l_hand", "r_elbow", "l_elbow"}
#: The joint kinds whose peak torques are reported (both sides), and walking norms [N m/kg].
TORQUE_JOINTS = ("hip", "knee", "ankle", "mtp", "shoulder", "elbow")
WALKING_PEAK_NMKG = {"hip": 1.0, "knee": 1.0, "ankle": 1.5}


def _figure(name: str, value: float, band=None, unit=None, source=None) -> dict:
    ref_unit, ref_band, ref_source = REFERENCE.get(name, (unit, band, source))
    band = band if band is not None else ref_band
    value = float(value)
    outside = None if band is None else bool(not band[0] <= value <= band[1])
    return {"value": value, "unit": unit or ref_unit, "range": None if band is None else list(band),
            "source": source or ref_source, "outside": outside}


def judged(scenario) -> dict[str, str]:
    """The figures whose ranges do not apply to this task, each with why (``WALKING_NORMS``, ``ARM_SWING``)."""
    out = {}
    loaded = bool(scenario.loads)
    if loaded or abs(scenario.slope) > LEVEL_SLOPE_RAD:
        why = ("a loaded task" if loaded else f"a {scenario.slope:g} rad slope") + "; the range is level walking's"
        out.update(dict.fromkeys(WALKING_NORMS, why))
    held = {ld.point for ld in scenario.loads} | {bc.point for bc in scenario.boundary}
    if held & ARM_POINTS:
        out.update(dict.fromkeys(ARM_SWING, "the hands hold or reach; the range is free arms'"))
    return out


def realism(motion, kin, zmp_model) -> dict:
    """The realism figures of a ``pipeline.files.motion.Motion`` (see the module docstring); name -> figure,
    each judged only where its range applies (``judged``)."""
    out = _figures(motion, kin, zmp_model)
    skip = judged(motion.scenario)
    for name, figure in out.items():
        figure["applies"] = figure["range"] is not None and name not in skip
        if name in skip and figure["range"] is not None:
            figure["outside"], figure["note"] = None, skip[name]
    return out


def _figures(motion, kin, zmp_model) -> dict:
    """Every figure with its range and verdict, before ``judged``."""
    body, sc = motion.body, motion.scenario
    t = np.linspace(0.0, motion.total_time, max(3, int(round(motion.total_time * GRID_HZ)) + 1))
    q, qd, qdd = motion.state(t)
    # the figures of gait are of the pattern's stages: a rolling single support's flat and heel-off parts are
    # one (the same stages on a rigid foot); the torques, below, of the stages the plan has
    rolled, rolled_of = motion.stages, motion.stage_at(t)
    sts = stages(sc.pattern)
    part_pattern = np.array([st.pattern_index for st in rolled])
    stage_of = part_pattern[rolled_of]
    durations = np.bincount(part_pattern, motion.durations, minlength=len(sts))
    stage_times = np.concatenate([[0.0], np.cumsum(durations)])
    ix = body.coordinate_index
    deg = np.degrees
    out = {}

    pxd = qd[:, ix("pelvis_x")]
    # speeds of the gait: over the walking time, without the standing stages (as cadence below); with them
    # a pickup that stands 0.3 s at each end had a mean 23 % below its walking speed, and so a peak ratio
    # of 1.85 for 1.45 while it walked
    walking_stages = [j for j, st in enumerate(sts) if st.support != "ST"] or list(range(len(sts)))  # (or all)
    walking_grid = np.isin(stage_of, walking_stages)
    walking = float(np.sum(durations[walking_stages]))          # the walking time [s]
    bounds = stage_times
    ends = motion.state(np.array([[bounds[j], bounds[j + 1]] for j in walking_stages]).ravel())[0][:, ix("pelvis_x")]
    mean = float(np.sum(ends[1::2] - ends[0::2])) / max(walking, 1e-9)
    out["speed_mean"] = _figure("speed_mean", mean)
    out["speed_start"] = _figure("speed_start", pxd[0])
    out["speed_end"] = _figure("speed_end", pxd[-1])
    out["speed_change"] = _figure("speed_change", pxd[-1] - pxd[0])
    out["speed_peak_ratio"] = _figure("speed_peak_ratio", np.max(np.abs(pxd[walking_grid])) / max(abs(mean), 1e-9))
    singles = [j for j, st in enumerate(sts) if st.support == "SS"]
    out["cadence"] = _figure("cadence", 60.0 * len(singles) / max(walking, 1e-9))   # steps per walking minute
    out["double_support_fraction"] = _figure(                 # of the walking time: standing stages are not gait
        "double_support_fraction", sum(d for d, st in zip(durations, sts, strict=True) if st.support == "DS")
        / max(walking, 1e-9))

    knee = {s: -deg(q[:, ix(f"{s}_knee")]) for s in "rl"}          # flexion positive
    swing_peaks, stance_mins = [], []
    # the norms are of steady gait: a step out of or into a standing stage (gait initiation, termination: a
    # half step that brings the feet together) is not one, unless the motion has no other
    gait = [j for j in singles if all(sts[k].support != "ST" for k in (j - 1, j + 1) if 0 <= k < len(sts))]
    for j in gait or singles:
        stance = {FOOT_OF[p] for p in sts[j].contact}
        (swing,) = {"r", "l"} - stance
        (side,) = stance
        window = (stage_of == j) | ((stage_of == j - 1) & (j > 0) & (sts[j - 1].support == "DS"))
        swing_peaks.append(float(knee[swing][window].max()))
        stance_mins.append(float(knee[side][stage_of == j].min()))
    out["knee_swing_peak"] = _figure("knee_swing_peak", min(swing_peaks, default=np.nan))
    out["knee_stance_min"] = _figure("knee_stance_min", max(stance_mins, default=np.nan))
    # the swinging foot of each steady single support left the ground as it began: its ankle's
    # plantarflexion (positive) at that instant; the weakest push-off over the steps, as the stiffest swing
    pushoffs = []
    for j in gait or singles:
        (swing,) = {"r", "l"} - {FOOT_OF[p] for p in sts[j].contact}
        if j > 0 and any(FOOT_OF[p] == swing for p in sts[j - 1].contact):      # down before: a toe-off
            at = motion.state(np.array([stage_times[j]]))[0][0]
            pushoffs.append(-float(deg(at[ix(f"{swing}_ankle")])))
    out["ankle_pushoff"] = _figure("ankle_pushoff", min(pushoffs, default=np.nan))
    for joint in ("hip", "knee", "ankle"):
        rng = max(float(np.ptp(deg(q[:, ix(f"{s}_{joint}")]))) for s in "rl")
        out[f"{joint}_range"] = _figure(f"{joint}_range", rng)
    if body.toes:
        out["mtp_dorsiflexion_peak"] = _figure("mtp_dorsiflexion_peak",
                                               max(float(deg(q[:, ix(f"{s}_mtp")]).max()) for s in "rl"))
        heel_offs = []
        for j in gait or singles:
            rise = [k for k, st in enumerate(rolled) if st.pattern_index == j and st.part == "heel-off"]
            if not rise or j == 0 or j + 1 >= len(sts) or "DS" not in (sts[j - 1].support, sts[j + 1].support):
                continue
            start = stage_times[j - 1] if sts[j - 1].support == "DS" else stage_times[j]
            end = stage_times[j + 2] if sts[j + 1].support == "DS" else stage_times[j + 1]
            heel_offs.append(100.0 * (motion.stage_times[rise[0]] - start) / (end - start))
        out["heel_off_stance"] = _figure("heel_off_stance", np.mean(heel_offs) if heel_offs else np.nan)

    lean = -deg(q[:, ix("trunk")] + sc.slope)
    out["trunk_lean_mean"] = _figure("trunk_lean_mean", lean.mean())
    out["trunk_lean_max"] = _figure("trunk_lean_max", lean.max())
    # over the steps of steady gait, as the knee figures: pickup-250's last step into its stand at the shelf
    # pitched the trunk 14 deg as it raised the box, its steady steps 6-7 deg
    pitch = [float(np.ptp(lean[(stage_of == j) | (stage_of == j + 1)])) for j in gait or singles]
    out["trunk_pitch_per_step"] = _figure("trunk_pitch_per_step", max(pitch, default=0.0))

    names = ["hip", "r_ankle", "l_ankle"]
    pos = kin.evaluate(q, points=np.array([kin.index[n] for n in names])).pos
    hip, ankle_r, ankle_l = pos[:, 0], pos[:, 1], pos[:, 2]
    down = np.array([[any(FOOT_OF[p] == s for p in sts[j].contact) for s in "rl"] for j in stage_of], float)
    weights = down / np.maximum(down.sum(axis=1, keepdims=True), 1.0)
    ankle = weights[:, :1] * ankle_r + weights[:, 1:] * ankle_l
    com = kin.center_of_mass(q)

    def incline(top):
        # from the ground normal, forward positive; the plumb line leans forward by the slope in the ground
        # frame (gravity is (-g sin a, -g cos a) there), so from gravity-vertical it is that minus the slope
        return deg(np.arctan2(top[:, 0] - ankle[:, 0], top[:, 1] - ankle[:, 1]) - sc.slope)

    legs, whole = incline(hip), incline(com)
    out["legs_incline_mean"] = _figure("legs_incline_mean", legs.mean())
    out["whole_body_incline_mean"] = _figure("whole_body_incline_mean", whole.mean())
    out["jackknife_max"] = _figure("jackknife_max", np.max(lean - legs))
    margin = min(float(np.min(body.upper[ix(f"{s}_hip")] - q[:, ix(f"{s}_hip")])) for s in "rl")
    out["hip_flexion_margin"] = _figure("hip_flexion_margin", deg(margin))
    out["pelvis_vertical_excursion"] = _figure("pelvis_vertical_excursion", 100.0 * np.ptp(q[:, ix("pelvis_y")]))
    out.update(_arm_swing(q, ix))

    trailing, leading = support_points(rolled, rolled_of, body.foot_points)
    tau = joint_torques(kin, zmp_model, q, qd, qdd, trailing, leading).actuated(body)
    for joint in TORQUE_JOINTS:
        cols = [i for i, name in enumerate(body.actuated) if name.endswith(f"_{joint}")]
        if not cols:
            continue
        peak = float(np.max(np.abs(tau[:, cols]))) / body.mass
        strength = [body.strength_per_kg.get(body.actuated[i]) for i in cols]
        known = None not in strength
        ceiling = min(strength) if known else None       # the strength ceiling holds for every task
        source = (f"strength ceiling (body model {body.name}): {STRENGTH}" if known
                  else f"body model {body.name} gives no strength for this joint")
        out[f"peak_torque_{joint}"] = _figure(f"peak_torque_{joint}", peak, (0.0, ceiling) if known else None,
                                              "N m/kg", source)
        if joint in WALKING_PEAK_NMKG:
            out[f"peak_torque_{joint}"]["walking_reference"] = WALKING_PEAK_NMKG[joint]
        out[f"peak_torque_{joint}"]["strength_fraction"] = (
            float(max(np.max(np.abs(tau[:, i])) / (body.mass * st) for i, st in zip(cols, strength, strict=True)))
            if known else None)
    return out


def _arm_swing(q: np.ndarray, ix) -> dict:
    """The arms' figures over the motion: the larger side's shoulder and elbow ranges [deg], and the arm-leg
    phase, the correlation of each side's shoulder flexion with its hip flexion (-1: the arm swings exactly
    against the leg of its side, as people's do), the larger (the less opposed) of the two sides; NaN where an
    arm or a leg does not move (no phase to read).  For a carried object or a push the arms follow the task
    and a band is information, as for the other walking norms."""
    deg = np.degrees
    out = {f"{joint}_range": _figure(f"{joint}_range", max(float(np.ptp(deg(q[:, ix(f"{s}_{joint}")])))
                                                          for s in "rl"))
           for joint in ("shoulder", "elbow")}
    phase = []
    for s in "rl":
        arm, leg = q[:, ix(f"{s}_shoulder")], q[:, ix(f"{s}_hip")]
        moves = np.ptp(arm) > 1e-6 and np.ptp(leg) > 1e-6
        phase.append(float(np.corrcoef(arm, leg)[0, 1]) if moves else np.nan)
    out["arm_leg_phase"] = _figure("arm_leg_phase", max(phase) if not np.isnan(phase).any() else np.nan)
    return out


def outside(figures: dict) -> list[str]:
    """The figures outside their range, one line each."""
    return [f"{name} {f['value']:.3g} {f['unit']} outside [{f['range'][0]:g}, {f['range'][1]:g}]"
            for name, f in figures.items() if f["outside"]]
