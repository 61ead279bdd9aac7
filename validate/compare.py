"""Validation checks: the planned motion against MuJoCo's inverse dynamics and forward replay.

Each check has a value and a threshold (``DEFAULT_THRESHOLDS``, overridable
in the scenario and on the command line); ``validation.json`` records both.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.files.atomic import atomic_write_bytes, atomic_write_json
from pipeline.files.formats import versioned
from pipeline.formulation.dense import DENSE_STEP_S
from pipeline.model.kinematics import Kinematics
from pipeline.model.zmp import ZMPModel
from pipeline.scenario.reader import VALIDATION_THRESHOLDS
from validate.inverse import inverse_zmp
from validate.plan import Plan
from validate.replay import ReplayRecord, replay, replay_times

#: check -> default threshold (a number: value <= threshold passes; a bool: the value must equal it).
DEFAULT_THRESHOLDS = dict(VALIDATION_THRESHOLDS)
#: Force-plate convention: the ground reaction and its moment are low-pass filtered (zero-phase
#: 4th-order Butterworth) before the CoP is formed; the unfiltered CoP is reported as well.  The planned
#: ZMP it is compared with goes through the same filter (``filtered_reference``).
FORCE_FILTER_HZ = 20.0
#: The zero-phase filter extends the signal at both ends by its point reflection over this many cutoff periods
#: (0.15 s at 20 Hz: the filter's response has died out).  SciPy's default, 3 x the filter order in samples (4 ms
#: here), is far shorter than that response: the filtered CoP then left the raw one at the last instant of every plan
#: ending at rest, by up to 16 cm, where the raw CoP followed the planned ZMP within 1 cm (a random pickup failed
#: ``cop_zmp_max_m`` so; 10 of 12 pickups had their largest error at that instant).
FILTER_PAD_PERIODS = 3.0
#: The replay starts with unloaded soft contacts, which take a few milliseconds to reach the planned
#: load; the CoP, force and friction measures skip this settling window [s].
SETTLE_S = 0.02
#: The filtered record's ends are reflected about the median of their samples over this span [s]
#: (``_zero_phase``): a contact lost for a few milliseconds there does not shift the whole reflection.
EDGE_PIVOT_S = 0.005


@dataclass
class Check:
    name: str
    value: float | bool
    threshold: float | bool
    passed: bool


@dataclass
class Validation:
    """All checks of one directory, and the records behind them."""

    checks: list[Check]
    replay: ReplayRecord
    extra: dict = field(default_factory=dict)
    #: the replay's and the plan's series through the force filter (``filtered_series``), computed once for the
    #: checks and ``replay.npz``
    filtered: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def failed(self) -> list[str]:
        return [c.name for c in self.checks if not c.passed]


def inverse_check(plan: Plan) -> tuple[float, dict]:
    """Largest |MuJoCo inverse-dynamics ZMP - predicted ZMP| [m] at the samples and on a 1 ms grid."""
    model = plan.model
    total = plan.total_time
    samples = plan.sample_times()
    dense = np.linspace(0.0, total, int(round(total / DENSE_STEP_S)) + 1)
    zmp_model = ZMPModel.on_slope(Kinematics(plan.body), plan.scenario.slope, plan.scenario.loads)
    worst = {}
    for name, t in (("samples", samples), ("dense", dense)):
        q, qd, qdd = plan.state(t)
        ours = zmp_model.evaluate(q, qd, qdd).x
        theirs = inverse_zmp(model, plan.body, q, qd, qdd, plan.scenario.loads).zmp
        worst[name] = float(np.max(np.abs(ours - theirs)))
    return max(worst.values()), worst


def filtered_force(rec: ReplayRecord, cutoff_hz: float = FORCE_FILTER_HZ, settle_s: float = SETTLE_S):
    """Zero-phase low-pass filtered ground reaction (n, 2) [N] and CoP (n,) [m] of a replay.

    Only the record after the settling window (``settle_s``) is filtered; within it the raw values are
    returned.  The soft contacts' first milliseconds carry an impulse of several body weights (a replay from
    rest: 4200 N at 0.8 ms); filtered with the rest, its ringing drove the filtered normal force through
    zero past the window, and the CoP formed from it 1.1 m off the raw one, which followed the plan within
    1 cm.  The filtered record's ends are padded by their point reflection about the median of their
    ``EDGE_PIVOT_S`` (``_zero_phase``), not about the first and last values: a contact may bounce there.
    """
    from scipy.signal import butter

    start = max(1, int(np.searchsorted(rec.t, settle_s, side="right")))
    if len(rec.t) - start < 64:                  # too short to filter: a replay stopped at once
        return rec.grf.copy(), rec.cop.copy()
    dt = float(rec.t[1] - rec.t[0])
    b, a = butter(4, cutoff_hz, fs=1.0 / dt)
    pad = min(int(round(FILTER_PAD_PERIODS / (cutoff_hz * dt))), len(rec.t) - start - 2)
    pivot = max(1, int(round(EDGE_PIVOT_S / dt)))
    grf = _zero_phase(b, a, rec.grf[start:], pad, pivot)
    moment = _zero_phase(b, a, rec.cop_moment[start:], pad, pivot)
    grf = np.vstack([rec.grf[:start], grf])
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = np.concatenate([rec.cop[:start], moment / grf[start:, 1]])
    return grf, cop


def filtered_reference(rec: ReplayRecord, cutoff_hz: float = FORCE_FILTER_HZ, settle_s: float = SETTLE_S):
    """The plan's ground reaction (n, 2) [N] and ZMP (n,) [m] at the replay's steps, through the filter the
    replay's are measured with (``filtered_force``): the planned force and its moment about the origin,
    ``zmp_ref * F_y,ref``, filtered, then divided, as the replay's CoP is formed.

    The CoP-ZMP and ground-reaction checks compare like with like: against the unfiltered plan they would measure
    the filter's own smoothing as well (zero-phase, it has no lag, but it rounds off the plan's fast moves).
    A stand-walk-stand of 1.36 m in 1.63 s (81 kg, 1.48 m), its ZMP moving 0.3 m within about 10 ms where a
    double support ends, is 10.6 mm off the unfiltered plan in single support and 7.6 mm off the filtered one;
    the built-ins' RMS figures are 0.2-0.8 mm lower against the filtered plan (docs/validation.md#replay).  What
    moves faster than the filter passes is in neither filtered record; ``cop_zmp_rms_unfiltered_m`` reports the
    raw CoP against the raw plan.
    """
    from types import SimpleNamespace

    # the moment zmp * F_y is 0 where the planned normal force is (its ZMP undefined there): a NaN would spread
    # through the whole filtered record
    with np.errstate(invalid="ignore"):
        moment = np.where(np.isfinite(rec.zmp_ref), rec.zmp_ref * rec.grf_ref[:, 1], 0.0)
    planned = SimpleNamespace(t=rec.t, grf=rec.grf_ref, cop=rec.zmp_ref, cop_moment=moment)
    return filtered_force(planned, cutoff_hz, settle_s)


def _zero_phase(b, a, x: np.ndarray, pad: int, pivot: int) -> np.ndarray:
    """``scipy.signal.filtfilt`` of ``x`` along axis 0, its ends extended by ``pad`` samples of point reflection
    about the median of the first (last) ``pivot`` samples.

    SciPy's odd padding reflects about the first (last) sample itself.  A replay of a climb down a 0.16 rad
    slope lost one foot's contacts from 19.0 to 20.3 ms, just past the settling window: its first filtered
    normal force was 0.11 body weights where the rest carried 1.09, the reflection about it was a step of two
    body weights into the record, and the filtered CoP stayed up to 26 cm off the raw one for the next 10 ms.
    A 430 N push's replay lost its contacts for its last sample only (0.06 body weights): reflected about
    it, the filtered CoP ended 28 cm off.
    """
    from scipy.signal import filtfilt

    head = 2.0 * np.median(x[:pivot], axis=0) - x[pad:0:-1]
    tail = 2.0 * np.median(x[-pivot:], axis=0) - x[-2:-pad - 2:-1]
    return filtfilt(b, a, np.concatenate([head, x, tail]), axis=0, padtype=None)[pad:pad + len(x)]


def filtered_series(rec: ReplayRecord) -> dict:
    """The replay's ground reaction and CoP (``filtered_force``) and the plan's ground reaction and ZMP
    (``filtered_reference``), each through the force filter: ``grf``, ``cop``, ``grf_ref``, ``zmp``."""
    grf, cop = filtered_force(rec)
    grf_ref, zmp = filtered_reference(rec)
    return {"grf": grf, "cop": cop, "grf_ref": grf_ref, "zmp": zmp}


def replay_metrics(plan: Plan, rec: ReplayRecord, filtered: dict | None = None) -> dict:
    """CoP-ZMP (both filtered alike, and both raw), ground reaction, drift, tracking, slip and friction of a
    replay; the plan's and the replay's excursions past the joint ranges (``joint_range_excess``).  ``filtered``:
    ``filtered_series(rec)`` if already computed."""
    weight = plan.body.weight
    use = rec.t > SETTLE_S
    if not np.any(use):                                   # a replay stopped within the settling window
        use = np.arange(len(rec.t)) > 0
    f = filtered if filtered is not None else filtered_series(rec)
    grf, cop, grf_ref, zmp = f["grf"], f["cop"], f["grf_ref"], f["zmp"]
    loaded = use & (grf[:, 1] > 0.05 * weight) & np.isfinite(cop)
    err = cop - zmp
    raw_loaded = use & (rec.grf[:, 1] > 0.05 * weight) & np.isfinite(rec.cop)
    raw_err = rec.cop - rec.zmp_ref
    single = np.array([st.support == "SS" for st in plan.stages], bool)[rec.stage]

    def rms(mask):
        return float(np.sqrt(np.mean(err[mask] ** 2))) if np.any(mask) else float("nan")

    grf_err = np.linalg.norm(grf - grf_ref, axis=1)
    grf_rel = float(np.sqrt(np.mean(grf_err[use] ** 2)) / np.sqrt(np.mean(np.sum(grf_ref[use] ** 2, axis=1))))
    body = plan.body
    root = [body.coordinate_index(c) for c in ("pelvis_x", "pelvis_y")]
    drift = float(np.linalg.norm(rec.q[-1, root] - rec.q_ref[-1, root]))
    actuated = body.actuated_index
    tracking = float(np.max(np.abs(rec.q[:, actuated] - rec.q_ref[:, actuated])))
    slip = 0.0
    for j, st in enumerate(plan.stages):
        in_stage = rec.stage == j
        for key in st.contact:
            x = rec.points[in_stage, body.foot_keys.index(key), 0]
            if len(x):
                slip = max(slip, float(x.max() - x.min()))
    return {"cop_zmp_rms_m": rms(loaded), "cop_zmp_rms_single_support_m": rms(loaded & single),
            "cop_zmp_rms_double_support_m": rms(loaded & ~single),
            "cop_zmp_max_m": float(np.max(np.abs(err[loaded]))) if np.any(loaded) else float("nan"),
            "grf_rms_rel_err": grf_rel, "root_drift_m": drift, "tracking_max_err_rad": tracking,
            "slip_max_m": slip,
            "required_friction": float(np.max(np.abs(grf[loaded, 0]) / grf[loaded, 1])) if np.any(loaded)
            else float("nan"),
            "contact_friction_max": float(np.max(rec.friction[use], initial=0.0)),
            "fell": bool(np.any(rec.fell)),
            "replay_completed": rec.diverged_at_s is None,
            "cop_zmp_rms_unfiltered_m": float(np.sqrt(np.mean(raw_err[raw_loaded] ** 2))) if np.any(raw_loaded)
            else float("nan"),
            "joint_range_excess_rad": joint_range_excess(body, plan.state(replay_times(plan))[0]),
            "replay_joint_range_excess_rad": joint_range_excess(body, rec.q)}


def joint_range_excess(body, q: np.ndarray) -> float:
    """Largest excursion [rad, or m] of the coordinates ``q`` (n, 13) beyond the body model's bounds (Eq. 17;
    an infinite bound is none); 0 within them.  On the plan it is the joint-range check (the replay's MuJoCo
    limits are off, ``replay``'s docstring); on the replay, how far tracking took a joint past its range
    (reported; ``tracking_max_err_rad`` bounds it for the joints)."""
    return float(np.max(np.maximum(q - body.upper, body.lower - q), initial=0.0))


def validate_plan(plan: Plan, thresholds: dict | None = None, gain: float = 1.0) -> Validation:
    """Run both checks on a plan; ``thresholds`` override the scenario's and the defaults.  ``gain`` scales the
    replay's feedback gains (``replay``: ``kp`` and ``kd`` both; 0.5 is a controller half as stiff), to find
    how weak a controller can still follow the plan."""
    limits = dict(DEFAULT_THRESHOLDS)
    limits["required_friction"] = plan.scenario.friction
    limits.update(plan.scenario.validation)          # the scenario's, then the command line's
    limits.update(thresholds or {})
    zmp_err, parts = inverse_check(plan)
    rec = replay(plan, gain=gain)
    filtered = filtered_series(rec)
    values = {"zmp_inverse_max_err_m": zmp_err, **replay_metrics(plan, rec, filtered)}
    checks = []
    for name, value in values.items():
        limit = limits[name]
        if isinstance(limit, bool):
            passed = bool(value) == limit
        elif limit == np.inf:
            passed = True                                   # reported only
        else:
            passed = bool(np.isfinite(value)) and value <= limit * (1 + 1e-9)
        checks.append(Check(name, value, limit, passed))
    return Validation(checks, rec, {"zmp_inverse_parts_m": parts, "replay_wall_time_s": rec.wall_time_s,
                                    "replay_diverged_at_s": rec.diverged_at_s,
                                    "settle_s": SETTLE_S, "force_filter_hz": FORCE_FILTER_HZ,
                                    "plan_filtered_as_replay": True, "feedback_gain": gain,
                                    "coordinates": list(plan.body.coordinates)}, filtered)


def write_validation(validation: Validation, path) -> dict:
    """validation.json: ``passed``, per check its value and threshold, and the replay's timing."""

    doc = versioned({"passed": validation.passed, "failed": validation.failed(),
                     "checks": {c.name: {"value": c.value, "threshold": c.threshold, "passed": c.passed}
                                for c in validation.checks},
                     **validation.extra})
    atomic_write_json(path, doc)
    return doc


def write_replay(validation: Validation, path) -> None:
    """``replay.npz``: the replay's time series, for plots and rendering (written atomically).

    ``t`` (n,) [s], ``q`` / ``q_ref`` (n, 13) simulated / planned coordinates,
    ``cop`` (n,) filtered centre of pressure [m], ``zmp_ref`` (n,) planned ZMP
    [m], ``zmp_filtered`` (n,) the planned ZMP through the CoP's filter (``filtered_reference``: what the
    CoP-ZMP checks compare ``cop`` with), ``grf`` (n, 2) filtered ground reaction [N], ``coordinates`` names.
    """
    import io


    rec = validation.replay
    f = validation.filtered or filtered_series(rec)
    buf = io.BytesIO()
    np.savez(buf, t=rec.t, q=rec.q, q_ref=rec.q_ref, cop=f["cop"], zmp_ref=rec.zmp_ref, zmp_filtered=f["zmp"],
             grf=f["grf"],
             coordinates=np.array(validation.extra["coordinates"]))
    atomic_write_bytes(path, buf.getvalue())
