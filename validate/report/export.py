"""Standard exports of a planned motion: OpenSim ``.mot`` and a resampled CSV.

Both are sampled from the B-spline of ``solution.npz`` at a uniform rate, so
any rate works.  The ``.mot`` file is OpenSim's Storage format (header,
``endheader``, a tab-separated table with ``time`` first); angles are in
degrees (``inDegrees=yes``), the pelvis translations in metres, and the
column names are this model's coordinate names (docs/models.md#names), or, with
``names="opensim"``, OpenSim's gait models' names, signs and frame
(``validate.report.opensim``), so that the file plays on such a model as it is.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.files.atomic import atomic_write_text
from validate.report.opensim import opensim_columns

FORMATS = ("mot", "csv")
#: Column names of an export: this model's, or OpenSim's gait models' (``.mot`` only).
NAMES = ("gaitzmp", "opensim")
DEFAULT_RATE_HZ = 100.0
MAX_RATE_HZ = 100000.0


def sample_times(total_time: float, rate_hz: float) -> np.ndarray:
    """Uniform times [s] from 0 to the end of the motion at ``rate_hz``, the end included."""
    if not (np.isfinite(rate_hz) and 0 < rate_hz <= MAX_RATE_HZ):
        raise InputError("command line", "--rate", f"expected a rate in (0, {MAX_RATE_HZ:g}] Hz, got {rate_hz:g}")
    n = int(np.floor(total_time * rate_hz + 1e-9)) + 1
    t = np.arange(n) / rate_hz
    return t if t[-1] >= total_time - 1e-12 else np.append(t, total_time)


def mot_text(name: str, t: np.ndarray, q: np.ndarray, coordinates, kinds, note: str | None = None) -> str:
    """OpenSim ``.mot`` text: angles (``kinds`` 'hinge') in degrees, translations in metres; ``note``: the header
    line that says which is which (the default names gaitzmp's pelvis translations)."""
    values = np.array(q, float, copy=True)
    for i, kind in enumerate(kinds):
        if kind == "hinge":
            values[:, i] = np.degrees(values[:, i])
    lines = [name, "version=1", f"nRows={len(t)}", f"nColumns={1 + len(coordinates)}", "inDegrees=yes", "",
             "Units are S.I. units (second, meters, Newtons, ...)",
             note or "Angles are in degrees; pelvis_x and pelvis_y are translations in meters.", "endheader",
             "\t".join(["time", *coordinates])]
    lines += ["\t".join(f"{v:.10g}" for v in (tk, *row)) for tk, row in zip(t, values, strict=True)]
    return "\n".join(lines) + "\n"


def csv_text(t: np.ndarray, q, qd, qdd, coordinates) -> str:
    """CSV resampled from the spline: ``t``, the coordinates [m, rad], ``d_`` rates and ``dd_`` accelerations."""
    header = ["t", *coordinates, *(f"d_{c}" for c in coordinates), *(f"dd_{c}" for c in coordinates)]
    rows = np.column_stack([t, q, qd, qdd])
    return ",".join(header) + "\n" + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows)


def read_mot(path) -> tuple[dict, list[str], np.ndarray]:
    """Read a ``.mot`` file back: header fields, column names, data (n, columns)."""
    text = Path(path).read_text().splitlines()
    end = text.index("endheader")
    header = dict(line.split("=", 1) for line in text[1:end] if "=" in line)
    header["name"] = text[0]
    columns = text[end + 1].split("\t")
    data = np.array([[float(v) for v in line.split("\t")] for line in text[end + 2:] if line.strip()])
    return header, columns, data


def export(motion, fmt: str, rate_hz: float = DEFAULT_RATE_HZ, output=None, names: str = "gaitzmp") -> Path:
    """Write ``motion.mot`` or ``motion_<rate>hz.csv`` (or ``output``) atomically; returns the path.  ``names``:
    ``gaitzmp`` (this model's coordinates) or ``opensim`` (OpenSim's names, signs and gravity frame; ``.mot``)."""

    if fmt not in FORMATS:
        raise InputError("command line", "--format", f"expected one of {', '.join(FORMATS)}, got {fmt!r}")
    if names not in NAMES:
        raise InputError("command line", "--names", f"expected one of {', '.join(NAMES)}, got {names!r}")
    if names == "opensim" and fmt != "mot":
        raise InputError("command line", "--names", "OpenSim's names are for --format mot; the CSV keeps gaitzmp's")
    t = sample_times(motion.total_time, rate_hz)
    q, qd, qdd = motion.state(t)
    body = motion.body
    d = Path(motion.directory)
    if fmt == "mot":
        path = Path(output) if output else d / ("motion_opensim.mot" if names == "opensim" else "motion.mot")
        if names == "opensim":
            columns, values, angles = opensim_columns(q, body.coordinates, motion.scenario.slope)
            text = mot_text(motion.scenario.name, t, values, columns, ["hinge" if a else "slide" for a in angles],
                            "Angles are in degrees, OpenSim's signs; pelvis_tx and pelvis_ty are the hip centre's "
                            "translations in meters, in the gravity frame (gaitzmp's validate.report.opensim).")
        else:
            text = mot_text(motion.scenario.name, t, q, body.coordinates, body.kinds)
        atomic_write_text(path, text)
    else:
        path = Path(output) if output else d / f"motion_{rate_hz:g}hz.csv"
        atomic_write_text(path, csv_text(t, q, qd, qdd, body.coordinates))
    return path
