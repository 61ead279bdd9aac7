"""``report.html``: one self-contained page summarizing a run directory, read top-down.

First a verdict line (converged, and at which of IPOPT's levels; validated; the judged realism figures outside
their ranges; the peak torque against strength), then the key figures with captions that say what to look
at (the chronophotograph, the ZMP with the replayed CoP, the joint moments), the other figures, and the
tables after them: the scenario, the solve (status, iterations, time, cost terms, for a solve
that did not converge its likely causes and the limits it pressed against,
constraint violations against their tolerances, stage durations, step
lengths, peak torques, carried objects), the MuJoCo checks as a table (value, threshold,
pass/fail) when ``validation.json`` exists, the realism figures against their
normative ranges, and every figure of the directory embedded as a
``data:image/png;base64`` URI: the page needs no other file and no network.
Everything written from the files is HTML-escaped.
"""

from __future__ import annotations

import base64
import json
from html import escape
from pathlib import Path

from pipeline.files.atomic import atomic_write_text
from pipeline.scenario.data import describe_loads
from pipeline.scenario.record import from_dict as scenario_from_dict

STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px; color: #222; }
h1 { font-size: 1.5em; } p.verdict { font-size: 1.05em; } figcaption { color: #444; font-size: 0.9em; }
h2 { font-size: 1.15em; border-bottom: 1px solid #ccc; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.pass { color: #176117; font-weight: 600; } .fail { color: #b00020; font-weight: 600; }
.info { color: #666; } figure { margin: 1em 0; } img { max-width: 100%; border: 1px solid #eee; }
pre { background: #f6f6f6; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
"""


def _num(value, digits: int = 4) -> str:
    """Plain text of a value (escape it where it enters the page)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (int, float)):
        return f"{value:.{digits}g}"
    return str(value)


#: What each figure shows and what to look at in it; in the page's order, the first three the key ones.
CAPTIONS = {
    "frames.png": "The motion: a figure at every stage boundary and mid single support, stance points marked. "
                  "Look for a posture no person would take: a lunge, a fold at the hips, a locked joint.",
    "zmp.png": "The zero moment point (black) inside its base of support (green) at every instant, and the "
               "centre of pressure of the MuJoCo replay (red) following it: a gap between them is what the "
               "validation's CoP checks measure.",
    "torques.png": "Internal joint moments per kg of body mass, extensors and plantarflexors positive, each "
                   "joint's strength dashed: a moment near its dashed line is a joint near its limit.",
    "joints.png": "Joint angles in degrees, flexion and dorsiflexion positive, over % of the gait cycle for a "
                  "steady task (else time): compare their shapes with a gait lab's.",
    "realism.png": "Every realism figure against its normative range, in range widths (grey: not judged for "
                   "this task).",
}


KEY_FIGURES = ("frames.png", "zmp.png", "torques.png")


def _level(result: dict) -> str:
    """How far a converged solve went: IPOPT's tolerance met, or its acceptable level."""
    if not result.get("converged"):
        return ""
    message = str(result.get("message") or "")
    return "at IPOPT's acceptable level" if "acceptable" in message else "to its tolerance"


def _verdict_line(result: dict, validation: dict | None) -> str:
    """The page's first line: the solve, the validation, the realism, the strength (as ``optimize`` says them)."""
    parts = []
    if result.get("converged"):
        parts.append(f'<span class="pass">converged</span> {escape(_level(result))} in '
                     f"{escape(str(result.get('iterations')))} iterations")
    else:
        parts.append(f'<span class="fail">{escape(str(result.get("status")))}</span>')
    if validation is not None:
        parts.append('validated in MuJoCo: ' + ('<span class="pass">passed</span>' if validation.get("passed")
                                                  else '<span class="fail">FAILED</span>'))
    figures = result.get("realism") or {}
    judged = [f for f in figures.values() if isinstance(f, dict) and f.get("outside") is not None]
    if judged:
        out = sum(bool(f["outside"]) for f in judged)
        parts.append(f"{out} of {len(judged)} judged realism figures outside their ranges")
    fractions = {name.removeprefix("peak_torque_"): f.get("strength_fraction") for name, f in figures.items()
                 if name.startswith("peak_torque_") and isinstance(f, dict) and f.get("strength_fraction")}
    if fractions:
        joint = max(fractions, key=fractions.get)
        share = fractions[joint]
        text = f"strongest effort: {joint} at {share:.2f} of its strength"
        parts.append(f'<span class="fail">{escape(text)}</span>' if share > 1.0 else escape(text))
    return '<p class="verdict">' + " · ".join(parts) + "</p>"


def _table(header: list[str], rows: list[list[str]], cls: str = "") -> str:
    """Rows are HTML already (escape their text before); a header of empty cells is left out (a key-value
    table)."""
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    thead = f"<thead><tr>{head}</tr></thead>" if any(header) else ""
    body = "".join("<tr>" + "".join(row) + "</tr>" for row in rows)
    return f'<table class="{cls}">{thead}<tbody>{body}</tbody></table>'


def _td(text: str, cls: str = "") -> str:
    return f'<td class="{cls}">{text}</td>' if cls else f"<td>{text}</td>"


def _verdict(passed, info: bool = False) -> str:
    """pass / FAIL, or info for a figure with no limit (``passed`` None, or ``info``)."""
    if passed is None or info:
        return _td("info", "info")
    return _td("pass", "pass") if passed else _td("FAIL", "fail")


def _scenario_section(result: dict) -> str:

    d = result["scenario"]                 # checked when the run directory was read (``load_motion``)
    loads = describe_loads(scenario_from_dict(d, "result.json").loads)
    rows = [["body", f"{d.get('body_model')} {_num(d.get('mass'))} kg, {_num(d.get('height'))} m"],
            ["ground", f"slope {_num(d.get('slope'))} rad, friction {_num(d.get('friction'))}"],
            ["loads", loads], ["stepping pattern", " ".join(d.get("pattern", []))],
            ["total time", f"{_num(d.get('total_time'))} s"],
            ["boundary states", " / ".join(d.get("boundary_states", []))],
            ["source", str(d.get("source"))]]
    table = _table(["", ""], [[_td(escape(k)), _td(escape(v))] for k, v in rows])
    full = escape(json.dumps(d, indent=2, allow_nan=False))
    return f"<h2>Scenario</h2>{table}<details><summary>resolved scenario</summary><pre>{full}</pre></details>"


def _solve_section(result: dict) -> str:
    rows = [["status", f"{result.get('status')} {_level(result)}".strip()], ["message", result.get("message")],
            ["strategy", (result.get("strategy") or {}).get("name")],
            ["iterations", result.get("iterations")], ["evaluations", result.get("evaluations")],
            ["wall time", f"{_num(result.get('wall_time_s'), 3)} s"], ["cost", _num(result.get("cost"), 6)]]
    rows += [[f"cost term {k}", _num(v, 5)] for k, v in (result.get("cost_terms") or {}).items()]
    out = "<h2>Solve</h2>" + _table(["", ""], [[_td(escape(str(k))), _td(escape(str(v)))] for k, v in rows])
    if not result.get("converged"):          # what ``optimize`` printed: the likely causes, the limits pressed
        for title, key in (("Likely causes", "diagnosis"), ("At a limit", "binding")):
            items = result.get(key) or []
            if items:
                out += f"<h3>{title}</h3><ul>" + "".join(f"<li>{escape(v)}</li>" for v in items) + "</ul>"
    tol, units = result.get("tolerances") or {}, result.get("units") or {}
    vrows = []
    for name, value in (result.get("violations") or {}).items():
        t = tol.get(name)
        ok = None if t is None or value is None else value <= t
        vrows.append([_td(escape(name)), _td(escape(_num(value)), "num"), _td(escape(_num(t)), "num"),
                      _td(escape(units.get(name, ""))), _verdict(ok)])
    out += "<h3>Constraint violations</h3>" + _table(["constraint", "violation", "tolerance", "unit", ""], vrows)
    names, durations = result.get("stage_names") or [], result.get("stage_durations_s") or []
    out += "<h3>Stages and steps</h3>" + _table(
        ["stage"] + [f"{j}: {n}" for j, n in enumerate(names)],
        [[_td("duration s")] + [_td(escape(_num(v, 3)), "num") for v in durations]])
    steps = result.get("step_lengths_m") or []
    out += _table(["step"] + [str(i + 1) for i in range(len(steps))],
                  [[_td("length m")] + [_td(escape(_num(v, 3)), "num") for v in steps]])
    peaks = result.get("peak_torque_Nm") or {}
    mass = (result.get("scenario") or {}).get("mass")
    per_kg = [_td(escape(_num(v / mass, 3)), "num") for v in peaks.values()] if mass else []
    out += "<h3>Peak joint torques (largest |torque| over the motion)</h3>" + _table(
        ["", *peaks], [[_td("N m"), *[_td(escape(_num(v, 4)), "num") for v in peaks.values()]],
                       *([[_td("N m/kg"), *per_kg]] if per_kg else [])])
    objects = result.get("objects") or []
    if objects:
        keys = ["name", "mass_kg", "points", "weight_N", "inertial_force_peak_N", "inertial_force_rms_N",
                "zmp_shift_peak_m", "zmp_shift_rms_m"]
        cells = [[_td(escape(" + ".join(o[k]) if k == "points" else _num(o.get(k)))) for k in keys] for o in objects]
        out += "<h3>Carried objects (units in the column names)</h3>" + _table(keys, cells)
    return out


def _validation_section(validation: dict | None) -> str:
    if validation is None:
        return "<h2>Validation in MuJoCo</h2><p>Not validated: run <code>gaitzmp validate DIR</code>.</p>"
    # a null threshold (strict JSON for no limit) is an information check, whatever its ``passed``
    rows = [[_td(escape(name)), _td(escape(_num(c.get("value"))), "num"),
             _td(escape(_num(c.get("threshold"))), "num"), _verdict(c.get("passed"), c.get("threshold") is None)]
            for name, c in (validation.get("checks") or {}).items()]
    verdict = '<span class="pass">passed</span>' if validation.get("passed") else '<span class="fail">FAILED</span>'
    return (f"<h2>Validation in MuJoCo: {verdict}</h2>"
            + _table(["check", "value", "threshold", "result"], rows, "checks"))


def _realism_section(figures: dict | None) -> str:
    if not figures:
        return ""
    rows = []
    for name, f in figures.items():
        band = "" if f.get("range") is None else f"[{_num(f['range'][0])}, {_num(f['range'][1])}]"
        outside = f.get("outside")
        if outside is None:
            verdict = _td(escape(f"not judged: {f['note']}") if f.get("note") else "", "info")
        else:
            verdict = _td("outside", "fail") if outside else _td("inside", "pass")
        rows.append([_td(escape(name)), _td(escape(_num(f.get("value"))), "num"), _td(escape(str(f.get("unit", "")))),
                     _td(escape(band)), verdict, _td(escape(str(f.get("source", ""))))])
    return ("<h2>Realism against normative bands</h2>"
            + _table(["figure", "value", "unit", "band", "", "source"], rows, "realism"))


def _figures_section(images: list[Path], title: str = "Figures") -> str:
    if not images:
        return ""
    out = [f"<h2>{escape(title)}</h2>"]
    for path in images:
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        caption = CAPTIONS.get(path.name, "")
        out.append(f'<figure><img alt="{escape(path.name)}" src="data:image/png;base64,{data}">'
                   f"<figcaption>{escape(caption)} ({escape(path.name)})</figcaption></figure>")
    return "".join(out)


def write_html(directory, result: dict, validation: dict | None, images: list[Path]) -> Path:
    """Write ``DIR/report.html`` atomically (module docstring); returns its path."""
    d = Path(directory)
    sc = result.get("scenario", {})
    title = f"gaitzmp: {sc.get('name', d.name)}"
    status = escape(str(result.get("status")))
    page = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{escape(title)}</title>'
            f"<style>{STYLE}</style></head><body><h1>{escape(title)} ({status})</h1>"
            + _verdict_line(result, validation)
            + _figures_section(sorted((p for p in images if p.name in KEY_FIGURES),
                                      key=lambda p: KEY_FIGURES.index(p.name)), "Key figures")
            + _figures_section([p for p in images if p.name not in KEY_FIGURES], "More figures")
            + _scenario_section(result) + _solve_section(result) + _validation_section(validation)
            + _realism_section(result.get("realism"))
            + f"<p class=\"info\">gaitzmp {escape(str((result.get('versions') or {}).get('gaitzmp', '')))}</p>"
            + "</body></html>\n")
    path = d / "report.html"
    atomic_write_text(path, page)
    return path
