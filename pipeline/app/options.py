"""Checks of command-line values: each bad one is one InputError line naming the option (exit 2), before any work."""

from __future__ import annotations

import math
import os
from pathlib import Path

from pipeline.errors import InputError


def parse_thresholds(items: list[str], defaults: dict) -> dict:
    """``--threshold NAME=VALUE`` items as a dict: NAME one of ``defaults``' keys, VALUE true/false where the
    default is a bool, else a finite number >= 0 (the largest value that passes)."""
    thresholds = {}
    for item in items:
        name, _, value = item.partition("=")
        if name not in defaults or not value:
            raise InputError("command line", "--threshold", f"expected NAME=VALUE with NAME one of "
                             f"{', '.join(defaults)}, got {item!r}")
        try:
            if isinstance(defaults[name], bool):
                if value.lower() not in ("true", "false"):
                    raise ValueError(value)
                thresholds[name] = value.lower() == "true"
            else:
                thresholds[name] = float(value)
        except ValueError:
            wanted = "true or false" if isinstance(defaults[name], bool) else "a number"
            raise InputError("command line", f"--threshold {name}", f"expected {wanted}, got {value!r}") from None
        limit = thresholds[name]
        if not isinstance(limit, bool) and not (math.isfinite(limit) and limit >= 0.0):
            raise InputError("command line", f"--threshold {name}", "expected a finite number >= 0 (the largest "
                             f"value that passes), got {value!r}")
    return thresholds


def check_positive(option: str, value: int | None) -> None:
    if value is not None and value < 1:
        raise InputError("command line", option, f"expected a positive integer, got {value}")


def check_number(option: str, value, high) -> None:
    """A finite number in (0, high] (an integer option's value is an int already, argparse saw to it)."""
    if not (math.isfinite(value) and 0 < value <= high):
        kind = "an integer" if isinstance(value, int) else "a finite number"
        raise InputError("command line", option, f"expected {kind} in (0, {high:g}], got {value:g}")


def check_output(path, kind: str) -> None:
    """``-o PATH`` can be written as a ``kind`` ("file" or "directory"): not an existing entry of the other
    kind, and its nearest existing parent a writable directory (InputError before any work)."""
    p = Path(path)
    field = f"-o {path}"
    if kind == "directory" and p.exists() and not p.is_dir():
        raise InputError("command line", field, "is a file; expected a directory")
    if kind == "file" and p.is_dir():
        raise InputError("command line", field, "is a directory; expected a file")
    parent = next((a for a in p.absolute().parents if a.exists()), None)
    if parent is not None and not parent.is_dir():
        raise InputError("command line", field, f"{parent} is a file; expected a directory")
    if parent is not None and not os.access(parent, os.W_OK | os.X_OK):
        raise InputError("command line", field, f"{parent} is not writable; expected a directory you may write to")
    if kind == "directory" and p.is_dir() and not os.access(p, os.W_OK | os.X_OK):
        raise InputError("command line", field, "is not writable; expected a directory you may write to")


def check_range(option: str, value, bounds) -> None:
    if value is not None and not bounds[0] <= value <= bounds[1]:
        raise InputError("command line", option, f"expected a value in [{bounds[0]:g}, {bounds[1]:g}], got {value:g}")
