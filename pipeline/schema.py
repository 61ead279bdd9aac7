"""Strict readers for YAML documents: every bad value becomes one InputError line."""

from __future__ import annotations

import difflib
import math
import re
from pathlib import Path
from typing import Any

import yaml

from pipeline.errors import InputError

#: Safe loading, by libyaml when PyYAML has it (the pure-Python loader took about 70 ms of building a problem,
#: reading the body model).
SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class DuplicateKey(yaml.YAMLError):
    """A mapping that names one key twice (YAML would silently keep the last value); ``first`` and ``second``
    are the lines (from 1) of the two."""

    def __init__(self, key: Any, first: int, second: int) -> None:
        super().__init__(f"duplicate key {key!r}")
        self.key, self.first, self.second = key, first, second


class _StrictLoader(SAFE_LOADER):
    """Safe loading that refuses a key given twice in one mapping (merge keys ``<<`` may still override)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=deep)
                line = key_node.start_mark.line + 1
                try:
                    if key in seen:
                        raise DuplicateKey(key, seen[key], line)
                    seen[key] = line
                except TypeError:                  # an unhashable key: the constructor says so below
                    continue
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: Path) -> Any:
    """Read a YAML file with safe loading; unreadable or malformed -> InputError."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(str(path), "", f"cannot read file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise InputError(str(path), "", "expected a UTF-8 text file") from None
    try:
        return yaml.load(text, Loader=_StrictLoader)
    except DuplicateKey as exc:
        where = f"on line {exc.first}" if exc.first == exc.second else f"on lines {exc.first} and {exc.second}"
        raise InputError(str(path), str(exc.key), f"given twice ({where}); expected each key once") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise InputError(str(path), "", f"invalid YAML{where}: {problem}") from None
    except (ValueError, TypeError, KeyError, AttributeError) as exc:   # a tag whose value does not convert
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise InputError(str(path), "", f"invalid YAML: a tagged value does not convert ({detail})") from None


class Reader:
    """Typed access to one YAML document, with field paths for error messages."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, field: str, message: str) -> InputError:
        return InputError(self.source, field, message)

    def mapping(self, value: Any, field: str, allowed: set[str], required: set[str] = frozenset()) -> dict:
        """Check ``value`` is a mapping with only ``allowed`` keys and all ``required`` ones."""
        if not isinstance(value, dict):
            raise self.fail(field or "(document)", f"expected a mapping, got {describe(value)}")
        for key in value:
            if not isinstance(key, str) or key not in allowed:
                near = difflib.get_close_matches(str(key), sorted(allowed), n=1)
                hint = f" (did you mean '{near[0]}'?)" if near else ""
                choices = ", ".join(sorted(allowed))
                raise self.fail(join(field, printable(key)), f"unknown key{hint}; expected one of: {choices}")
        for key in sorted(required):
            if key not in value:
                raise self.fail(join(field, key), "missing required key")
        return value

    def number(self, value: Any, field: str, low: float | None = None, high: float | None = None,
               *, low_open: bool = False) -> float:
        """A finite real number in [low, high] (``(low, high]`` when ``low_open``).

        Also takes exponent literals such as ``5e-5``, which YAML 1.1 (PyYAML)
        reads as text unless written ``5.0e-5``.
        """
        if isinstance(value, str) and EXPONENT_LITERAL.fullmatch(value.strip()):
            value = float(value)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(field, f"expected a number, got {describe(value)}")
        try:
            x = float(value)
        except OverflowError:                   # an integer beyond any float (400 digits)
            raise self.fail(field, f"expected a finite number, got an integer of about "
                            f"{int(value.bit_length() * 0.30103) + 1} digits (beyond any float)") from None
        if not math.isfinite(x):
            raise self.fail(field, f"expected a finite number, got {value!r}")
        if low is not None and (x < low or (low_open and x <= low)):
            op = ">" if low_open else ">="
            raise self.fail(field, f"expected a number {op} {low:g}, got {x:g}")
        if high is not None and x > high:
            raise self.fail(field, f"expected a number <= {high:g}, got {x:g}")
        return x

    def optional_number(self, value: Any, field: str, **bounds: Any) -> float | None:
        return None if value is None else self.number(value, field, **bounds)

    def integer(self, value: Any, field: str, low: int | None = None, high: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(field, f"expected an integer, got {describe(value)}")
        if low is not None and value < low:
            raise self.fail(field, f"expected an integer >= {low}, got {value}")
        if high is not None and value > high:
            raise self.fail(field, f"expected an integer <= {high}, got {value}")
        return value

    def boolean(self, value: Any, field: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(field, f"expected true or false, got {describe(value)}")
        return value

    def string(self, value: Any, field: str, choices: list[str] | None = None) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(field, f"expected a non-empty string, got {describe(value)}")
        if choices is not None and value not in choices:
            near = difflib.get_close_matches(value, choices, n=1)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            raise self.fail(field, f"unknown value '{value}'{hint}; expected one of: {', '.join(choices)}")
        return value

    def sequence(self, value: Any, field: str, length: int | None = None, min_length: int = 0) -> list:
        if not isinstance(value, list):
            raise self.fail(field, f"expected a list, got {describe(value)}")
        if length is not None and len(value) != length:
            raise self.fail(field, f"expected a list of {length} items, got {len(value)}")
        if len(value) < min_length:
            raise self.fail(field, f"expected at least {min_length} items, got {len(value)}")
        return value

    def vector2(self, value: Any, field: str) -> tuple[float, float]:
        items = self.sequence(value, field, length=2)
        return (self.number(items[0], f"{field}[0]"), self.number(items[1], f"{field}[1]"))


EXPONENT_LITERAL = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def join(field: str, key: str) -> str:
    return f"{field}.{key}" if field else key


def printable(key: Any) -> str:
    """A key as it can stand in a one-line message (repr when it has control characters)."""
    text = str(key)
    return text if text.isprintable() and text.strip() == text and text else repr(key)


def describe(value: Any) -> str:
    """Short description of a YAML value for error messages."""
    if value is None:
        return "nothing (null)"
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{type(value).__name__} {text}"


#: A name (a scenario's, a sweep's) is an identifier, never a path: it names the default output directory.
NAME_PATTERN = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,127}")


def check_name(r: Reader, value: object, field: str, names: str = "the output directory") -> str:
    """A scenario, sweep or object name: letters, digits, ``.``, ``_``, ``-``, not starting with a dot
    (InputError); ``names`` says what it names, for the message."""
    if not isinstance(value, str) or not NAME_PATTERN.fullmatch(value):
        shown = printable(value) if isinstance(value, str) and 0 < len(value) <= 40 else describe(value)
        raise r.fail(field, f"expected a name of letters, digits, '.', '_' and '-' (at most 128, not starting "
                     f"with a dot; it names {names}), got {shown}")
    return value
